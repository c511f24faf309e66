// Cost of one advance() + outputs() of each plant, for the daemon's CPU budget.
#include <benchmark/benchmark.h>

#include <span>

#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/plantsim/ups_inverter.h"

namespace sintonia::plantsim {
namespace {

void step_loop(benchmark::State& state, Plant& p) {
  double u[2] = {0.1, 1.0};
  double y[3];
  for (auto _ : state) {
    p.advance(std::span<const double>(u, p.num_inputs()));
    p.outputs(std::span<double>(y, p.num_outputs()));
    benchmark::DoNotOptimize(y);
    u[0] = -u[0];
  }
}

void BM_QuadRollAxis(benchmark::State& state) {
  QuadRollAxis q;
  step_loop(state, q);
}
void BM_QuadRollAxisNoiseFilterTurbulence(benchmark::State& state) {
  QuadRollAxis::Params p;
  p.filter_cutoff_hz = 10;
  p.noise_rate_rad_s = 0.01;
  p.noise_angle_rad = 0.001;
  p.noise_velocity_m_s = 0.01;
  p.turbulence_std_m_s = 1;
  QuadRollAxis q(p);
  step_loop(state, q);
}
void BM_UpsInverterWithLoadSteps(benchmark::State& state) {
  UpsInverter::Params p;
  p.load = LoadStepSchedule::step_and_back(0.0, 0.2, 648, 1296);
  UpsInverter u(p);
  step_loop(state, u);
}
void BM_LpvPlantRk4x40(benchmark::State& state) {
  LpvPlant l;
  step_loop(state, l);
}
void BM_CstrRk4x40(benchmark::State& state) {
  Cstr c;
  step_loop(state, c);
}

BENCHMARK(BM_QuadRollAxis);
BENCHMARK(BM_QuadRollAxisNoiseFilterTurbulence);
BENCHMARK(BM_UpsInverterWithLoadSteps);
BENCHMARK(BM_LpvPlantRk4x40);
BENCHMARK(BM_CstrRk4x40);

}  // namespace
}  // namespace sintonia::plantsim

BENCHMARK_MAIN();
