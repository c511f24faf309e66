#include "sintonia/recorder/recording_reader.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <optional>
#include <sstream>

#include "sintonia/recorder/loop_file.h"
#include "recording.pb.h"
#include "sintonia/json/json.h"

namespace sintonia::recorder {
namespace {

using mcap::ByteView;

template <typename Proto>
Proto parse_proto(const mcap::MessageView& m, const std::string& topic) {
  Proto p;
  if (!p.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) {
    throw mcap::FormatError("message on " + topic + " does not parse as " + Proto::descriptor()->full_name());
  }
  return p;
}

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

std::string format_ns(std::uint64_t ns) {
  char b[64];
  std::snprintf(b, sizeof b, "%" PRIu64 ".%09" PRIu64, static_cast<std::uint64_t>(ns / 1'000'000'000U),
                static_cast<std::uint64_t>(ns % 1'000'000'000U));
  return b;
}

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

namespace {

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

Dataset extract_dataset(const std::map<std::string, LoopRecording>& loops, const DatasetRequest& req) {
  const std::string key = req.asset_id + "/" + req.loop_id;
  auto it = loops.find(key);
  if (it == loops.end()) {
    std::string known;
    for (const auto& [k, l] : loops) known += (known.empty() ? "" : ", ") + k;
    throw DatasetError("unknown loop " + key + " (recorded loops: " + (known.empty() ? "none" : known) + ")");
  }
  const LoopRecording& lr = it->second;
  Dataset d;
  d.request = req;

  std::vector<SampleRow> rows;
  if (!req.experiment_id.empty()) {
    const wire::ExperimentEvent* start = nullptr;
    const wire::ExperimentEvent* end = nullptr;
    for (const auto& e : lr.experiments) {
      if (e.experiment_id != req.experiment_id) continue;
      if (start == nullptr && e.phase == wire::ExperimentPhase::EXPERIMENT_STARTED) start = &e;
      else if (start != nullptr && end == nullptr && e.phase != wire::ExperimentPhase::EXPERIMENT_STARTED) end = &e;
    }
    if (start == nullptr) {
      std::string known;
      for (const auto& e : lr.experiments) {
        if (e.phase == wire::ExperimentPhase::EXPERIMENT_STARTED) known += (known.empty() ? "" : ", ") + e.experiment_id;
      }
      throw DatasetError("loop " + key + " has no STARTED marker for experiment \"" + req.experiment_id +
                         "\" (experiments: " + (known.empty() ? "none" : known) + ")");
    }
    if (end == nullptr) {
      throw DatasetError("experiment \"" + req.experiment_id + "\" of loop " + key +
                         " has no FINISHED or ABORTED marker (still running, or the marker was lost)");
    }
    d.markers = {*start, *end};
    d.outcome = phase_name(end->phase);
    d.start_step = start->step;
    d.end_step = end->step;
    d.start_ns = start->stamp_ns;
    d.end_ns = end->stamp_ns;
    for (const auto& s : lr.samples) {
      if (s.step >= start->step && s.step <= end->step) rows.push_back(s);
    }
  } else {
    if (req.to_ns < req.from_ns) {
      throw DatasetError("time range must have from_ns <= to_ns (got " + std::to_string(req.from_ns) +
                         " > " + std::to_string(req.to_ns) + ")");
    }
    d.start_ns = req.from_ns;
    d.end_ns = req.to_ns;
    for (const auto& s : lr.samples) {
      if (s.stamp_ns >= req.from_ns && s.stamp_ns <= req.to_ns) rows.push_back(s);
    }
  }

  // Time order, not seq order: seqs restart with the publisher, time does not.
  std::sort(rows.begin(), rows.end(), [](const SampleRow& a, const SampleRow& b) {
    return a.stamp_ns != b.stamp_ns ? a.stamp_ns < b.stamp_ns : a.seq < b.seq;
  });
  for (const auto& r : rows) {
    if (!d.samples.empty() && d.samples.back().seq == r.seq && d.samples.back().stamp_ns == r.stamp_ns) {
      ++d.loss.duplicates;
      continue;
    }
    if (!d.samples.empty() && r.seq > d.samples.back().seq + 1) {
      const std::uint64_t first = d.samples.back().seq + 1;
      d.loss.gaps.push_back({first, r.seq - first});
    }
    d.samples.push_back(r);
  }

  // Edges.
  if (!req.experiment_id.empty()) {
    const auto expected = static_cast<std::uint64_t>(d.end_step - d.start_step + 1);
    if (d.samples.empty()) {
      d.loss.gaps.push_back({0, expected});
    } else {
      const auto lead = static_cast<std::uint64_t>(d.samples.front().step - d.start_step);
      const auto trail = static_cast<std::uint64_t>(d.end_step - d.samples.back().step);
      if (lead > 0) d.loss.gaps.insert(d.loss.gaps.begin(), SeqRange{d.samples.front().seq - lead, lead});
      if (trail > 0) d.loss.gaps.push_back({d.samples.back().seq + 1, trail});
    }
  } else if (!d.samples.empty()) {
    // Neighbours just outside the range reveal samples lost at its edges.
    const SampleRow* before = nullptr;
    const SampleRow* after = nullptr;
    for (const auto& s : lr.samples) {
      if (s.stamp_ns < req.from_ns && (before == nullptr || s.stamp_ns > before->stamp_ns)) before = &s;
      if (s.stamp_ns > req.to_ns && (after == nullptr || s.stamp_ns < after->stamp_ns)) after = &s;
    }
    if (before != nullptr && d.samples.front().seq > before->seq + 1) {
      d.loss.gaps.insert(d.loss.gaps.begin(),
                         SeqRange{before->seq + 1, d.samples.front().seq - before->seq - 1});
    }
    if (after != nullptr && after->seq > d.samples.back().seq + 1) {
      d.loss.gaps.push_back({d.samples.back().seq + 1, after->seq - d.samples.back().seq - 1});
    }
  }
  d.loss.received = d.samples.size();
  for (const auto& g : d.loss.gaps) d.loss.missing += g.count;
  d.loss.expected = d.loss.received + d.loss.missing;
  if (req.experiment_id.empty() && !d.samples.empty()) {
    d.start_ns = d.samples.front().stamp_ns;
    d.end_ns = d.samples.back().stamp_ns;
  }

  // Gains: the last commit at or before the start, and every commit inside.
  const GainCommitEvent* in_force = nullptr;
  for (const auto& g : lr.gain_commits) {
    const bool inside = req.experiment_id.empty()
                            ? (g.stamp_ns >= req.from_ns && g.stamp_ns <= req.to_ns)
                            : (g.commit_step >= d.start_step && g.commit_step <= d.end_step);
    const bool before = req.experiment_id.empty() ? g.stamp_ns < req.from_ns : g.commit_step < d.start_step;
    if (before) in_force = &g;
    if (inside) d.gain_commits.push_back(g);
  }
  if (in_force != nullptr) d.gain_commits.insert(d.gain_commits.begin(), *in_force);
  return d;
}

void write_samples_csv(const std::string& asset_id, const std::string& loop_id,
                       const std::vector<SampleRow>& rows, std::ostream& out) {
  out << "asset_id,loop_id,seq,step,stamp_ns,ts_s,gain_version,experiment_id,reference,measurement,"
         "control,schedule,switched_off\n";
  char b[512];
  for (const auto& r : rows) {
    std::string exp = r.experiment_id;
    if (exp.find_first_of(",\"\n") != std::string::npos) {
      std::string e = "\"";
      for (char c : exp) e += (c == '"') ? std::string("\"\"") : std::string(1, c);
      exp = e + "\"";
    }
    std::snprintf(b, sizeof b, "%" PRIu64 ",%" PRId64 ",%" PRId64 ",%.17g,%" PRIu64 ",", r.seq, r.step,
                  r.stamp_ns, r.ts_s, r.gain_version);
    out << asset_id << ',' << loop_id << ',' << b << exp;
    std::snprintf(b, sizeof b, ",%.17g,%.17g,%.17g,%.17g,%d\n", r.reference, r.measurement, r.control,
                  r.schedule, r.switched_off ? 1 : 0);
    out << b;
  }
}

DatasetReply answer_dataset_request(const std::vector<ByteView>& files, const DatasetRequest& req,
                                    ByteSink& out) {
  DatasetReply r;
  try {
    const Dataset d = extract_dataset(load_loops(files), req);
    r.outcome = d.outcome;
    r.start_ns = d.start_ns;
    r.end_ns = d.end_ns;
    r.loss = d.loss;
    const IoStatus st = write_dataset_mcap(d, out);
    if (!st.ok) {
      r.error = st.error;
      return r;
    }
    r.ok = true;
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

IoStatus write_dataset_mcap(const Dataset& d, ByteSink& sink, mcap::WriterOptions options) {
  LoopFile f(sink, d.request.asset_id, d.request.loop_id, std::move(options));
  for (const auto& g : d.gain_commits) f.write_gain_commit(g);
  for (const auto& m : d.markers) f.write_experiment(m);
  for (const auto& s : d.samples) f.write_sample(s);
  std::string gaps;
  for (const auto& g : d.loss.gaps) {
    gaps += (gaps.empty() ? "" : ",") + std::to_string(g.first_seq) + ":" + std::to_string(g.count);
  }
  f.writer().add_metadata("sintonia.dataset",
                          {{"asset_id", d.request.asset_id},
                           {"loop_id", d.request.loop_id},
                           {"experiment_id", d.request.experiment_id},
                           {"from_ns", std::to_string(d.request.from_ns)},
                           {"to_ns", std::to_string(d.request.to_ns)},
                           {"outcome", d.outcome},
                           {"expected", std::to_string(d.loss.expected)},
                           {"received", std::to_string(d.loss.received)},
                           {"missing", std::to_string(d.loss.missing)},
                           {"duplicates", std::to_string(d.loss.duplicates)},
                           {"gaps", gaps}});
  return f.writer().close();
}

}  // namespace sintonia::recorder
