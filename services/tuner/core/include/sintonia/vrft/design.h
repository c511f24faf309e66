#pragma once
// What to design, as one value, and the one entry point that designs it. The offline CLI (its spec
// file) and the live job engine (its IDL request) both convert to a DesignSpec and call design().
//
// One vocabulary: a method's and a prefilter kind's word is the same in the spec file
// (method = feedback, prefilter = td_squared_normalized), in `sintonia tune --method/--filter`, in
// the IDL (METHOD_FEEDBACK, FILTER_TD_SQUARED_NORMALIZED) and in C++ (Method::kFeedback,
// Prefilter::Kind::kTdSquaredNormalized).
#include <optional>
#include <string>
#include <vector>

#include "sintonia/signal/transfer_function.h"
#include "sintonia/vrft/result.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft {

enum class Method {
  kStandard,  // design_standard
  kIv,        // design_iv: every experiment carries y2
  kFlexible,  // design_flexible: td is the unit-gain shape of Td(k, z) = k td
  kLpv,       // design_lpv: the controller is DesignSpec::lpv; every experiment carries p
  kFeedback,  // design_feedback_path
  kJoint,     // design_joint_voltage_current: every experiment carries i_l
};

/// standard, iv, flexible, lpv, feedback, joint.
std::string to_string(Method m);
/// The method with that word, or none.
std::optional<Method> method_from_string(const std::string& word);
/// The prefilter kind with that word (to_string(Prefilter::Kind)), or none.
std::optional<Prefilter::Kind> prefilter_kind_from_string(const std::string& word);
/// The prefilter a method uses when none is named: td_squared_normalized for flexible (L must not
/// depend on k), td_squared for feedback (UPS eq. 27), td_one_minus_td otherwise.
Prefilter::Kind default_prefilter(Method m);

struct DesignSpec {
  Method method = Method::kStandard;
  /// The controller class: its basis C = beta^T rho (LTI methods; joint: the voltage controller's)
  /// or, for kLpv, its LPV structure.
  std::vector<TransferFunction> beta;
  LpvStructure lpv;
  /// The reference model Td (kFlexible: its unit-gain shape).
  TransferFunction td;
  Prefilter prefilter;
  Options options;
};

/// Runs spec.method on the experiments. Throws std::invalid_argument as the method's designer does.
VrftResult design(const DesignSpec& spec, Experiments experiments);

}  // namespace sintonia::vrft
