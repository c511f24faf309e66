// JobEngine: the events in, the actions out (the state and its parts: job_engine_impl.h).
#include "sintonia/tuner/job_engine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "job_engine_impl.h"
#include "sintonia/controller/lease.h"
#include "sintonia/signal/filter.h"
#include "sintonia/text/text.h"
#include "sintonia/tuner/candidate.h"
#include "sintonia/tuner/verification.h"
#include "sintonia/vrft/limits.h"

namespace sintonia::tuner {

using namespace detail;
using wire::JobPhase;

std::string phase_name(wire::JobPhase p) {
  const auto i = static_cast<std::size_t>(p);
  const auto& n = wire::EnumInfo<wire::JobPhase>::kNames;
  return i < n.size() ? std::string(n[i]) : "PHASE_#" + std::to_string(i);
}


// ------------------------------------------------------------------------------------ public
JobEngine::JobEngine(std::vector<LoopConfig> loops, EngineOptions opt) : impl_(std::make_unique<Impl>()) {
  impl_->opt = std::move(opt);
  for (auto& l : loops) {
    const std::string k = key(l.descriptor.asset_id, l.descriptor.loop_id);
    if (impl_->loops.count(k)) throw std::invalid_argument("loops: duplicate loop '" + k + "'");
    impl_->loops.emplace(k, std::move(l));
  }
}
JobEngine::~JobEngine() = default;
JobEngine::JobEngine(JobEngine&&) noexcept = default;
JobEngine& JobEngine::operator=(JobEngine&&) noexcept = default;

RequestOutcome JobEngine::on_request(const wire::TuningRequest& req, double now_s) {
  Impl& m = *impl_;
  RequestOutcome o;
  o.reply.job_id = req.job_id;
  o.reply.rep.request_id = req.req.request_id;
  o.reply.rep.responder = m.opt.responder;
  auto reject = [&](wire::ReplyStatus s, const std::string& why) {
    o.reply.rep.status = s;
    o.reply.rep.reason = why;
    o.actions.clear();
    return o;
  };
  using wire::ReplyStatus;
  if (req.job_id.empty()) return reject(ReplyStatus::STATUS_INVALID, "job_id must be non-empty");
  if (const auto r = m.restored_request.find(req.job_id);
      r != m.restored_request.end() && !r->second.empty() && r->second == req.req.request_id) {
    o.reply.rep.status = ReplyStatus::STATUS_OK;
    o.reply.rep.reason = "accepted before the tuner restarted; the job ended " +
                         phase_name(m.results.at(req.job_id).final_phase);
    return o;
  }
  if (m.jobs.count(req.job_id) || m.results.count(req.job_id))
    return reject(ReplyStatus::STATUS_INVALID, "job_id '" + req.job_id + "' was already used");
  if (req.loop_ids.empty()) return reject(ReplyStatus::STATUS_INVALID, "loop_ids must name at least one loop");
  if (const auto nf = first_non_finite(req); !nf.empty()) return reject(ReplyStatus::STATUS_INVALID, nf);
  // Sizes and scalars within their bounds (limits.h) before anything computes with them.
  if (const std::string p = request_bounds_problem(req); !p.empty()) return reject(ReplyStatus::STATUS_INVALID, p);
  if (!(req.experiment_timeout_s > 0.0))
    return reject(ReplyStatus::STATUS_INVALID, "experiment_timeout_s must be > 0 (got " + num(req.experiment_timeout_s) + ")");
  if (!(req.job_timeout_s > 0.0))
    return reject(ReplyStatus::STATUS_INVALID, "job_timeout_s must be > 0 (got " + num(req.job_timeout_s) + ")");
  std::vector<const LoopConfig*> loops;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < req.loop_ids.size(); ++i) {
    const std::string k = key(req.asset_id, req.loop_ids[i]);
    if (!seen.insert(k).second)
      return reject(ReplyStatus::STATUS_INVALID, "loop_ids[" + std::to_string(i) + "]: loop '" + req.loop_ids[i] + "' listed twice");
    const auto it = m.loops.find(k);
    if (it == m.loops.end())
      return reject(ReplyStatus::STATUS_NOT_FOUND, "loop_ids[" + std::to_string(i) + "]: unknown loop '" +
                                                       req.loop_ids[i] + "' of asset '" + req.asset_id + "'");
    if (const auto h = m.holder.find(k); h != m.holder.end())
      return reject(ReplyStatus::STATUS_BUSY, "loop_ids[" + std::to_string(i) + "]: loop '" + req.loop_ids[i] +
                                                  "' is busy with job '" + h->second + "'");
    const auto& allowed = it->second.descriptor.allowed_requesters;
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), req.req.requester) == allowed.end())
      return reject(ReplyStatus::STATUS_UNAUTHORIZED, "requester '" + req.req.requester +
                                                          "' is not allowed to change loop '" + req.loop_ids[i] + "'");
    loops.push_back(&it->second);
  }
  Recipe recipe;
  try {
    recipe = make_recipe(req, loops);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const bool mismatch = what.rfind("controller_class", 0) == 0 || what.rfind("method", 0) == 0 ||
                          what.find("hosts ") != std::string::npos;
    return reject(mismatch ? ReplyStatus::STATUS_REJECTED : ReplyStatus::STATUS_INVALID, what);
  }
  Impl::Job j;
  j.req = req;
  j.recipe = std::move(recipe);
  j.loop_ids = req.loop_ids;
  j.started_s = now_s;
  for (const auto* l : loops) j.pre_job[l->descriptor.loop_id] = l->active;
  for (const auto& id : req.loop_ids) m.holder[key(req.asset_id, id)] = req.job_id;
  Impl::Job& job = m.jobs.emplace(req.job_id, std::move(j)).first->second;
  o.reply.rep.status = ReplyStatus::STATUS_OK;
  job.wait = Wait::kLease;
  m.journal(job, "accepted", false, o.actions);
  for (const auto& id : job.loop_ids) {
    job.pending_leases.insert(id);
    o.actions.push_back(m.gain_command(job, wire::GainAction::GAIN_LEASE, id));
  }
  m.status(job, "taking the lease of " + std::to_string(job.loop_ids.size()) + " loop(s)", o.actions);
  return o;
}

