#include "sintonia/plantsim/cstr_experiments.h"

#include <stdexcept>
#include <string>

#include "sintonia/plantsim/cstr.h"

namespace sintonia::plantsim {

namespace {
constexpr double kLow = 0.1;
constexpr double kHigh = 0.4;
}  // namespace

std::vector<double> cstr_test_reference(std::size_t samples_per_level) {
  if (samples_per_level == 0) throw std::invalid_argument("samples_per_level must be >= 1 (got 0)");
  std::vector<double> r;
  for (double v : {0.10, 0.16, 0.22, 0.28, 0.34, 0.40, 0.34, 0.28, 0.22, 0.16, 0.10})
    r.insert(r.end(), samples_per_level, v);
  return r;
}

std::vector<double> cstr_identification_input(double step, std::size_t hold_samples, std::size_t n) {
  if (!(step > 0.0 && step <= kHigh - kLow))
    throw std::invalid_argument("step must be in (0, 0.3] (got " + std::to_string(step) + ")");
  if (hold_samples == 0) throw std::invalid_argument("hold_samples must be >= 1 (got 0)");
  if (n == 0) throw std::invalid_argument("n must be >= 1 (got 0)");
  // Levels are counted in grid steps so that the turning points land on 0.1 and 0.4 exactly when
  // step divides 0.3 (no accumulated rounding).
  const auto top = static_cast<long>((kHigh - kLow) / step + 1e-9);
  constexpr int kPattern[3] = {+1, -1, +1};
  long level = 0;
  int dir = +1;
  std::size_t phase = 0;
  std::vector<double> u(n);
  double current = Cstr::equilibrium_input(kLow);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0 && k % hold_samples == 0) {
      level += dir * kPattern[phase++ % 3];
      if ((dir > 0 && level >= top) || (dir < 0 && level <= 0)) {
        dir = -dir;
        phase = 0;
      }
      current = Cstr::equilibrium_input(kLow + step * static_cast<double>(level));
    }
    u[k] = current;
  }
  return u;
}

}  // namespace sintonia::plantsim
