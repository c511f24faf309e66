#pragma once
// Single-slot mailbox that hands committed gain sets from the node's command thread to the
// loop's real-time thread. Not part of the pure core (it is the node's thread-safety piece).
//
//   command thread:   book.commit(); mailbox.post(book.active());
//   loop thread:      if (auto s = mailbox.take()) core.offer(std::move(s)); core.step(r, y);
//
// The slot is a std::atomic<std::shared_ptr<const GainVersion>>: post/take are single atomic
// exchanges, so no lock is ever held across LoopCore::step(). (libstdc++ implements the atomic
// shared_ptr with a short internal spin bit, not a mutex.) Sets posted must stay referenced by
// the GainBook's history, so that dropping them on the loop thread never frees memory.

#include <atomic>
#include <memory>

#include "sintonia/controller/gain_set.h"

namespace sintonia::controller {

class GainMailbox {
 public:
  // Latest wins: replaces a set not yet taken. Returns true if it superseded one.
  bool post(std::shared_ptr<const GainVersion> set) noexcept {
    return static_cast<bool>(slot_.exchange(std::move(set), std::memory_order_acq_rel));
  }
  // Posts only into an empty slot (every set is then taken exactly once, in order). Returns
  // false, and posts nothing, while the previous set has not been taken yet.
  bool try_post(std::shared_ptr<const GainVersion> set) noexcept {
    std::shared_ptr<const GainVersion> empty;
    return slot_.compare_exchange_strong(empty, std::move(set), std::memory_order_acq_rel,
                                         std::memory_order_acquire);
  }
  // Takes the set, leaving the slot empty; null if none was posted since the last take().
  std::shared_ptr<const GainVersion> take() noexcept {
    return slot_.exchange(nullptr, std::memory_order_acq_rel);
  }
  bool empty() const noexcept { return !slot_.load(std::memory_order_acquire); }

 private:
  std::atomic<std::shared_ptr<const GainVersion>> slot_;
};

}  // namespace sintonia::controller
