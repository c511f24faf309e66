#pragma once
// Every topic of the running system: its name, wire type and QoS class, defined once. Daemons and
// tools take their topics from here; request/reply services are named by kService* and use
// `<service>/request` and `<service>/reply` (request_reply.h).
#include "sintonia/transport/typed.h"

namespace sintonia::transport::topics {

// Plant <-> controller, one pair per plant instance (keyed by asset_id).
inline TopicSpec plant_output() { return topic<wire::PlantOutput>("sintonia/plant/output", QosClass::kCommand, 256); }
inline TopicSpec actuation() { return topic<wire::Actuation>("sintonia/plant/actuation", QosClass::kCommand, 256); }

// What each loop level did, sample by sample (batched), for the recorder and the tuner.
inline TopicSpec loop_samples() { return topic<wire::SampleBatch>("sintonia/loop/samples", QosClass::kStreamReliable, 1024); }
inline TopicSpec experiment_events() { return topic<wire::ExperimentEvent>("sintonia/experiment/events", QosClass::kStreamReliable, 256); }

// The recorder's dataset files, in pieces, before its DatasetReply (kServiceDatasets).
inline TopicSpec dataset_chunks() { return topic<wire::DatasetChunk>("sintonia/recorder/dataset", QosClass::kStreamReliable, 256); }

// Live state: late joiners receive the current value per key.
inline TopicSpec assets() { return topic<wire::AssetDescriptor>("sintonia/fleet/assets", QosClass::kState); }
inline TopicSpec loops() { return topic<wire::LoopDescriptor>("sintonia/fleet/loops", QosClass::kState); }
inline TopicSpec gain_state() { return topic<wire::GainState>("sintonia/gains/state", QosClass::kState); }
inline TopicSpec mode_state() { return topic<wire::ModeState>("sintonia/mode/state", QosClass::kState); }
inline TopicSpec job_status() { return topic<wire::JobStatus>("sintonia/tuning/status", QosClass::kState); }
inline TopicSpec job_results() { return topic<wire::JobResult>("sintonia/tuning/results", QosClass::kState); }
inline TopicSpec heartbeats() { return topic<wire::Heartbeat>("sintonia/health/heartbeat", QosClass::kState); }

// Request/reply services.
inline constexpr const char* kServiceGains = "sintonia/gains";            // GainRequest -> GainReply
inline constexpr const char* kServiceExperiments = "sintonia/experiment";  // ExperimentCommand -> ExperimentAck
inline constexpr const char* kServiceMode = "sintonia/mode";              // ModeRequest -> ModeReply
inline constexpr const char* kServiceTuning = "sintonia/tuning";          // TuningRequest -> TuningReply
inline constexpr const char* kServiceJobControl = "sintonia/tuning/control";  // JobControl -> JobControlReply
inline constexpr const char* kServiceDatasets = "sintonia/recorder";      // DatasetRequest -> DatasetReply

}  // namespace sintonia::transport::topics
