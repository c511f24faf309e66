#include "sintonia/tuner/job_engine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sintonia/control/controller.h"
#include "sintonia/control/lpv_controller.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/controller/lease.h"
#include "sintonia/signal/filter.h"
#include "sintonia/text/text.h"
#include "sintonia/tuner/candidate.h"
#include "sintonia/tuner/verification.h"
#include "sintonia/vrft/limits.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::tuner {

std::string phase_name(wire::JobPhase p) {
  const auto i = static_cast<std::size_t>(p);
  const auto& n = wire::EnumInfo<wire::JobPhase>::kNames;
  return i < n.size() ? std::string(n[i]) : "PHASE_#" + std::to_string(i);
}

namespace {

using signal::TransferFunction;
using wire::JobPhase;

std::string key(const std::string& asset, const std::string& loop) { return asset + "/" + loop; }

// Numbers in messages as an ostream prints them (6 significant digits).
std::string num(double v) { return text::num(v, 6); }

bool finite(double v) { return std::isfinite(v); }

// First non-finite number of an experiment design, named by its field under `prefix`, or "".
std::string first_non_finite(const wire::ExperimentDesign& e, const std::string& prefix) {
  const std::pair<const char*, double> scalars[] = {
      {"amplitude", e.amplitude},           {"offset", e.offset},
      {"duration_s", e.duration_s},         {"period_s", e.period_s},
      {"output_limit", e.output_limit},     {"max_saturation_s", e.max_saturation_s},
      {"load_step_at_s", e.load_step_at_s}, {"load_step_duration_s", e.load_step_duration_s},
      {"load_step_admittance_s", e.load_step_admittance_s}, {"settle_s", e.settle_s}};
  for (const auto& [name, v] : scalars)
    if (!finite(v)) return prefix + "." + name + " must be finite (got " + num(v) + ")";
  for (std::size_t i = 0; i < e.tones_hz.size(); ++i)
    if (!finite(e.tones_hz[i])) return prefix + ".tones_hz[" + std::to_string(i) + "] must be finite";
  for (std::size_t i = 0; i < e.levels.size(); ++i)
    if (!finite(e.levels[i])) return prefix + ".levels[" + std::to_string(i) + "] must be finite";
  return "";
}

// First non-finite number of the request, named by its field, or "".
std::string first_non_finite(const wire::TuningRequest& r) {
  if (auto m = first_non_finite(r.experiment, "experiment"); !m.empty()) return m;
  for (const auto& [name, v] : {std::pair<const char*, double>{"experiment_timeout_s", r.experiment_timeout_s},
                                {"job_timeout_s", r.job_timeout_s}})
    if (!finite(v)) return std::string(name) + " must be finite (got " + num(v) + ")";
  if (auto m = first_non_finite(r.trial, "trial"); !m.empty()) return m;
  for (const auto& p : r.reference_model.params)
    if (!finite(p.value)) return "reference_model.params." + p.name + " must be finite (got " + num(p.value) + ")";
  auto tf = [](const wire::TransferFunction& t, const std::string& f) -> std::string {
    for (std::size_t i = 0; i < t.num.size(); ++i)
      if (!finite(t.num[i])) return f + ".num[" + std::to_string(i) + "] must be finite";
    for (std::size_t i = 0; i < t.den.size(); ++i)
      if (!finite(t.den[i])) return f + ".den[" + std::to_string(i) + "] must be finite";
    return "";
  };
  if (auto m = tf(r.reference_model.model, "reference_model.model"); !m.empty()) return m;
  return tf(r.user_filter, "user_filter");
}

// Td's output for a trial whose loop starts at rest at `rest`: rest + Td (r - rest), the filter
// from rest (see operating_point).
std::vector<double> filtered(const TransferFunction& td, const std::vector<double>& r, double rest) {
  signal::Filter f(td);
  std::vector<double> out(r.size());
  for (std::size_t k = 0; k < r.size(); ++k) out[k] = rest + f.step(r[k] - rest);
  return out;
}

// mean[(y - Td r)^2], Td's output as above.
double measured_jmr(const TransferFunction& td, const std::vector<double>& r, const std::vector<double>& y,
                    double rest) {
  if (r.size() != y.size() || r.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> ym = filtered(td, r, rest);
  double s = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) s += (y[k] - ym[k]) * (y[k] - ym[k]);
  return s / static_cast<double>(r.size());
}

// Where a trial's loop rests when it starts. An LPV loop runs a nonlinear plant at an operating
// point (the CSTR at y = 0.1, u = 6.4): its trials start at rest at their first output y(0), which
// precedes the trial's first input, while the VRFT, ARX and reference-model filters start from
// rest at 0, so they work in deviations from y(0). (u is used as recorded: the input before the
// trial is not in the dataset, and u(0) is already the excitation.) Other loops' trials start at 0
// or in a periodic steady state (the UPS sine), where a first sample is no rest point: 0.
bool at_operating_point(const RecipeStep& st) { return st.method == wire::TuningMethod::METHOD_LPV_VRFT; }
double operating_point(const RecipeStep& st, const std::vector<double>& x) {
  return at_operating_point(st) && !x.empty() ? x.front() : 0.0;
}

std::vector<double> minus(const std::vector<double>& x, double x0) {
  std::vector<double> out(x);
  for (double& v : out) v -= x0;
  return out;
}

bool closed_loop_excitation(wire::ExcitationKind k) { return is_closed_loop(k); }

// The controller's zeros as figures: zero_<i>_re, zero_<i>_im, max_zero_modulus, min_zero_real_part.
void zeros_figures(const TransferFunction& c, std::vector<wire::NamedValue>& figures) {
  const Eigen::VectorXcd z = c.zeros();
  double max_mod = 0.0, min_re = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const std::string n = "zero_" + std::to_string(i);
    figures.push_back({n + "_re", z(i).real()});
    figures.push_back({n + "_im", z(i).imag()});
    max_mod = std::max(max_mod, std::abs(z(i)));
    min_re = std::min(min_re, z(i).real());
  }
  figures.push_back({"max_zero_modulus", max_mod});
  figures.push_back({"min_zero_real_part", min_re});
}

