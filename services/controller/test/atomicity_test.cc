// Atomicity of gain commits against a running loop (issue 4, "Tests: Atomicity").
//
// A writer thread commits 10,000 versions through the GainBook and hands each to the loop via
// the GainMailbox while the loop thread steps the LoopCore as fast as it can. A checker in the
// loop thread verifies, at every step, from the control output itself, that the controller used
// the complete gain set of exactly one version, and that every committed version took effect at
// one step, in order, and stayed in effect until the next one.

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/gain_mailbox.h"
#include "sintonia/controller/loop_core.h"

namespace sintonia::controller {
namespace {

constexpr std::uint64_t kCommits = 10000;

// Gains of version v: distinct for every version and every position, so that any mix of two
// versions changes the output.
std::vector<double> gains_of(std::uint64_t v) {
  const double x = static_cast<double>(v);
  return {1.0 + 1e-3 * x, 0.5 + 7e-4 * x, 0.25 + 3e-4 * x};
}

LoopSpec pid_spec() {
  LoopSpec s;
  s.loop_id = "atomicity.pid";
  s.controller_class = ControllerClass::CTRL_PID;
  s.ts_s = 0.001;
  s.gain_names = {"kp", "ki", "kd"};
  s.bounds = {{0.0, 100.0}, {0.0, 100.0}, {0.0, 100.0}};
  s.u_min = -1e12;  // no clamp: the checker reads the raw controller output
  s.u_max = 1e12;
  return s;
}

TEST(Atomicity, TenThousandConcurrentCommitsNeverMixAndApplyFromTheirCommitStep) {
  const LoopSpec spec = pid_spec();
  GainBook book(spec, gains_of(1));
  LoopCore core(spec, book.active());
  GainMailbox mailbox;

  std::atomic<std::int64_t> loop_step{0};
  std::atomic<bool> writer_done{false};
  std::vector<std::int64_t> posted_at(kCommits + 2, -1);  // written by the writer only

  std::thread writer([&] {
    for (std::uint64_t v = 2; v <= kCommits + 1; ++v) {
      const GainStatus st = book.stage({spec.loop_id, book.active()->version, gains_of(v)});
      if (!st.ok() || !book.commit().ok()) {
        std::fprintf(stderr, "commit %llu failed: %s\n", static_cast<unsigned long long>(v), st.message.c_str());
        break;
      }
      const std::int64_t before = loop_step.load(std::memory_order_acquire);
      while (!mailbox.try_post(book.active())) std::this_thread::yield();
      posted_at[v] = before;
    }
    writer_done.store(true, std::memory_order_release);
  });

  // Checker state (loop thread).
  std::uint64_t version = 1;
  std::vector<std::int64_t> applied_at(kCommits + 2, -1);
  applied_at[1] = 0;
  double e1 = 0.0, e2 = 0.0, u_prev = 0.0;
  std::uint64_t lcg = 12345;  // fixed seed
  std::int64_t mixes = 0, gain_mismatches = 0, unflagged_changes = 0, skipped = 0, steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (!(writer_done.load(std::memory_order_acquire) && mailbox.empty()) || core.pending()) {
    if (auto s = mailbox.take()) core.offer(std::move(s));
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    const double e = static_cast<double>(lcg >> 11) / 9007199254740992.0 - 0.5;  // in [−0.5, 0.5)
    const LoopStep st = core.step(e, 0.0);
    loop_step.store(st.step + 1, std::memory_order_release);
    ++steps;
    if (st.version != version) {
      if (!st.applied_commit) ++unflagged_changes;
      if (st.version != version + 1) ++skipped;
      version = st.version;
      if (version < applied_at.size()) applied_at[version] = st.step;
    } else if (st.applied_commit) {
      ++unflagged_changes;
    }
    // The output must be the PID's velocity form with the gains of exactly this version:
    // Δu = (kp + ki + kd) e(k) − (kp + 2 kd) e(k−1) + kd e(k−2).
    const std::vector<double> g = gains_of(version);
    const double du = (g[0] + g[1] + g[2]) * e - (g[0] + 2.0 * g[2]) * e1 + g[2] * e2;
    if (std::abs((st.control_unclamped - u_prev) - du) > 1e-9 * (1.0 + std::abs(du))) ++mixes;
    const auto used = core.controller().gains();
    for (std::size_t i = 0; i < 3; ++i) {
      if (used[i] != g[i] || core.active()->values[i] != g[i]) ++gain_mismatches;
    }
    if (core.active()->hash != gain_set_hash(*core.active())) ++gain_mismatches;
    u_prev = st.control_unclamped;
    e2 = e1;
    e1 = e;
  }
  writer.join();
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("atomicity: %llu commits over %lld loop steps in %.3f s\n",
              static_cast<unsigned long long>(kCommits), static_cast<long long>(steps), elapsed_s);

  EXPECT_EQ(book.active()->version, kCommits + 1);
  EXPECT_EQ(version, kCommits + 1);
  EXPECT_EQ(mixes, 0);
  EXPECT_EQ(gain_mismatches, 0);
  EXPECT_EQ(unflagged_changes, 0);
  EXPECT_EQ(skipped, 0);
  // Each version applies at one step, after it was posted, and stays until the next one.
  std::int64_t order_errors = 0;
  for (std::uint64_t v = 2; v <= kCommits + 1; ++v) {
    // (Version 1 is the initial set: version 2 may already apply at step 0.)
    const bool after_previous = v == 2 ? applied_at[v] >= 0 : applied_at[v] > applied_at[v - 1];
    if (applied_at[v] < 0 || applied_at[v] < posted_at[v] || !after_previous) {
      if (++order_errors <= 3) {
        ADD_FAILURE() << "version " << v << " posted at step " << posted_at[v] << ", applied at " << applied_at[v]
                      << ", previous applied at " << applied_at[v - 1];
      }
    }
  }
  EXPECT_EQ(order_errors, 0);
}

TEST(Atomicity, LatestWinsMailboxNeverMixesEvenWhenCommitsOutrunTheLoop) {
  // The writer does not wait: sets the loop has not taken yet are superseded. The loop still
  // only ever runs complete sets, in increasing version order, and ends on the last commit.
  const LoopSpec spec = pid_spec();
  GainBook book(spec, gains_of(1));
  LoopCore core(spec, book.active());
  GainMailbox mailbox;
  std::atomic<bool> writer_done{false};
  std::thread writer([&] {
    for (std::uint64_t v = 2; v <= kCommits + 1; ++v) {
      if (!book.stage({spec.loop_id, book.active()->version, gains_of(v)}).ok() || !book.commit().ok()) break;
      mailbox.post(book.active());
    }
    writer_done.store(true, std::memory_order_release);
  });
  std::uint64_t version = 1;
  std::int64_t mixes = 0, backwards = 0;
  double e1 = 0.0, e2 = 0.0, u_prev = 0.0;
  std::uint64_t lcg = 999;
  while (!(writer_done.load(std::memory_order_acquire) && mailbox.empty()) || core.pending()) {
    if (auto s = mailbox.take()) core.offer(std::move(s));
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    const double e = static_cast<double>(lcg >> 11) / 9007199254740992.0 - 0.5;
    const LoopStep st = core.step(e, 0.0);
    if (st.version < version) ++backwards;
    version = st.version;
    const std::vector<double> g = gains_of(version);
    const double du = (g[0] + g[1] + g[2]) * e - (g[0] + 2.0 * g[2]) * e1 + g[2] * e2;
    if (std::abs((st.control_unclamped - u_prev) - du) > 1e-9 * (1.0 + std::abs(du))) ++mixes;
    u_prev = st.control_unclamped;
    e2 = e1;
    e1 = e;
  }
  writer.join();
  EXPECT_EQ(mixes, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_EQ(version, kCommits + 1);
}

}  // namespace
}  // namespace sintonia::controller