ControlOutcome JobEngine::on_control(const wire::JobControl& c, double now_s) {
  Impl& m = *impl_;
  ControlOutcome o;
  o.reply.job_id = c.job_id;
  o.reply.rep.request_id = c.req.request_id;
  o.reply.rep.responder = m.opt.responder;
  const auto it = m.jobs.find(c.job_id);
  if (it == m.jobs.end()) {
    const auto r = m.results.find(c.job_id);
    o.reply.rep.status = wire::ReplyStatus::STATUS_NOT_FOUND;
    o.reply.rep.reason = r == m.results.end() ? "unknown job '" + c.job_id + "'"
                                              : "job '" + c.job_id + "' already ended in " + phase_name(r->second.final_phase);
    if (r != m.results.end()) o.reply.phase = r->second.final_phase;
    return o;
  }
  Impl::Job& j = it->second;
  for (const auto& id : j.loop_ids) {
    const auto& allowed = m.loop_of(j, id).descriptor.allowed_requesters;
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), c.req.requester) == allowed.end()) {
      o.reply.rep.status = wire::ReplyStatus::STATUS_UNAUTHORIZED;
      o.reply.rep.reason = "requester '" + c.req.requester + "' is not allowed to control loop '" + id + "'";
      o.reply.phase = j.phase;
      return o;
    }
  }
  const std::string job_id = c.job_id;
  if (c.action == wire::JobAction::JOB_ABORT) {
    if (j.ending) {
      o.reply.rep.status = wire::ReplyStatus::STATUS_REJECTED;
      o.reply.rep.reason = "job is already ending: " + j.final_reason;
      o.reply.phase = j.phase;
      return o;
    }
    m.end_job(j, wire::JobPhase::PHASE_ABORTED, "aborted by '" + c.req.requester + "' in " + phase_name(j.phase), now_s,
              o.actions);
  } else {
    if (j.wait != Wait::kApproval) {
      o.reply.rep.status = wire::ReplyStatus::STATUS_REJECTED;
      o.reply.rep.reason = "job is in " + phase_name(j.phase) + ", not PHASE_AWAITING_APPROVAL";
      o.reply.phase = j.phase;
      return o;
    }
    if (c.action == wire::JobAction::JOB_APPROVE) {
      m.stage(j, o.actions);
    } else {
      if (!j.reports.empty()) j.reports.back().outcome = "rejected by '" + c.req.requester + "'";
      m.end_job(j, wire::JobPhase::PHASE_ABORTED, "candidate rejected by '" + c.req.requester + "'", now_s, o.actions);
    }
  }
  o.reply.rep.status = wire::ReplyStatus::STATUS_OK;
  const auto p = phase(job_id);
  o.reply.phase = p ? *p : m.results.at(job_id).final_phase;
  return o;
}

