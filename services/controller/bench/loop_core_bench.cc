// Cost of one LoopCore::step per structure, and of a step that applies a commit.
//   controller_bench --benchmark_min_time=0.2

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "sintonia/controller/cascade.h"
#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/loop_core.h"

namespace sintonia::controller {
namespace {

LoopSpec spec(ControllerClass s, std::vector<std::string> names) {
  LoopSpec l;
  l.loop_id = "bench";
  l.controller_class = s;
  l.ts_s = 1.0 / 21600.0;
  l.bounds.assign(names.size(), GainBound{-100.0, 100.0});
  l.gain_names = std::move(names);
  l.u_min = -260.0;
  l.u_max = 260.0;
  l.resonant_f0_hz = 60.0;
  l.resonant_num_poles = 4;
  l.lpv_degree = 1;
  return l;
}

void run(benchmark::State& state, const LoopSpec& s, const std::vector<double>& v) {
  GainBook book(s, v);
  LoopCore core(s, book.active());
  double y = 0.0;
  for (auto _ : state) {
    const LoopStep st = core.step(1.0, y, 0.7);
    y = 0.99 * y + 0.001 * st.control;
    benchmark::DoNotOptimize(y);
  }
}

void BM_StepPid(benchmark::State& st) { run(st, spec(ControllerClass::CTRL_PID, {"kp", "ki", "kd"}), {1.0, 0.1, 0.01}); }
void BM_StepResonant4(benchmark::State& st) {
  run(st, spec(ControllerClass::CTRL_RESONANT, {"r0", "r1", "r2", "r3", "r4"}), {1, -3, 3.5, -1.9, 0.4});
}
void BM_StepLpvPid(benchmark::State& st) {
  run(st, spec(ControllerClass::CTRL_LPV_PID, {"a", "b", "c", "d", "e", "f"}), {4.4, -0.3, -8.6, 1.5, 4.4, -1.2});
}

void BM_StepApplyingACommit(benchmark::State& state) {
  const LoopSpec s = spec(ControllerClass::CTRL_PID, {"kp", "ki", "kd"});
  GainBook book(s, {1.0, 0.1, 0.01});
  LoopCore core(s, book.active());
  // Versions prepared up front; each iteration offers the next one and steps.
  std::vector<std::shared_ptr<const GainVersion>> sets;
  for (int i = 0; i < 4096; ++i) {
    book.stage({"bench", book.active()->version, {1.0 + 1e-4 * i, 0.1, 0.01}});
    book.commit();
    sets.push_back(book.active());
  }
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == sets.size()) {
      state.PauseTiming();
      LoopCore fresh(s, book.history().front());
      core = std::move(fresh);
      i = 0;
      state.ResumeTiming();
    }
    core.offer(sets[i++]);
    benchmark::DoNotOptimize(core.step(1.0, 0.0));
  }
}

void BM_QuadCascadePositionMode(benchmark::State& state) {
  auto level = [](const char* id, ControllerClass st, std::vector<std::string> n, std::vector<double> v) {
    LoopSpec l = spec(st, std::move(n));
    l.loop_id = id;
    l.ts_s = 0.0041;
    GainBook b(l, v);
    return LoopCore(l, b.active());
  };
  QuadRollCascade c(level("rate", ControllerClass::CTRL_P, {"kp"}, {0.0897}), level("angle", ControllerClass::CTRL_P, {"kp"}, {5.1049}),
                    level("vel", ControllerClass::CTRL_PI, {"rho", "varrho"}, {0.2361, 0.001273}));
  QuadRollMeasurements y;
  for (auto _ : state) {
    const QuadRollStep s = c.step(FlightMode::kPosition, 1.0, y);
    y.rate_rad_s += 1e-6 * s.motor_command;
    benchmark::DoNotOptimize(y);
  }
}

BENCHMARK(BM_StepPid);
BENCHMARK(BM_StepResonant4);
BENCHMARK(BM_StepLpvPid);
BENCHMARK(BM_StepApplyingACommit);
BENCHMARK(BM_QuadCascadePositionMode);

}  // namespace
}  // namespace sintonia::controller

BENCHMARK_MAIN();
