// JobEngine::Impl: a validation step, and the guarded trial judged on its live samples.
#include "job_engine_impl.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace sintonia::tuner {

using namespace detail;
using wire::JobPhase;

void JobEngine::Impl::validate_step(Job& j, const Dataset& d, const Dataset* bus, double now_s, std::vector<Action>& out) {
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
void JobEngine::Impl::break_stream(Job& j) {
  j.stream_broken = true;
  j.streamed = false;
  if (j.fresh_monitor) j.monitor = j.fresh_monitor;
}

void JobEngine::Impl::guard_samples(Job& j, const std::vector<double>& r, const std::vector<double>& y, const std::vector<double>& u, double now_s, std::vector<Action>& out) {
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

}  // namespace sintonia::tuner
