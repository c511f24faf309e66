#include "sintonia/recorder/loop_recording.h"

#include <optional>

#include "proto_message.h"
#include "recording.pb.h"

namespace sintonia::recorder {
namespace {

using mcap::ByteView;

class LoopsVisitor : public mcap::RecordVisitor {
 public:
  explicit LoopsVisitor(std::map<std::string, LoopRecording>& loops) : loops_(loops) {}
  void on_schema(const mcap::Schema& s) override { schema_names_[s.id] = s.name; }
  void on_channel(const mcap::Channel& c) override {
    Ch ch;
    ch.topic = c.topic;
    auto a = c.metadata.find("asset_id");
    auto l = c.metadata.find("loop_id");
    if (a == c.metadata.end() || l == c.metadata.end()) return;
    ch.key = a->second + "/" + l->second;
    ch.schema = schema_names_[c.schema_id];
    auto& lr = loops_[ch.key];
    lr.asset_id = a->second;
    lr.loop_id = l->second;
    channels_[c.id] = ch;
  }
  void on_message(const mcap::MessageView& m) override {
    auto it = channels_.find(m.channel_id);
    if (it == channels_.end()) return;
    const Ch& ch = it->second;
    LoopRecording& lr = loops_[ch.key];
    if (ch.schema == "sintonia.recording.Sample") {
      const auto s = parse_proto<recording::Sample>(m, ch.topic);
      lr.samples.push_back(SampleRow{s.seq(), s.step(), s.stamp_ns(), s.ts_s(), s.gain_version(),
                                     s.experiment_id(), s.reference(), s.measurement(), s.control(),
                                     s.schedule(), s.switched_off()});
    } else if (ch.schema == "sintonia.recording.ExperimentEvent") {
      const auto e = parse_proto<recording::ExperimentEvent>(m, ch.topic);
      lr.experiments.push_back(wire::ExperimentEvent{e.asset_id(), e.loop_id(), e.experiment_id(),
                                                     phase_of_record(e.phase()), e.step(), e.stamp_ns(), e.reason()});
    } else if (ch.schema == "sintonia.recording.GainCommitEvent") {
      const auto g = parse_proto<recording::GainCommitEvent>(m, ch.topic);
      lr.gain_commits.push_back(GainCommitEvent{g.asset_id(), g.loop_id(), g.version(), g.hash(),
                                                {g.values().begin(), g.values().end()},
                                                g.commit_step(), g.stamp_ns()});
    }
  }

 private:
  struct Ch {
    std::string topic;
    std::string key;
    std::string schema;
  };
  std::map<std::string, LoopRecording>& loops_;
  std::map<std::uint16_t, std::string> schema_names_;
  std::map<std::uint16_t, Ch> channels_;
};

}  // namespace

std::map<std::string, LoopRecording> load_loops(const std::vector<ByteView>& files) {
  std::map<std::string, LoopRecording> loops;
  for (const auto& f : files) {
    LoopsVisitor v(loops);  // channel ids are per file
    // A closed file is read through its index; one that was never closed, by a scan.
    std::optional<mcap::IndexedMcap> ix;
    try {
      ix = mcap::open_indexed(f);
    } catch (const mcap::FormatError&) {
      ix.reset();
    }
    if (ix) {
      for (const auto& [id, sc] : ix->schemas) v.on_schema(sc);
      for (const auto& [id, c] : ix->channels) v.on_channel(c);
      mcap::read_indexed(f, *ix, v);
    } else {
      mcap::scan_mcap(f, v);
    }
  }
  return loops;
}

}  // namespace sintonia::recorder
