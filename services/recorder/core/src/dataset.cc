#include "sintonia/recorder/dataset.h"

#include <algorithm>

namespace sintonia::recorder {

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

}  // namespace sintonia::recorder
