#include "sintonia/recorder/recorder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "sintonia/recorder/loop_directory.h"
#include "sintonia/recorder/recover.h"

namespace sintonia::recorder {

std::string check_id(const std::string& field, const std::string& value) {
  bool ok = !value.empty() && value.size() <= 64 && value != "." && value != "..";
  for (char c : value) {
    const bool allowed = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                         c == '_' || c == '.' || c == '-';
    ok = ok && allowed;
  }
  if (ok) return "";
  return field + " must match [A-Za-z0-9_.-]{1,64} (got \"" + value + "\")";
}

void RecorderConfig::validate() const {
  if (output_dir.empty()) throw std::invalid_argument("output_dir must not be empty");
  writer.validate();
  if (rotate_bytes != 0 && rotate_bytes < 64 * 1024) {
    throw std::invalid_argument("rotate_bytes must be 0 or >= 65536 (got " +
                                std::to_string(rotate_bytes) + ")");
  }
  if (rotate_period_ns < 0) {
    throw std::invalid_argument("rotate_period_ns must be >= 0 (got " +
                                std::to_string(rotate_period_ns) + ")");
  }
  if (chunk_flush_period_ns <= 0) {
    throw std::invalid_argument("chunk_flush_period_ns must be > 0 (got " +
                                std::to_string(chunk_flush_period_ns) + ")");
  }
  if (retry_period_ns <= 0) {
    throw std::invalid_argument("retry_period_ns must be > 0 (got " +
                                std::to_string(retry_period_ns) + ")");
  }
  for (const auto& l : loops) {
    const auto slash = l.find('/');
    if (slash == std::string::npos) {
      throw std::invalid_argument("loops entries must be \"asset_id/loop_id\" (got \"" + l + "\")");
    }
    auto e = check_id("loops asset_id", l.substr(0, slash));
    if (e.empty()) e = check_id("loops loop_id", l.substr(slash + 1));
    if (!e.empty()) throw std::invalid_argument(e);
  }
}

struct Recorder::Loop {
  std::string asset_id;
  std::string loop_id;
  std::string key;
  std::unique_ptr<ByteSink> sink;
  std::unique_ptr<LoopFile> file;
  std::string path;
  std::int64_t file_start_ns = 0;
  std::int64_t chunk_open_since_ns = -1;  // wall time the open chunk got its first message
  std::uint32_t file_index = 0;
  GapTracker tracker;
  LoopStatus status;
  std::int64_t failed_at_ns = 0;
  // Per-file accounting, written as metadata at close.
  std::uint64_t file_samples = 0;
  std::uint64_t file_gaps = 0;
  std::uint64_t file_gap_samples = 0;
  std::uint64_t file_late = 0;
  std::uint64_t file_duplicates = 0;
};

Recorder::Recorder(RecorderConfig config, FileSystem& fs)
    : config_((config.validate(), std::move(config))), fs_(fs), selected_(config_.loops.begin(), config_.loops.end()) {}

Recorder::~Recorder() { close(); }

std::string Recorder::loop_dir(const Loop& l) const {
  return config_.output_dir + "/" + l.asset_id + "/" + l.loop_id;
}

void Recorder::resume(Loop& l) {
  std::vector<std::string> paths;
  if (const IoStatus st = list_recordings(fs_, loop_dir(l), paths); !st.ok) {
    warnings_.push_back(l.key + ": gap accounting not resumed: " + st.error);
    return;
  }
  std::map<std::string, LoopRecording> loops;
  for (auto p = paths.rbegin(); p != paths.rend(); ++p) {
    mcap::Bytes bytes;
    const IoStatus read = fs_.read(*p, bytes);
    std::string problem = read.ok ? read_recording(bytes, loops) : read.error;
    if (!problem.empty()) {
      warnings_.push_back(l.key + ": " + quarantine(fs_, *p, std::move(problem)).warning());
      continue;
    }
    mcap::RecordVisitor skip;
    if (!mcap::scan_mcap(bytes, skip).complete) recover_in_place(l, *p, bytes);
    const auto it = loops.find(l.key);
    if (it == loops.end() || it->second.samples.empty()) continue;  // an empty file: look further back
    const auto& rows = it->second.samples;
    const SampleRow& newest = *std::max_element(rows.begin(), rows.end(), [](const SampleRow& a, const SampleRow& b) {
      return a.stamp_ns != b.stamp_ns ? a.stamp_ns < b.stamp_ns : a.seq < b.seq;
    });
    l.tracker.resume(newest.seq + 1, newest.stamp_ns);
    l.status.resumed_from = *p;
    l.status.resumed_next_seq = newest.seq + 1;
    return;
  }
}

void Recorder::recover_in_place(const Loop& l, const std::string& path, const mcap::Bytes& bytes) {
  // Rebuilt beside it and renamed over it: a crash meanwhile leaves the torn file as it was.
  const std::string tmp = path + ".recovering";
  fs_.remove(tmp);  // a leftover of a crash during an earlier recovery
  IoStatus st;
  if (auto sink = fs_.create(tmp, st)) {
    mcap::RecoverReport r;
    try {
      r = mcap::recover_mcap(bytes, *sink, std::nullopt, config_.writer);
      st = r.output;
    } catch (const std::exception& e) {  // the file is untrusted input: keep it as it is
      st = IoStatus::Fail(std::string("recover: ") + e.what());
    }
    const IoStatus closed = sink->close();
    if (st.ok) st = closed;
    sink.reset();
    if (st.ok) st = fs_.rename(tmp, path);
    if (st.ok) {
      warnings_.push_back(l.key + ": recovered torn " + path + ": kept " + std::to_string(r.messages) +
                          " messages (" + std::to_string(r.kept_bytes) + " bytes), dropped " +
                          std::to_string(r.dropped_bytes) + " bytes (" + r.source_problem + ")");
      return;
    }
    fs_.remove(tmp);
  }
  warnings_.push_back(l.key + ": torn " + path + " left as it is (readable up to its tear): " + st.error);
}

bool Recorder::open_file(Loop& l, std::int64_t now_ns) {
  const std::string dir = loop_dir(l);
  IoStatus st = fs_.make_directories(dir);
  if (!st.ok) {
    fail(l, st.error, now_ns);
    return false;
  }
  char name[64];
  std::snprintf(name, sizeof name, "/%lld_%04u.mcap", static_cast<long long>(now_ns), l.file_index);
  const std::string path = dir + name;
  auto sink = fs_.create(path, st);
  if (!sink) {
    fail(l, st.error, now_ns);
    return false;
  }
  l.sink = std::move(sink);
  l.file = std::make_unique<LoopFile>(*l.sink, l.asset_id, l.loop_id, config_.writer);
  if (l.file->writer().failed()) {
    // Not even the magic and header fit (a full disk): a file without them is no recording and
    // would only make every later read of this loop fail, so it goes.
    const std::string error = l.file->writer().status().error;
    l.file.reset();
    l.sink.reset();
    const IoStatus removed = fs_.remove(path);
    fail(l, removed.ok ? error : error + "; and " + removed.error, now_ns);
    return false;
  }
  l.path = path;
  l.file_start_ns = now_ns;
  l.chunk_open_since_ns = -1;
  ++l.file_index;
  l.status.current_file = path;
  l.status.files.push_back(path);
  l.status.failed = false;
  l.status.error.clear();
  l.file_samples = l.file_gaps = l.file_gap_samples = l.file_late = l.file_duplicates = 0;
  return true;
}

void Recorder::close_file(Loop& l) {
  if (!l.file) return;
  auto& w = l.file->writer();
  const auto& t = l.tracker;
  w.add_metadata("sintonia.loop", {{"asset_id", l.asset_id},
                                   {"loop_id", l.loop_id},
                                   {"file_index", std::to_string(l.file_index - 1)},
                                   {"clean_close", "true"}});
  w.add_metadata("sintonia.streams",
                 {{"topic", samples_topic(l.asset_id, l.loop_id)},
                  {"file.samples", std::to_string(l.file_samples)},
                  {"file.gap_events", std::to_string(l.file_gaps)},
                  {"file.gap_samples", std::to_string(l.file_gap_samples)},
                  {"file.late_samples", std::to_string(l.file_late)},
                  {"file.duplicate_samples", std::to_string(l.file_duplicates)},
                  {"stream.first_seq", std::to_string(t.first_seq())},
                  {"stream.next_expected_seq", std::to_string(t.next_expected())},
                  {"stream.expected", std::to_string(t.expected())},
                  {"stream.received", std::to_string(t.received())},
                  {"stream.missing", std::to_string(t.missing())},
                  {"stream.duplicates", std::to_string(t.duplicates())},
                  {"stream.late", std::to_string(t.late())},
                  {"stream.restarts", std::to_string(t.restarts())},
                  {"stream.lost_io", std::to_string(l.status.samples_lost_io)}});
  const IoStatus st = w.close();
  if (!st.ok) {
    l.status.failed = true;
    l.status.error = "recording of " + l.key + " failed at close: " + st.error;
  }
  l.file.reset();
  l.sink.reset();
  l.status.current_file.clear();
}

void Recorder::fail(Loop& l, std::string error, std::int64_t now_ns) {
  if (l.file) {
    // Messages of the open chunk die with the file.
    l.status.samples_lost_io += l.file->writer().open_chunk_messages(l.file->samples_channel());
    const bool holds_data = l.file->writer().chunk_count() > 0;
    l.file->writer().close();
    l.file.reset();
    l.sink.reset();
    if (!holds_data) {
      // Header and channels only: no recording, and every retry on a full disk would add one.
      if (const IoStatus removed = fs_.remove(l.path); removed.ok) {
        l.status.files.pop_back();
      } else {
        error += "; and " + removed.error;
      }
    }
  }
  l.status.failed = true;
  l.status.error = "recording of " + l.key + " stopped: " + error;
  l.status.current_file.clear();
  l.failed_at_ns = now_ns;
}

Recorder::Loop* Recorder::loop_for(const std::string& asset_id, const std::string& loop_id,
                                   std::int64_t now_ns, IngestStatus& st) {
  std::string e = check_id("asset_id", asset_id);
  if (e.empty()) e = check_id("loop_id", loop_id);
  if (!e.empty()) {
    st = {IngestResult::kRejected, e};
    return nullptr;
  }
  if (closed_) {
    st = {IngestResult::kFailed, "recorder is closed"};
    return nullptr;
  }
  const std::string key = asset_id + "/" + loop_id;
  auto it = loops_.find(key);
  if (it == loops_.end()) {
    if (!selected_.empty() && selected_.count(key) == 0) {
      st = {IngestResult::kIgnored, "loop " + key + " is not selected for recording"};
      return nullptr;
    }
    auto l = std::make_unique<Loop>();
    l->asset_id = asset_id;
    l->loop_id = loop_id;
    l->key = key;
    l->status.loop = key;
    it = loops_.emplace(key, std::move(l)).first;
    resume(*it->second);
    open_file(*it->second, now_ns);
  }
  Loop* l = it->second.get();
  if (!l->file) {
    st = {IngestResult::kFailed, l->status.error};
  }
  return l;
}

void Recorder::after_write(Loop& l, std::int64_t now_ns) {
  if (!l.file) return;
  auto& w = l.file->writer();
  if (w.failed()) {
    fail(l, w.status().error, now_ns);
    return;
  }
  if (w.open_chunk_messages() == 0) {
    l.chunk_open_since_ns = -1;
  } else if (l.chunk_open_since_ns < 0) {
    l.chunk_open_since_ns = now_ns;
  }
  if (config_.rotate_bytes > 0 && w.bytes_written() + w.open_chunk_bytes() >= config_.rotate_bytes) {
    close_file(l);
    open_file(l, now_ns);
  }
}

IngestStatus Recorder::ingest(const wire::SampleBatch& b, std::int64_t now_ns) {
  IngestStatus st;
  const std::size_t n = b.measurement.size();
  std::string e;
  if (!(std::isfinite(b.ts_s) && b.ts_s > 0)) {
    char got[32];
    std::snprintf(got, sizeof got, "%g", b.ts_s);
    e = std::string("ts_s must be finite and > 0 (got ") + got + ")";
  } else if (b.first_stamp_ns < 0) {
    e = "first_stamp_ns must be >= 0 (got " + std::to_string(b.first_stamp_ns) + ")";
  } else if (n == 0 || b.reference.size() != n || b.control.size() != n ||
             !(b.schedule.empty() || b.schedule.size() == n)) {
    e = "reference, measurement, control must have equal length >= 1 and schedule that length or 0 "
        "(got " + std::to_string(b.reference.size()) + ", " + std::to_string(n) + ", " +
        std::to_string(b.control.size()) + ", " + std::to_string(b.schedule.size()) + ")";
  }
  if (!e.empty()) return {IngestResult::kRejected, b.asset_id + "/" + b.loop_id + ": " + e};
  Loop* l = loop_for(b.asset_id, b.loop_id, now_ns, st);
  if (l == nullptr) return st;
  if (!l->file) {
    l->status.samples_lost_io += n;
    return st;
  }
  l->tracker.observe(b.first_seq, n, b.first_stamp_ns, anomalies_, accepted_);
  for (const auto& a : anomalies_) {
    l->file->write_gap(a, b.first_stamp_ns);
    if (a.kind == GapKind::kGap) {
      ++l->file_gaps;
      l->file_gap_samples += a.range.count;
    } else if (a.kind == GapKind::kLate) {
      l->file_late += a.range.count;
    } else if (a.kind == GapKind::kDuplicate) {
      l->file_duplicates += a.range.count;
    }
  }
  std::uint64_t to_write = 0;
  for (const auto& r : accepted_) to_write += r.count;
  if (l->file->writer().failed()) {
    l->status.samples_lost_io += to_write;
    fail(*l, l->file->writer().status().error, now_ns);
    return {IngestResult::kFailed, l->status.error};
  }
  const double ts_ns = b.ts_s * 1e9;
  SampleRow row;
  row.ts_s = b.ts_s;
  row.gain_version = b.gain_version;
  row.experiment_id = b.experiment_id;
  row.switched_off = b.switched_off;
  bool ok = true;
  for (const auto& r : accepted_) {
    for (std::uint64_t seq = r.first_seq; ok && seq < r.first_seq + r.count; ++seq) {
      const std::size_t i = static_cast<std::size_t>(seq - b.first_seq);
      row.seq = seq;
      row.step = b.first_step + static_cast<std::int64_t>(i);
      row.stamp_ns = b.first_stamp_ns + std::llround(static_cast<double>(i) * ts_ns);
      row.reference = b.reference[i];
      row.measurement = b.measurement[i];
      row.control = b.control[i];
      row.schedule = b.schedule.empty() ? 0.0 : b.schedule[i];
      // A failed write still appended this sample to the (now lost) open chunk: fail() counts it.
      ok = l->file->write_sample(row).ok;
      ++l->file_samples;
      ++l->status.samples_recorded;
      --to_write;
    }
  }
  if (!ok) l->status.samples_lost_io += to_write;  // the rest of the batch never reached a writer
  after_write(*l, now_ns);
  if (!l->file && l->status.failed) return {IngestResult::kFailed, l->status.error};
  return st;
}

IngestStatus Recorder::ingest(const wire::ExperimentEvent& ev, std::int64_t now_ns) {
  IngestStatus st;
  if (ev.stamp_ns < 0) return {IngestResult::kRejected, "stamp_ns must be >= 0"};
  if (ev.experiment_id.empty()) return {IngestResult::kRejected, "experiment_id must not be empty"};
  if (ev.phase != wire::ExperimentPhase::EXPERIMENT_STARTED && ev.phase != wire::ExperimentPhase::EXPERIMENT_FINISHED &&
      ev.phase != wire::ExperimentPhase::EXPERIMENT_ABORTED) {
    return {IngestResult::kRejected, "phase must be EXPERIMENT_STARTED, EXPERIMENT_FINISHED or EXPERIMENT_ABORTED (got " +
                                         std::to_string(static_cast<int>(ev.phase)) + ")"};
  }
  Loop* l = loop_for(ev.asset_id, ev.loop_id, now_ns, st);
  if (l == nullptr || !l->file) return st;
  l->file->write_experiment(ev);
  ++l->status.events_recorded;
  after_write(*l, now_ns);
  if (!l->file) return {IngestResult::kFailed, l->status.error};
  return st;
}

IngestStatus Recorder::ingest(const GainCommitEvent& ev, std::int64_t now_ns) {
  IngestStatus st;
  if (ev.stamp_ns < 0) return {IngestResult::kRejected, "stamp_ns must be >= 0"};
  Loop* l = loop_for(ev.asset_id, ev.loop_id, now_ns, st);
  if (l == nullptr || !l->file) return st;
  l->file->write_gain_commit(ev);
  ++l->status.events_recorded;
  after_write(*l, now_ns);
  if (!l->file) return {IngestResult::kFailed, l->status.error};
  return st;
}

void Recorder::tick(std::int64_t now_ns) {
  if (closed_) return;
  for (auto& [key, lp] : loops_) {
    Loop& l = *lp;
    if (!l.file) {
      if (l.status.failed && now_ns - l.failed_at_ns >= config_.retry_period_ns) open_file(l, now_ns);
      continue;
    }
    if (l.chunk_open_since_ns >= 0 && now_ns - l.chunk_open_since_ns >= config_.chunk_flush_period_ns) {
      l.file->writer().flush_chunk();
      l.chunk_open_since_ns = -1;
      if (l.file->writer().failed()) {
        fail(l, l.file->writer().status().error, now_ns);
        continue;
      }
    }
    if (config_.rotate_period_ns > 0 && now_ns - l.file_start_ns >= config_.rotate_period_ns) {
      close_file(l);
      open_file(l, now_ns);
    }
  }
}

IoStatus Recorder::flush(const std::string& asset_id, const std::string& loop_id) {
  const std::string key = asset_id + "/" + loop_id;
  auto it = loops_.find(key);
  if (it == loops_.end()) return IoStatus::Fail("unknown loop " + key + " (not recorded by this recorder)");
  Loop& l = *it->second;
  if (!l.file) return IoStatus::Fail(l.status.error.empty() ? "loop " + key + " has no open file" : l.status.error);
  const IoStatus st = l.file->writer().flush_chunk();
  l.chunk_open_since_ns = -1;
  if (!st.ok) fail(l, st.error, l.failed_at_ns);
  return st;
}

void Recorder::close() {
  if (closed_) return;
  for (auto& [key, l] : loops_) close_file(*l);
  closed_ = true;
}

std::vector<LoopStatus> Recorder::status() const {
  std::vector<LoopStatus> out;
  for (const auto& [key, l] : loops_) {
    LoopStatus s = l->status;
    s.samples_expected = l->tracker.expected();
    s.samples_missing = l->tracker.missing();
    s.duplicates = l->tracker.duplicates();
    s.late = l->tracker.late();
    s.gap_events = l->tracker.gap_events();
    s.samples_in_open_chunk = l->file ? l->file->writer().open_chunk_messages(l->file->samples_channel()) : 0;
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::string> Recorder::take_warnings() {
  std::vector<std::string> out;
  out.swap(warnings_);
  return out;
}

std::vector<std::string> Recorder::selected_but_unseen() const {
  std::vector<std::string> out;
  for (const auto& k : selected_) {
    if (loops_.count(k) == 0) out.push_back(k);
  }
  return out;
}

}  // namespace sintonia::recorder
