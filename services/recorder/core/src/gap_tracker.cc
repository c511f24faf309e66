#include "sintonia/recorder/gap_tracker.h"

#include <algorithm>
#include <stdexcept>

namespace sintonia::recorder {

std::string samples_topic(const std::string& a, const std::string& l) { return "/" + a + "/" + l + "/samples"; }
std::string experiment_topic(const std::string& a, const std::string& l) { return "/" + a + "/" + l + "/experiment"; }
std::string gain_commit_topic(const std::string& a, const std::string& l) { return "/" + a + "/" + l + "/gain_commit"; }

int recorded_phase(wire::ExperimentPhase p) { return static_cast<int>(p) + 1; }
wire::ExperimentPhase phase_of_record(int recorded) { return static_cast<wire::ExperimentPhase>(recorded - 1); }

const char* phase_name(wire::ExperimentPhase p) {
  switch (p) {
    case wire::ExperimentPhase::EXPERIMENT_STARTED: return "STARTED";
    case wire::ExperimentPhase::EXPERIMENT_FINISHED: return "FINISHED";
    case wire::ExperimentPhase::EXPERIMENT_ABORTED: return "ABORTED";
  }
  return "?";
}

const char* gap_kind_name(GapKind k) {
  switch (k) {
    case GapKind::kGap: return "GAP";
    case GapKind::kLate: return "LATE";
    case GapKind::kDuplicate: return "DUPLICATE";
    case GapKind::kRestart: return "RESTART";
  }
  return "?";
}

void GapTracker::open_gap(std::uint64_t a, std::uint64_t b, std::vector<SeqAnomaly>& anomalies) {
  gaps_[a] = b;
  missing_ += b - a;
  ++gap_events_;
  anomalies.push_back({GapKind::kGap, {a, b - a}, next_expected_});
  if (gaps_.size() > kMaxOpenGaps) gaps_.erase(gaps_.begin());  // stays counted as missing
}

void GapTracker::resume(std::uint64_t next_expected_seq, std::int64_t newest_stamp_ns) {
  if (started_) throw std::logic_error("GapTracker::resume on a stream already started");
  started_ = true;
  resumed_run_ = true;
  first_seq_ = next_expected_seq;
  next_expected_ = next_expected_seq;
  newest_stamp_ns_ = newest_stamp_ns;
}

void GapTracker::observe(std::uint64_t a, std::uint64_t n, std::int64_t first_stamp_ns,
                         std::vector<SeqAnomaly>& anomalies, std::vector<SeqRange>& accepted) {
  anomalies.clear();
  accepted.clear();
  if (n == 0) return;
  const std::uint64_t b = a + n;
  if (!started_) {
    started_ = true;
    first_seq_ = a;
    next_expected_ = a;
    newest_stamp_ns_ = first_stamp_ns;
  } else if (b <= next_expected_ && first_stamp_ns > newest_stamp_ns_) {
    // Seqs went back while time went on: the publisher restarted. A new run starts at a.
    anomalies.push_back({GapKind::kRestart, {a, n}, next_expected_});
    ++restarts_;
    expected_before_ += next_expected_ - first_seq_;
    gaps_.clear();  // their samples stay counted in missing_
    resumed_run_ = false;
    first_seq_ = a;
    next_expected_ = a;
  }
  if (b > next_expected_) newest_stamp_ns_ = std::max(newest_stamp_ns_, first_stamp_ns);
  if (a < first_seq_ && resumed_run_) {
    // Below the point resumed from: the earlier files hold (or counted) these seqs.
    const std::uint64_t end = std::min(b, first_seq_);
    duplicates_ += end - a;
    anomalies.push_back({GapKind::kDuplicate, {a, end - a}, next_expected_});
    if (b <= first_seq_) return;
    a = first_seq_;
  } else if (a < first_seq_) {
    // Older than anything seen: extend the stream backwards.
    const std::uint64_t old_first = first_seq_;
    const std::uint64_t end = std::min(b, old_first);
    anomalies.push_back({GapKind::kLate, {a, end - a}, next_expected_});
    late_ += end - a;
    received_ += end - a;
    accepted.push_back({a, end - a});
    first_seq_ = a;
    if (end < old_first) open_gap(end, old_first, anomalies);
    if (b <= old_first) return;
    a = old_first;
  }
  // Below next_expected: late fills of open gaps, duplicates elsewhere.
  std::uint64_t cur = a;
  const std::uint64_t low_end = std::min(b, next_expected_);
  while (cur < low_end) {
    auto it = gaps_.upper_bound(cur);
    if (it != gaps_.begin()) {
      auto prev = std::prev(it);
      if (prev->second > cur) it = prev;  // cur lies inside prev
    }
    if (it == gaps_.end() || it->first >= low_end) {
      duplicates_ += low_end - cur;
      anomalies.push_back({GapKind::kDuplicate, {cur, low_end - cur}, next_expected_});
      break;
    }
    if (it->first > cur) {
      duplicates_ += it->first - cur;
      anomalies.push_back({GapKind::kDuplicate, {cur, it->first - cur}, next_expected_});
      cur = it->first;
    }
    const std::uint64_t g_first = it->first;
    const std::uint64_t g_end = it->second;
    const std::uint64_t fill_end = std::min(g_end, low_end);
    anomalies.push_back({GapKind::kLate, {cur, fill_end - cur}, next_expected_});
    accepted.push_back({cur, fill_end - cur});
    late_ += fill_end - cur;
    received_ += fill_end - cur;
    missing_ -= fill_end - cur;
    gaps_.erase(it);
    if (g_first < cur) gaps_[g_first] = cur;
    if (fill_end < g_end) gaps_[fill_end] = g_end;
    cur = fill_end;
  }
  // At or above next_expected: new samples, after a gap if the batch skipped some.
  if (b > next_expected_) {
    const std::uint64_t start = std::max(a, next_expected_);
    if (start > next_expected_) open_gap(next_expected_, start, anomalies);
    accepted.push_back({start, b - start});
    received_ += b - start;
    next_expected_ = b;
  }
}

std::vector<SeqRange> GapTracker::open_gaps() const {
  std::vector<SeqRange> out;
  for (const auto& [f, e] : gaps_) out.push_back({f, e - f});
  return out;
}

}  // namespace sintonia::recorder
