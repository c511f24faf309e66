#include "sintonia/vrft/closed_loop.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sintonia/control/lpv_controller.h"
#include "sintonia/signal/filter.h"

namespace sintonia::vrft {

ClosedLoopResult simulate_closed_loop(plantsim::Plant& plant, const std::vector<Loop>& loops,
                                      const std::vector<double>& reference, const SimulationOptions& opt) {
  if (loops.empty()) throw std::invalid_argument("loops must not be empty");
  const std::size_t n = reference.size();
  const std::size_t ny = plant.num_outputs(), nu = plant.num_inputs();
  if (opt.plant_input >= nu)
    throw std::invalid_argument("plant_input must be < " + std::to_string(nu) + " (got " + std::to_string(opt.plant_input) + ")");
  for (const auto& [idx, sig] : opt.exogenous_inputs) {
    if (idx >= nu || idx == opt.plant_input)
      throw std::invalid_argument("exogenous_inputs: input index " + std::to_string(idx) + " is invalid");
    if (sig.size() < n) throw std::invalid_argument("exogenous_inputs[" + std::to_string(idx) + "] is shorter than the reference");
  }
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const auto& l = loops[i];
    if (!l.controller) throw std::invalid_argument("loops[" + std::to_string(i) + "].controller must not be null");
    if (l.measured_output >= ny)
      throw std::invalid_argument("loops[" + std::to_string(i) + "].measured_output must be < " + std::to_string(ny));
    if (l.schedule_output && *l.schedule_output >= ny)
      throw std::invalid_argument("loops[" + std::to_string(i) + "].schedule_output must be < " + std::to_string(ny));
    if (!l.schedule_output && !l.schedule_signal.empty() && l.schedule_signal.size() < n)
      throw std::invalid_argument("loops[" + std::to_string(i) + "].schedule_signal is shorter than the reference");
  }
  if (opt.reset_plant) plant.reset();
  if (opt.reset_controllers)
    for (const auto& l : loops) l.controller->reset();

  ClosedLoopResult res;
  res.loops.resize(loops.size());
  for (auto& t : res.loops) {
    t.r.reserve(n);
    t.y.reserve(n);
    t.u.reserve(n);
  }
  res.plant_outputs.reserve(n);
  std::vector<double> y(ny), u(nu, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    plant.outputs(y);
    res.plant_outputs.push_back(y);
    double r = reference[k];
    double out = 0.0;
    for (std::size_t i = 0; i < loops.size(); ++i) {
      const auto& l = loops[i];
      auto& tr = res.loops[i];
      const double meas = y[l.measured_output];
      double p = 0.0;
      if (l.schedule_output) p = y[*l.schedule_output];
      else if (!l.schedule_signal.empty()) p = l.schedule_signal[k];
      if (l.feedback_path) out = r - l.controller->step(meas, p);
      else out = l.controller->step(r - meas, p);
      tr.r.push_back(r);
      tr.y.push_back(meas);
      tr.u.push_back(out);
      if (l.schedule_output || !l.schedule_signal.empty()) tr.p.push_back(p);
      r = out;
    }
    u[opt.plant_input] = out + opt.input_offset;
    for (const auto& [idx, sig] : opt.exogenous_inputs) u[idx] = sig[k];
    if (!std::isfinite(out) || std::abs(out) > opt.divergence_limit) {
      res.diverged = true;
      break;
    }
    plant.advance(u);
  }
  for (const auto& l : loops)
    if (const auto* lpv = dynamic_cast<const control::LpvController*>(l.controller))
      res.schedule_out_of_range += lpv->out_of_range_count();
  return res;
}

std::vector<std::vector<double>> simulate_open_loop(plantsim::Plant& plant,
                                                    const std::vector<std::vector<double>>& inputs,
                                                    bool reset_plant) {
  if (inputs.size() != plant.num_inputs())
    throw std::invalid_argument("inputs must have one signal per plant input (" + std::to_string(plant.num_inputs()) +
                                ", got " + std::to_string(inputs.size()) + ")");
  const std::size_t n = inputs.empty() ? 0 : inputs[0].size();
  for (std::size_t i = 0; i < inputs.size(); ++i)
    if (inputs[i].size() != n)
      throw std::invalid_argument("inputs[" + std::to_string(i) + "] has " + std::to_string(inputs[i].size()) +
                                  " samples, inputs[0] has " + std::to_string(n));
  if (reset_plant) plant.reset();
  std::vector<std::vector<double>> out(plant.num_outputs(), std::vector<double>(n));
  std::vector<double> y(plant.num_outputs()), u(plant.num_inputs());
  for (std::size_t k = 0; k < n; ++k) {
    plant.outputs(y);
    for (std::size_t j = 0; j < y.size(); ++j) out[j][k] = y[j];
    for (std::size_t i = 0; i < u.size(); ++i) u[i] = inputs[i][k];
    plant.advance(u);
  }
  return out;
}

double j_mr(const signal::TransferFunction& td, const std::vector<double>& r, const std::vector<double>& y,
            std::size_t skip) {
  if (r.size() != y.size())
    throw std::invalid_argument("y has " + std::to_string(y.size()) + " samples but r has " + std::to_string(r.size()));
  if (skip >= r.size()) throw std::invalid_argument("skip must be < the number of samples");
  const auto yd = signal::filter(td, r);
  double acc = 0.0;
  for (std::size_t k = skip; k < r.size(); ++k) acc += (y[k] - yd[k]) * (y[k] - yd[k]);
  return acc / static_cast<double>(r.size() - skip);
}

std::vector<double> pulse_train(const std::vector<double>& widths_s, double amplitude, double ts_s) {
  if (!(ts_s > 0.0)) throw std::invalid_argument("ts_s must be > 0 (got " + std::to_string(ts_s) + ")");
  if (widths_s.empty()) throw std::invalid_argument("widths_s must not be empty");
  std::vector<double> r;
  for (double w : widths_s) {
    if (!(w >= ts_s)) throw std::invalid_argument("widths_s entries must be >= ts_s (got " + std::to_string(w) + ")");
    const auto m = static_cast<std::size_t>(std::lround(w / ts_s));
    for (double level : {amplitude, 0.0, -amplitude, 0.0}) r.insert(r.end(), m, level);
  }
  return r;
}

}  // namespace sintonia::vrft
