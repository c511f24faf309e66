#pragma once
// A fake shell for the engine tests: carries out the engine's actions against an in-memory gain
// service (the controller core's GainBook) and a simulated loop, and feeds the replies back.
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "sintonia/controller/gain_book.h"
#include "sintonia/tuner/job_engine.h"

namespace sintonia::tuner::testing {

inline wire::GainSet wire_set(const std::string& asset, const controller::GainVersion& s, wire::ControllerClass c) {
  wire::GainSet w;
  w.asset_id = asset;
  w.loop_id = s.loop_id;
  w.controller_class = c;
  w.version = s.version;
  w.hash = s.hash;
  w.names = s.names;
  w.values = s.values;
  return w;
}

class Harness {
 public:
  using DataFn = std::function<Dataset(const std::string& loop_id, const std::string& experiment_id,
                                       const std::string& excited_loop, const wire::ExperimentDesign& d)>;

  Harness(std::vector<LoopConfig> loops, DataFn data, EngineOptions opt = {}) : data_(std::move(data)) {
    for (const auto& l : loops) {
      books_.emplace(l.descriptor.loop_id, controller::GainBook(l.spec, l.active.values));
      classes_[l.descriptor.loop_id] = l.descriptor.controller_class;
    }
    engine_ = std::make_unique<JobEngine>(std::move(loops), std::move(opt));
  }

  JobEngine& engine() { return *engine_; }
  controller::GainBook& book(const std::string& loop) { return books_.at(loop); }
  const std::vector<Action>& log() const { return log_; }
  double now = 0.0;
  bool auto_ack = true, auto_finish = true, auto_data = true, auto_gain = true;
  bool answer_leases = true;         // leases and releases are answered also when auto_gain is off
  std::int64_t ack_start_step = -1;  // the plant step an experiment's ack names (-1: unknown)
  std::uint64_t incarnation = 7;     // the controller process that acknowledges experiments
  /// Called when the shell carries out a WriteJournal (after every earlier action).
  std::function<void(const JournalRecord&)> on_journal;
  std::map<std::string, std::string> running;  // experiments started and neither finished nor stopped

  void feed(std::vector<Action> actions) {
    for (auto& a : actions) {
      log_.push_back(a);
      queue_.push_back(std::move(a));
    }
    if (pumping_) return;
    pumping_ = true;
    while (!queue_.empty()) {
      Action a = std::move(queue_.front());
      queue_.pop_front();
      handle(a);
    }
    pumping_ = false;
  }

  RequestOutcome request(const wire::TuningRequest& r) {
    auto o = engine_->on_request(r, now);
    feed(o.actions);
    return o;
  }
  ControlOutcome control(const std::string& job, wire::JobAction a, const std::string& who = "op") {
    wire::JobControl c;
    c.req.requester = who;
    c.job_id = job;
    c.action = a;
    auto o = engine_->on_control(c, now);
    feed(o.actions);
    return o;
  }
  void finish_experiment(const std::string& id) {
    running.erase(id);
    feed(engine_->on_experiment_event(id, wire::ExperimentPhase::EXPERIMENT_FINISHED, "", now));
  }

  template <class T>
  std::vector<T> all() const {
    std::vector<T> v;
    for (const auto& a : log_)
      if (const auto* t = std::get_if<T>(&a)) v.push_back(*t);
    return v;
  }
  std::size_t gain_commands(wire::GainAction act) const {
    std::size_t n = 0;
    for (const auto& g : all<wire::GainRequest>()) n += g.action == act;
    return n;
  }
  /// The gain commands that change a loop (stage, commit, rollback, discard; not lease, release).
  std::vector<wire::GainRequest> gain_changes() const {
    std::vector<wire::GainRequest> v;
    for (const auto& g : all<wire::GainRequest>())
      if (g.action != wire::GainAction::GAIN_LEASE && g.action != wire::GainAction::GAIN_RELEASE) v.push_back(g);
    return v;
  }
  /// The gain service's answer for `loop` as its book now stands (after the test acted on it).
  GainReplyEvent reply(const std::string& loop, wire::GainAction action, const controller::GainStatus& done = {}) const {
    const auto& b = books_.at(loop);
    GainReplyEvent e;
    e.asset_id = asset;
    e.loop_id = loop;
    e.action = action;
    e.answered = true;
    e.status = done.ok() ? wire::ReplyStatus::STATUS_OK : wire::ReplyStatus::STATUS_REJECTED;
    e.reason = done.message;
    e.active_version = b.active()->version;
    e.active_hash = b.active()->hash;
    if (const auto st = b.staged_identity()) {
      e.staged_version = st->version;
      e.staged_hash = st->hash;
    }
    return e;
  }
  std::string asset = "a";

 private:
  void handle(const Action& a) {
    if (const auto* s = std::get_if<StartExperiment>(&a)) {
      running[s->experiment_id] = s->loop_id;
      excited_[s->experiment_id] = s->loop_id;
      designs_[s->experiment_id] = s->design;
      if (auto_ack) feed(engine_->on_experiment_ack(s->experiment_id, true, "", ack_start_step, incarnation, now));
      if (auto_finish) finish_experiment(s->experiment_id);
    } else if (const auto* w = std::get_if<WriteJournal>(&a)) {
      if (on_journal) on_journal(w->record);
    } else if (const auto* st = std::get_if<StopExperiment>(&a)) {
      running.erase(st->experiment_id);
      ++stops;
    } else if (const auto* d = std::get_if<RequestDataset>(&a)) {
      if (auto_data)
        feed(engine_->on_dataset(data_(d->loop_id, d->experiment_id, excited_.at(d->experiment_id),
                                       designs_.at(d->experiment_id)),
                                 now));
    } else if (const auto* g = std::get_if<wire::GainRequest>(&a)) {
      const bool lease = g->action == wire::GainAction::GAIN_LEASE || g->action == wire::GainAction::GAIN_RELEASE;
      if (!(auto_gain || (lease && answer_leases))) return;
      auto& b = books_.at(g->gains.loop_id);
      controller::GainStatus gs;
      switch (g->action) {
        case wire::GainAction::GAIN_STAGE:
          gs = b.stage({g->gains.loop_id, g->expected_version, g->gains.values});
          break;
        case wire::GainAction::GAIN_COMMIT:
          gs = b.commit(controller::StagedIdentity{g->gains.version, g->gains.hash});
          break;
        case wire::GainAction::GAIN_ROLLBACK:
          gs = b.rollback(g->target_version, g->expected_version);
          break;
        case wire::GainAction::GAIN_DISCARD:
          b.discard_staged();
          break;
        case wire::GainAction::GAIN_LEASE:
        case wire::GainAction::GAIN_RELEASE:
          break;
      }
      GainReplyEvent e = reply(g->gains.loop_id, g->action, gs);
      e.asset_id = g->gains.asset_id;
      e.request_id = g->req.request_id;
      feed(engine_->on_gain_reply(e, now));
    }
  }

  DataFn data_;
  std::unique_ptr<JobEngine> engine_;
  std::map<std::string, controller::GainBook> books_;
  std::map<std::string, wire::ControllerClass> classes_;
  std::map<std::string, wire::ExperimentDesign> designs_;
  std::map<std::string, std::string> excited_;  // experiment id -> excited loop
  std::vector<Action> log_;
  std::deque<Action> queue_;
  bool pumping_ = false;

 public:
  std::size_t stops = 0;
};

}  // namespace sintonia::tuner::testing