std::vector<Action> JobEngine::on_experiment_ack(const std::string& experiment_id, bool accepted,
                                                 const std::string& reason, std::int64_t start_step,
                                                 std::uint64_t incarnation, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  Impl::Job* j = m.job_of_experiment(experiment_id);
  if (j == nullptr || j->ending || experiment_id != j->experiment_id) return out;
  if (j->wait != Wait::kExpAck && j->wait != Wait::kGuardAck) return out;
  const bool guard = j->wait == Wait::kGuardAck;
  if (!accepted) {
    j->wait = Wait::kNone;  // nothing to stop
    m.end_job(*j, guard ? wire::JobPhase::PHASE_ROLLED_BACK : wire::JobPhase::PHASE_FAILED,
              "experiment " + experiment_id + " refused by the controller: " + reason, now_s, out);
    return out;
  }
  j->wait = guard ? Wait::kGuardEnd : Wait::kExpEnd;
  j->experiment_incarnation = incarnation;
  if (guard) {
    j->trial_start_step = start_step;
    if (j->stream_first_step >= 0 && j->stream_first_step != start_step) m.break_stream(*j);
  }
  m.status(*j, "experiment " + experiment_id + " running", out);
  return out;
}

std::vector<Action> JobEngine::on_experiment_event(const std::string& experiment_id, wire::ExperimentPhase phase_in,
                                                   const std::string& reason, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  Impl::Job* j = m.job_of_experiment(experiment_id);
  if (j == nullptr || j->ending || experiment_id != j->experiment_id) return out;
  const bool running = j->wait == Wait::kExpAck || j->wait == Wait::kExpEnd;
  const bool guard = j->wait == Wait::kGuardAck || j->wait == Wait::kGuardEnd;
  if (!running && !guard) return out;
  if (phase_in == wire::ExperimentPhase::EXPERIMENT_STARTED) {
    j->wait = guard ? Wait::kGuardEnd : Wait::kExpEnd;
    return out;
  }
  if (phase_in == wire::ExperimentPhase::EXPERIMENT_ABORTED) {
    j->wait = Wait::kNone;  // the controller already stopped it
    if (guard && !j->reports.empty()) j->reports.back().outcome = "rolled back: guarded trial aborted: " + reason;
    m.end_job(*j, guard ? wire::JobPhase::PHASE_ROLLED_BACK : wire::JobPhase::PHASE_FAILED,
              "experiment " + experiment_id + " aborted by the controller: " + reason, now_s, out);
    return out;
  }
  const std::string loop_id = guard ? m.guard_loop(*j) : m.tuned_loop(*j);
  out.push_back(RequestDataset{j->req.job_id, j->req.asset_id, loop_id, experiment_id});
  if (const auto& bus = m.step_of(*j).bus_loop_index; bus && !guard)
    out.push_back(RequestDataset{j->req.job_id, j->req.asset_id, j->loop_ids[*bus], experiment_id});
  if (guard) {
    j->wait = Wait::kGuardDataset;
    m.journal(*j, "guarded trial finished; requesting its dataset", false, out);
    m.status(*j, "guarded trial finished; requesting its dataset", out);
  } else {
    m.set_phase(*j, wire::JobPhase::PHASE_DATA, Wait::kDataset,
                "experiment finished; requesting the dataset of " + loop_id, out);
  }
  return out;
}

