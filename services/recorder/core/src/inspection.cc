#include "sintonia/recorder/inspection.h"

#include <algorithm>

#include "proto_message.h"
#include "recording.pb.h"

namespace sintonia::recorder {
namespace {

using mcap::ByteView;

GapRecord to_gap(const recording::StreamGap& g) {
  GapRecord r;
  r.asset_id = g.asset_id();
  r.loop_id = g.loop_id();
  r.topic = g.topic();
  r.anomaly.kind = static_cast<GapKind>(static_cast<int>(g.kind()));
  r.anomaly.range = {g.first_seq(), g.count()};
  r.anomaly.next_expected_seq = g.next_expected_seq();
  r.detected_stamp_ns = g.detected_stamp_ns();
  return r;
}

class InfoVisitor : public mcap::RecordVisitor {
 public:
  explicit InfoVisitor(FileInfo& info) : info_(info) {}
  void on_schema(const mcap::Schema& s) override { schemas_[s.id] = s; }
  void on_channel(const mcap::Channel& c) override {
    if (index_.count(c.id) != 0) return;
    ChannelInfo ci;
    ci.id = c.id;
    ci.topic = c.topic;
    ci.message_encoding = c.message_encoding;
    ci.metadata = c.metadata;
    if (auto it = schemas_.find(c.schema_id); it != schemas_.end()) {
      ci.schema_name = it->second.name;
      ci.schema_encoding = it->second.encoding;
    }
    index_[c.id] = info_.channels.size();
    info_.channels.push_back(ci);
  }
  void on_message(const mcap::MessageView& m) override {
    auto it = index_.find(m.channel_id);
    if (it == index_.end()) return;
    ChannelInfo& c = info_.channels[it->second];
    if (c.message_count == 0) {
      c.first_log_time_ns = c.last_log_time_ns = m.log_time_ns;
    } else {
      c.first_log_time_ns = std::min(c.first_log_time_ns, m.log_time_ns);
      c.last_log_time_ns = std::max(c.last_log_time_ns, m.log_time_ns);
    }
    ++c.message_count;
    if (c.topic == kGapsTopic && c.schema_name == "sintonia.recording.StreamGap") {
      info_.gaps.push_back(to_gap(parse_proto<recording::StreamGap>(m, c.topic)));
    }
  }
  void on_metadata(const mcap::Metadata& m) override { info_.metadata.push_back(m); }

 private:
  FileInfo& info_;
  std::map<std::uint16_t, mcap::Schema> schemas_;
  std::map<std::uint16_t, std::size_t> index_;
};

}  // namespace

bool FileInfo::has_gaps() const {
  for (const auto& s : streams) {
    if (s.gap_events > 0) return true;
  }
  return false;
}

FileInfo inspect_file(ByteView file) {
  FileInfo info;
  InfoVisitor v(info);
  info.scan = mcap::scan_mcap(file, v);
  if (info.scan.complete) info.index_problem = mcap::verify_indexes(file, info.scan);
  bool first = true;
  for (const auto& c : info.channels) {
    info.message_count += c.message_count;
    if (c.message_count == 0) continue;
    if (first) {
      info.first_log_time_ns = c.first_log_time_ns;
      info.last_log_time_ns = c.last_log_time_ns;
      first = false;
    } else {
      info.first_log_time_ns = std::min(info.first_log_time_ns, c.first_log_time_ns);
      info.last_log_time_ns = std::max(info.last_log_time_ns, c.last_log_time_ns);
    }
  }
  for (const auto& c : info.channels) {
    if (c.schema_name != "sintonia.recording.Sample") continue;
    StreamLossInfo s;
    s.topic = c.topic;
    s.samples = c.message_count;
    for (const auto& g : info.gaps) {
      if (g.topic != c.topic) continue;
      switch (g.anomaly.kind) {
        case GapKind::kGap:
          ++s.gap_events;
          s.gap_samples += g.anomaly.range.count;
          break;
        case GapKind::kLate:
          s.late_samples += g.anomaly.range.count;
          break;
        case GapKind::kDuplicate:
          s.duplicate_samples += g.anomaly.range.count;
          break;
        case GapKind::kRestart:
          ++s.restarts;
          break;
      }
    }
    info.streams.push_back(s);
  }
  return info;
}

}  // namespace sintonia::recorder
