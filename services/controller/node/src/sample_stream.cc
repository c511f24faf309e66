// The controller node's sample stream: each level's samples into SampleBatches (cut at a gain
// version or experiment change), experiment markers, and the publisher thread that sends them
// (a slow reader back-pressures that thread, never the loop).
#include "node_state.h"

namespace sintonia::controller {
using namespace node_detail;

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

}  // namespace sintonia::controller