std::vector<Action> JobEngine::on_dataset(const Dataset& d, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  Impl::Job* j = m.job_of_experiment(d.experiment_id);
  if (j == nullptr || j->ending || d.experiment_id != j->experiment_id) return out;
  if (d.control.size() > vrft::kMaxLiveDatasetSamples)
    return on_dataset_error(d.experiment_id, d.loop_id,
                            std::to_string(d.control.size()) + " samples, at most " +
                                std::to_string(vrft::kMaxLiveDatasetSamples),
                            now_s);
  if (j->wait == Wait::kDataset) {
    const RecipeStep& st = m.step_of(*j);
    const bool mine = d.loop_id.empty() || d.loop_id == m.tuned_loop(*j);
    const bool bus = st.bus_loop_index && d.loop_id == j->loop_ids[*st.bus_loop_index];
    if (!mine && !bus) return out;
    (mine ? j->step_data : j->bus_data) = d;
    if (!j->step_data || (st.bus_loop_index && !j->bus_data)) return out;  // the other one is on its way
    const Dataset own = *j->step_data;
    if (st.kind == StepKind::kTune) m.tune(*j, own, now_s, out);
    else m.validate_step(*j, own, j->bus_data ? &*j->bus_data : nullptr, now_s, out);
    return out;
  }
  if (!d.loop_id.empty() && d.loop_id != m.guard_loop(*j)) return out;
  if (j->wait == Wait::kGuardDataset) {
    // The trial is judged on complete data only: the experiment's gate, less the excitation checks
    // (a trial is not there to identify anything).
    DataQualityOptions complete = m.step_of(*j).quality;
    complete.required_pe_order = 0;
    complete.max_condition_number = std::numeric_limits<double>::infinity();
    const DataQuality q =
        check_data_quality(d.control, d.measurement, d.gap_count, d.expected_samples, d.received_samples, complete);
    if (!q.ok) {
      if (!j->reports.empty()) j->reports.back().outcome = "rolled back: guarded trial data quality: " + q.reason;
      m.end_job(*j, wire::JobPhase::PHASE_ROLLED_BACK, "guarded trial data quality: " + q.reason, now_s, out);
      return out;
    }
    if (!j->streamed) {
      const std::string job_id = j->req.job_id;
      m.guard_samples(*j, d.reference, d.measurement, d.control, now_s, out);
      if (!m.jobs.count(job_id) || j->ending) return out;
    }
    const auto& st = m.step_of(*j);
    const std::string loop_id = m.guard_loop(*j);
    const TransferFunction& td = m.guard_td(*j);
    auto& rep = j->reports.back();
    const double y0 = operating_point(st, d.measurement);
    rep.jmr_after = measured_jmr(td, d.reference, d.measurement, y0);
    rep.outcome = "committed (guarded trial passed)";
    j->trials.push_back({st.name + " (guarded trial " + d.experiment_id + ")", loop_id,
                         m.loop_of(*j, loop_id).descriptor.ts_s, d.reference, d.measurement,
                         filtered(td, d.reference, y0), d.control});
    m.status(*j, "guarded trial on " + loop_id + " passed: J_MR " + num(rep.jmr_after), out,
             {{"jmr_after", rep.jmr_after}, {"jmr_before", rep.jmr_before}});
    m.next_step(*j, now_s, out);
  }
  return out;
}

