#include "sintonia/vrft/reference_kind.h"

#include <array>
#include <stdexcept>

#include "sintonia/vrft/reference_models.h"

namespace sintonia::vrft {

namespace {
constexpr std::array kKinds{ReferenceKind::kExplicit,   ReferenceKind::kQuadcopterRate,
                            ReferenceKind::kQuadcopterAngle, ReferenceKind::kQuadcopterVelocity,
                            ReferenceKind::kUps,        ReferenceKind::kUpsCurrent,
                            ReferenceKind::kUpsCurrentAsPrinted, ReferenceKind::kSecondOrder};
}  // namespace

std::string to_string(ReferenceKind k) {
  switch (k) {
    case ReferenceKind::kExplicit: return "explicit";
    case ReferenceKind::kQuadcopterRate: return "quadcopter_rate";
    case ReferenceKind::kQuadcopterAngle: return "quadcopter_angle";
    case ReferenceKind::kQuadcopterVelocity: return "quadcopter_velocity";
    case ReferenceKind::kUps: return "ups";
    case ReferenceKind::kUpsCurrent: return "ups_current";
    case ReferenceKind::kUpsCurrentAsPrinted: return "ups_current_as_printed";
    case ReferenceKind::kSecondOrder: return "second_order";
  }
  return "unknown";
}

std::optional<ReferenceKind> reference_kind_from_string(const std::string& word) {
  for (ReferenceKind k : kKinds)
    if (to_string(k) == word) return k;
  return std::nullopt;
}

ReferenceModel make_reference_model(ReferenceKind kind, const ReferenceParams& p) {
  switch (kind) {
    case ReferenceKind::kExplicit: return {p.model, to_string(kind)};
    case ReferenceKind::kQuadcopterRate:
    case ReferenceKind::kQuadcopterAngle:
    case ReferenceKind::kQuadcopterVelocity: {
      const auto m = quadcopter_reference_models(p.t_m_s, p.ts_s, p.overshoot_percent);
      const TransferFunction& td = kind == ReferenceKind::kQuadcopterRate    ? m.t1d_shape
                                   : kind == ReferenceKind::kQuadcopterAngle ? m.t2d_shape
                                                                             : m.t3d;
      return {td, to_string(kind)};
    }
    case ReferenceKind::kUps:
    case ReferenceKind::kUpsCurrent:
    case ReferenceKind::kUpsCurrentAsPrinted: {
      const auto m = ups_reference_model(p.p0, p.f0_hz, p.fs_hz);
      const std::string description =
          to_string(kind) + " (z0 = " + std::to_string(m.z0) + ", k = " + std::to_string(m.k) + ")";
      if (kind == ReferenceKind::kUps) return {m.td, description};
      if (kind == ReferenceKind::kUpsCurrentAsPrinted) {
        return {ups_current_model_as_printed(m.td, p.c_f_f, p.y0_s), description};
      }
      return {ups_current_model(m.td, p.c_f_f, p.fs_hz, p.y0_s), description};
    }
    case ReferenceKind::kSecondOrder:
      return {second_order_model(p.settling_time_s, p.overshoot, p.ts_s, p.zero_z, p.delay_samples), to_string(kind)};
  }
  throw std::invalid_argument("reference: unknown kind " + std::to_string(static_cast<int>(kind)));
}

}  // namespace sintonia::vrft
