#include "sintonia/vrft/design.h"

#include <array>
#include <stdexcept>

namespace sintonia::vrft {

namespace {
constexpr std::array kMethods{Method::kStandard, Method::kIv,       Method::kFlexible,
                              Method::kLpv,      Method::kFeedback, Method::kJoint};
constexpr std::array kPrefilters{Prefilter::Kind::kTdOneMinusTd, Prefilter::Kind::kUnity,
                                 Prefilter::Kind::kTdSquaredNormalized, Prefilter::Kind::kUser,
                                 Prefilter::Kind::kSpectral, Prefilter::Kind::kTdSquared};
}  // namespace

std::string to_string(Method m) {
  switch (m) {
    case Method::kStandard: return "standard";
    case Method::kIv: return "iv";
    case Method::kFlexible: return "flexible";
    case Method::kLpv: return "lpv";
    case Method::kFeedback: return "feedback";
    case Method::kJoint: return "joint";
  }
  return "unknown";
}

std::optional<Method> method_from_string(const std::string& word) {
  for (Method m : kMethods)
    if (to_string(m) == word) return m;
  return std::nullopt;
}

std::optional<Prefilter::Kind> prefilter_kind_from_string(const std::string& word) {
  for (Prefilter::Kind k : kPrefilters)
    if (to_string(k) == word) return k;
  return std::nullopt;
}

Prefilter::Kind default_prefilter(Method m) {
  if (m == Method::kFlexible) return Prefilter::Kind::kTdSquaredNormalized;
  if (m == Method::kFeedback) return Prefilter::Kind::kTdSquared;
  return Prefilter::Kind::kTdOneMinusTd;
}

VrftResult design(const DesignSpec& s, Experiments e) {
  switch (s.method) {
    case Method::kStandard: return design_standard(e, s.td, s.beta, s.prefilter, s.options);
    case Method::kIv: return design_iv(e, s.td, s.beta, s.prefilter, s.options);
    case Method::kFlexible: return design_flexible(e, s.td, s.beta, s.prefilter, s.options);
    case Method::kLpv: return design_lpv(e, s.td, s.lpv, s.prefilter, s.options);
    case Method::kFeedback: return design_feedback_path(e, s.td, s.beta, s.prefilter, s.options);
    case Method::kJoint: return design_joint_voltage_current(e, s.td, s.beta, s.prefilter, s.options);
  }
  throw std::invalid_argument("method: unknown value " + std::to_string(static_cast<int>(s.method)));
}

}  // namespace sintonia::vrft