std::vector<Action> JobEngine::on_dataset_error(const std::string& experiment_id, const std::string& loop_id,
                                                const std::string& reason, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  Impl::Job* j = m.job_of_experiment(experiment_id);
  if (j == nullptr || j->ending || experiment_id != j->experiment_id) return out;
  if (!loop_id.empty() && loop_id != m.tuned_loop(*j)) return out;
  const std::string why = "dataset of " + m.tuned_loop(*j) + " (experiment " + experiment_id + "): " + reason;
  if (j->wait == Wait::kDataset) {
    // The step's report names the refusal, as a failed data gate does.
    const RecipeStep& st = m.step_of(*j);
    StepReport rep;
    rep.name = st.name;
    rep.loop_id = m.tuned_loop(*j);
    rep.method = st.kind == StepKind::kTune
                     ? std::string(wire::EnumInfo<wire::TuningMethod>::kNames[static_cast<std::size_t>(st.method)])
                     : "validation";
    rep.old_gains = rep.new_gains = m.loop_of(*j, rep.loop_id).active;
    rep.outcome = "refused: dataset";
    j->reports.push_back(rep);
    m.end_job(*j, wire::JobPhase::PHASE_FAILED, why, now_s, out);
  } else if (j->wait == Wait::kGuardDataset) {
    // Without the trial's data its J_MR cannot be measured nor, if the live samples were lost, the
    // trial judged at all: the commit is rolled back rather than kept on trust.
    if (!j->reports.empty()) j->reports.back().outcome = "rolled back: guarded trial dataset unavailable";
    m.end_job(*j, wire::JobPhase::PHASE_ROLLED_BACK, "guarded trial " + why, now_s, out);
  }
  return out;
}

