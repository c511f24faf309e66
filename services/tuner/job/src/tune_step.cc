// JobEngine::Impl: a tuning step, from its dataset to the candidate applied per the policy.
#include "job_engine_impl.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "sintonia/control/controller.h"
#include "sintonia/control/lpv_controller.h"
#include "sintonia/tuner/candidate.h"
#include "sintonia/tuner/step_design.h"
#include "sintonia/vrft/design.h"

namespace sintonia::tuner {

using namespace detail;
using wire::JobPhase;

// The step's dataset, its output in deviations from the operating point (the schedule stays
// absolute), the candidate solved for it, verified independently, then applied per the policy.
void JobEngine::Impl::tune(Job& j, const Dataset& d, double now_s, std::vector<Action>& out) {
  const RecipeStep& st = step_of(j);
  const std::string loop_id = tuned_loop(j);
  LoopConfig& lc = loop_of(j, loop_id);
  StepReport rep;
  rep.name = st.name;
  rep.loop_id = loop_id;
  rep.method = std::string(wire::EnumInfo<wire::TuningMethod>::kNames[static_cast<std::size_t>(st.method)]);
  rep.old_gains = lc.active;
  const double y0 = operating_point(st, d.measurement);
  const StepData data{d, y0, minus(d.measurement, y0)};
  rep.quality = check_data_quality(d.control, data.y, d.gap_count, d.expected_samples, d.received_samples, st.quality);
  if (!rep.quality.ok) {
    rep.outcome = "refused: data quality";
    j.reports.push_back(rep);
    end_job(j, JobPhase::PHASE_FAILED, "data quality: " + rep.quality.reason, now_s, out);
    return;
  }
  set_phase(j, JobPhase::PHASE_SOLVING, Wait::kNone, "solving " + rep.method + " on " + loop_id, out,
            {{"pe_order", static_cast<double>(rep.quality.pe_order)},
             {"regressor_condition_number", rep.quality.regressor_condition_number}});
  const std::optional<Solved> solved = solve(j, data, rep, now_s, out);
  if (!solved) return;
  j.values.assign(solved->result.rho.data(), solved->result.rho.data() + solved->result.rho.size());
  rep.new_gains = lc.active;
  rep.new_gains.values = j.values;
  rep.new_gains.version = 0;
  rep.new_gains.hash = 0;
  j.step_td[j.step] = solved->td;
  set_phase(j, JobPhase::PHASE_VERIFYING, Wait::kNone, "verifying the candidate for " + loop_id, out,
            {{"jvr", rep.jvr}, {"condition_number", rep.condition_number}});

  controller::LoopSpec spec = lc.spec;
  spec.require_stable_positive_zeros = spec.require_stable_positive_zeros || st.zeros_in_right_half_disc;
  const vrft::DesignSpec& design = solved->design;
  if (spec.require_stable_positive_zeros && !design.beta.empty() && design.method != vrft::Method::kFeedback) {
    try {
      zeros_figures(vrft::controller_transfer_function(design.beta, solved->result.rho), rep.figures);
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
  const Verification v = verify(j, data, *solved, rep);
  rep.verified = v.ok;
  rep.verification = v.ok ? "ok: closed-loop poles max |z| = " + num(v.max_pole_modulus) : v.reason;
  rep.max_pole_modulus = v.max_pole_modulus;
  rep.jmr_predicted = v.jmr_predicted_candidate;
  rep.jmr_predicted_current = v.jmr_predicted_current;
  const auto& y_abs = d.measurement;
  const TransferFunction& td = solved->td;
  if (closed_loop_excitation(st.experiment.excitation)) rep.jmr_before = measured_jmr(td, d.reference, y_abs, data.y0);
  else if (const auto b = j.validation_jmr.find(guard_loop(j)); st.guard_loop_index && b != j.validation_jmr.end())
    rep.jmr_before = b->second;  // the pre-step figure of the loop the guard judges
  j.e_pre.resize(y_abs.size());
  for (std::size_t k = 0; k < y_abs.size(); ++k)
    j.e_pre[k] = (k < d.reference.size() ? d.reference[k] : 0.0) - y_abs[k];
  j.trials.push_back({st.name + " (trial " + d.experiment_id + ")", loop_id, lc.descriptor.ts_s, d.reference, y_abs,
                      filtered(td, d.reference, data.y0), d.control});
  if (!v.ok) {
    rep.outcome = "refused: verification";
    j.reports.push_back(rep);
    end_job(j, JobPhase::PHASE_FAILED, "verification: " + v.reason, now_s, out);
    return;
  }
  j.reports.push_back(rep);
  apply(j, now_s, out);
}

// The step's DesignSpec (the loop's controller class) solved by vrft::design; none when the solver
// refused the data or failed (the job is then ended).
std::optional<JobEngine::Impl::Solved> JobEngine::Impl::solve(Job& j, const StepData& data, StepReport& rep,
                                                              double now_s, std::vector<Action>& out) {
  const RecipeStep& st = step_of(j);
  vrft::Experiment ex;
  ex.u = data.d.control;
  ex.y = data.y;
  ex.p = data.d.schedule;
  ex.r = data.d.reference;
  ex.name = data.d.experiment_id;
  Solved s;
  try {
    s.design = design_spec(st, loop_of(j, tuned_loop(j)));
    s.result = vrft::design(s.design, {ex});
  } catch (const std::exception& e) {
    rep.outcome = "refused: solver input";
    j.reports.push_back(rep);
    end_job(j, JobPhase::PHASE_FAILED, std::string("solver: ") + e.what(), now_s, out);
    return std::nullopt;
  }
  const vrft::VrftResult& res = s.result;
  rep.jvr = res.diagnostics.j_vr;
  rep.condition_number = res.diagnostics.condition_number;
  rep.k_flexible = res.k;
  if (!res.ok()) {
    rep.outcome = "refused: solver";
    j.reports.push_back(rep);
    end_job(j, JobPhase::PHASE_FAILED, "solver: " + vrft::to_string(res.status) + ": " + res.reason, now_s, out);
    return std::nullopt;
  }
  s.td = s.design.method == vrft::Method::kFlexible ? res.k * st.td : st.td;
  return s;
}

// Independent verification: an ARX model from the same data, closed with the candidate and the
// current gains (LPV: at operating points across the data's schedule range). Sets j.t_pred, the
// candidate's predicted closed loop, and the report's model figures.
Verification JobEngine::Impl::verify(Job& j, const StepData& data, const Solved& s, StepReport& rep) {
  const RecipeStep& st = step_of(j);
  const LoopConfig& lc = loop_of(j, tuned_loop(j));
  const std::vector<double>& u = data.d.control;
  const std::vector<double>& y = data.y;
  const std::vector<TransferFunction>& beta = s.design.beta;
  const vrft::LpvStructure& lpv = s.design.lpv;
  const bool feedback = s.design.method == vrft::Method::kFeedback;
  const vrft::VrftResult& res = s.result;
  const TransferFunction& td = s.td;
  Verification v;
  try {
    // Open-loop trials carry no meaningful reference: the prediction then uses a unit step.
    std::vector<double> r = minus(data.d.reference, data.y0);
    if (!closed_loop_excitation(st.experiment.excitation) || r.size() != y.size()) r.assign(y.size(), 1.0);
    VerificationOptions vo;
    vo.feedback_path = feedback;
    TransferFunction c_cand, c_cur;
    if (s.design.method == vrft::Method::kLpv) {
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
          verify_scheduled_candidate(u, y, data.d.schedule, frozen(j.values), frozen(cur), td, r, so);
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
  return v;
}

// The verified candidate (the last report's) per the request's policy: logged, awaiting approval, or
// staged for the guarded trial.
void JobEngine::Impl::apply(Job& j, double now_s, std::vector<Action>& out) {
  const StepReport& rep = j.reports.back();
  const std::string loop_id = rep.loop_id;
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

void JobEngine::Impl::stage(Job& j, std::vector<Action>& out) {
  const std::string loop_id = tuned_loop(j);
  LoopConfig& lc = loop_of(j, loop_id);
  wire::GainRequest g = gain_command(j, wire::GainAction::GAIN_STAGE, loop_id);
  g.gains = lc.active;
  g.gains.values = j.values;
  g.gains.version = 0;  // assigned by the gain service on commit
  g.gains.hash = 0;
  g.expected_version = lc.active.version;
  out.push_back(std::move(g));
  j.gain_loop = loop_id;
  set_phase(j, JobPhase::PHASE_COMMITTING, Wait::kStage, "staging the candidate on " + loop_id, out);
}

}  // namespace sintonia::tuner
