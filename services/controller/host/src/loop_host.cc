#include "sintonia/controller/loop_host.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "sintonia/controller/wire_design.h"

namespace sintonia::controller {
namespace {

using wire::ReplyStatus;

ReplyStatus status_for(GainError e) {
  switch (e) {
    case GainError::kOk: return ReplyStatus::STATUS_OK;
    case GainError::kNotFinite:
    case GainError::kWrongNames:
    case GainError::kWrongStructure:
    case GainError::kWrongLength: return ReplyStatus::STATUS_INVALID;
    case GainError::kUnknownVersion: return ReplyStatus::STATUS_NOT_FOUND;
    case GainError::kCorrupt: return ReplyStatus::STATUS_ERROR;
    case GainError::kWrongLoopId:
    case GainError::kOutOfBounds:
    case GainError::kStaleVersion:
    case GainError::kUnstable:
    case GainError::kResonantOffF0:
    case GainError::kBadZero:
    case GainError::kNothingStaged:
    case GainError::kStagedMismatch: return ReplyStatus::STATUS_REJECTED;
  }
  return ReplyStatus::STATUS_ERROR;
}

GainBook make_book(const HostedLoopConfig& config, const GainStore* store, std::vector<AnsweredRequest>* answered) {
  GainBook book(config.spec, config.initial_values);
  if (store && !store->restore(book, answered)) store->save(book);  // first start: persist version 1
  return book;
}

std::string seconds(std::int64_t ns) { return std::to_string(ns / 1'000'000'000) + " s"; }

}  // namespace

LoopHost::LoopHost(HostedLoopConfig config, const GainStore* store)
    : spec_(config.spec),
      experiment_bounds_(config.experiment_bounds),
      allowed_(std::move(config.allowed_requesters)),
      store_(store),
      book_(make_book(config, store, &answered_)),
      core_(spec_, book_.active()) {
  live_version_.store(book_.active()->version);
}

bool LoopHost::authorized(const std::string& requester) const {
  return allowed_.empty() || std::find(allowed_.begin(), allowed_.end(), requester) != allowed_.end();
}

wire::GainReply LoopHost::reply(ReplyStatus status, std::string reason) const {
  wire::GainReply r;
  r.rep.status = status;
  r.rep.reason = std::move(reason);
  r.active_version = book_.active()->version;
  r.active_hash = book_.active()->hash;
  const StagedIdentity staged = book_.staged_identity().value_or(StagedIdentity{});
  r.staged_version = staged.version;
  r.staged_hash = staged.hash;
  r.effective_step = -1;
  if (lease_) r.lease_job_id = lease_->job_id;
  return r;
}

std::string LoopHost::lease_holder(std::int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lease_ && lease_->expires_ns > now_ns ? lease_->job_id : "";
}

std::optional<wire::GainReply> LoopHost::refuse_by_lease(const LeaseClaim& claim, bool breaks) const {
  const std::string& loop = spec_.loop_id;
  if (!claim.job_id.empty()) {
    if (!(claim.lease_s > 0.0 && claim.lease_s <= kMaxLeaseS)) {
      return reply(ReplyStatus::STATUS_INVALID, "lease_s must be in (0, " + std::to_string(static_cast<int>(kMaxLeaseS)) +
                                            "] with a job_id (got " + std::to_string(claim.lease_s) + ")");
    }
    if (claim.job_id == broken_job_) {
      return reply(ReplyStatus::STATUS_REJECTED, "the lease of job '" + claim.job_id + "' on loop '" + loop +
                                             "' was broken by an operator's rollback");
    }
  }
  const bool held = lease_ && lease_->expires_ns > claim.now_ns;
  if (!held || lease_->job_id == claim.job_id || (claim.job_id.empty() && breaks)) return std::nullopt;
  return reply(ReplyStatus::STATUS_BUSY, "loop '" + loop + "' is held by job '" + lease_->job_id + "' (its lease runs " +
                                     seconds(lease_->expires_ns - claim.now_ns) + " more)");
}

void LoopHost::update_lease(const LeaseClaim& claim, bool breaks) {
  if (claim.job_id.empty()) {
    if (breaks && lease_ && lease_->expires_ns > claim.now_ns) broken_job_ = lease_->job_id;
    if (breaks) lease_.reset();
    return;
  }
  lease_ = Lease{claim.job_id, claim.now_ns + static_cast<std::int64_t>(claim.lease_s * 1e9)};
}

wire::GainReply LoopHost::commit_durably(const wire::GainRequest& c) {
  // Commit on a copy, persist it, and only then make it the book: a failed save changes
  // nothing, and nothing reaches the loop that is not on disk.
  GainBook next = book_;
  const GainStatus s = c.action == wire::GainAction::GAIN_COMMIT
                           ? next.commit(StagedIdentity{c.gains.version, c.gains.hash}, c.req.requester)
                           : next.rollback(c.target_version, c.expected_version, c.req.requester);
  if (!s.ok()) return reply(status_for(s.code), s.message);
  std::vector<AnsweredRequest> answered = answered_;
  if (!c.req.request_id.empty()) {
    answered.push_back({c.req.request_id, next.active()->version});
    if (answered.size() > kAnsweredKept) answered.erase(answered.begin());
  }
  if (store_) {
    try {
      GainHistory h = history_of(next);
      h.answered = answered;
      store_->save(h);
    } catch (const StoreError& e) {
      return reply(ReplyStatus::STATUS_ERROR, e.what());
    }
  }
  book_ = std::move(next);
  answered_ = std::move(answered);
  gains_mailbox_.post(book_.active());
  return reply(ReplyStatus::STATUS_OK, "");
}

wire::GainReply LoopHost::handle_gain(const wire::GainRequest& request, std::int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  wire::GainReply r = serve_gain(request, {request.job_id, request.lease_s, now_ns});
  r.rep.request_id = request.req.request_id;
  r.asset_id = request.asset_id;
  r.loop_id = request.loop_id;
  return r;
}

wire::GainReply LoopHost::serve_gain(const wire::GainRequest& c, const LeaseClaim& claim) {
  using wire::GainAction;
  const std::string loop_id = core_loop_id(c.asset_id, c.loop_id);
  if (loop_id != spec_.loop_id) {
    return reply(ReplyStatus::STATUS_NOT_FOUND, "loop_id must be '" + spec_.loop_id + "' (got '" + loop_id + "')");
  }
  const std::string& requester = c.req.requester;
  if (!authorized(requester)) {
    return reply(ReplyStatus::STATUS_UNAUTHORIZED,
                 "requester '" + requester + "' may not change the gains of loop '" + spec_.loop_id + "'");
  }
  if (lease_ && lease_->expires_ns <= claim.now_ns) lease_.reset();
  const std::string& request_id = c.req.request_id;
  const bool durable = c.action == GainAction::GAIN_COMMIT || c.action == GainAction::GAIN_ROLLBACK;
  if (durable && !request_id.empty()) {
    if (!storable_token(request_id)) {
      return reply(ReplyStatus::STATUS_INVALID, "request_id must be 1.." + std::to_string(kMaxRequestIdBytes) +
                                                    " printable ASCII bytes without spaces");
    }
    // Carried out before (perhaps by this loop's previous process): the same answer again.
    for (const AnsweredRequest& a : answered_) {
      if (a.request_id != request_id) continue;
      wire::GainReply r = reply(ReplyStatus::STATUS_OK, "");
      r.active_version = a.version;
      if (const auto set = book_.find(a.version)) r.active_hash = set->hash;
      return r;
    }
  }
  const bool breaks = c.action == GainAction::GAIN_ROLLBACK;
  if (auto refused = refuse_by_lease(claim, breaks)) return *refused;
  GainStatus s;
  wire::GainReply r;
  switch (c.action) {
    case GainAction::GAIN_STAGE:
      if (!c.gains.names.empty() && c.gains.names != spec_.gain_names) {
        std::string want;
        for (const auto& n : spec_.gain_names) want += (want.empty() ? "" : " ") + n;
        return reply(ReplyStatus::STATUS_INVALID, "gains.names must be empty or exactly [" + want + "]");
      }
      s = book_.stage({core_loop_id(c.gains.asset_id, c.gains.loop_id), c.expected_version, c.gains.values});
      if (!s.ok()) return reply(status_for(s.code), s.message);
      r = reply(ReplyStatus::STATUS_OK, "");
      break;
    case GainAction::GAIN_DISCARD:
      book_.discard_staged();
      r = reply(ReplyStatus::STATUS_OK, "");
      break;
    case GainAction::GAIN_LEASE:
      if (claim.job_id.empty()) return reply(ReplyStatus::STATUS_INVALID, "a lease needs a job_id");
      r = reply(ReplyStatus::STATUS_OK, "");
      break;
    case GainAction::GAIN_RELEASE:
      if (claim.job_id.empty()) return reply(ReplyStatus::STATUS_INVALID, "a release needs a job_id");
      if (lease_ && lease_->job_id == claim.job_id) lease_.reset();
      return reply(ReplyStatus::STATUS_OK, "");
    case GainAction::GAIN_COMMIT:
      if (c.expected_version != book_.active()->version) {
        return reply(ReplyStatus::STATUS_REJECTED, "expected_version must be the active version " +
                                                       std::to_string(book_.active()->version) + " of loop '" +
                                                       spec_.loop_id + "' (got " + std::to_string(c.expected_version) +
                                                       ")");
      }
      if (book_.staged() && c.gains.version == 0) {
        return reply(ReplyStatus::STATUS_INVALID, "a commit must name the staged set: gains.version and gains.hash "
                                                  "(the stage reply's staged_version and staged_hash)");
      }
      [[fallthrough]];
    case GainAction::GAIN_ROLLBACK:
      r = commit_durably(c);
      if (r.rep.status != ReplyStatus::STATUS_OK) return r;
      break;
    default:
      return reply(ReplyStatus::STATUS_INVALID,
                   "action must be GAIN_STAGE, GAIN_COMMIT, GAIN_ROLLBACK, GAIN_DISCARD, GAIN_LEASE or GAIN_RELEASE");
  }
  update_lease(claim, breaks);
  r.lease_job_id = lease_ ? lease_->job_id : "";
  return r;
}

wire::ExperimentAck LoopHost::handle_experiment(const wire::ExperimentCommand& command, std::int64_t now_ns) {
  wire::ExperimentAck ack;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ack.rep = serve_experiment(command, {command.job_id, command.lease_s, now_ns});
  }
  ack.rep.request_id = command.req.request_id;
  ack.asset_id = command.asset_id;
  ack.loop_id = command.loop_id;
  ack.experiment_id = command.experiment_id;
  ack.start_step = -1;
  return ack;
}

wire::ReplyHeader LoopHost::serve_experiment(const wire::ExperimentCommand& c, const LeaseClaim& claim) {
  const auto answer = [](ReplyStatus status, std::string reason) {
    wire::ReplyHeader h;
    h.status = status;
    h.reason = std::move(reason);
    return h;
  };
  const std::string loop_id = core_loop_id(c.asset_id, c.loop_id);
  if (loop_id != spec_.loop_id) {
    return answer(ReplyStatus::STATUS_NOT_FOUND, "loop_id must be '" + spec_.loop_id + "' (got '" + loop_id + "')");
  }
  if (!authorized(c.req.requester)) {
    return answer(ReplyStatus::STATUS_UNAUTHORIZED,
                  "requester '" + c.req.requester + "' may not run experiments on loop '" + spec_.loop_id + "'");
  }
  if (c.action != wire::ExperimentAction::EXPERIMENT_START) {
    abort_requested_.store(true, std::memory_order_release);
    return answer(ReplyStatus::STATUS_OK, "");
  }
  if (c.experiment_id.empty()) return answer(ReplyStatus::STATUS_INVALID, "experiment_id must be non-empty");
  if (lease_ && lease_->expires_ns <= claim.now_ns) lease_.reset();
  if (auto refused = refuse_by_lease(claim, false)) return refused->rep;
  if (experiment_running_.load(std::memory_order_acquire) || plan_mailbox_.load()) {
    return answer(ReplyStatus::STATUS_BUSY, "loop '" + spec_.loop_id + "' already runs an experiment");
  }
  std::shared_ptr<ExperimentPlan> plan;
  try {
    plan = std::make_shared<ExperimentPlan>(
        make_experiment_plan(c.experiment_id, design_from_wire(c.design), spec_, experiment_bounds_));
  } catch (const std::invalid_argument& e) {
    return answer(ReplyStatus::STATUS_INVALID, e.what());
  }
  // Only into an empty slot: a plan not yet taken is never replaced.
  std::shared_ptr<ExperimentPlan> empty;
  if (!plan_mailbox_.compare_exchange_strong(empty, std::move(plan), std::memory_order_acq_rel)) {
    return answer(ReplyStatus::STATUS_BUSY, "loop '" + spec_.loop_id + "' already has an experiment pending");
  }
  update_lease(claim, false);
  return answer(ReplyStatus::STATUS_OK, "");
}

GainStateSnapshot LoopHost::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  GainStateSnapshot s;
  s.committed = book_.active();
  s.live_version = live_version_.load(std::memory_order_acquire);
  s.live_since_step = live_since_step_.load(std::memory_order_acquire);
  s.staged_version = book_.staged() ? book_.last_version() + 1 : 0;
  if (lease_) s.lease_job_id = lease_->job_id;
  s.refused_experiments = refused_experiments_.load(std::memory_order_relaxed);
  for (const auto& h : book_.history()) {
    s.history.push_back(h->version);
    s.history_by.push_back(h->committed_by);
  }
  return s;
}

LoopStep LoopHost::step(double reference, double measurement, double schedule) noexcept {
  if (auto set = gains_mailbox_.take()) core_.offer(std::move(set));
  if (auto plan = plan_mailbox_.exchange(nullptr, std::memory_order_acq_rel)) {
    experiment_running_.store(true, std::memory_order_release);
    // Validated on the command side; start_experiment can only refuse a second experiment, which
    // handle_experiment excludes except in the few instructions between the take above and the
    // store; such a plan is counted, not lost silently.
    try {
      core_.start_experiment(std::move(*plan));
    } catch (...) {
      refused_experiments_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  if (abort_requested_.exchange(false, std::memory_order_acq_rel)) core_.request_abort();
  const LoopStep s = core_.step(reference, measurement, schedule);
  if (s.applied_commit) {
    live_since_step_.store(s.step, std::memory_order_release);
    live_version_.store(s.version, std::memory_order_release);
  }
  experiment_running_.store(core_.experiment_running() || static_cast<bool>(plan_mailbox_.load()),
                            std::memory_order_release);
  return s;
}

void LoopHost::abort_experiment(AbortReason reason) noexcept {
  if (plan_mailbox_.exchange(nullptr, std::memory_order_acq_rel)) refused_experiments_.fetch_add(1, std::memory_order_relaxed);
  core_.abort_experiment(reason);
  experiment_running_.store(false, std::memory_order_release);
}

}  // namespace sintonia::controller