std::vector<Action> JobEngine::on_gain_reply(const GainReplyEvent& r, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  const std::string& loop_id = r.loop_id;
  const auto h = m.holder.find(key(r.asset_id, loop_id));
  if (h == m.holder.end()) return out;
  Impl::Job& j = m.jobs.at(h->second);
  LoopConfig& lc = m.loop_of(j, loop_id);
  using wire::GainAction;
  if (r.answered) {
    lc.active.version = r.active_version;
    lc.active.hash = r.active_hash;
  }
  const std::string why = r.answered ? r.reason
                                     : "no reply from the gain service (request " + r.request_id + ")";
  if (j.ending) {
    if (r.action == GainAction::GAIN_COMMIT && j.await_commit_reply && loop_id == j.gain_loop) {
      j.await_commit_reply = false;
      if (r.ok()) {
        j.committed[loop_id] = r.active_version;
        lc.active.values = j.values;
        m.rollback(j, loop_id, r.active_version, out);
      } else if (r.answered) {
        out.push_back(m.discard(j, loop_id));
      } else {
        m.rollback(j, loop_id, j.staged_version, out);  // it may have been carried out
      }
      if (j.pending_rollbacks.empty()) m.finish(j, j.final_phase, j.final_reason, out);
      return out;
    }
    if (r.action != GainAction::GAIN_ROLLBACK || !j.pending_rollbacks.count(loop_id)) return out;
    if (!r.answered && j.rollback_attempts[loop_id] < kRollbackAttempts) {
      ++j.rollback_attempts[loop_id];
      out.push_back(j.rollbacks_sent.at(loop_id));  // the same request id: carried out at most once
      return out;
    }
    j.pending_rollbacks.erase(loop_id);
    const std::uint64_t pre = j.pre_job.at(loop_id).version;
    if (r.ok()) {
      lc.active = j.pre_job.at(loop_id);
      lc.active.version = r.active_version;
      lc.active.hash = r.active_hash;
      j.committed.erase(loop_id);
    } else if (r.answered && r.active_version == pre) {
      j.committed.erase(loop_id);  // a commit that never happened: the loop is on its pre-job set
    } else {
      j.final_phase = wire::JobPhase::PHASE_FAILED;
      j.final_reason += "; rollback of loop '" + loop_id + "' to version " + std::to_string(pre) + " failed: " + why;
    }
    if (j.pending_rollbacks.empty() && !j.await_commit_reply) m.finish(j, j.final_phase, j.final_reason, out);
    return out;
  }
  if (j.wait == Wait::kLease && r.action == GainAction::GAIN_LEASE) {
    if (!r.ok()) {
      j.wait = Wait::kNone;
      m.end_job(j, wire::JobPhase::PHASE_FAILED, "lease of loop '" + loop_id + "': " + why, now_s, out);
      return out;
    }
    j.pending_leases.erase(loop_id);
    if (j.pending_leases.empty()) m.start_experiment(j, false, now_s, out);
    return out;
  }
  if (loop_id != j.gain_loop) return out;
  if (j.wait == Wait::kStage && r.action == GainAction::GAIN_STAGE) {
    if (!r.ok()) {
      j.wait = r.answered ? Wait::kNone : Wait::kStage;  // unanswered: end_job discards what it may have staged
      m.end_job(j, wire::JobPhase::PHASE_FAILED, "gain service refused the stage on '" + loop_id + "': " + why, now_s, out);
      return out;
    }
    j.staged_version = r.staged_version;
    j.staged_hash = r.staged_hash;
    wire::GainRequest g = m.gain_command(j, GainAction::GAIN_COMMIT, loop_id);
    g.gains.version = r.staged_version;  // names the set this job staged: nobody else's
    g.gains.hash = r.staged_hash;
    g.expected_version = lc.active.version;
    out.push_back(std::move(g));
    m.set_phase(j, wire::JobPhase::PHASE_COMMITTING, Wait::kCommit,
                "committing the candidate on " + loop_id + " as version " + std::to_string(r.staged_version) + " (hash " +
                    text::hex(r.staged_hash) + ")",
                out);
    return out;
  }
  if (j.wait == Wait::kCommit && r.action == GainAction::GAIN_COMMIT) {
    const bool exact = r.ok() && r.active_version == j.staged_version && r.active_hash == j.staged_hash;
    if (!exact) {
      if (r.ok() || !r.answered) {
        // Carried out (as something else?) or perhaps carried out: never keep it untried.
        j.wait = Wait::kNone;
        m.rollback(j, loop_id, r.ok() ? r.active_version : j.staged_version, out);
        const std::string what = r.ok() ? "the commit on '" + loop_id + "' made version " + std::to_string(r.active_version) +
                                              " hash " + text::hex(r.active_hash) + ", not the staged " +
                                              std::to_string(j.staged_version) + " hash " + text::hex(j.staged_hash)
                                        : "the commit on '" + loop_id + "' was not confirmed: " + why;
        m.end_job(j, wire::JobPhase::PHASE_FAILED, what + "; rolled back to the pre-job gains", now_s, out);
        return out;
      }
      j.wait = Wait::kStage;  // makes end_job discard the staged set
      j.values.clear();
      m.end_job(j, wire::JobPhase::PHASE_FAILED, "gain service refused the commit on '" + loop_id + "': " + why, now_s, out);
      return out;
    }
    j.committed[loop_id] = r.active_version;
    lc.active.values = j.values;
    j.reports.back().new_gains = lc.active;
    j.reports.back().outcome = "committed";
    j.wait = Wait::kNone;
    m.journal(j, "committed version " + std::to_string(r.active_version) + " (hash " + text::hex(r.active_hash) + ") on " + loop_id,
              false, out);
    if (j.req.policy == wire::ApplyPolicy::APPLY_GUARDED_TRIAL && m.step_of(j).guarded) {
      GuardOptions go = m.opt.guard;
      go.rest_at_first_measurement = at_operating_point(m.step_of(j));
      const LoopConfig& gl = m.loop_of(j, m.guard_loop(j));
      go.ts_s = gl.descriptor.ts_s;
      go.u_min = gl.spec.u_min;
      go.u_max = gl.spec.u_max;
      if (m.step_of(j).guard_error_floor > 0.0) go.error_floor = m.step_of(j).guard_error_floor;
      if (go.max_saturation_s == 0.0) go.max_saturation_s = m.step_of(j).guard_experiment.max_saturation_s;
      if (go.output_limit == 0.0) go.output_limit = m.step_of(j).guard_experiment.output_limit;
      // A closed-loop trial of the step gives the pre-job tracking error; after an open-loop
      // trial the baseline is the candidate's predicted tracking error.
      // A guard on another loop than the tuned one compares with that loop's last validation
      // trial (the same design).
      const auto base = j.validation_error.find(m.guard_loop(j));
      if (closed_loop_excitation(m.step_of(j).experiment.excitation) && !m.step_of(j).guard_loop_index)
        j.monitor.emplace(go, j.e_pre);
      else if (base != j.validation_error.end()) j.monitor.emplace(go, base->second);
      else j.monitor.emplace(go, j.t_pred);
      j.fresh_monitor = j.monitor;
      j.trial_start_step = j.stream_first_step = j.stream_next_step = -1;
      j.stream_broken = false;
      m.start_experiment(j, true, now_s, out);
    } else {
      m.status(j, "committed version " + std::to_string(r.active_version) + " on " + loop_id, out);
      m.next_step(j, now_s, out);
    }
  }
  return out;
}

