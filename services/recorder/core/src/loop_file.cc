#include "sintonia/recorder/loop_file.h"

#include "sintonia/recorder/protobuf_schema.h"
#include "recording.pb.h"

namespace sintonia::recorder {
namespace {

std::uint64_t log_time(std::int64_t stamp_ns) {
  return stamp_ns < 0 ? 0 : static_cast<std::uint64_t>(stamp_ns);
}

mcap::ByteView view(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

}  // namespace

LoopFile::LoopFile(ByteSink& sink, const std::string& asset_id, const std::string& loop_id,
                   mcap::WriterOptions options)
    : asset_id_(asset_id),
      loop_id_(loop_id),
      writer_(sink, std::move(options)),
      sample_(std::make_unique<recording::Sample>()) {
  const std::map<std::string, std::string> meta{{"asset_id", asset_id}, {"loop_id", loop_id}};
  auto schema = [&](const google::protobuf::Descriptor* d) {
    return writer_.add_schema(d->full_name(), "protobuf", file_descriptor_set(d));
  };
  samples_ch_ = writer_.add_channel(samples_topic(asset_id, loop_id),
                                    schema(recording::Sample::descriptor()), "protobuf", meta);
  experiment_ch_ = writer_.add_channel(experiment_topic(asset_id, loop_id),
                                       schema(recording::ExperimentEvent::descriptor()), "protobuf",
                                       meta);
  gain_ch_ = writer_.add_channel(gain_commit_topic(asset_id, loop_id),
                                 schema(recording::GainCommitEvent::descriptor()), "protobuf", meta);
  gaps_ch_ = writer_.add_channel(kGapsTopic, schema(recording::StreamGap::descriptor()), "protobuf",
                                 meta);
}

LoopFile::~LoopFile() = default;

IoStatus LoopFile::write_sample(const SampleRow& r) {
  recording::Sample& s = *sample_;
  s.set_seq(r.seq);
  s.set_step(r.step);
  s.set_stamp_ns(r.stamp_ns);
  s.set_ts_s(r.ts_s);
  s.set_gain_version(r.gain_version);
  s.set_experiment_id(r.experiment_id);
  s.set_reference(r.reference);
  s.set_measurement(r.measurement);
  s.set_control(r.control);
  s.set_schedule(r.schedule);
  s.set_switched_off(r.switched_off);
  s.SerializeToString(&scratch_);
  return writer_.write_message(samples_ch_, static_cast<std::uint32_t>(r.seq), log_time(r.stamp_ns),
                               log_time(r.stamp_ns), view(scratch_));
}

IoStatus LoopFile::write_experiment(const wire::ExperimentEvent& e) {
  recording::ExperimentEvent m;
  m.set_asset_id(e.asset_id);
  m.set_loop_id(e.loop_id);
  m.set_experiment_id(e.experiment_id);
  m.set_phase(static_cast<recording::ExperimentEvent::Phase>(recorded_phase(e.phase)));
  m.set_step(e.step);
  m.set_stamp_ns(e.stamp_ns);
  m.set_reason(e.reason);
  m.SerializeToString(&scratch_);
  return writer_.write_message(experiment_ch_, experiment_seq_++, log_time(e.stamp_ns),
                               log_time(e.stamp_ns), view(scratch_));
}

IoStatus LoopFile::write_gain_commit(const GainCommitEvent& g) {
  recording::GainCommitEvent m;
  m.set_asset_id(g.asset_id);
  m.set_loop_id(g.loop_id);
  m.set_version(g.version);
  m.set_hash(g.hash);
  for (double v : g.values) m.add_values(v);
  m.set_commit_step(g.commit_step);
  m.set_stamp_ns(g.stamp_ns);
  m.SerializeToString(&scratch_);
  return writer_.write_message(gain_ch_, gain_seq_++, log_time(g.stamp_ns), log_time(g.stamp_ns),
                               view(scratch_));
}

IoStatus LoopFile::write_gap(const SeqAnomaly& a, std::int64_t detected_stamp_ns) {
  recording::StreamGap m;
  m.set_asset_id(asset_id_);
  m.set_loop_id(loop_id_);
  m.set_topic(samples_topic(asset_id_, loop_id_));
  m.set_kind(static_cast<recording::StreamGap::Kind>(static_cast<int>(a.kind)));
  m.set_first_seq(a.range.first_seq);
  m.set_count(a.range.count);
  m.set_next_expected_seq(a.next_expected_seq);
  m.set_detected_stamp_ns(detected_stamp_ns);
  m.SerializeToString(&scratch_);
  return writer_.write_message(gaps_ch_, gap_seq_++, log_time(detected_stamp_ns),
                               log_time(detected_stamp_ns), view(scratch_));
}

}  // namespace sintonia::recorder
