#pragma once
// The controller daemon's transport-free part: one hosted loop serves the wire's gain and
// experiment requests, persists commits, and hands them to the loop thread. The DDS node routes
// each request to its loop, adds what only it knows (its id, the step a commit took effect), and
// calls step() on its timer.
//
// Threads: "command side" (handle_*, state, experiment_event) may be called from any thread; it
// is serialised by a mutex the loop side never takes. "Loop side" (step) is called by the loop's
// own thread; it drains single-slot mailboxes with atomic exchanges, so no lock is ever held
// across LoopCore::step().

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "sintonia/controller/experiment_design.h"
#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/gain_mailbox.h"
#include "sintonia/controller/gain_store.h"
#include "sintonia/controller/lease.h"
#include "sintonia/controller/loop_core.h"
#include "sintonia/wire/types.h"

namespace sintonia::controller {

struct HostedLoopConfig {
  LoopSpec spec;
  std::vector<double> initial_values;       // version 1 when the store has no history
  ExperimentBounds experiment_bounds;       // safety bounds of every experiment on this loop
  std::vector<std::string> allowed_requesters;  // empty: anyone may change this loop's gains
};

// The current gain state, for the reliable transient-local GainState topic.
struct GainStateSnapshot {
  std::shared_ptr<const GainVersion> committed;  // the book's active set
  std::uint64_t live_version = 0;            // the version the loop is running
  std::int64_t live_since_step = 0;          // the step from which it runs it
  std::uint64_t staged_version = 0;
  std::vector<std::uint64_t> history;        // committed versions, oldest first
  std::vector<std::string> history_by;       // who committed each (GainVersion::committed_by)
  std::int64_t refused_experiments = 0;      // accepted plans the loop could not start (race)
  std::string lease_job_id;                  // as of the last command ("" none)
};

class LoopHost {
 public:
  // Restores the committed history from `store` (if given and the loop has a file), else starts
  // at version 1 with initial_values and persists it. Throws std::invalid_argument (bad config)
  // or StoreError (corrupt or unwritable store), naming the field or file.
  LoopHost(HostedLoopConfig config, const GainStore* store);

  // ---- command side (now_ns: the monotonic clock, for leases)
  // Stage validates (and holds) a candidate; commit persists the new history atomically before
  // it becomes active, then hands it to the loop (applied at its next step); rollback commits an
  // earlier version's values as a new version; discard drops the staged set; lease and release
  // take and give back the loop's lease (LeaseClaim). A refused request changes nothing, not
  // even the store. The reply answers the request's id with the loop's versions, hashes and
  // lease after it; rep.responder and effective_step are left to the node.
  wire::GainReply handle_gain(const wire::GainRequest& request, std::int64_t now_ns);
  // Start validates the design into a plan and hands it to the loop (STATUS_BUSY if one is pending
  // or running); stop requests an abort at the next step (anyone's: stopping is always safe). The
  // ack carries the outcome; rep.responder, start_step and incarnation are left to the node.
  wire::ExperimentAck handle_experiment(const wire::ExperimentCommand& command, std::int64_t now_ns);
  GainStateSnapshot state() const;
  // The job holding the lease at now_ns, or "".
  std::string lease_holder(std::int64_t now_ns) const;
  const LoopSpec& spec() const noexcept { return spec_; }

  // ---- loop side (the loop's thread only)
  LoopStep step(double reference, double measurement, double schedule = 0.0) noexcept;
  // Whether the loop is running an open-loop experiment (as of its last step).
  bool open_loop_experiment_running() const noexcept { return core_.open_loop_experiment_running(); }
  // After a step that ended an experiment: its report and reason (allocates; call after step()).
  ExperimentReport experiment_report(std::string* reason) const { return core_.experiment_report(reason); }
  // The level interface of QuadRollSwitch (cascade.h), for a level a flight mode switches on and
  // off: LoopCore::prepare_resume; abort_experiment also drops a plan not yet started (counted in
  // refused_experiments: it cannot run on a level that is not stepped).
  bool prepare_resume(double u0) noexcept { return core_.prepare_resume(u0); }
  void abort_experiment(AbortReason reason) noexcept;
  bool experiment_running() const noexcept { return core_.experiment_running(); }
  const std::shared_ptr<const GainVersion>& active() const noexcept { return core_.active(); }
  // Whether `requester` may command this loop (allowed_requesters; empty: anyone).
  bool authorized(const std::string& requester) const;

 private:
  // A reply with the loop's versions, hashes and lease as they are now.
  wire::GainReply reply(wire::ReplyStatus status, std::string reason) const;
  wire::GainReply serve_gain(const wire::GainRequest& r, const LeaseClaim& claim);
  wire::ReplyHeader serve_experiment(const wire::ExperimentCommand& c, const LeaseClaim& claim);
  // The lease rule (LeaseClaim) for a command; nullopt: allowed. `breaks`: an operator's rollback.
  std::optional<wire::GainReply> refuse_by_lease(const LeaseClaim& claim, bool breaks) const;
  // After an allowed command: renew the holder's lease, or break it (an operator's rollback).
  void update_lease(const LeaseClaim& claim, bool breaks);
  // Commit or rollback on a copy of the book, persisted with the request id before it is made
  // the book and handed to the loop.
  wire::GainReply commit_durably(const wire::GainRequest& r);

  struct Lease {
    std::string job_id;
    std::int64_t expires_ns = 0;
  };

  LoopSpec spec_;
  ExperimentBounds experiment_bounds_;
  std::vector<std::string> allowed_;
  const GainStore* store_;

  mutable std::mutex mutex_;  // command side only
  std::vector<AnsweredRequest> answered_;  // persisted with the book, oldest first (before book_:
                                           // the constructor restores both from the store)
  GainBook book_;
  std::optional<Lease> lease_;
  std::string broken_job_;                 // the job whose lease an operator's rollback broke

  GainMailbox gains_mailbox_;
  std::atomic<std::shared_ptr<ExperimentPlan>> plan_mailbox_;
  std::atomic<bool> abort_requested_{false};
  std::atomic<bool> experiment_running_{false};
  std::atomic<std::int64_t> refused_experiments_{0};
  std::atomic<std::uint64_t> live_version_{0};
  std::atomic<std::int64_t> live_since_step_{0};

  LoopCore core_;  // loop side only
};

}  // namespace sintonia::controller
