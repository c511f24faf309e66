#include "sintonia/recorder/render.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "sintonia/json/json.h"

namespace sintonia::recorder {
namespace {

std::string format_ns(std::uint64_t ns) {
  char b[64];
  std::snprintf(b, sizeof b, "%" PRIu64 ".%09" PRIu64, static_cast<std::uint64_t>(ns / 1'000'000'000U),
                static_cast<std::uint64_t>(ns % 1'000'000'000U));
  return b;
}

}  // namespace

std::string info_text(const std::string& path, const FileInfo& info) {
  std::ostringstream o;
  const auto& s = info.scan;
  o << "file:        " << path << "\n";
  o << "state:       "
    << (s.complete ? "closed (summary, indexes and CRCs valid)"
                   : "NOT CLOSED: " + s.problem + " (run `sintonia-record recover`)")
    << "\n";
  if (s.complete && !info.index_problem.empty()) o << "indexes:     INCONSISTENT: " << info.index_problem << "\n";
  o << "profile:     " << s.header.profile << "   library: " << s.header.library << "\n";
  o << "size:        " << s.file_size << " bytes";
  if (!s.complete) o << " (intact up to " << s.valid_end << ")";
  o << "\n";
  std::string comp;
  for (const auto& c : s.compressions) comp += (comp.empty() ? "" : ",") + (c.empty() ? std::string("none") : c);
  o << "chunks:      " << s.chunk_count << " (" << (comp.empty() ? "-" : comp) << ")\n";
  o << "messages:    " << info.message_count << "\n";
  if (info.message_count > 0) {
    o << "time span:   " << format_ns(info.first_log_time_ns) << " .. " << format_ns(info.last_log_time_ns)
      << " s (" << format_ns(info.last_log_time_ns - info.first_log_time_ns) << " s)\n";
  }
  o << "streams:\n";
  for (const auto& c : info.channels) {
    o << "  " << c.topic << "  [" << c.schema_name << "]  " << c.message_count << " msgs";
    if (c.message_count > 0) {
      o << ", " << format_ns(c.first_log_time_ns) << " .. " << format_ns(c.last_log_time_ns);
    }
    o << "\n";
  }
  o << "gaps:\n";
  bool any = false;
  for (const auto& st : info.streams) {
    o << "  " << st.topic << ": " << st.gap_events << " gap(s), " << st.gap_samples << " samples skipped, "
      << st.late_samples << " late, " << st.duplicate_samples << " duplicate, " << st.restarts
      << " publisher restart(s), net missing " << st.net_missing() << "\n";
    any = true;
  }
  for (const auto& g : info.gaps) {
    o << "    " << gap_kind_name(g.anomaly.kind) << " seq " << g.anomaly.range.first_seq << " +"
      << g.anomaly.range.count << " (expected " << g.anomaly.next_expected_seq << ", at "
      << format_ns(static_cast<std::uint64_t>(std::max<std::int64_t>(0, g.detected_stamp_ns))) << ")\n";
  }
  if (!any) o << "  (no sample streams)\n";
  for (const auto& m : info.metadata) {
    o << "metadata " << m.name << ":";
    for (const auto& [k, v] : m.metadata) o << " " << k << "=" << v;
    o << "\n";
  }
  return o.str();
}

std::string info_json(const std::string& path, const FileInfo& info) {
  const auto& s = info.scan;
  json::Json channels = json::Json::array();
  for (const auto& c : info.channels) {
    channels.push_back({{"id", c.id}, {"topic", c.topic}, {"schema", c.schema_name},
                        {"schema_encoding", c.schema_encoding}, {"message_encoding", c.message_encoding},
                        {"messages", c.message_count}, {"start_ns", c.first_log_time_ns},
                        {"end_ns", c.last_log_time_ns}});
  }
  json::Json streams = json::Json::array();
  for (const auto& st : info.streams) {
    streams.push_back({{"topic", st.topic}, {"samples", st.samples}, {"gap_events", st.gap_events},
                       {"gap_samples", st.gap_samples}, {"late_samples", st.late_samples},
                       {"duplicate_samples", st.duplicate_samples}, {"restarts", st.restarts},
                       {"net_missing", st.net_missing()}});
  }
  json::Json gaps = json::Json::array();
  for (const auto& g : info.gaps) {
    gaps.push_back({{"topic", g.topic}, {"kind", gap_kind_name(g.anomaly.kind)},
                    {"first_seq", g.anomaly.range.first_seq}, {"count", g.anomaly.range.count},
                    {"next_expected_seq", g.anomaly.next_expected_seq}, {"detected_stamp_ns", g.detected_stamp_ns}});
  }
  json::Json metadata = json::Json::array();
  for (const auto& m : info.metadata) {
    json::Json values = json::Json::object();
    for (const auto& [k, v] : m.metadata) values[k] = v;
    metadata.push_back({{"name", m.name}, {"values", std::move(values)}});
  }
  return json::dump({{"file", path}, {"closed", s.complete}, {"problem", s.problem},
                     {"index_problem", info.index_problem}, {"profile", s.header.profile},
                     {"library", s.header.library}, {"size_bytes", s.file_size},
                     {"intact_bytes", s.complete ? s.file_size : s.valid_end}, {"chunks", s.chunk_count},
                     {"messages", info.message_count}, {"start_ns", info.first_log_time_ns},
                     {"end_ns", info.last_log_time_ns}, {"channels", std::move(channels)},
                     {"streams", std::move(streams)}, {"gaps", std::move(gaps)}, {"metadata", std::move(metadata)}});
}

}  // namespace sintonia::recorder