enum class Wait {
  kNone, kLease, kExpAck, kExpEnd, kDataset, kApproval, kStage, kCommit, kGuardAck, kGuardEnd, kGuardDataset, kRollback
};

// Whether the job waits on an experiment it started (its ack or its end, tuning or guarded trial).
bool experiment_in_flight(Wait w) {
  return w == Wait::kExpAck || w == Wait::kExpEnd || w == Wait::kGuardAck || w == Wait::kGuardEnd;
}

// Resends of a rollback that got no reply (each one is a whole call with its own timeout).
constexpr int kRollbackAttempts = 8;

}  // namespace

struct JobEngine::Impl {
  struct Job {
    wire::TuningRequest req;
    Recipe recipe;
    std::vector<std::string> loop_ids;
    std::map<std::string, wire::GainSet> pre_job;     // loop_id -> active set at start
    std::map<std::string, std::uint64_t> committed;   // loop_id -> version this job committed
    std::size_t step = 0;
    JobPhase phase = JobPhase::PHASE_QUEUED;
    Wait wait = Wait::kNone;
    std::string experiment_id, experiment_loop;
    double experiment_started_s = 0.0, started_s = 0.0;
    int experiment_seq = 0;
    // The current step's candidate.
    std::vector<double> values;
    std::vector<double> e_pre;                        // r - y of the step's trial (guard baseline)
    TransferFunction t_pred;                          // predicted closed loop of the candidate
    std::map<std::size_t, TransferFunction> step_td;  // Td (k applied) per tuned step
    std::optional<GuardedTrialMonitor> monitor;
    std::optional<GuardedTrialMonitor> fresh_monitor;  // the monitor before any sample
    bool streamed = false;
    // The trial's sample stream: judged live only while complete from the trial's first sample.
    std::int64_t trial_start_step = -1;               // from the experiment's ack
    std::uint64_t experiment_incarnation = 0;         // the controller process running it (ack)
    std::int64_t stream_first_step = -1, stream_next_step = -1;
    bool stream_broken = false;
    std::string gain_loop;                            // loop of the stage/commit in flight
    std::uint64_t staged_version = 0, staged_hash = 0;  // the stage reply's staged set
    std::set<std::string> pending_leases;
    int gain_seq = 0;                                 // request ids job_id-g<seq>
    std::map<std::string, GainCommand> rollbacks_sent;  // loop_id -> the rollback (resent as is)
    std::map<std::string, int> rollback_attempts;
    std::vector<StepReport> reports;
    std::vector<TrialTrace> trials;
    // The tracking error r - y of the last validation trial per loop (a later guard's baseline).
    std::map<std::string, std::vector<double>> validation_error;
    std::map<std::string, double> validation_jmr;
    // A validation step's datasets as they arrive (its own loop's, the bus loop's).
    std::optional<Dataset> step_data, bus_data;
    // Ending: waiting for the rollbacks.
    bool ending = false;
    JobPhase final_phase = JobPhase::PHASE_FAILED;
    std::string final_reason;
    std::set<std::string> pending_rollbacks;
    bool await_commit_reply = false;  // ended while a commit was in flight
  };

