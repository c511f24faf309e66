#include "expected_json.h"

#include <string>

namespace sintonia::recorder::testing {
namespace {

using json::Json;

// protobuf's JSON mapping writes 64-bit integers as strings.
std::string i64(std::int64_t v) { return std::to_string(v); }
std::string u64(std::uint64_t v) { return std::to_string(v); }

}  // namespace

ExpectedMessage expect_sample(const std::string& asset, const std::string& loop, const SampleRow& r) {
  return {samples_topic(asset, loop), static_cast<std::uint64_t>(r.stamp_ns),
          Json{{"seq", u64(r.seq)}, {"step", i64(r.step)}, {"stamp_ns", i64(r.stamp_ns)}, {"ts_s", r.ts_s},
               {"gain_version", u64(r.gain_version)}, {"experiment_id", r.experiment_id},
               {"reference", r.reference}, {"measurement", r.measurement}, {"control", r.control},
               {"schedule", r.schedule}, {"switched_off", r.switched_off}}};
}

ExpectedMessage expect_experiment(const wire::ExperimentEvent& e) {
  return {experiment_topic(e.asset_id, e.loop_id), static_cast<std::uint64_t>(e.stamp_ns),
          Json{{"asset_id", e.asset_id}, {"loop_id", e.loop_id}, {"experiment_id", e.experiment_id},
               {"phase", phase_name(e.phase)}, {"step", i64(e.step)}, {"stamp_ns", i64(e.stamp_ns)},
               {"reason", e.reason}}};
}

ExpectedMessage expect_gain_commit(const GainCommitEvent& g) {
  return {gain_commit_topic(g.asset_id, g.loop_id), static_cast<std::uint64_t>(g.stamp_ns),
          Json{{"asset_id", g.asset_id}, {"loop_id", g.loop_id}, {"version", u64(g.version)}, {"hash", g.hash},
               {"values", g.values}, {"commit_step", i64(g.commit_step)}, {"stamp_ns", i64(g.stamp_ns)}}};
}

ExpectedMessage expect_gap(const std::string& asset, const std::string& loop, const SeqAnomaly& a,
                           std::int64_t detected_stamp_ns) {
  return {kGapsTopic, static_cast<std::uint64_t>(detected_stamp_ns),
          Json{{"asset_id", asset}, {"loop_id", loop}, {"topic", samples_topic(asset, loop)},
               {"kind", gap_kind_name(a.kind)}, {"first_seq", u64(a.range.first_seq)}, {"count", u64(a.range.count)},
               {"next_expected_seq", u64(a.next_expected_seq)}, {"detected_stamp_ns", i64(detected_stamp_ns)}}};
}

std::string expected_loop_json(const std::string& dir, const std::string& asset, const std::string& loop,
                               std::size_t min_files, const std::vector<ExpectedMessage>& messages) {
  const std::pair<std::string, std::string> ch[] = {
      {samples_topic(asset, loop), "sintonia.recording.Sample"},
      {experiment_topic(asset, loop), "sintonia.recording.ExperimentEvent"},
      {gain_commit_topic(asset, loop), "sintonia.recording.GainCommitEvent"},
      {kGapsTopic, "sintonia.recording.StreamGap"}};
  Json channels = Json::array();
  for (const auto& [topic, schema] : ch) {
    channels.push_back({{"topic", topic}, {"schemaName", schema}, {"schemaEncoding", "protobuf"},
                        {"messageEncoding", "protobuf"}, {"metadata", {{"asset_id", asset}, {"loop_id", loop}}}});
  }
  Json msgs = Json::array();
  for (const auto& m : messages) {
    msgs.push_back({{"topic", m.topic}, {"logTime", std::to_string(m.log_time_ns)}, {"fields", m.fields}});
  }
  return json::dump({{"dir", dir}, {"min_files", min_files}, {"channels", std::move(channels)},
                     {"messages", std::move(msgs)}}) +
         "\n";
}

}  // namespace sintonia::recorder::testing
