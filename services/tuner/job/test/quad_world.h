#pragma once
// The quadcopter roll-axis cascade as a fake shell's world (plantsim QuadRollAxis, docs/methods.md §2
// calibration): rate (P), angle (P), velocity (PI) loops, trials on the angle reference (pulse
// train) or the velocity reference (x5 pulse train), and the cascade recipe's request.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "harness.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/vrft/closed_loop.h"

namespace sintonia::tuner::testing {

inline LoopConfig quad_loop(const std::string& id, wire::ControllerClass c, controller::ControllerClass s,
                     std::vector<std::string> names, std::vector<controller::GainBound> bounds,
                     std::vector<double> initial) {
  LoopConfig l;
  l.descriptor.asset_id = "quad1";
  l.descriptor.loop_id = id;
  l.descriptor.controller_class = c;
  l.descriptor.ts_s = 0.0041;
  l.spec.loop_id = id;
  l.spec.controller_class = s;
  l.spec.ts_s = 0.0041;
  l.spec.gain_names = std::move(names);
  l.spec.bounds = std::move(bounds);
  l.spec.u_min = -1e6;
  l.spec.u_max = 1e6;
  const controller::GainBook book(l.spec, initial);
  l.active = wire_set("quad1", *book.active(), c);
  return l;
}

struct QuadWorld {
  Harness* h = nullptr;
  Dataset trial(const std::string& loop, const std::string& id, const std::string& excited,
                const wire::ExperimentDesign& d) {
    plantsim::QuadRollAxis plant;
    auto make = [&](const std::string& l) {
      return controller::make_controller(h->book(l).spec(), h->book(l).active()->values);
    };
    auto rate = make("rate"), angle = make("angle"), velocity = make("velocity");
    std::vector<vrft::Loop> loops;
    std::vector<std::string> order;
    std::vector<double> r;
    if (excited == "velocity") {
      loops = {{velocity.get(), 2, {}, {}, false}, {angle.get(), 1, {}, {}, false}, {rate.get(), 0, {}, {}, false}};
      order = {"velocity", "angle", "rate"};
      r = vrft::pulse_train({1.25, 2.5, 5.0, 10.0}, d.amplitude, plant.ts_s());
    } else {
      loops = {{angle.get(), 1, {}, {}, false}, {rate.get(), 0, {}, {}, false}};
      order = {"angle", "rate"};
      r = vrft::pulse_train({0.25, 0.5, 1.0, 2.0}, d.amplitude, plant.ts_s());
    }
    const auto sim = vrft::simulate_closed_loop(plant, loops, r);
    const std::size_t i = static_cast<std::size_t>(std::find(order.begin(), order.end(), loop) - order.begin());
    Dataset ds;
    ds.experiment_id = id;
    ds.loop_id = loop;
    ds.reference = sim.loops.at(i).r;
    ds.measurement = sim.loops.at(i).y;
    ds.control = sim.loops.at(i).u;
    ds.expected_samples = ds.received_samples = r.size();
    return ds;
  }
};

struct QuadFixture {
  QuadWorld world;
  std::unique_ptr<Harness> h;
  QuadFixture() {
    using wire::ControllerClass;
    std::vector<LoopConfig> loops{
        quad_loop("rate", ControllerClass::CTRL_P, ControllerClass::CTRL_P, {"kp"}, {{0.0, 1.0}}, {0.04}),
        quad_loop("angle", ControllerClass::CTRL_P, ControllerClass::CTRL_P, {"kp"}, {{0.0, 20.0}}, {2.0}),
        quad_loop("velocity", ControllerClass::CTRL_PI, ControllerClass::CTRL_PI, {"rho", "varrho"},
                  {{-1.0, 1.0}, {-1.0, 1.0}}, {0.1809, 0.0})};
    h = std::make_unique<Harness>(
        std::move(loops), [this](const std::string& loop, const std::string& id, const std::string& excited,
                                 const wire::ExperimentDesign& d) { return world.trial(loop, id, excited, d); });
    world.h = h.get();
  }
};

inline wire::TuningRequest quad_request(wire::FilterKind velocity_filter) {
  wire::TuningRequest r;
  r.req.requester = "op";
  r.job_id = "q1";
  r.asset_id = "quad1";
  r.loop_ids = {"rate", "angle", "velocity"};
  r.recipe = "quadcopter_cascade";
  r.reference_model.params = {{"t_m_s", 0.0136}, {"overshoot", 5.0}};
  r.filter = velocity_filter;
  r.experiment.amplitude = 0.2;  // rad for the angle trials, m/s for the velocity trial
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.experiment_timeout_s = 120.0;
  r.job_timeout_s = 600.0;
  return r;
}

}  // namespace sintonia::tuner::testing