std::vector<Action> JobEngine::on_trial_samples(const std::string& experiment_id, std::int64_t first_step,
                                                const std::vector<double>& reference,
                                                const std::vector<double>& measurement,
                                                const std::vector<double>& control, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  Impl::Job* j = m.job_of_experiment(experiment_id);
  if (j == nullptr || j->ending || experiment_id != j->experiment_id) return out;
  if (j->wait != Wait::kGuardAck && j->wait != Wait::kGuardEnd) return out;
  if (j->stream_broken) return out;
  const bool first = j->stream_next_step < 0;
  if (first) j->stream_first_step = first_step;
  if ((!first && first_step != j->stream_next_step) ||
      (j->trial_start_step >= 0 && j->stream_first_step != j->trial_start_step)) {
    m.break_stream(*j);
    return out;
  }
  j->stream_next_step = first_step + static_cast<std::int64_t>(reference.size());
  j->streamed = true;
  m.guard_samples(*j, reference, measurement, control, now_s, out);
  return out;
}

std::vector<Action> JobEngine::on_time(double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  std::vector<std::string> ids;
  for (const auto& [id, j] : m.jobs) ids.push_back(id);
  for (const auto& id : ids) {
    const auto it = m.jobs.find(id);
    if (it == m.jobs.end() || it->second.ending) continue;
    Impl::Job& j = it->second;
    if (now_s - j.started_s > j.req.job_timeout_s) {
      m.end_job(j, wire::JobPhase::PHASE_FAILED,
                "job_timeout_s (" + num(j.req.job_timeout_s) + " s) exceeded in " + phase_name(j.phase), now_s, out);
      continue;
    }
    if (experiment_in_flight(j.wait) && now_s - j.experiment_started_s > j.req.experiment_timeout_s)
      m.end_job(j, j.phase == wire::JobPhase::PHASE_GUARDED_TRIAL ? wire::JobPhase::PHASE_ROLLED_BACK
                                                                  : wire::JobPhase::PHASE_FAILED,
                "experiment_timeout_s (" + num(j.req.experiment_timeout_s) + " s) exceeded in " + phase_name(j.phase) +
                    " (experiment " + j.experiment_id + ")",
                now_s, out);
  }
  return out;
}

