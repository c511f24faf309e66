#include "expected_json.h"

#include <cinttypes>
#include <cstdio>
#include <sstream>

namespace sintonia::recorder::testing {
namespace {

std::string q(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}
std::string i64(std::int64_t v) { return "\"" + std::to_string(v) + "\""; }
std::string u64(std::uint64_t v) { return "\"" + std::to_string(v) + "\""; }
std::string dbl(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

ExpectedMessage expect_sample(const std::string& asset, const std::string& loop, const SampleRow& r) {
  std::ostringstream o;
  o << "{\"seq\":" << u64(r.seq) << ",\"step\":" << i64(r.step) << ",\"stamp_ns\":" << i64(r.stamp_ns)
    << ",\"ts_s\":" << dbl(r.ts_s) << ",\"gain_version\":" << u64(r.gain_version)
    << ",\"experiment_id\":" << q(r.experiment_id) << ",\"reference\":" << dbl(r.reference)
    << ",\"measurement\":" << dbl(r.measurement) << ",\"control\":" << dbl(r.control)
    << ",\"schedule\":" << dbl(r.schedule) << ",\"switched_off\":" << (r.switched_off ? "true" : "false") << "}";
  return {samples_topic(asset, loop), static_cast<std::uint64_t>(r.stamp_ns), o.str()};
}

ExpectedMessage expect_experiment(const wire::ExperimentEvent& e) {
  std::ostringstream o;
  o << "{\"asset_id\":" << q(e.asset_id) << ",\"loop_id\":" << q(e.loop_id) << ",\"experiment_id\":"
    << q(e.experiment_id) << ",\"phase\":" << q(phase_name(e.phase)) << ",\"step\":" << i64(e.step)
    << ",\"stamp_ns\":" << i64(e.stamp_ns) << ",\"reason\":" << q(e.reason) << "}";
  return {experiment_topic(e.asset_id, e.loop_id), static_cast<std::uint64_t>(e.stamp_ns), o.str()};
}

ExpectedMessage expect_gain_commit(const GainCommitEvent& g) {
  std::ostringstream o;
  o << "{\"asset_id\":" << q(g.asset_id) << ",\"loop_id\":" << q(g.loop_id) << ",\"version\":" << u64(g.version)
    << ",\"hash\":" << q(g.hash) << ",\"values\":[";
  for (std::size_t i = 0; i < g.values.size(); ++i) o << (i ? "," : "") << dbl(g.values[i]);
  o << "],\"commit_step\":" << i64(g.commit_step) << ",\"stamp_ns\":" << i64(g.stamp_ns) << "}";
  return {gain_commit_topic(g.asset_id, g.loop_id), static_cast<std::uint64_t>(g.stamp_ns), o.str()};
}

ExpectedMessage expect_gap(const std::string& asset, const std::string& loop, const SeqAnomaly& a,
                           std::int64_t detected_stamp_ns) {
  std::ostringstream o;
  o << "{\"asset_id\":" << q(asset) << ",\"loop_id\":" << q(loop) << ",\"topic\":" << q(samples_topic(asset, loop))
    << ",\"kind\":" << q(gap_kind_name(a.kind)) << ",\"first_seq\":" << u64(a.range.first_seq)
    << ",\"count\":" << u64(a.range.count) << ",\"next_expected_seq\":" << u64(a.next_expected_seq)
    << ",\"detected_stamp_ns\":" << i64(detected_stamp_ns) << "}";
  return {kGapsTopic, static_cast<std::uint64_t>(detected_stamp_ns), o.str()};
}

std::string expected_loop_json(const std::string& dir, const std::string& asset, const std::string& loop,
                               std::size_t min_files, const std::vector<ExpectedMessage>& messages) {
  std::ostringstream o;
  o << "{\"dir\":" << q(dir) << ",\"min_files\":" << min_files << ",\"channels\":[";
  const std::pair<std::string, std::string> ch[] = {
      {samples_topic(asset, loop), "sintonia.recording.Sample"},
      {experiment_topic(asset, loop), "sintonia.recording.ExperimentEvent"},
      {gain_commit_topic(asset, loop), "sintonia.recording.GainCommitEvent"},
      {kGapsTopic, "sintonia.recording.StreamGap"}};
  for (std::size_t i = 0; i < 4; ++i) {
    o << (i ? "," : "") << "{\"topic\":" << q(ch[i].first) << ",\"schemaName\":" << q(ch[i].second)
      << ",\"schemaEncoding\":\"protobuf\",\"messageEncoding\":\"protobuf\",\"metadata\":{\"asset_id\":" << q(asset)
      << ",\"loop_id\":" << q(loop) << "}}";
  }
  o << "],\"messages\":[\n";
  for (std::size_t i = 0; i < messages.size(); ++i) {
    o << (i ? ",\n" : "") << "{\"topic\":" << q(messages[i].topic) << ",\"logTime\":\"" << messages[i].log_time_ns
      << "\",\"fields\":" << messages[i].fields_json << "}";
  }
  o << "]}\n";
  return o.str();
}

}  // namespace sintonia::recorder::testing
