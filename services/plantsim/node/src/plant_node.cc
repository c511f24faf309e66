#include "sintonia/plantsim/plant_node.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "sintonia/plantsim/latency_histogram.h"
#include "sintonia/text/wall_clock.h"
#include "sintonia/transport/topics.h"

namespace sintonia::plantsim {
namespace {

using text::mono_ns;

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1000000000), static_cast<long>(t_ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

constexpr std::int64_t kLatencyWarmup = 100;

}  // namespace

ClockMode parse_clock(const std::string& name) {
  if (name == "lockstep") return ClockMode::kLockstep;
  if (name == "realtime") return ClockMode::kRealtime;
  throw std::invalid_argument("--clock must be lockstep or realtime (got \"" + name + "\")");
}

std::vector<PlantSpec> plant_specs_from(const fleet::FleetFile& file) {
  std::vector<PlantSpec> specs;
  for (const fleet::Section* s : file.of_type("plant")) {
    if (s->ids().size() != 1) throw s->error("asset", "a plant section names one asset: [plant <asset>]");
    PlantSpec p;
    p.asset_id = s->ids()[0];
    p.plant_id = "plant";
    p.kind = s->text("kind");
    for (const auto& e : s->entries()) {
      if (e.key == "kind") continue;
      p.params[e.key] = s->number(e.key);
    }
    try {
      make_plant(p.kind, p.params);
    } catch (const std::invalid_argument& ex) {
      // make_plant names the field; the section says where it is.
      const std::string what = ex.what();
      std::string key = "kind";
      for (const auto& e : s->entries()) {
        if (what.find(e.key) != std::string::npos) key = e.key;
      }
      throw s->error(key, what);
    }
    s->reject_unused();
    specs.push_back(std::move(p));
  }
  if (specs.empty()) throw fleet::ConfigError(file.path + ": no [plant <asset>] section");
  return specs;
}

struct PlantNode::Instance {
  std::string asset_id;
  Plant* plant = nullptr;
  std::unique_ptr<LockstepStepper> stepper;
  mutable std::mutex mutex;
  wire::PlantOutput out;
  std::uint64_t seq = 0;
  std::int64_t published_ns = 0;       // when y(k) was last published
  LatencyHistogram latencies;  // y(k) → u(k), ns
  std::atomic<std::int64_t> progress{0};  // steps advanced
  std::atomic<bool> finished{false};
  std::int64_t first_ns = 0, last_ns = 0;
  std::int64_t republished = 0;
  // realtime
  std::vector<double> u_latest;
  std::int64_t u_step = -1;
  std::int64_t late = 0;
  RealTimeCounters rt;
};

PlantNode::PlantNode(transport::Transport& transport, const std::vector<PlantSpec>& specs, PlantNodeOptions options)
    : options_(options), output_(transport, transport::topics::plant_output()) {
  host_.add_all(specs);
  for (const auto& spec : specs) {
    auto inst = std::make_unique<Instance>();
    inst->asset_id = spec.asset_id;
    inst->plant = host_.find(spec.asset_id, spec.plant_id);
    if (by_asset_.count(spec.asset_id)) {
      throw std::invalid_argument("plant " + spec.asset_id + ": asset_id is used by two plants");
    }
    inst->out.asset_id = spec.asset_id;
    inst->out.y.reserve(inst->plant->num_outputs());
    inst->u_latest.assign(inst->plant->num_inputs(), 0.0);
    if (options_.clock == ClockMode::kLockstep) {
      Instance* self = inst.get();
      inst->stepper = std::make_unique<LockstepStepper>(
          *inst->plant,
          [this, self](std::int64_t step, std::int64_t stamp_ns, std::span<const double> y) {
            self->out.seq = self->seq++;
            self->out.step = step;
            self->out.stamp_ns = stamp_ns;
            self->out.y.assign(y.begin(), y.end());
            self->published_ns = mono_ns();
            output_.write(self->out);
          },
          options_.steps);
    }
    by_asset_[spec.asset_id] = inst.get();
    instances_.push_back(std::move(inst));
  }
  actuation_ = std::make_unique<transport::Subscription<wire::Actuation>>(
      transport, transport::topics::actuation(), [this](const wire::Actuation& a) { on_actuation(a); });
}

PlantNode::~PlantNode() {
  stop();
  actuation_.reset();  // no callback runs into a half-destroyed node
}

void PlantNode::on_actuation(const wire::Actuation& a) {
  auto it = by_asset_.find(a.asset_id);
  if (it == by_asset_.end()) {
    ++unknown_assets_;
    return;
  }
  Instance& inst = *it->second;
  std::lock_guard lock(inst.mutex);
  if (options_.clock == ClockMode::kRealtime) {
    if (a.u.size() == inst.u_latest.size() && a.step > inst.u_step) {
      std::copy(a.u.begin(), a.u.end(), inst.u_latest.begin());
      inst.u_step = a.step;
    }
    return;
  }
  if (!inst.stepper->started()) return;
  const std::int64_t received_ns = mono_ns();
  const std::int64_t k = inst.stepper->step();
  const std::int64_t sent_ns = inst.published_ns;
  if (inst.stepper->on_actuation(a.step, a.u) != ActuationStatus::kAdvanced) return;
  if (k >= kLatencyWarmup) inst.latencies.add(received_ns - sent_ns);
  if (k == 0) inst.first_ns = received_ns;
  inst.last_ns = received_ns;
  inst.progress.store(k + 1, std::memory_order_release);
  if (inst.stepper->finished()) inst.finished.store(true, std::memory_order_release);
}

void PlantNode::start() {
  if (options_.clock == ClockMode::kLockstep) {
    threads_.emplace_back([this] { supervise(); });
  } else {
    for (auto& inst : instances_) threads_.emplace_back([this, p = inst.get()] { run_realtime(*p); });
  }
}

void PlantNode::supervise() {
  // Publish y(0) once a controller listens (a sample written before the match would be lost;
  // the republish below covers a match that is announced before the reader is really ready).
  while (!stop_ && (output_.matched_readers() < 1 || actuation_->matched_writers() < 1)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (auto& inst : instances_) {
    std::lock_guard lock(inst->mutex);
    if (!stop_) inst->stepper->start();
  }
  std::vector<std::int64_t> last(instances_.size(), -1);
  std::vector<std::int64_t> quiet_since(instances_.size(), mono_ns());
  const std::int64_t timeout_ns = static_cast<std::int64_t>(options_.republish_ms) * 1'000'000;
  while (!stop_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::max(1, options_.republish_ms / 4)));
    const std::int64_t now = mono_ns();
    for (std::size_t i = 0; i < instances_.size(); ++i) {
      Instance& inst = *instances_[i];
      if (inst.finished.load()) continue;
      const std::int64_t p = inst.progress.load(std::memory_order_acquire);
      if (p != last[i]) {
        last[i] = p;
        quiet_since[i] = now;
      } else if (now - quiet_since[i] >= timeout_ns) {
        std::lock_guard lock(inst.mutex);
        if (inst.progress.load() == p) {
          inst.stepper->republish();
          ++inst.republished;
        }
        quiet_since[i] = now;
      }
    }
  }
}

