// Fleets of many assets tune like one: the demo's cascade job (deploy/demo.sh) on every asset of a
// fleet of copies of the demo quadcopter at once, in lockstep, against the same job on the
// one-asset demo fleet. Every cascade ends DONE, with the one-asset gains.
// SINTONIA_SOAK=1 runs the long version (20 cascades per vendor, label soak).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

bool soak() {
  const char* s = std::getenv("SINTONIA_SOAK");
  return s && std::string(s) == "1";
}

struct CascadeGains {
  double rate = 0, angle = 0, rho = 0, varrho = 0;
};

CascadeGains gains_of(System& sys, const std::string& asset) {
  CascadeGains g;
  g.rate = sys.states->get(asset + "/rate")->active.values.at(0);
  g.angle = sys.states->get(asset + "/angle")->active.values.at(0);
  g.rho = sys.states->get(asset + "/velocity")->active.values.at(0);
  g.varrho = sys.states->get(asset + "/velocity")->active.values.at(1);
  return g;
}

// The demo cascade on every asset of a fleet of `copies` at once; their gains, asset by asset.
std::vector<CascadeGains> tune_fleet(const std::string& vendor, int copies) {
  System sys(vendor, vendor, vendor, demo_fleet(copies));
  std::vector<std::unique_ptr<ChildProcess>> jobs;
  for (int i = 1; i <= copies; ++i) {
    const std::string asset = "quad-" + std::to_string(i);
    jobs.push_back(sys.start_cli(cascade_job(asset, "fleet-" + asset)));
  }
  std::vector<CascadeGains> out;
  for (int i = 1; i <= copies; ++i) {
    auto& job = *jobs[static_cast<std::size_t>(i - 1)];
    const auto code = job.wait(1200s);
    EXPECT_EQ(code.value_or(-1), 0) << "quad-" << i << ": " << job.out() << job.err();
    EXPECT_EQ(at(document(job.out()), "final_phase"), "PHASE_DONE") << job.out();
  }
  std::this_thread::sleep_for(500ms);  // the last GainStates
  for (int i = 1; i <= copies; ++i) out.push_back(gains_of(sys, "quad-" + std::to_string(i)));
  sys.stop_all();
  return out;
}

void print(const char* what, const CascadeGains& g) {
  std::printf("%s: rate kp %.9g, angle kp %.9g, rho %.9g, varrho %.9g\n", what, g.rate, g.angle, g.rho, g.varrho);
}

// Relative spread of one figure against the baseline.
double rel(double got, double want) { return std::abs(got - want) / std::abs(want); }

void fleet_tunes_like_one(const std::string& vendor) {
  const CascadeGains one = tune_fleet(vendor, 1).at(0);
  print("one asset", one);
  std::vector<CascadeGains> all;
  for (int round = 0; round < (soak() ? 5 : 1); ++round)
    for (const auto& g : tune_fleet(vendor, 2)) all.push_back(g);
  for (const auto& g : tune_fleet(vendor, 10)) all.push_back(g);
  double worst = 0.0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    print(("fleet cascade " + std::to_string(i)).c_str(), all[i]);
    for (const auto& [got, want] : {std::pair{all[i].rate, one.rate}, std::pair{all[i].angle, one.angle},
                                    std::pair{all[i].rho, one.rho}, std::pair{all[i].varrho, one.varrho}})
      worst = std::max(worst, rel(got, want));
  }
  std::printf("%zu fleet cascades (%s): worst relative difference to the one-asset gains %.3g\n", all.size(),
              vendor.c_str(), worst);
  // The experiments start at whatever step their command reaches the loop (wall time, not
  // lockstep time), so a trial starts at rest only up to the settle's residue, and the gains are
  // not bit-identical: the worst relative difference over 12 fleet cascades was 6.6e-6 with the
  // machine otherwise idle and 5.0e-4 beside another e2e test. One-asset runs differ among
  // themselves by as much (angle kp 5.3177 .. 5.3221, 8e-4): the fleet must stay in that band.
  EXPECT_LT(worst, 1e-3);
}

TEST(FleetCascade, FastTenCopiesOfTheDemoQuadcopterTuneLikeOne) { fleet_tunes_like_one("fast"); }
TEST(FleetCascade, CycloneTenCopiesOfTheDemoQuadcopterTuneLikeOne) {
  if (!soak()) GTEST_SKIP() << "the Cyclone fleet run is part of the soak (SINTONIA_SOAK=1); Fast runs it in e2e";
  fleet_tunes_like_one("cyclone");
}

}  // namespace
}  // namespace sintonia::testing::loops
