// The controller node's command side: gain, experiment and mode requests (one Replier thread
// each), and the GainState and ModeState they change.
#include <thread>

#include "node_state.h"
#include "sintonia/controller/wire_design.h"
#include "sintonia/transport/sender.h"

namespace sintonia::controller {
using namespace node_detail;

void ControllerNode::publish_state(Asset& a, Level& l) {
  const GainStateSnapshot snap = l.host->state();
  wire::GainState g;
  g.asset_id = a.config.asset_id;
  g.loop_id = l.config.loop_id;
  g.active.asset_id = a.config.asset_id;
  g.active.loop_id = l.config.loop_id;
  g.active.controller_class = snap.committed->controller_class;
  g.active.version = snap.committed->version;
  g.active.hash = snap.committed->hash;
  g.active.names = snap.committed->names;
  g.active.values = snap.committed->values;
  // The step the committed version runs since (the first step for the initial or restored set),
  // or −1 while the loop has not applied it yet (not stepping).
  const std::int64_t applied = l.applied_step.load(std::memory_order_acquire);
  g.active_since_step = l.applied_version.load() == snap.committed->version ? applied : -1;
  g.staged_version = snap.staged_version;
  const std::size_t skip = snap.history.size() > kPublishedHistory ? snap.history.size() - kPublishedHistory : 0;
  g.history.assign(snap.history.begin() + static_cast<std::ptrdiff_t>(skip), snap.history.end());
  g.history_by.assign(snap.history_by.begin() + static_cast<std::ptrdiff_t>(skip), snap.history_by.end());
  g.stamp_ns = wall_ns();
  g.lease_job_id = snap.lease_job_id;
  g.incarnation = incarnation_;
  gain_state_.write(g);
}

wire::GainReply ControllerNode::handle_gain(const wire::GainRequest& req) {
  wire::GainReply rep;
  rep.rep.request_id = req.req.request_id;
  rep.rep.responder = service_id_;
  rep.asset_id = req.asset_id;
  rep.loop_id = req.loop_id;
  rep.effective_step = -1;
  Asset* a = nullptr;
  Level* l = find(req.asset_id, req.loop_id, &a);
  if (!l) {
    rep.rep.status = wire::ReplyStatus::STATUS_NOT_FOUND;
    rep.rep.reason = "asset_id/loop_id '" + req.asset_id + "/" + req.loop_id + "' is not hosted by " + service_id_;
    return rep;
  }
  if (tuners_stage_ && req.action != wire::GainAction::GAIN_ROLLBACK && transport::role_of(req.req.requester) != "tuner") {
    rep.rep.status = wire::ReplyStatus::STATUS_UNAUTHORIZED;
    rep.rep.reason = "requester '" + req.req.requester +
                     "' may not stage, commit or lease gains: only a tuner identity does (others may roll back)";
    return rep;
  }
  rep = l->host->handle_gain(req, mono_ns());
  rep.rep.responder = service_id_;
  const bool ok = rep.rep.status == wire::ReplyStatus::STATUS_OK;
  // A level the flight mode switched off applies a commit when the mode runs it again: no step yet.
  if (ok && (req.action == wire::GainAction::GAIN_COMMIT || req.action == wire::GainAction::GAIN_ROLLBACK) &&
      !switched_off(*a, *l)) {
    // Off the loop: wait until the loop has run the new version, so the reply names its step.
    const std::uint64_t v = rep.active_version;
    if (wait_while_running(*a, [&] { return l->applied_version.load(std::memory_order_acquire) >= v; }) &&
        l->applied_version.load() == v) {
      rep.effective_step = l->applied_step.load(std::memory_order_acquire);
    }
  }
  if (ok) publish_state(*a, *l);
  return rep;
}

void ControllerNode::publish_changed_states() {
  while (!stop_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    // The first step and what the loop changed by itself: late joiners see the step a set or a
    // mode runs from.
    for (auto& a : assets_) {
      for (auto& l : a->levels) {
        if (l->state_dirty.exchange(false, std::memory_order_acq_rel)) publish_state(*a, *l);
      }
      if (a->quad && a->mode_dirty.exchange(false, std::memory_order_acq_rel)) publish_mode(*a);
    }
  }
}

wire::ExperimentAck ControllerNode::handle_experiment(const wire::ExperimentCommand& cmd) {
  wire::ExperimentAck ack;
  ack.rep.request_id = cmd.req.request_id;
  ack.rep.responder = service_id_;
  ack.asset_id = cmd.asset_id;
  ack.loop_id = cmd.loop_id;
  ack.experiment_id = cmd.experiment_id;
  ack.start_step = -1;
  ack.incarnation = incarnation_;
  Asset* a = nullptr;
  Level* l = find(cmd.asset_id, cmd.loop_id, &a);
  if (!l) {
    ack.rep.status = wire::ReplyStatus::STATUS_NOT_FOUND;
    ack.rep.reason = "asset_id/loop_id '" + cmd.asset_id + "/" + cmd.loop_id + "' is not hosted by " + service_id_;
    return ack;
  }
  const bool start = cmd.action == wire::ExperimentAction::EXPERIMENT_START;
  const auto& d = cmd.design;
  if (start && a->quad && !mode_runs(a->quad->requested_mode(), l->depth)) {
    ack.rep.status = wire::ReplyStatus::STATUS_REJECTED;
    ack.rep.reason = "loop '" + cmd.loop_id + "' of asset '" + cmd.asset_id + "' is switched off in " +
                     flight_mode_name(a->quad->requested_mode()) + " mode: it runs no experiment";
    return ack;
  }
  if (start && d.load_step_admittance_s != 0.0 && a->config.load_input < 0) {
    ack.rep.status = wire::ReplyStatus::STATUS_INVALID;
    ack.rep.reason = "design.load_step_admittance_s: asset '" + cmd.asset_id + "' has no load_input for a load step";
    return ack;
  }
  std::string previous;
  const std::uint64_t serial = l->experiment_serial.load();
  if (start) {
    std::lock_guard lock(a->mutex);
    previous = l->pending_experiment_id;
    l->pending_experiment_id = cmd.experiment_id;
  }
  ack = l->host->handle_experiment(cmd, mono_ns());
  ack.rep.responder = service_id_;
  ack.incarnation = incarnation_;
  const bool ok = ack.rep.status == wire::ReplyStatus::STATUS_OK;
  if (start && !ok) {
    std::lock_guard lock(a->mutex);
    l->pending_experiment_id = previous;
  }
  if (start && ok &&
      wait_while_running(*a, [&] { return l->experiment_serial.load(std::memory_order_acquire) > serial; })) {
    ack.start_step = l->experiment_start.load(std::memory_order_acquire);
  }
  return ack;
}

// ---------------------------------------------------------------- flight modes (mode service thread)

bool ControllerNode::switched_off(const Asset& a, const Level& l) const {
  return a.quad && !mode_runs(a.quad->live().mode, l.depth);
}

void ControllerNode::publish_mode(Asset& a) {
  const QuadRollHost::LiveMode live = a.quad->live();
  wire::ModeState m;
  m.asset_id = a.config.asset_id;
  m.mode = static_cast<wire::FlightMode>(static_cast<int>(live.mode));
  m.since_step = live.since_step;
  m.stamp_ns = wall_ns();
  mode_state_.write(m);
}

wire::ModeReply ControllerNode::handle_mode(const wire::ModeRequest& req) {
  wire::ModeReply rep;
  rep.rep.request_id = req.req.request_id;
  rep.rep.responder = service_id_;
  rep.asset_id = req.asset_id;
  rep.effective_step = -1;
  auto it = by_asset_.find(req.asset_id);
  if (it == by_asset_.end()) {
    rep.rep.status = wire::ReplyStatus::STATUS_NOT_FOUND;
    rep.rep.reason = "asset_id '" + req.asset_id + "' is not hosted by " + service_id_;
    return rep;
  }
  Asset& a = *it->second;
  if (!a.quad) {
    rep.rep.status = wire::ReplyStatus::STATUS_REJECTED;
    rep.rep.reason = "asset '" + req.asset_id + "' has no flight modes (not a quadcopter cascade: cascade = quad_roll)";
    return rep;
  }
  rep.mode = static_cast<wire::FlightMode>(static_cast<int>(a.quad->live().mode));
  // A mode decides what every level runs: the requester must be allowed on each of them.
  for (const auto& l : a.levels) {
    if (!l->host->authorized(req.req.requester)) {
      rep.rep.status = wire::ReplyStatus::STATUS_UNAUTHORIZED;
      rep.rep.reason = "requester '" + req.req.requester + "' may not switch the flight mode of '" + req.asset_id +
                       "': not in allowed_requesters of loop '" + l->config.loop_id + "'";
      return rep;
    }
  }
  for (const auto& l : a.levels) {
    if (const std::string job = l->host->lease_holder(mono_ns()); !job.empty()) {
      rep.rep.status = wire::ReplyStatus::STATUS_BUSY;
      rep.rep.reason = "asset '" + req.asset_id + "' is being tuned by job '" + job + "' (loop '" + l->config.loop_id +
                       "'): its flight mode stays as it is";
      return rep;
    }
  }
  const int m = static_cast<int>(req.mode);
  if (m < 0 || m > static_cast<int>(FlightMode::kPosition)) {
    rep.rep.status = wire::ReplyStatus::STATUS_INVALID;
    rep.rep.reason = "mode must be MODE_RATE, MODE_STABILIZED or MODE_POSITION (got " + std::to_string(m) + ")";
    return rep;
  }
  const auto mode = static_cast<FlightMode>(m);
  a.quad->request_mode(mode);
  // Off the loop: wait until the loop runs the mode, so the reply names the step it runs from.
  if (wait_while_running(a, [&] { return a.quad->live().mode == mode && a.quad->live().since_step >= 0; })) {
    rep.effective_step = a.quad->live().since_step;
  }
  rep.rep.status = wire::ReplyStatus::STATUS_OK;
  rep.mode = req.mode;
  a.mode_dirty.store(false, std::memory_order_release);
  publish_mode(a);
  return rep;
}

}  // namespace sintonia::controller