void PlantNode::run_realtime(Instance& inst) {
  while (!stop_ && (output_.matched_readers() < 1 || actuation_->matched_writers() < 1)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::int64_t start = mono_ns() + 10'000'000;
  RealTimeSchedule schedule = RealTimeSchedule::from_ts_s(inst.plant->ts_s(), start);
  const std::int64_t end =
      options_.duration_s > 0 ? start + static_cast<std::int64_t>(options_.duration_s * 1e9) : INT64_MAX;
  schedule.end_at(end);
  std::vector<double> y(inst.plant->num_outputs());
  std::vector<double> u(inst.plant->num_inputs(), 0.0);
  std::int64_t k = 0;
  inst.first_ns = start;
  while (!stop_) {
    const std::int64_t release = schedule.next_release_ns();
    if (release >= end) break;
    sleep_until_ns(release);
    {
      std::lock_guard lock(inst.mutex);
      if (k > 0) {
        if (inst.u_step != k - 1) ++inst.late;
        std::copy(inst.u_latest.begin(), inst.u_latest.end(), u.begin());
        inst.plant->advance(u);
      }
      inst.plant->outputs(y);
      inst.out.seq = inst.seq++;
      inst.out.step = k;
      inst.out.stamp_ns = mono_ns();
      inst.out.y.assign(y.begin(), y.end());
      output_.write(inst.out);
      inst.progress.store(k, std::memory_order_release);
      ++k;
      schedule.complete(mono_ns());
      inst.rt = schedule.counters();
      inst.last_ns = mono_ns();
    }
  }
  inst.finished.store(true);
}

bool PlantNode::done() const {
  if (options_.clock == ClockMode::kLockstep && options_.steps < 0) return false;
  if (options_.clock == ClockMode::kRealtime && options_.duration_s <= 0) return false;
  for (const auto& inst : instances_) {
    if (!inst->finished.load()) return false;
  }
  return true;
}

void PlantNode::stop() {
  stop_ = true;
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

std::int64_t PlantNode::total_steps() const {
  std::int64_t n = 0;
  for (const auto& inst : instances_) n += inst->progress.load();
  return n;
}

std::vector<PlantReport> PlantNode::reports() const {
  std::vector<PlantReport> out;
  for (const auto& inst : instances_) {
    std::lock_guard lock(inst->mutex);
    PlantReport r;
    r.asset_id = inst->asset_id;
    r.steps = inst->progress.load();
    r.finished = inst->finished.load();
    r.elapsed_s = static_cast<double>(inst->last_ns - inst->first_ns) * 1e-9;
    r.steps_per_s = r.elapsed_s > 0 ? static_cast<double>(r.steps) / r.elapsed_s : 0.0;
    r.republished = inst->republished;
    if (inst->stepper) r.lockstep = inst->stepper->counters();
    r.realtime = inst->rt;
    r.late_actuations = inst->late;
    const std::int64_t n = inst->latencies.count();
    r.step_p50_us = inst->latencies.value_at_rank(n / 2) * 1e-3;
    r.step_p99_us = inst->latencies.value_at_rank(n * 99 / 100) * 1e-3;
    out.push_back(std::move(r));
  }
  return out;
}

std::string format_report(const PlantReport& r, ClockMode clock) {
  char buf[512];
  if (clock == ClockMode::kLockstep) {
    std::snprintf(buf, sizeof buf,
                  "PLANT %s clock=lockstep steps=%lld finished=%d elapsed_s=%.3f steps_per_s=%.0f step_p50_us=%.1f "
                  "step_p99_us=%.1f republished=%lld duplicate=%lld stale=%lld",
                  r.asset_id.c_str(), static_cast<long long>(r.steps), r.finished ? 1 : 0, r.elapsed_s, r.steps_per_s,
                  r.step_p50_us, r.step_p99_us, static_cast<long long>(r.republished),
                  static_cast<long long>(r.lockstep.duplicate), static_cast<long long>(r.lockstep.stale));
  } else {
    const double ticks = static_cast<double>(r.realtime.completed_ticks);
    std::snprintf(buf, sizeof buf,
                  "PLANT %s clock=realtime ticks=%lld missed=%lld miss_rate=%.6f skipped=%lld max_lateness_us=%.1f "
                  "late_actuations=%lld late_rate=%.6f",
                  r.asset_id.c_str(), static_cast<long long>(r.realtime.completed_ticks),
                  static_cast<long long>(r.realtime.missed_deadlines),
                  ticks > 0 ? static_cast<double>(r.realtime.missed_deadlines) / ticks : 0.0,
                  static_cast<long long>(r.realtime.skipped_ticks),
                  static_cast<double>(r.realtime.max_lateness_ns) * 1e-3, static_cast<long long>(r.late_actuations),
                  ticks > 0 ? static_cast<double>(r.late_actuations) / ticks : 0.0);
  }
  return buf;
}

}  // namespace sintonia::plantsim
