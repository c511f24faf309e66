#include "sintonia/controller/loop_host.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace sintonia::controller {
namespace {

ReplyCode code_for(GainError e) {
  switch (e) {
    case GainError::kOk: return ReplyCode::kOk;
    case GainError::kNotFinite:
    case GainError::kWrongNames:
    case GainError::kWrongStructure:
    case GainError::kWrongLength: return ReplyCode::kInvalid;
    case GainError::kUnknownVersion: return ReplyCode::kNotFound;
    case GainError::kCorrupt: return ReplyCode::kError;
    case GainError::kWrongLoopId:
    case GainError::kOutOfBounds:
    case GainError::kStaleVersion:
    case GainError::kUnstable:
    case GainError::kResonantOffF0:
    case GainError::kBadZero:
    case GainError::kNothingStaged:
    case GainError::kStagedMismatch: return ReplyCode::kRejected;
  }
  return ReplyCode::kError;
}

GainBook make_book(const HostedLoopConfig& config, const GainStore* store, std::vector<AnsweredRequest>* answered) {
  GainBook book(config.spec, config.initial_values);
  if (store && !store->restore(book, answered)) store->save(book);  // first start: persist version 1
  return book;
}

std::string seconds(std::int64_t ns) { return std::to_string(ns / 1'000'000'000) + " s"; }

}  // namespace

std::string_view reply_code_name(ReplyCode c) {
  switch (c) {
    case ReplyCode::kOk: return "ok";
    case ReplyCode::kRejected: return "rejected";
    case ReplyCode::kInvalid: return "invalid";
    case ReplyCode::kNotFound: return "not_found";
    case ReplyCode::kBusy: return "busy";
    case ReplyCode::kUnauthorized: return "unauthorized";
    case ReplyCode::kError: return "error";
  }
  return "unknown";
}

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

CommandReply LoopHost::reply(ReplyCode code, std::string reason) const {
  CommandReply r;
  r.code = code;
  r.reason = std::move(reason);
  r.active_version = book_.active()->version;
  r.active_hash = book_.active()->hash;
  r.staged = book_.staged_identity().value_or(StagedIdentity{});
  if (lease_) r.lease_job_id = lease_->job_id;
  return r;
}

std::string LoopHost::lease_holder(std::int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lease_ && lease_->expires_ns > now_ns ? lease_->job_id : "";
}

std::optional<CommandReply> LoopHost::refuse_by_lease(const LeaseClaim& claim, bool breaks) const {
  const std::string& loop = spec_.loop_id;
  if (!claim.job_id.empty()) {
    if (!(claim.lease_s > 0.0 && claim.lease_s <= kMaxLeaseS)) {
      return reply(ReplyCode::kInvalid, "lease_s must be in (0, " + std::to_string(static_cast<int>(kMaxLeaseS)) +
                                            "] with a job_id (got " + std::to_string(claim.lease_s) + ")");
    }
    if (claim.job_id == broken_job_) {
      return reply(ReplyCode::kRejected, "the lease of job '" + claim.job_id + "' on loop '" + loop +
                                             "' was broken by an operator's rollback");
    }
  }
  const bool held = lease_ && lease_->expires_ns > claim.now_ns;
  if (!held || lease_->job_id == claim.job_id || (claim.job_id.empty() && breaks)) return std::nullopt;
  return reply(ReplyCode::kBusy, "loop '" + loop + "' is held by job '" + lease_->job_id + "' (its lease runs " +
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

CommandReply LoopHost::commit_durably(const GainCommand& c) {
  // Commit on a copy, persist it, and only then make it the book: a failed save changes
  // nothing, and nothing reaches the loop that is not on disk.
  GainBook next = book_;
  const GainStatus s = c.action == GainAction::kCommit ? next.commit(c.staged)
                                                       : next.rollback(c.target_version, c.expected_version);
  if (!s.ok()) return reply(code_for(s.code), s.message);
  std::vector<AnsweredRequest> answered = answered_;
  if (!c.request_id.empty()) {
    answered.push_back({c.request_id, next.active()->version});
    if (answered.size() > kAnsweredKept) answered.erase(answered.begin());
  }
  if (store_) {
    try {
      GainHistory h = history_of(next);
      h.answered = answered;
      store_->save(h);
    } catch (const StoreError& e) {
      return reply(ReplyCode::kError, e.what());
    }
  }
  book_ = std::move(next);
  answered_ = std::move(answered);
  gains_mailbox_.post(book_.active());
  return reply(ReplyCode::kOk, "");
}

CommandReply LoopHost::handle_gain(const GainCommand& c) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (c.loop_id != spec_.loop_id) {
    return reply(ReplyCode::kNotFound, "loop_id must be '" + spec_.loop_id + "' (got '" + c.loop_id + "')");
  }
  if (!authorized(c.requester)) {
    return reply(ReplyCode::kUnauthorized,
                 "requester '" + c.requester + "' may not change the gains of loop '" + spec_.loop_id + "'");
  }
  if (lease_ && lease_->expires_ns <= c.lease.now_ns) lease_.reset();
  const bool durable = c.action == GainAction::kCommit || c.action == GainAction::kRollback;
  if (durable && !c.request_id.empty()) {
    if (!storable_request_id(c.request_id)) {
      return reply(ReplyCode::kInvalid, "request_id must be 1.." + std::to_string(kMaxRequestIdBytes) +
                                            " printable ASCII bytes without spaces");
    }
    // Carried out before (perhaps by this loop's previous process): the same answer again.
    for (const AnsweredRequest& a : answered_) {
      if (a.request_id != c.request_id) continue;
      CommandReply r = reply(ReplyCode::kOk, "");
      r.active_version = a.version;
      if (const auto set = book_.find(a.version)) r.active_hash = set->hash;
      return r;
    }
  }
  const bool breaks = c.action == GainAction::kRollback;
  if (auto refused = refuse_by_lease(c.lease, breaks)) return *refused;
  GainStatus s;
  CommandReply r;
  switch (c.action) {
    case GainAction::kStage:
      s = book_.stage({c.gains_loop_id, c.expected_version, c.values, c.names, c.structure});
      if (!s.ok()) return reply(code_for(s.code), s.message);
      r = reply(ReplyCode::kOk, "");
      break;
    case GainAction::kDiscard:
      book_.discard_staged();
      r = reply(ReplyCode::kOk, "");
      break;
    case GainAction::kLease:
      if (c.lease.job_id.empty()) return reply(ReplyCode::kInvalid, "a lease needs a job_id");
      r = reply(ReplyCode::kOk, "");
      break;
    case GainAction::kRelease:
      if (c.lease.job_id.empty()) return reply(ReplyCode::kInvalid, "a release needs a job_id");
      if (lease_ && lease_->job_id == c.lease.job_id) lease_.reset();
      return reply(ReplyCode::kOk, "");
    case GainAction::kCommit:
      if (c.expected_version != book_.active()->version) {
        return reply(ReplyCode::kRejected, "expected_version must be the active version " +
                                               std::to_string(book_.active()->version) + " of loop '" + spec_.loop_id +
                                               "' (got " + std::to_string(c.expected_version) + ")");
      }
      if (book_.staged() && c.staged.version == 0) {
        return reply(ReplyCode::kInvalid, "a commit must name the staged set: gains.version and gains.hash "
                                          "(the stage reply's staged_version and staged_hash)");
      }
      [[fallthrough]];
    case GainAction::kRollback:
      r = commit_durably(c);
      if (r.code != ReplyCode::kOk) return r;
      break;
    default:
      return reply(ReplyCode::kInvalid, "action must be stage, commit, rollback, discard, lease or release");
  }
  update_lease(c.lease, breaks);
  r.lease_job_id = lease_ ? lease_->job_id : "";
  return r;
}

CommandReply LoopHost::handle_experiment(const ExperimentCommandCore& c) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (c.loop_id != spec_.loop_id) {
    return reply(ReplyCode::kNotFound, "loop_id must be '" + spec_.loop_id + "' (got '" + c.loop_id + "')");
  }
  if (!authorized(c.requester)) {
    return reply(ReplyCode::kUnauthorized,
                 "requester '" + c.requester + "' may not run experiments on loop '" + spec_.loop_id + "'");
  }
  if (!c.start) {
    abort_requested_.store(true, std::memory_order_release);
    return reply(ReplyCode::kOk, "");
  }
  if (lease_ && lease_->expires_ns <= c.lease.now_ns) lease_.reset();
  if (auto refused = refuse_by_lease(c.lease, false)) return *refused;
  if (experiment_running_.load(std::memory_order_acquire) || plan_mailbox_.load()) {
    return reply(ReplyCode::kBusy, "loop '" + spec_.loop_id + "' already runs an experiment");
  }
  std::shared_ptr<ExperimentPlan> plan;
  try {
    plan = std::make_shared<ExperimentPlan>(make_experiment_plan(c.experiment_id, c.design, spec_, experiment_bounds_));
  } catch (const std::invalid_argument& e) {
    return reply(ReplyCode::kInvalid, e.what());
  }
  // Only into an empty slot: a plan not yet taken is never replaced.
  std::shared_ptr<ExperimentPlan> empty;
  if (!plan_mailbox_.compare_exchange_strong(empty, std::move(plan), std::memory_order_acq_rel)) {
    return reply(ReplyCode::kBusy, "loop '" + spec_.loop_id + "' already has an experiment pending");
  }
  update_lease(c.lease, false);
  return reply(ReplyCode::kOk, "");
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
  for (const auto& h : book_.history()) s.history.push_back(h->version);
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

LoopHost& ControllerHost::add_loop(HostedLoopConfig config) {
  const std::string id = config.spec.loop_id;
  if (loops_.count(id)) throw std::invalid_argument("loop_id '" + id + "' is already hosted");
  auto host = std::make_unique<LoopHost>(std::move(config), store_);
  LoopHost& ref = *host;
  loops_.emplace(id, std::move(host));
  return ref;
}

LoopHost* ControllerHost::find(const std::string& loop_id) noexcept {
  auto it = loops_.find(loop_id);
  return it == loops_.end() ? nullptr : it->second.get();
}

CommandReply ControllerHost::handle_gain(const GainCommand& c) {
  if (LoopHost* h = find(c.loop_id)) return h->handle_gain(c);
  CommandReply r;
  r.code = ReplyCode::kNotFound;
  r.reason = "loop_id '" + c.loop_id + "' is not hosted by this controller";
  return r;
}

CommandReply ControllerHost::handle_experiment(const ExperimentCommandCore& c) {
  if (LoopHost* h = find(c.loop_id)) return h->handle_experiment(c);
  CommandReply r;
  r.code = ReplyCode::kNotFound;
  r.reason = "loop_id '" + c.loop_id + "' is not hosted by this controller";
  return r;
}

std::vector<std::string> ControllerHost::loop_ids() const {
  std::vector<std::string> ids;
  for (const auto& [id, h] : loops_) ids.push_back(id);
  return ids;
}

}  // namespace sintonia::controller
