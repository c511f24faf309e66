// The real-time contract of the plant step paths: no heap allocation after configuration. This
// executable replaces the global operator new to count allocations inside a guarded scope.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/lockstep_stepper.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/plantsim/plant_host.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/plantsim/real_time_schedule.h"
#include "sintonia/plantsim/ups_inverter.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
int* volatile g_sink = nullptr;  // keeps the compiler from eliding the probe allocation
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
// noinline: once inlined, GCC sees free() paired with new and warns (-Wmismatched-new-delete)
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace sintonia::plantsim {
namespace {

// Allocations made by f().
template <typename F>
long allocations_in(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

void run(Plant& p, int n) {
  double u[4] = {0.3, 1.0, 0.0, 0.0};
  double y[4];
  for (int k = 0; k < n; ++k) {
    p.advance(std::span<const double>(u, p.num_inputs()));
    p.outputs(std::span<double>(y, p.num_outputs()));
    u[0] = -u[0];
  }
}

TEST(NoAllocation, CountingWorks) {
  EXPECT_GE(allocations_in([] { g_sink = new int(3); }), 1);
  delete g_sink;
}

TEST(NoAllocation, EveryPlantStepsWithoutAllocating) {
  QuadRollAxis::Params qp;
  qp.filter_cutoff_hz = 10;
  qp.noise_rate_rad_s = 0.01;
  qp.turbulence_std_m_s = 1;
  qp.gust_amplitude_m_s = 2;
  qp.u_max = 0.2;
  QuadRollAxis quad(qp);
  UpsInverter::Params up;
  up.load = LoadStepSchedule::step_and_back(0.0, 0.2, 100, 200);
  up.noise_v_out_v = 0.1;
  UpsInverter ups(up);
  LpvPlant::Params lp;
  lp.p_profile = SinusoidProfile::lpv_test(0.2);
  LpvPlant lpv_profile(lp);
  LpvPlant lpv;
  Cstr cstr;
  for (Plant* p : std::initializer_list<Plant*>{&quad, &ups, &lpv_profile, &lpv, &cstr}) {
    EXPECT_EQ(allocations_in([&] { run(*p, 1000); }), 0);
    EXPECT_EQ(allocations_in([&] { p->reset(); }), 0);
  }
}

TEST(NoAllocation, HostedPlantsStepWithoutAllocating) {
  PlantHost host;
  host.add({"q", "p", "quadcopter", {{"filter_cutoff_hz", 10}}});
  host.add({"u", "p", "ups", {{"load_step_at_s", 0.01}}});
  Plant* q = host.find("q", "p");
  Plant* u = host.find("u", "p");
  EXPECT_EQ(allocations_in([&] {
              run(*q, 500);
              run(*u, 500);
            }),
            0);
}

TEST(NoAllocation, LockstepAndScheduleDoNotAllocate) {
  QuadRollAxis quad;
  double last = 0;
  LockstepStepper s(quad, [&](std::int64_t, std::int64_t, std::span<const double> y) { last = y[0]; });
  RealTimeSchedule rt(4'100'000, 0);
  s.start();
  const long n = allocations_in([&] {
    const double u[1] = {0.5};
    for (std::int64_t k = 0; k < 1000; ++k) {
      s.on_actuation(k, u);
      s.on_actuation(k, u);  // duplicate
      rt.complete(k * 4'100'000 + (k % 7 == 0 ? 9'000'000 : 1'000));
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(s.step(), 1000);
  EXPECT_NE(last, 0.0);
}

}  // namespace
}  // namespace sintonia::plantsim
