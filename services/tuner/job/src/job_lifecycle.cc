// JobEngine::Impl: the status and journal outputs, experiments and steps, and the ending of a job.
#include "job_engine_impl.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "sintonia/controller/lease.h"

namespace sintonia::tuner {

using namespace detail;
using wire::JobPhase;

double JobEngine::Impl::progress(const Job& j) const {
  static const std::map<JobPhase, double> frac{
      {JobPhase::PHASE_QUEUED, 0.0},     {JobPhase::PHASE_EXPERIMENT, 0.1},
      {JobPhase::PHASE_DATA, 0.4},       {JobPhase::PHASE_SOLVING, 0.5},
      {JobPhase::PHASE_VERIFYING, 0.6},  {JobPhase::PHASE_AWAITING_APPROVAL, 0.7},
      {JobPhase::PHASE_COMMITTING, 0.75}, {JobPhase::PHASE_GUARDED_TRIAL, 0.8}};
  const double n = static_cast<double>(std::max<std::size_t>(1, j.recipe.steps.size()));
  const auto it = frac.find(j.phase);
  const double f = it == frac.end() ? 1.0 : it->second;
  return std::min(100.0, 100.0 * (static_cast<double>(j.step) + f) / n);
}

void JobEngine::Impl::status(const Job& j, const std::string& message, std::vector<Action>& out, std::vector<wire::NamedValue> figures) {
  wire::JobStatus s;
  s.job_id = j.req.job_id;
  s.asset_id = j.req.asset_id;
  s.loop_id = j.step < j.recipe.steps.size() ? tuned_loop(j) : j.loop_ids.front();
  s.phase = j.phase;
  s.progress_pct = progress(j);
  s.message = message;
  s.figures = std::move(figures);
  out.push_back(PublishStatus{std::move(s)});
}

void JobEngine::Impl::journal(const Job& j, const std::string& reason, bool final, std::vector<Action>& out) {
  JournalRecord r;
  r.seq = ++journal_seq;
  r.job_id = j.req.job_id;
  r.requester = j.req.req.requester;
  r.request_id = j.req.req.request_id;
  r.asset_id = j.req.asset_id;
  r.recipe = j.req.recipe;
  r.loop_ids = j.loop_ids;
  r.policy = j.req.policy;
  r.phase = j.phase;
  r.step = static_cast<std::uint32_t>(j.step);
  for (const auto& id : j.loop_ids) {
    JournalLoop l;
    l.loop_id = id;
    l.pre_job_version = j.pre_job.at(id).version;
    const auto c = j.committed.find(id);
    l.committed_version = c == j.committed.end() ? 0 : c->second;
    l.gain_command_in_flight = (j.wait == Wait::kStage || j.wait == Wait::kCommit) && j.gain_loop == id;
    if (j.wait == Wait::kCommit && j.gain_loop == id) l.commit_in_flight_version = j.staged_version;
    r.loops.push_back(l);
  }
  if (experiment_in_flight(j.wait)) {
    r.experiment_in_flight = j.experiment_id;
    r.experiment_loop_id = j.experiment_loop;
  }
  r.final = final;
  r.reason = reason;
  out.push_back(WriteJournal{std::move(r)});
}

void JobEngine::Impl::set_phase(Job& j, JobPhase p, Wait w, const std::string& message, std::vector<Action>& out, std::vector<wire::NamedValue> figures) {
  j.phase = p;
  j.wait = w;
  journal(j, message, false, out);
  status(j, message, out, std::move(figures));
}

void JobEngine::Impl::start_experiment(Job& j, bool guard, double now_s, std::vector<Action>& out) {
  const RecipeStep& st = step_of(j);
  j.experiment_id = j.req.job_id + "-s" + std::to_string(j.step) + (guard ? "-guard-" : "-") +
                    std::to_string(++j.experiment_seq);
  j.experiment_loop = guard ? guard_excited_loop(j) : j.loop_ids[st.excite_loop_index];
  j.experiment_started_s = now_s;
  experiment_job[j.experiment_id] = j.req.job_id;
  out.push_back(StartExperiment{j.req.job_id, j.req.asset_id, j.experiment_loop, j.experiment_id,
                                guard ? st.guard_experiment : st.experiment, lease_s(j)});
  if (guard)
    set_phase(j, JobPhase::PHASE_GUARDED_TRIAL, Wait::kGuardAck,
              "step " + std::to_string(j.step + 1) + ": guarded trial " + j.experiment_id + " on " + j.experiment_loop,
              out);
  else
    set_phase(j, JobPhase::PHASE_EXPERIMENT, Wait::kExpAck,
              "step " + std::to_string(j.step + 1) + " (" + st.name + "): experiment " + j.experiment_id + " on " +
                  j.experiment_loop,
              out);
}

void JobEngine::Impl::next_step(Job& j, double now_s, std::vector<Action>& out) {
  ++j.step;
  j.monitor.reset();
  j.fresh_monitor.reset();
  j.streamed = false;
  j.step_data.reset();
  j.bus_data.reset();
  if (j.step >= j.recipe.steps.size()) {
    j.step = j.recipe.steps.size() - 1;
    finish(j, JobPhase::PHASE_DONE, "", out);
    return;
  }
  start_experiment(j, false, now_s, out);
}

void JobEngine::Impl::end_job(Job& j, JobPhase final_phase, const std::string& reason, double now_s, std::vector<Action>& out) {
  (void)now_s;
  if (j.ending) return;
  j.ending = true;
  j.final_phase = final_phase;
  j.final_reason = reason;
  if (experiment_in_flight(j.wait))
    out.push_back(StopExperiment{j.req.job_id, j.req.asset_id, j.experiment_loop, j.experiment_id, reason});
  std::set<std::string> to_roll;
  for (const auto& [loop_id, v] : j.committed) to_roll.insert(loop_id);
  // A stage in flight: the gain service handles requests in order, so a discard after it drops
  // whatever it staged. A commit in flight: its outcome decides whether a rollback is needed,
  // and with which expected version, so wait for its reply.
  if (j.wait == Wait::kStage) out.push_back(discard(j, j.gain_loop));
  if (j.wait == Wait::kCommit) j.await_commit_reply = true;
  for (const auto& loop_id : to_roll) rollback(j, loop_id, loop_of(j, loop_id).active.version, out);
  if (j.pending_rollbacks.empty() && !j.await_commit_reply) {
    finish(j, final_phase, reason, out);
    return;
  }
  j.wait = Wait::kRollback;
  journal(j, "restoring the pre-job gains: " + reason, false, out);
  status(j, "restoring the pre-job gains (" + reason + ")", out);
}

wire::GainRequest JobEngine::Impl::discard(Job& j, const std::string& loop_id) {
  wire::GainRequest g = gain_command(j, wire::GainAction::GAIN_DISCARD, loop_id);
  g.expected_version = loops.at(key(j.req.asset_id, loop_id)).active.version;
  return g;
}

// Back to the version active when the job started. `expected`: the version the loop is on now
// as far as the job knows (for a commit whose reply never came, the version it would have made).
void JobEngine::Impl::rollback(Job& j, const std::string& loop_id, std::uint64_t expected, std::vector<Action>& out) {
  wire::GainRequest g = gain_command(j, wire::GainAction::GAIN_ROLLBACK, loop_id);
  g.gains = j.pre_job.at(loop_id);
  g.expected_version = expected;
  g.target_version = j.pre_job.at(loop_id).version;
  j.rollbacks_sent[loop_id] = g;
  j.rollback_attempts[loop_id] = 1;
  out.push_back(std::move(g));
  j.pending_rollbacks.insert(loop_id);
}

void JobEngine::Impl::finish(Job& j, JobPhase final_phase, const std::string& reason, std::vector<Action>& out) {
  j.phase = final_phase;
  j.wait = Wait::kNone;
  j.ending = true;
  wire::JobResult res;
  res.job_id = j.req.job_id;
  res.asset_id = j.req.asset_id;
  res.loop_id = j.loop_ids.front();
  res.final_phase = final_phase;
  res.reason = reason;
  res.report_path = opt.report_root + "/" + j.req.job_id;
  res.jmr_before = res.jmr_after = res.jmr_predicted = res.jvr = res.condition_number =
      std::numeric_limits<double>::quiet_NaN();
  // The summary is the last tuned step's; every step is in the report.
  for (auto it = j.reports.rbegin(); it != j.reports.rend(); ++it) {
    if (it->method == "validation") continue;
    res.loop_id = it->loop_id;
    res.old_gains = it->old_gains;
    res.new_gains = it->new_gains;
    res.jmr_before = it->jmr_before;
    res.jmr_after = it->jmr_after;
    res.jmr_predicted = it->jmr_predicted;
    res.jvr = it->jvr;
    res.condition_number = it->condition_number;
    break;
  }
  // Named by the step's index in the report ("steps[2].voltage.jmr_after"): several steps of
  // one loop have figures of the same name, and a name must say which step it is.
  for (std::size_t i = 0; i < j.reports.size(); ++i) {
    const auto& s = j.reports[i];
    const std::string at = "steps[" + std::to_string(i) + "]." + s.loop_id + ".";
    res.figures.push_back({at + "jmr_before", s.jmr_before});
    res.figures.push_back({at + "jmr_after", s.jmr_after});
    res.figures.push_back({at + "jmr_predicted", s.jmr_predicted});
    for (const auto& f : s.figures) res.figures.push_back({at + f.name, f.value});
  }
  for (const auto& id : j.loop_ids) {
    const auto c = j.committed.find(id);
    const bool kept = final_phase == JobPhase::PHASE_DONE && c != j.committed.end();
    res.figures.push_back({id + ".active_version", static_cast<double>(loop_of(j, id).active.version)});
    res.figures.push_back({id + ".committed", kept ? 1.0 : 0.0});
    out.push_back(gain_command(j, wire::GainAction::GAIN_RELEASE, id));
  }
  // What is live, as the controller last said (its replies and GainState), not what the job meant.
  if (final_phase == JobPhase::PHASE_DONE) res.new_gains = loop_of(j, res.loop_id).active;
  JobReport rep;
  rep.job_id = j.req.job_id;
  rep.asset_id = j.req.asset_id;
  rep.recipe = j.req.recipe;
  rep.requester = j.req.req.requester;
  rep.policy = j.req.policy;
  rep.final_phase = final_phase;
  rep.reason = reason;
  rep.steps = j.reports;
  rep.trials = j.trials;
  out.push_back(WriteReport{std::move(rep)});
  journal(j, reason, true, out);
  status(j, reason.empty() ? "done" : reason, out);
  out.push_back(PublishResult{res});
  results[j.req.job_id] = res;
  for (const auto& id : j.loop_ids) holder.erase(key(j.req.asset_id, id));
  for (auto it = experiment_job.begin(); it != experiment_job.end();)
    it = it->second == j.req.job_id ? experiment_job.erase(it) : std::next(it);
  const std::string id = j.req.job_id;
  jobs.erase(id);  // j is dangling from here on
}

}  // namespace sintonia::tuner
