// The real-time contract of LoopCore::step (docs/architecture.md, "Real-time paths"): no
// allocation after configuration. The global operator new is replaced to count allocations made
// while `counting` is set.

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/controller/cascade.h"
#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/gain_mailbox.h"
#include "sintonia/controller/loop_core.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace sintonia::controller {
namespace {

LoopSpec spec(const char* id, ControllerClass s, std::vector<std::string> names) {
  LoopSpec l;
  l.loop_id = id;
  l.controller_class = s;
  l.ts_s = 0.01;
  l.bounds.assign(names.size(), GainBound{-100.0, 100.0});
  l.gain_names = std::move(names);
  l.u_min = -1.0;
  l.u_max = 1.0;
  l.resonant_f0_hz = 5.0;
  l.resonant_num_poles = 4;
  l.lpv_degree = 1;
  return l;
}

struct Case {
  LoopSpec spec;
  std::vector<double> a, b;
};

TEST(RealTime, StepNeverAllocatesAcrossCommitsAndExperiments) {
  const std::vector<Case> cases = {
      {spec("p", ControllerClass::CTRL_P, {"kp"}), {1.0}, {2.0}},
      {spec("pi", ControllerClass::CTRL_PI, {"rho", "varrho"}), {0.2, 0.01}, {0.3, 0.02}},
      {spec("pid", ControllerClass::CTRL_PID, {"kp", "ki", "kd"}), {1.0, 0.1, 0.01}, {2.0, 0.2, 0.02}},
      {spec("res", ControllerClass::CTRL_RESONANT, {"r0", "r1", "r2", "r3", "r4"}), {1, -3, 3.5, -1.9, 0.4}, {1, -3, 3.4, -1.8, 0.4}},
      {spec("lpv", ControllerClass::CTRL_LPV_PID, {"t00", "t01", "t10", "t11", "t20", "t21"}), {4.4, -0.3, -8.6, 1.5, 4.4, -1.2},
       {4.3, -0.3, -8.5, 1.5, 4.3, -1.2}},
      {spec("fb", ControllerClass::CTRL_FEEDBACK_GAIN, {"k"}), {3.0}, {4.0}},
  };
  for (const Case& c : cases) {
    GainBook book(c.spec, c.a);
    LoopCore core(c.spec, book.active());
    GainMailbox mailbox;
    // Everything allocating happens here, before counting: sets, signals, plans.
    std::vector<std::shared_ptr<const GainVersion>> sets;
    for (int i = 0; i < 20; ++i) {
      ASSERT_TRUE(book.stage({c.spec.loop_id, book.active()->version, i % 2 ? c.a : c.b}).ok());
      ASSERT_TRUE(book.commit().ok());
      sets.push_back(book.active());
    }
    auto sig = std::make_shared<SquareWave>(SquareWaveSpec{0.5, 0.04, 0.01, 1.0, 0.0}, ExperimentBounds{1.0, 10.0});
    ExperimentPlan first{"square-wave-trial-one", ExperimentKind::kOpenLoop, sig, AbortLimits{-2.0, 2.0, 0.02, 10.0}, false};
    ExperimentPlan second{"step-profile-trial-two", ExperimentKind::kClosedLoop,
                          std::make_shared<StepSequence>(StepSequenceSpec{{0.2}, {5.0}, 0.01}, ExperimentBounds{1.0, 10.0}),
                          AbortLimits{-2.0, 2.0, 100.0, 10.0}, false};

    allocations = 0;
    counting = true;
    double y = 0.0;
    core.start_experiment(std::move(first));  // ids longer than the small-string buffer
    for (int k = 0; k < 2000; ++k) {
      if (k == 40) core.start_experiment(std::move(second));  // after the first aborted
      if (k % 100 == 50) mailbox.post(sets[static_cast<std::size_t>(k / 100)]);
      if (auto s = mailbox.take()) core.offer(std::move(s));
      if (k == 30) y = 3.0;  // trips the envelope: abort + restore inside step()
      if (k == 31) y = 0.0;
      const LoopStep st = core.step(0.5 * static_cast<double>(k % 7), y, 0.5 + 0.001 * k);
      y = 0.9 * y + 0.1 * st.control;
    }
    counting = false;
    EXPECT_EQ(allocations.load(), 0) << c.spec.loop_id;
    EXPECT_EQ(core.active()->version, 21u) << c.spec.loop_id;
    // The second experiment was superseded by the commit at k = 50.
    EXPECT_EQ(core.experiment_report().state, ExperimentState::kAborted) << c.spec.loop_id;
    EXPECT_EQ(core.experiment_report().decision.reason, AbortReason::kGainsCommitted) << c.spec.loop_id;
    EXPECT_EQ(core.experiment_report().experiment_id, "step-profile-trial-two");
  }
}

}  // namespace
}  // namespace sintonia::controller
