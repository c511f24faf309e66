#pragma once
// The reference model Td of a design, built from a kind and its parameters: the one builder the
// offline CLI (its spec file: reference = ups, ups.p0 = 0.75) and the live job engine (its IDL
// request: REF_UPS, params p0) both call.
//
// One vocabulary: a kind's word is the same in the spec file (reference = quadcopter_rate), in
// `sintonia tune --reference`, in the IDL (REF_QUADCOPTER_RATE) and in C++
// (ReferenceKind::kQuadcopterRate). ups_current and ups_current_as_printed are the spec file's
// only (the IDL has no current-model kind).
#include <optional>
#include <string>

#include "sintonia/signal/transfer_function.h"

namespace sintonia::vrft {

using signal::TransferFunction;

enum class ReferenceKind {
  kExplicit,             // params.model
  kQuadcopterRate,       // (1-a1)^2/(z-a1)^2: the unit-gain shape of T1d (flexible VRFT)
  kQuadcopterAngle,      // (1-a2)^2/(z-a2)^2: the unit-gain shape of T2d (flexible VRFT)
  kQuadcopterVelocity,   // T3d, unit static gain
  kUps,                  // k z (z-z0)^2/(z-p0)^4
  kUpsCurrent,           // ups_current_model of the kUps model (physical T_diL)
  kUpsCurrentAsPrinted,  // ups_current_model_as_printed of the kUps model (the thesis's T_diL)
  kSecondOrder,          // second_order_model
};

/// explicit, quadcopter_rate, quadcopter_angle, quadcopter_velocity, ups, ups_current,
/// ups_current_as_printed, second_order.
std::string to_string(ReferenceKind k);
/// The kind with that word, or none.
std::optional<ReferenceKind> reference_kind_from_string(const std::string& word);

/// What the kinds are built from (sintonia/vrft/reference_models.h); each kind reads only its
/// own fields, which the caller fills (the spec file's and the request's defaults differ).
struct ReferenceParams {
  TransferFunction model;  // explicit
  // quadcopter_*: quadcopter_reference_models(t_m_s, ts_s, overshoot_percent).
  double t_m_s = 0.0;
  double overshoot_percent = 5.0;
  // quadcopter_*, second_order: the model's sampling period.
  double ts_s = 0.0;
  // ups*: ups_reference_model(p0, f0_hz, fs_hz); ups_current*: c_f_f, y0_s.
  double p0 = 0.0;
  double f0_hz = 60.0;
  double fs_hz = 21600.0;
  double c_f_f = 300e-6;
  double y0_s = 0.0;
  // second_order: second_order_model(settling_time_s, overshoot, ts_s, zero_z, delay_samples).
  double settling_time_s = 0.0;
  double overshoot = 0.0;
  std::optional<double> zero_z;
  int delay_samples = 0;
};

struct ReferenceModel {
  TransferFunction td;
  /// The kind's word; for the UPS kinds with the model's z0 and k: "ups (z0 = 0.867130, k = 0.219600)".
  std::string description;
};

/// Td of `kind` from `p`. Throws std::invalid_argument as the designer of the kind does, naming its
/// parameter as reference_models.h does ("p0 must be in (0, 1)").
ReferenceModel make_reference_model(ReferenceKind kind, const ReferenceParams& p);

}  // namespace sintonia::vrft
