#include "sintonia/controller/loop_spec.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sintonia::controller {
namespace {

[[noreturn]] void fail(const std::string& m) { throw std::invalid_argument(m); }

}  // namespace

std::string core_loop_id(const std::string& asset_id, const std::string& loop_id) { return asset_id + "." + loop_id; }

void validate_loop_spec(const LoopSpec& s) {
  std::ostringstream os;
  if (s.loop_id.empty()) fail("loop_id must be non-empty (got '')");
  for (char c : s.loop_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) fail("loop_id must use only [A-Za-z0-9_.-] (got '" + s.loop_id + "')");
  }
  if (s.loop_id == "." || s.loop_id == "..") fail("loop_id must not be '.' or '..'");
  if (!std::isfinite(s.ts_s) || s.ts_s <= 0.0) {
    os << "ts_s must be finite and > 0 (got " << s.ts_s << ")";
    fail(os.str());
  }
  if (s.gain_names.empty()) fail("gain_names must hold at least one name (got 0)");
  if (s.bounds.size() != s.gain_names.size()) {
    os << "bounds must hold one bound per gain (" << s.gain_names.size() << ", got "
       << s.bounds.size() << ")";
    fail(os.str());
  }
  for (std::size_t i = 0; i < s.bounds.size(); ++i) {
    const GainBound& b = s.bounds[i];
    if (s.gain_names[i].empty()) {
      os << "gain_names[" << i << "] must be non-empty";
      fail(os.str());
    }
    for (char c : s.gain_names[i]) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '.' || c == '-';
      if (!ok) fail("gain_names[" + std::to_string(i) + "] must use only [A-Za-z0-9_.-] (got '" + s.gain_names[i] + "')");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (s.gain_names[j] == s.gain_names[i]) fail("gain_names must be unique (got '" + s.gain_names[i] + "' twice)");
    }
    if (!std::isfinite(b.min) || !std::isfinite(b.max) || b.min > b.max) {
      os << "bounds[" << i << "] (" << s.gain_names[i] << ") must be finite with min <= max (got ["
         << b.min << ", " << b.max << "])";
      fail(os.str());
    }
  }
  if (!std::isfinite(s.u_min) || !std::isfinite(s.u_max) || !(s.u_min < s.u_max)) {
    os << "u_min must be < u_max, both finite (got [" << s.u_min << ", " << s.u_max << "])";
    fail(os.str());
  }
  if (s.controller_class == ControllerClass::CTRL_RESONANT) {
    const double nyquist = 0.5 / s.ts_s;
    if (!std::isfinite(s.resonant_f0_hz) || s.resonant_f0_hz <= 0.0 || s.resonant_f0_hz >= nyquist) {
      os << "resonant_f0_hz must be in (0, " << nyquist << ") (got " << s.resonant_f0_hz << ")";
      fail(os.str());
    }
    if (s.resonant_num_poles < 2 || s.resonant_num_poles > 4) {
      os << "resonant_num_poles must be in [2, 4] (got " << s.resonant_num_poles << ")";
      fail(os.str());
    }
  }
  if (s.controller_class == ControllerClass::CTRL_LINEAR_TF) {
    if (s.linear_tf_basis.size() != s.gain_names.size()) {
      os << "linear_tf_basis must hold one numerator per gain (" << s.gain_names.size() << ", got "
         << s.linear_tf_basis.size() << ")";
      fail(os.str());
    }
    if (s.linear_tf_den.empty()) fail("linear_tf_den must be a nonzero polynomial (got empty)");
    const double nyquist = 0.5 / s.ts_s;
    if (!std::isfinite(s.resonant_f0_hz) || s.resonant_f0_hz < 0.0 || s.resonant_f0_hz >= nyquist) {
      os << "resonant_f0_hz must be 0 (none) or in (0, " << nyquist << ") for linear_tf (got " << s.resonant_f0_hz
         << ")";
      fail(os.str());
    }
  }
  if (s.controller_class == ControllerClass::CTRL_LPV_PID && (s.lpv_degree < 0 || s.lpv_degree > 8)) {
    os << "lpv_degree must be in [0, 8] (got " << s.lpv_degree << ")";
    fail(os.str());
  }
}

}  // namespace sintonia::controller
