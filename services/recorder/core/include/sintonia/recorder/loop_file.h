// One MCAP file holding the streams of one loop: the four channels (samples, experiment markers,
// gain commits, gaps), their protobuf schemas, and typed write calls. Used by the Recorder and by
// the dataset writer.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/mcap_writer.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recording {
class Sample;
}

namespace sintonia::recorder {

class LoopFile {
 public:
  /// Writes the header, schemas and channels to `sink` (not owned). Channel metadata carries
  /// asset_id and loop_id. Throws std::invalid_argument on bad writer options.
  LoopFile(ByteSink& sink, const std::string& asset_id, const std::string& loop_id,
           mcap::WriterOptions options);
  ~LoopFile();
  LoopFile(const LoopFile&) = delete;
  LoopFile& operator=(const LoopFile&) = delete;

  /// log_time = publish_time = row.stamp_ns; MCAP sequence = low 32 bits of row.seq.
  IoStatus write_sample(const SampleRow& row);
  IoStatus write_experiment(const wire::ExperimentEvent& e);
  IoStatus write_gain_commit(const GainCommitEvent& g);
  IoStatus write_gap(const SeqAnomaly& a, std::int64_t detected_stamp_ns);

  std::uint16_t samples_channel() const { return samples_ch_; }
  mcap::McapWriter& writer() { return writer_; }
  const mcap::McapWriter& writer() const { return writer_; }

 private:
  std::string asset_id_;
  std::string loop_id_;
  mcap::McapWriter writer_;
  std::uint16_t samples_ch_ = 0;
  std::uint16_t experiment_ch_ = 0;
  std::uint16_t gain_ch_ = 0;
  std::uint16_t gaps_ch_ = 0;
  std::uint32_t experiment_seq_ = 0;
  std::uint32_t gain_seq_ = 0;
  std::uint32_t gap_seq_ = 0;
  std::unique_ptr<recording::Sample> sample_;  // reused: no per-sample allocation in protobuf
  std::string scratch_;
};

}  // namespace sintonia::recorder