std::vector<Action> JobEngine::on_gain_state(const wire::GainState& state, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  const std::string k = key(state.asset_id, state.loop_id);
  const auto it = m.loops.find(k);
  if (it == m.loops.end()) return out;
  wire::GainSet active = state.active;
  active.asset_id = state.asset_id;  // the state's key names the loop; the set's ids are the core's
  active.loop_id = state.loop_id;
  // A state of a process older than one already seen, or an older version of the same process,
  // is a late one (a reply or a newer process was faster).
  std::uint64_t& latest = m.incarnation[k];
  if (state.incarnation < latest) return out;
  if (state.incarnation == latest && active.version < it->second.active.version) return out;
  latest = state.incarnation;
  it->second.active = active;
  const auto h = m.holder.find(k);
  if (h == m.holder.end()) return out;
  Impl::Job& j = m.jobs.at(h->second);
  if (j.ending) return out;
  const bool exp = experiment_in_flight(j.wait);
  const bool running = j.wait == Wait::kExpEnd || j.wait == Wait::kGuardEnd;
  if (running && j.experiment_incarnation != 0 && state.incarnation > j.experiment_incarnation) {
    // The experiment died with the process: fail now, not at the experiment timeout.
    j.wait = Wait::kNone;
    const bool guard = j.phase == wire::JobPhase::PHASE_GUARDED_TRIAL;
    m.end_job(j, guard ? wire::JobPhase::PHASE_ROLLED_BACK : wire::JobPhase::PHASE_FAILED,
              "the controller of '" + state.loop_id + "' restarted during experiment " + j.experiment_id, now_s, out);
    return out;
  }
  // A version this job did not make: someone else (an operator's rollback) changed the loop.
  const auto c = j.committed.find(state.loop_id);
  const std::uint64_t mine = c != j.committed.end() ? c->second : j.pre_job.at(state.loop_id).version;
  const bool committing = j.wait == Wait::kCommit && j.gain_loop == state.loop_id && active.version == j.staged_version;
  if (active.version > mine && !committing) {
    j.committed.erase(state.loop_id);  // whoever changed it decided; the job does not undo that
    if (exp) j.wait = Wait::kNone;     // the commit aborted the experiment already
    m.end_job(j, wire::JobPhase::PHASE_ABORTED,
              "loop '" + state.loop_id + "' was changed outside the job: version " + std::to_string(active.version) +
                  (state.lease_job_id.empty() ? " (its lease was broken)" : ""),
              now_s, out);
  }
  return out;
}

std::vector<Action> JobEngine::on_journal_failure(const std::string& job_id, const std::string& reason, double now_s) {
  Impl& m = *impl_;
  std::vector<Action> out;
  const auto it = m.jobs.find(job_id);
  if (it == m.jobs.end() || it->second.ending) return out;
  m.end_job(it->second, wire::JobPhase::PHASE_FAILED, "journal: " + reason, now_s, out);
  return out;
}

void JobEngine::restore(const std::vector<JournalRecord>& records) {
  Impl& m = *impl_;
  for (const JournalRecord& r : records) {
    wire::JobResult& res = m.results[r.job_id];
    res.job_id = r.job_id;
    res.asset_id = r.asset_id;
    res.loop_id = r.loop_ids.empty() ? "" : r.loop_ids.front();
    res.final_phase = r.phase;
    res.reason = r.reason;
    m.restored_request[r.job_id] = r.request_id;
    m.journal_seq = std::max(m.journal_seq, r.seq);
  }
}

std::optional<wire::JobPhase> JobEngine::phase(const std::string& job_id) const {
  const auto it = impl_->jobs.find(job_id);
  if (it != impl_->jobs.end()) return it->second.phase;
  const auto r = impl_->results.find(job_id);
  if (r != impl_->results.end()) return r->second.final_phase;
  return std::nullopt;
}

std::string JobEngine::job_of_loop(const std::string& asset_id, const std::string& loop_id) const {
  const auto it = impl_->holder.find(key(asset_id, loop_id));
  return it == impl_->holder.end() ? "" : it->second;
}

const LoopConfig* JobEngine::loop(const std::string& asset_id, const std::string& loop_id) const {
  const auto it = impl_->loops.find(key(asset_id, loop_id));
  return it == impl_->loops.end() ? nullptr : &it->second;
}

std::size_t JobEngine::active_jobs() const { return impl_->jobs.size(); }
const std::map<std::string, wire::JobResult>& JobEngine::results() const { return impl_->results; }

}  // namespace sintonia::tuner
