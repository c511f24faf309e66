// The controller node's loop side: each plant output steps its asset's levels and answers with
// the actuation (the transport's listener thread); sample_stream.cc records what they did.
#include <algorithm>

#include "node_state.h"

namespace sintonia::controller {
using namespace node_detail;

void ControllerNode::on_output(const wire::PlantOutput& y) {
  auto it = by_asset_.find(y.asset_id);
  if (it == by_asset_.end()) {
    ++ignored_;
    return;
  }
  Asset& a = *it->second;
  std::lock_guard lock(a.mutex);
  if (a.started && y.step == a.last_step) {
    actuation_.write(a.actuation);  // the plant did not get it: same answer, loops not stepped
    a.repeats.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (a.started && y.step < a.last_step) {
    // One plant writer's steps only grow: an earlier step is a new plant process. Its loops run
    // on from here; an experiment in progress is aborted at once (its data would mix two plants).
    plant_restarts_.fetch_add(1, std::memory_order_relaxed);
    a.started = false;
    for (auto& l : a.levels) {
      if (!l->host->experiment_running()) continue;
      l->host->abort_experiment(AbortReason::kPlantRestarted);
      l->aborted_by_plant_restart = true;
    }
  }
  for (const auto& l : a.levels) {
    const int need = std::max(l->config.measure_index, l->config.schedule_index);
    if (need >= static_cast<int>(y.y.size())) {
      ++ignored_;
      return;
    }
  }
  if (!a.started) {
    a.started = true;
    a.step_offset = y.step;
    // The initial or restored set runs from this first step: GainState names it (not −1).
    for (auto& l : a.levels) {
      l->applied_step.store(y.step, std::memory_order_release);
      l->state_dirty.store(true, std::memory_order_release);
    }
  }
  double r = a.config.reference.value(y.step, a.levels.front()->host->spec().ts_s);
  double load_s = 0.0;  // the load admittance a load-step experiment asks for at this sample
  if (a.quad) {
    Level& vel = *a.levels[0];
    Level& ang = *a.levels[1];
    Level& rate = *a.levels[2];
    const auto at = [&](const Level& l) { return y.y[static_cast<std::size_t>(l.config.measure_index)]; };
    const FlightMode before = a.quad->live().mode;
    const bool first = a.quad->live().since_step < 0;
    const QuadRollStep q = a.quad->step(y.step, r, {at(rate), at(ang), at(vel)});
    record(a, vel, q.velocity, 0.0, y.step, y.stamp_ns);
    record(a, ang, q.angle, 0.0, y.step, y.stamp_ns);
    record(a, rate, q.rate, 0.0, y.step, y.stamp_ns);
    r = q.motor_command;
    if (first || q.mode != before) a.mode_dirty.store(true, std::memory_order_release);
  } else {
    // Levels above one in an open-loop experiment drive nothing: they are held (stepped with zero
    // error) so that they do not wind up on an error they cannot act on.
    std::size_t held = 0;
    for (std::size_t i = a.levels.size(); i-- > 1;)
      if (a.levels[i]->host->open_loop_experiment_running()) {
        held = i;
        break;
      }
    for (std::size_t i = 0; i < a.levels.size(); ++i) {
      Level& l = *a.levels[i];
      const double m = y.y[static_cast<std::size_t>(l.config.measure_index)];
      const double p = l.config.schedule_index >= 0 ? y.y[static_cast<std::size_t>(l.config.schedule_index)] : 0.0;
      const LoopStep s = l.host->step(i < held ? m : r, m, p);
      record(a, l, signals_of(s), p, y.step, y.stamp_ns);
      r = s.control;
      load_s += s.load_admittance_s;
    }
  }
  std::fill(a.actuation.u.begin(), a.actuation.u.end(), 0.0);
  a.actuation.u[static_cast<std::size_t>(a.config.control_input)] = r;
  // The load current over this sample, from the voltage at its start (a resistive load held
  // over the sample).
  if (a.config.load_input >= 0 && static_cast<std::size_t>(a.config.load_measure) < y.y.size())
    a.actuation.u[static_cast<std::size_t>(a.config.load_input)] = load_s * y.y[static_cast<std::size_t>(a.config.load_measure)];
  a.actuation.step = y.step;
  if (!actuation_.write(a.actuation)) failed_writes_.fetch_add(1, std::memory_order_relaxed);
  ++a.actuation.seq;
  a.last_step = y.step;
  a.last_step_ns.store(mono_ns(), std::memory_order_release);
  a.steps.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace sintonia::controller
