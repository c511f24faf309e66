#include "sintonia/controller/controller_node.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "sintonia/controller/wire_design.h"
#include "sintonia/log/log.h"
#include "sintonia/text/wall_clock.h"
#include "sintonia/transport/topics.h"

namespace sintonia::controller {
namespace {

using text::wall_ns;

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

constexpr std::int64_t kActiveWindowNs = 1'000'000'000;  // an asset stepped this recently is "running"
constexpr std::size_t kMaxQueuedBatches = 100000;
constexpr std::chrono::seconds kDrainOnStop{3};  // SIGTERM stops the daemon within 5 s
constexpr std::int64_t kApplyTimeoutNs = 5'000'000'000;
// GainState carries the last kPublishedHistory committed versions: a state sample must not grow
// with every commit of a long-lived loop. The durable store keeps the complete history.
constexpr std::size_t kPublishedHistory = 64;

}  // namespace

struct ControllerNode::Level {
  LevelConfig config;
  std::unique_ptr<LoopHost> host;
  wire::SampleBatch batch;
  std::uint64_t next_seq = 0;
  ExperimentState last_experiment = ExperimentState::kIdle;
  std::string pending_experiment_id;  // set by the experiments worker under the asset mutex
  std::atomic<std::uint64_t> applied_version{0};
  std::atomic<std::int64_t> applied_step{-1};     // plant step from which applied_version runs
  std::atomic<std::int64_t> experiment_start{-1}; // plant step of the last experiment start
  std::atomic<std::uint64_t> experiment_serial{0};
  int depth = -1;  // quad_roll: 0 rate, 1 angle, 2 velocity (mode_runs); −1 in a plain chain
  std::atomic<bool> state_dirty{false};  // applied_step changed outside a gain command: GainState to publish
  bool aborted_by_plant_restart = false;  // its next recorded step reports the experiment aborted
};

struct ControllerNode::Asset {
  AssetConfig config;
  std::vector<std::unique_ptr<Level>> levels;
  std::mutex mutex;  // loop side of this asset (the listener may run on more than one thread)
  std::int64_t last_step = -1;
  std::int64_t step_offset = 0;  // plant step of core step 0
  bool started = false;
  wire::Actuation actuation;
  std::atomic<std::int64_t> last_step_ns{0};
  std::atomic<std::int64_t> steps{0}, repeats{0};
  std::unique_ptr<QuadRollHost> quad;  // quad_roll assets only
  std::atomic<bool> mode_dirty{false};  // the loop started or switched: ModeState to publish
};

ControllerNode::ControllerNode(transport::Transport& transport, std::vector<AssetConfig> assets,
                               const GainStore* store, std::string service_id)
    : transport_(transport),
      service_id_(std::move(service_id)),
      actuation_(transport, transport::topics::actuation()),
      samples_(transport, transport::topics::loop_samples()),
      events_(transport, transport::topics::experiment_events()),
      gain_state_(transport, transport::topics::gain_state()),
      loop_descriptors_(transport, transport::topics::loops()),
      asset_descriptors_(transport, transport::topics::assets()),
      mode_state_(transport, transport::topics::mode_state()),
      incarnation_(static_cast<std::uint64_t>(wall_ns())) {
  std::set<std::string> loop_ids;  // core loop ids: each names one gain store file
  for (auto& ac : assets) {
    if (by_asset_.count(ac.asset_id)) throw std::invalid_argument("asset_id '" + ac.asset_id + "' is configured twice");
    auto a = std::make_unique<Asset>();
    a->config = ac;
    a->actuation.asset_id = ac.asset_id;
    a->actuation.u.assign(static_cast<std::size_t>(ac.num_inputs), 0.0);
    for (auto& lc : ac.levels) {
      auto l = std::make_unique<Level>();
      l->config = lc;
      if (!loop_ids.insert(lc.hosted.spec.loop_id).second) {
        throw std::invalid_argument("loop_id '" + lc.hosted.spec.loop_id + "' is configured twice");
      }
      l->host = std::make_unique<LoopHost>(lc.hosted, store);
      l->applied_version = l->host->state().live_version;
      l->batch.asset_id = ac.asset_id;
      l->batch.loop_id = lc.loop_id;
      l->batch.ts_s = lc.hosted.spec.ts_s;
      for (auto* v : {&l->batch.reference, &l->batch.measurement, &l->batch.control, &l->batch.schedule}) {
        v->reserve(static_cast<std::size_t>(ac.batch));
      }
      l->pending_experiment_id.reserve(64);
      a->levels.push_back(std::move(l));
    }
    if (ac.quad_roll) {
      // Outermost first: velocity, angle, rate.
      for (std::size_t i = 0; i < 3; ++i) a->levels[i]->depth = 2 - static_cast<int>(i);
      a->quad = std::make_unique<QuadRollHost>(*a->levels[2]->host, *a->levels[1]->host, *a->levels[0]->host,
                                               ac.initial_mode);
    }
    by_asset_[ac.asset_id] = a.get();
    assets_.push_back(std::move(a));
  }
}

ControllerNode::~ControllerNode() { stop(); }

void ControllerNode::start() {
  for (auto& a : assets_) {
    wire::AssetDescriptor ad;
    ad.asset_id = a->config.asset_id;
    ad.kind = a->quad ? wire::AssetKind::ASSET_QUADCOPTER : wire::AssetKind::ASSET_GENERIC;
    ad.description = "hosted by " + service_id_;
    for (std::size_t i = 0; i < a->levels.size(); ++i) {
      Level& l = *a->levels[i];
      ad.loop_ids.push_back(l.config.loop_id);
      wire::LoopDescriptor d;
      d.asset_id = a->config.asset_id;
      d.loop_id = l.config.loop_id;
      const LoopSpec& spec = l.host->spec();
      d.controller_class = controller_class_of(spec.structure);
      d.ts_s = spec.ts_s;
      d.outer_loop_id = i > 0 ? a->levels[i - 1]->config.loop_id : "";
      d.measured_signal = "y[" + std::to_string(l.config.measure_index) + "]";
      d.schedule_signal = l.config.schedule_index >= 0 ? "y[" + std::to_string(l.config.schedule_index) + "]" : "";
      for (std::size_t g = 0; g < spec.gain_names.size(); ++g) {
        d.bounds.push_back({spec.gain_names[g], spec.bounds[g].min, spec.bounds[g].max});
      }
      d.allowed_requesters = l.config.hosted.allowed_requesters;
      loop_descriptors_.write(d);
      publish_state(*a, l);
    }
    asset_descriptors_.write(ad);
    if (a->quad) publish_mode(*a);
  }
  gain_service_ = std::make_unique<transport::Replier<wire::GainRequest, wire::GainReply>>(
      transport_, transport::topics::kServiceGains, service_id_, [this](const wire::GainRequest& r) {
        ++gain_requests_count_;
        return handle_gain(r);
      });
  experiment_service_ = std::make_unique<transport::Replier<wire::ExperimentCommand, wire::ExperimentAck>>(
      transport_, transport::topics::kServiceExperiments, service_id_, [this](const wire::ExperimentCommand& c) {
        ++experiment_commands_count_;
        return handle_experiment(c);
      });
  mode_service_ = std::make_unique<transport::Replier<wire::ModeRequest, wire::ModeReply>>(
      transport_, transport::topics::kServiceMode, service_id_, [this](const wire::ModeRequest& r) {
        ++mode_requests_count_;
        return handle_mode(r);
      });
  publisher_ = std::thread([this] { publish_batches(); });
  state_publisher_ = std::thread([this] { publish_changed_states(); });
  outputs_ = std::make_unique<transport::Subscription<wire::PlantOutput>>(
      transport_, transport::topics::plant_output(), [this](const wire::PlantOutput& y) { on_output(y); });
}

void ControllerNode::stop() {
  stop_ = true;
  gain_service_.reset();
  experiment_service_.reset();
  mode_service_.reset();
  if (state_publisher_.joinable()) state_publisher_.join();
  outputs_.reset();
  for (auto& a : assets_) {
    std::lock_guard lock(a->mutex);
    for (auto& l : a->levels) flush(*a, *l);
  }
  {
    std::lock_guard lock(outbox_mutex_);
    drain_deadline_ = std::chrono::steady_clock::now() + kDrainOnStop;
    outbox_closed_ = true;
  }
  outbox_ready_.notify_one();
  if (publisher_.joinable()) {
    publisher_.join();
    // Written is not delivered: the last batches are lost if the writer goes before the readers acked.
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(drain_deadline_ - std::chrono::steady_clock::now());
    if (!samples_.wait_for_acks(std::max(left, std::chrono::milliseconds(0)))) {
      log::warning("controller: sample batches not acknowledged by every reader within " +
                   std::to_string(kDrainOnStop.count()) + " s of stop");
    }
  }
}

void ControllerNode::publish_batches() {
  std::unique_lock lock(outbox_mutex_);
  for (;;) {
    outbox_ready_.wait(lock, [&] { return outbox_closed_ || !outbox_.empty(); });
    if (outbox_.empty()) return;  // closed and drained
    wire::SampleBatch b = std::move(outbox_.front());
    outbox_.pop_front();
    lock.unlock();
    // A refused write is retried (the reader's acknowledgements free the history). At shutdown
    // the queue drains for up to kDrainOnStop in all, then what is left counts as lost: a
    // per-batch budget would let a slow reader lose batches in the middle of the tail.
    while (!samples_.write(b)) {
      if (outbox_closed_ && std::chrono::steady_clock::now() >= drain_deadline_) {
        failed_writes_.fetch_add(1, std::memory_order_relaxed);
        break;
      }
      retried_writes_.fetch_add(1, std::memory_order_relaxed);
    }
    lock.lock();
  }
}

ControllerCounters ControllerNode::counters() const {
  ControllerCounters c;
  for (const auto& a : assets_) {
    c.steps += a->steps.load();
    c.repeats += a->repeats.load();
  }
  c.ignored = ignored_.load();
  c.plant_restarts = plant_restarts_.load();
  c.failed_writes = failed_writes_.load();
  c.retried_writes = retried_writes_.load();
  c.sample_readers = samples_.matched_readers();
  c.gain_requests = gain_requests_count_.load();
  c.experiment_commands = experiment_commands_count_.load();
  c.mode_requests = mode_requests_count_.load();
  if (gain_service_) c.overloaded += static_cast<std::int64_t>(gain_service_->overloaded());
  if (experiment_service_) c.overloaded += static_cast<std::int64_t>(experiment_service_->overloaded());
  if (mode_service_) c.overloaded += static_cast<std::int64_t>(mode_service_->overloaded());
  return c;
}

// ---------------------------------------------------------------- loop side (listener thread)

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

void ControllerNode::record(Asset& a, Level& l, const LevelSignals& stepped, double schedule, std::int64_t step,
                            std::int64_t stamp_ns) {
  LevelSignals s = stepped;
  if (l.aborted_by_plant_restart) {
    s.experiment = ExperimentState::kAborted;
    l.aborted_by_plant_restart = false;
  }
  if (s.applied_commit) {
    l.applied_step.store(step, std::memory_order_release);
    l.applied_version.store(s.version, std::memory_order_release);
  }
  const bool running = s.experiment == ExperimentState::kRunning;
  if (running && l.last_experiment != ExperimentState::kRunning) {
    flush(a, l);
    l.batch.experiment_id = l.pending_experiment_id;
    event(a, l, l.batch.experiment_id, wire::ExperimentPhase::EXPERIMENT_STARTED, step, stamp_ns, "");
    l.experiment_start.store(step, std::memory_order_release);
    l.experiment_serial.fetch_add(1, std::memory_order_acq_rel);
  } else if (s.experiment == ExperimentState::kFinished || s.experiment == ExperimentState::kAborted) {
    flush(a, l);
    std::string reason;
    l.host->experiment_report(&reason);
    // An experiment aborted while it was settling never started: its id is still the pending one.
    event(a, l, l.last_experiment == ExperimentState::kRunning ? l.batch.experiment_id : l.pending_experiment_id,
          s.experiment == ExperimentState::kFinished ? wire::ExperimentPhase::EXPERIMENT_FINISHED
                                                     : wire::ExperimentPhase::EXPERIMENT_ABORTED,
          step, stamp_ns, reason);
    l.batch.experiment_id.clear();
  }
  l.last_experiment = s.experiment;
  if (!l.batch.reference.empty() && (l.batch.gain_version != s.version || l.batch.switched_off == s.active)) {
    flush(a, l);
  }
  if (l.batch.reference.empty()) {
    l.batch.first_seq = l.next_seq;
    l.batch.first_step = step;
    l.batch.first_stamp_ns = stamp_ns;
    l.batch.gain_version = s.version;
    l.batch.switched_off = !s.active;
  }
  l.batch.reference.push_back(s.reference);
  l.batch.measurement.push_back(s.measurement);
  l.batch.control.push_back(s.control);
  l.batch.schedule.push_back(schedule);
  ++l.next_seq;
  if (static_cast<int>(l.batch.reference.size()) >= a.config.batch) flush(a, l);
}

void ControllerNode::flush(Asset&, Level& l) {
  if (l.batch.reference.empty()) return;
  {
    // Handed to the publisher thread: back-pressure from a slow sample reader (a full reliable
    // history blocks the writer) must neither stall the loop nor lose the batch.
    std::lock_guard lock(outbox_mutex_);
    if (outbox_.size() >= kMaxQueuedBatches) {
      failed_writes_.fetch_add(1, std::memory_order_relaxed);
    } else {
      outbox_.push_back(l.batch);
    }
  }
  outbox_ready_.notify_one();
  l.batch.reference.clear();
  l.batch.measurement.clear();
  l.batch.control.clear();
  l.batch.schedule.clear();
}

void ControllerNode::event(Asset& a, Level& l, const std::string& experiment_id, wire::ExperimentPhase phase,
                           std::int64_t step, std::int64_t stamp_ns, const std::string& reason) {
  wire::ExperimentEvent e;
  e.asset_id = a.config.asset_id;
  e.loop_id = l.config.loop_id;
  e.experiment_id = experiment_id;
  e.phase = phase;
  e.step = step;
  e.stamp_ns = stamp_ns;
  e.reason = reason;
  events_.write(e);
}

// ---------------------------------------------------------------- command side (worker threads)

ControllerNode::Level* ControllerNode::find(const std::string& asset_id, const std::string& loop_id, Asset** asset) {
  auto it = by_asset_.find(asset_id);
  if (it == by_asset_.end()) return nullptr;
  for (auto& l : it->second->levels) {
    if (l->config.loop_id == loop_id) {
      *asset = it->second;
      return l.get();
    }
  }
  return nullptr;
}

bool ControllerNode::wait_while_running(Asset& a, const std::function<bool()>& done) {
  const std::int64_t start = mono_ns();
  while (!done()) {
    const std::int64_t now = mono_ns();
    if (stop_ || now - a.last_step_ns.load(std::memory_order_acquire) > kActiveWindowNs ||
        now - start > kApplyTimeoutNs) {
      return done();
    }
    std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  return true;
}

void ControllerNode::publish_state(Asset& a, Level& l) {
  const GainStateSnapshot snap = l.host->state();
  wire::GainState g;
  g.asset_id = a.config.asset_id;
  g.loop_id = l.config.loop_id;
  g.active.asset_id = a.config.asset_id;
  g.active.loop_id = l.config.loop_id;
  g.active.controller_class = controller_class_of(snap.committed->structure);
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
