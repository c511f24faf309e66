// The controller node's life: hosting the fleet's assets, starting and stopping the threads, and
// its counters. The loop side is in loop_side.cc, the sample stream in sample_stream.cc, the
// command side in commands.cc.
#include "sintonia/controller/controller_node.h"

#include <set>
#include <stdexcept>

#include "node_state.h"
#include "sintonia/controller/wire_design.h"
#include "sintonia/log/log.h"
#include "sintonia/transport/topics.h"

namespace sintonia::controller {
using namespace node_detail;

ControllerNode::ControllerNode(transport::Transport& transport, std::vector<AssetConfig> assets,
                               const GainStore* store, std::string service_id, bool tuners_stage)
    : transport_(transport),
      service_id_(std::move(service_id)),
      tuners_stage_(tuners_stage),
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
      d.controller_class = spec.controller_class;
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
      },
      transport::kAdmissionCapacity, kExperimentWorkers);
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
  c.event_readers = events_.matched_readers();
  c.gain_requests = gain_requests_count_.load();
  c.experiment_commands = experiment_commands_count_.load();
  c.mode_requests = mode_requests_count_.load();
  if (gain_service_) c.overloaded += static_cast<std::int64_t>(gain_service_->overloaded());
  if (experiment_service_) c.overloaded += static_cast<std::int64_t>(experiment_service_->overloaded());
  if (mode_service_) c.overloaded += static_cast<std::int64_t>(mode_service_->overloaded());
  return c;
}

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

}  // namespace sintonia::controller