  EngineOptions opt;
  std::map<std::string, LoopConfig> loops;     // key(asset, loop)
  std::map<std::string, std::string> holder;   // key(asset, loop) -> job_id
  std::map<std::string, Job> jobs;             // job_id
  std::map<std::string, std::string> experiment_job;  // experiment id -> job id
  std::map<std::string, wire::JobResult> results;
  std::map<std::string, std::uint64_t> incarnation;  // key(asset, loop) -> GainState.incarnation
  std::uint64_t journal_seq = 0;

  // A job's lease on its loops runs from each command for its whole timeout and a minute more.
  static double lease_s(const Job& j) { return std::min(controller::kMaxLeaseS, j.req.job_timeout_s + 60.0); }
  GainCommand gain_command(Job& j, wire::GainAction action, const std::string& loop_id) {
    GainCommand g;
    g.job_id = j.req.job_id;
    g.action = action;
    g.gains.asset_id = j.req.asset_id;
    g.gains.loop_id = loop_id;
    g.request_id = j.req.job_id + "-g" + std::to_string(++j.gain_seq);
    g.lease_s = lease_s(j);
    return g;
  }

  LoopConfig& loop_of(const Job& j, const std::string& loop_id) { return loops.at(key(j.req.asset_id, loop_id)); }
  const RecipeStep& step_of(const Job& j) const { return j.recipe.steps[j.step]; }
  const std::string& tuned_loop(const Job& j) const { return j.loop_ids[step_of(j).loop_index]; }
  // The loop the step's guarded trial runs on and is judged by.
  const std::string& guard_loop(const Job& j) const {
    const RecipeStep& st = step_of(j);
    return st.guard_loop_index ? j.loop_ids[*st.guard_loop_index] : tuned_loop(j);
  }
  const std::string& guard_excited_loop(const Job& j) const {
    const RecipeStep& st = step_of(j);
    return j.loop_ids[st.guard_loop_index ? *st.guard_loop_index : st.excite_loop_index];
  }
  const TransferFunction& guard_td(const Job& j) const {
    return step_of(j).guard_loop_index ? step_of(j).guard_td : j.step_td.at(j.step);
  }

  // ------------------------------------------------------------------------------ outputs
  double progress(const Job& j) const {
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

  void status(const Job& j, const std::string& message, std::vector<Action>& out,
              std::vector<wire::NamedValue> figures = {}) {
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

  void journal(const Job& j, const std::string& reason, bool final, std::vector<Action>& out) {
    JournalRecord r;
    r.seq = ++journal_seq;
    r.job_id = j.req.job_id;
    r.requester = j.req.req.requester;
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

  void set_phase(Job& j, JobPhase p, Wait w, const std::string& message, std::vector<Action>& out,
                 std::vector<wire::NamedValue> figures = {}) {
    j.phase = p;
    j.wait = w;
    journal(j, message, false, out);
    status(j, message, out, std::move(figures));
  }

  // ------------------------------------------------------------------------------ steps
  void start_experiment(Job& j, bool guard, double now_s, std::vector<Action>& out) {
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

  void next_step(Job& j, double now_s, std::vector<Action>& out) {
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

  void tune(Job& j, const Dataset& d, double now_s, std::vector<Action>& out) {
    const RecipeStep& st = step_of(j);
    const std::string loop_id = tuned_loop(j);
    LoopConfig& lc = loop_of(j, loop_id);
    StepReport rep;
    rep.name = st.name;
    rep.loop_id = loop_id;
    rep.method = std::string(wire::EnumInfo<wire::TuningMethod>::kNames[static_cast<std::size_t>(st.method)]);
    rep.old_gains = lc.active;
    // Regression data in deviations from the operating point (the schedule stays absolute).
    const double y0 = operating_point(st, d.measurement);
    const std::vector<double>& u = d.control;
    const std::vector<double> y = minus(d.measurement, y0);
    rep.quality = check_data_quality(u, y, d.gap_count, d.expected_samples, d.received_samples, st.quality);
    if (!rep.quality.ok) {
      rep.outcome = "refused: data quality";
      j.reports.push_back(rep);
      end_job(j, JobPhase::PHASE_FAILED, "data quality: " + rep.quality.reason, now_s, out);
      return;
    }
    set_phase(j, JobPhase::PHASE_SOLVING, Wait::kNone, "solving " + rep.method + " on " + loop_id, out,
              {{"pe_order", static_cast<double>(rep.quality.pe_order)},
               {"regressor_condition_number", rep.quality.regressor_condition_number}});

    // Solve with the controller class's own basis.
    vrft::Experiment ex;
    ex.u = u;
    ex.y = y;
    ex.p = d.schedule;
    ex.r = d.reference;
    ex.name = d.experiment_id;
    vrft::VrftResult res;
    std::vector<TransferFunction> beta;
    TransferFunction td = st.td;
    TransferFunction c_cand, c_cur;
    bool feedback = false;
    vrft::LpvStructure lpv;
    try {
      vrft::Options solver;
      solver.skip_initial_rows = static_cast<std::size_t>(std::llround(st.skip_initial_s / lc.descriptor.ts_s));
      const std::vector<double> zeros(controller::structure_gain_count(lc.spec), 0.0);
      const auto ctrl = controller::make_controller(lc.spec, zeros);
      if (const auto* lin = dynamic_cast<const control::LinearController*>(ctrl.get())) beta = lin->basis();
      switch (st.method) {
        case wire::TuningMethod::METHOD_FLEXIBLE_VRFT:
          res = vrft::design_flexible({ex}, st.td, beta, st.prefilter, solver);
          if (res.ok()) td = res.k * st.td;
          break;
        case wire::TuningMethod::METHOD_FEEDBACK_VRFT:
          feedback = true;
          beta = {TransferFunction()};
          res = vrft::design_feedback_path({ex}, st.td, beta, std::nullopt, solver);
          break;
        case wire::TuningMethod::METHOD_LPV_VRFT:
          lpv.basis = control::ScheduleBasis::monomials(lc.spec.lpv_degree);
          res = vrft::design_lpv({ex}, st.td, lpv, st.prefilter, solver);
          break;
        default:
          res = vrft::design_standard({ex}, st.td, beta, st.prefilter, solver);
          break;
      }
    } catch (const std::exception& e) {
      rep.outcome = "refused: solver input";
      j.reports.push_back(rep);
      end_job(j, JobPhase::PHASE_FAILED, std::string("solver: ") + e.what(), now_s, out);
      return;
    }
    rep.jvr = res.diagnostics.j_vr;
    rep.condition_number = res.diagnostics.condition_number;
    rep.k_flexible = res.k;
    if (!res.ok()) {
      rep.outcome = "refused: solver";
      j.reports.push_back(rep);
      end_job(j, JobPhase::PHASE_FAILED, "solver: " + vrft::to_string(res.status) + ": " + res.reason, now_s, out);
      return;
    }
    j.values.assign(res.rho.data(), res.rho.data() + res.rho.size());
    rep.new_gains = lc.active;
    rep.new_gains.values = j.values;
    rep.new_gains.version = 0;
    rep.new_gains.hash = 0;
    j.step_td[j.step] = td;
    set_phase(j, JobPhase::PHASE_VERIFYING, Wait::kNone, "verifying the candidate for " + loop_id, out,
              {{"jvr", rep.jvr}, {"condition_number", rep.condition_number}});

    controller::LoopSpec spec = lc.spec;
    spec.require_stable_positive_zeros = spec.require_stable_positive_zeros || st.zeros_in_right_half_disc;
    if (spec.require_stable_positive_zeros && !beta.empty() && !feedback) {
      try {
        zeros_figures(vrft::controller_transfer_function(beta, res.rho), rep.figures);
      } catch (const std::exception&) {
        // a zero numerator has no zeros to report; the candidate check below names it
      }
    }
    const CandidateCheck cc = validate_candidate(spec, j.values);
    if (!cc.ok) {
      rep.outcome = "refused: candidate " + cc.code;
      j.reports.push_back(rep);
      end_job(j, JobPhase::PHASE_FAILED, "candidate: " + cc.code + ": " + cc.message, now_s, out);
      return;
    }
    // Independent verification: ARX model from the same data, closed with candidate and current.
    Verification v;
    try {
      // Open-loop trials carry no meaningful reference: the prediction then uses a unit step.
      std::vector<double> r = minus(d.reference, y0);
      if (!closed_loop_excitation(st.experiment.excitation) || r.size() != y.size()) r.assign(y.size(), 1.0);
      VerificationOptions vo;
      vo.feedback_path = feedback;
      if (st.method == wire::TuningMethod::METHOD_LPV_VRFT) {
        // Frozen at p: b_i = sum_j Theta_ij f_j(p), C = sum b_i z^-i / Q; verified at operating
        // points across the data's schedule range, each on its local model.
        auto frozen = [&](const std::vector<double>& theta) {
          return [&lpv, theta](double p) {
            const std::size_t m = lpv.basis.size();
            std::vector<double> b(lpv.n, 0.0);
            for (std::size_t i = 0; i < lpv.n; ++i)
              for (std::size_t jj = 0; jj < m; ++jj) b[i] += theta[i * m + jj] * lpv.basis.functions[jj](p);
            return TransferFunction::from_z_inverse(b, lpv.q);
          };
        };
        const std::vector<double> cur = lc.active.values.size() == j.values.size()
                                            ? lc.active.values
                                            : std::vector<double>(j.values.size(), 0.0);
        ScheduledVerificationOptions so;
        so.max_order = st.verify_max_order;
        so.verification = vo;
        const ScheduledVerification sv =
            verify_scheduled_candidate(u, y, d.schedule, frozen(j.values), frozen(cur), td, r, so);
        v.ok = sv.ok;
        v.reason = sv.reason;
        v.max_pole_modulus = sv.max_pole_modulus;
        v.jmr_predicted_candidate = sv.jmr_predicted_candidate;
        v.jmr_predicted_current = sv.jmr_predicted_current;
        for (std::size_t i = 0; i < sv.points.size(); ++i) {
          const OperatingPointCheck& pc = sv.points[i];
          const std::string n = "point_" + std::to_string(i) + "_";
          rep.figures.push_back({n + "schedule", pc.p});
          rep.figures.push_back({n + "arx_order", static_cast<double>(pc.model.na)});
          rep.figures.push_back({n + "max_pole_modulus", pc.v.max_pole_modulus});
          rep.figures.push_back({n + "jmr_predicted", pc.v.jmr_predicted_candidate});
          rep.figures.push_back({n + "jmr_predicted_current", pc.v.jmr_predicted_current});
        }
        // The guard's predicted baseline (after an open-loop trial) is the middle point's loop.
        const OperatingPointCheck& mid = sv.points[sv.points.size() / 2];
        rep.arx_order = mid.model.na;
        c_cand = frozen(j.values)(mid.p);
        j.t_pred = predicted_closed_loop(mid.model.g, c_cand.minreal(1e-9), false).minreal(1e-10);
      } else {
        if (feedback) {
          c_cand = TransferFunction::gain(j.values[0]);
          c_cur = TransferFunction::gain(lc.active.values.empty() ? 0.0 : lc.active.values[0]);
        } else {
          c_cand = vrft::controller_transfer_function(beta, res.rho);
          Eigen::VectorXd cur = Eigen::VectorXd::Zero(res.rho.size());
          for (std::size_t i = 0; i < lc.active.values.size() && i < static_cast<std::size_t>(cur.size()); ++i)
            cur(static_cast<Eigen::Index>(i)) = lc.active.values[i];
          c_cur = vrft::controller_transfer_function(beta, cur);
        }
        const ArxModel model = identify_arx_auto(u, y, st.verify_max_order);
        rep.arx_order = model.na;
        v = verify_candidate(model, c_cand, c_cur, td, r, vo);
        j.t_pred = predicted_closed_loop(model.g, c_cand.minreal(1e-9), feedback).minreal(1e-10);
      }
    } catch (const std::exception& e) {
      v.ok = false;
      v.reason = std::string("verification could not run: ") + e.what();
    }
    rep.verified = v.ok;
    rep.verification = v.ok ? "ok: closed-loop poles max |z| = " + num(v.max_pole_modulus) : v.reason;
    rep.max_pole_modulus = v.max_pole_modulus;
    rep.jmr_predicted = v.jmr_predicted_candidate;
    rep.jmr_predicted_current = v.jmr_predicted_current;
    const auto& y_abs = d.measurement;
    if (closed_loop_excitation(st.experiment.excitation)) rep.jmr_before = measured_jmr(td, d.reference, y_abs, y0);
    else if (const auto b = j.validation_jmr.find(guard_loop(j)); st.guard_loop_index && b != j.validation_jmr.end())
      rep.jmr_before = b->second;  // the pre-step figure of the loop the guard judges
    j.e_pre.resize(y_abs.size());
    for (std::size_t k = 0; k < y_abs.size(); ++k)
      j.e_pre[k] = (k < d.reference.size() ? d.reference[k] : 0.0) - y_abs[k];
    j.trials.push_back({st.name + " (trial " + d.experiment_id + ")", loop_id, lc.descriptor.ts_s, d.reference, y_abs,
                        filtered(td, d.reference, y0), d.control});
    if (!v.ok) {
      rep.outcome = "refused: verification";
      j.reports.push_back(rep);
      end_job(j, JobPhase::PHASE_FAILED, "verification: " + v.reason, now_s, out);
      return;
    }
    j.reports.push_back(rep);
    const std::vector<wire::NamedValue> figs{{"jmr_predicted", rep.jmr_predicted},
                                             {"jmr_predicted_current", rep.jmr_predicted_current},
                                             {"jmr_before", rep.jmr_before},
                                             {"max_pole_modulus", rep.max_pole_modulus}};
    switch (j.req.policy) {
      case wire::ApplyPolicy::APPLY_LOG_ONLY:
        j.reports.back().outcome = "logged (APPLY_LOG_ONLY)";
        status(j, "candidate for " + loop_id + " logged, gains untouched", out, figs);
        next_step(j, now_s, out);
        return;
      case wire::ApplyPolicy::APPLY_ON_APPROVAL:
        set_phase(j, JobPhase::PHASE_AWAITING_APPROVAL, Wait::kApproval,
                  "candidate for " + loop_id + " verified; awaiting approval", out, figs);
        return;
      case wire::ApplyPolicy::APPLY_GUARDED_TRIAL:
        status(j, "candidate for " + loop_id + " verified", out, figs);
        stage(j, out);
        return;
    }
  }

  void stage(Job& j, std::vector<Action>& out) {
    const std::string loop_id = tuned_loop(j);
    LoopConfig& lc = loop_of(j, loop_id);
    GainCommand g = gain_command(j, wire::GainAction::GAIN_STAGE, loop_id);
    g.gains = lc.active;
    g.gains.values = j.values;
    g.gains.version = 0;  // assigned by the gain service on commit
    g.gains.hash = 0;
    g.expected_version = lc.active.version;
    out.push_back(std::move(g));
    j.gain_loop = loop_id;
    set_phase(j, JobPhase::PHASE_COMMITTING, Wait::kStage, "staging the candidate on " + loop_id, out);
  }

  void validate_step(Job& j, const Dataset& d, const Dataset* bus, double now_s, std::vector<Action>& out) {
    const RecipeStep& st = step_of(j);
    const std::string loop_id = tuned_loop(j);
    const LoopConfig& lc = loop_of(j, loop_id);
    StepReport rep;
    rep.name = st.name;
    rep.loop_id = loop_id;
    rep.method = "validation";
    rep.old_gains = lc.active;
    rep.new_gains = lc.active;
    TransferFunction td = st.td;
    if (const auto it = j.step_td.find(st.validates_step); it != j.step_td.end()) td = it->second;
    const double y0 = operating_point(st, d.measurement);
    rep.jmr_after = measured_jmr(td, d.reference, d.measurement, y0);
    rep.quality = check_data_quality(d.control, d.measurement, d.gap_count, d.expected_samples, d.received_samples,
                                     st.quality);
    j.trials.push_back({st.name + " (trial " + d.experiment_id + ")", loop_id, lc.descriptor.ts_s, d.reference,
                        d.measurement, filtered(td, d.reference, y0), d.control});
    if (st.validates_step < j.reports.size() && std::isnan(j.reports[st.validates_step].jmr_after))
      j.reports[st.validates_step].jmr_after = rep.jmr_after;
    j.validation_jmr[loop_id] = rep.jmr_after;
    auto& err = j.validation_error[loop_id];
    err.resize(d.measurement.size());
    for (std::size_t k = 0; k < err.size(); ++k) err[k] = (k < d.reference.size() ? d.reference[k] : 0.0) - d.measurement[k];
    if (d.gap_count > 0 && !st.quality.allow_gaps) {
      rep.outcome = "refused: data quality";
      j.reports.push_back(rep);
      end_job(j, JobPhase::PHASE_FAILED, "validation data quality: " + rep.quality.reason, now_s, out);
      return;
    }
    if (st.envelope) {
      // Each load step (on, and back off) is judged from its instant to the next one.
      const double on_s = st.experiment.load_step_at_s;
      const double off_s = on_s + st.experiment.load_step_duration_s;
      const std::vector<double> rms = sliding_rms(d.measurement, st.rms_window);
      const auto off_k = std::min(rms.size(), static_cast<std::size_t>(std::llround(off_s / lc.descriptor.ts_s)));
      std::string failed;
      const std::pair<const char*, double> steps[] = {{"load_on", on_s}, {"load_off", off_s}};
      for (const auto& [name, t_s] : steps) {
        EnvelopeResult env;
        try {
          const bool first = t_s == on_s;
          const std::vector<double> part(rms.begin(), first ? rms.begin() + static_cast<std::ptrdiff_t>(off_k) : rms.end());
          env = check_voltage_envelope(part, lc.descriptor.ts_s, st.nominal_rms, t_s);
          if (env.ok && std::isnan(env.min_pct_after_2s)) {
            env.ok = false;
            env.reason = "IEEE 944 not judged: the trial holds less than 2 s after the step at " + num(t_s) + " s";
          }
        } catch (const std::exception& e) {
          env.ok = false;
          env.reason = e.what();
        }
        const std::string p = std::string(name) + ".";
        rep.figures.push_back({p + "rms_worst_deviation_pct", env.worst_deviation_pct});
        rep.figures.push_back({p + "rms_worst_deviation_first_100ms_pct", env.worst_deviation_first_100ms_pct});
        rep.figures.push_back({p + "rms_worst_deviation_after_100ms_pct", env.worst_deviation_after_100ms_pct});
        rep.figures.push_back({p + "rms_min_pct_after_2s", env.min_pct_after_2s});
        rep.figures.push_back({p + "rms_max_pct_after_2s", env.max_pct_after_2s});
        if (!env.ok && failed.empty()) failed = std::string(name) + ": " + env.reason;
      }
      if (!failed.empty()) {
        rep.outcome = "refused: envelope";
        j.reports.push_back(rep);
        end_job(j, JobPhase::PHASE_ROLLED_BACK, "validation: " + failed, now_s, out);
        return;
      }
    }
    if (st.bus_loop_index) {
      // The bus loop's control is the plant input: at its clamp, the bridge asks for more than
      // the bus has.
      const LoopConfig& bl = loop_of(j, j.loop_ids[*st.bus_loop_index]);
      double max_abs = 0.0;
      std::size_t at_limit = 0;
      for (double u : bus ? bus->control : std::vector<double>{}) {
        max_abs = std::max(max_abs, std::abs(u));
        at_limit += (u <= bl.spec.u_min || u >= bl.spec.u_max) ? 1 : 0;
      }
      const double limit = std::min(std::abs(bl.spec.u_min), std::abs(bl.spec.u_max));
      rep.figures.push_back({"bus.max_abs_u", max_abs});
      rep.figures.push_back({"bus.limit", limit});
      rep.figures.push_back({"bus.samples_at_limit", static_cast<double>(at_limit)});
      rep.figures.push_back({"bus.samples", static_cast<double>(bus ? bus->control.size() : 0)});
      std::string why;
      // The bus loop's samples over the trial are cut by time, so their count may differ from the
      // excited loop's by the edges; an empty set is a missing dataset.
      if (bus == nullptr || bus->control.empty())
        why = "no samples of the bus loop '" + bl.descriptor.loop_id + "' over the trial";
      else if (at_limit > 0)
        why = "DC bus saturation: the bridge voltage of '" + bl.descriptor.loop_id + "' reached its limit in " +
              std::to_string(at_limit) + " samples (max |u| " + num(max_abs) + " V)";
      if (!why.empty()) {
        rep.outcome = "refused: bus";
        j.reports.push_back(rep);
        end_job(j, JobPhase::PHASE_ROLLED_BACK, "validation: " + why, now_s, out);
        return;
      }
    }
    rep.outcome = "validated";
    j.reports.push_back(rep);
    status(j, "validation on " + loop_id + ": J_MR " + num(rep.jmr_after), out, {{"jmr_measured", rep.jmr_after}});
    next_step(j, now_s, out);
  }

  // The live stream of a guarded trial missed samples (its first, or between batches): the trial
  // is judged on its dataset instead, from a monitor that has seen nothing.
  void break_stream(Job& j) {
    j.stream_broken = true;
    j.streamed = false;
    if (j.fresh_monitor) j.monitor = j.fresh_monitor;
  }

  void guard_samples(Job& j, const std::vector<double>& r, const std::vector<double>& y, const std::vector<double>& u,
                     double now_s, std::vector<Action>& out) {
    if (!j.monitor) return;
    const std::size_t n = std::min({r.size(), y.size(), u.size()});
    for (std::size_t k = 0; k < n; ++k) {
      const GuardVerdict v = j.monitor->step(r[k], y[k], u[k]);
      if (v.decision == GuardDecision::kRollback) {
        if (j.wait == Wait::kGuardAck || j.wait == Wait::kGuardEnd)
          out.push_back(StopExperiment{j.req.job_id, j.req.asset_id, j.experiment_loop, j.experiment_id,
                                       "guarded trial: " + v.reason});
        j.wait = Wait::kNone;  // the stop has been sent; end_job must not send another
        if (!j.reports.empty()) j.reports.back().outcome = "rolled back: " + v.reason;
        end_job(j, JobPhase::PHASE_ROLLED_BACK,
                "guarded trial: " + v.reason + " (sample " + std::to_string(v.sample) + ")", now_s, out);
        return;
      }
    }
  }

  // ------------------------------------------------------------------------------ ending
  void end_job(Job& j, JobPhase final_phase, const std::string& reason, double now_s, std::vector<Action>& out) {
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

  GainCommand discard(Job& j, const std::string& loop_id) {
    GainCommand g = gain_command(j, wire::GainAction::GAIN_DISCARD, loop_id);
    g.expected_version = loops.at(key(j.req.asset_id, loop_id)).active.version;
    return g;
  }

  // Back to the version active when the job started. `expected`: the version the loop is on now
  // as far as the job knows (for a commit whose reply never came, the version it would have made).
  void rollback(Job& j, const std::string& loop_id, std::uint64_t expected, std::vector<Action>& out) {
    GainCommand g = gain_command(j, wire::GainAction::GAIN_ROLLBACK, loop_id);
    g.gains = j.pre_job.at(loop_id);
    g.expected_version = expected;
    g.target_version = j.pre_job.at(loop_id).version;
    j.rollbacks_sent[loop_id] = g;
    j.rollback_attempts[loop_id] = 1;
    out.push_back(std::move(g));
    j.pending_rollbacks.insert(loop_id);
  }

  void finish(Job& j, JobPhase final_phase, const std::string& reason, std::vector<Action>& out) {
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

  Job* job_of_experiment(const std::string& experiment_id) {
    const auto it = experiment_job.find(experiment_id);
    if (it == experiment_job.end()) return nullptr;
    const auto jt = jobs.find(it->second);
    return jt == jobs.end() ? nullptr : &jt->second;
  }
};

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
    GainCommand g = m.gain_command(j, GainAction::GAIN_COMMIT, loop_id);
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
