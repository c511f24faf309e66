#include "sintonia/controller/gain_set.h"

#include <bit>
#include <stdexcept>
#include <string>

namespace sintonia::controller {
namespace {

constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

std::uint64_t mix_u64(std::uint64_t state, std::uint64_t v) {
  // Little-endian byte order regardless of the host, so hashes agree across machines.
  for (int i = 0; i < 8; ++i) {
    state ^= (v >> (8 * i)) & 0xffU;
    state *= kFnvPrime;
  }
  return state;
}

}  // namespace

std::string_view controller_class_name(ControllerClass c) {
  switch (c) {
    case ControllerClass::CTRL_P: return "p";
    case ControllerClass::CTRL_PI: return "pi";
    case ControllerClass::CTRL_PID: return "pid";
    case ControllerClass::CTRL_LINEAR_TF: return "linear_tf";
    case ControllerClass::CTRL_RESONANT: return "resonant";
    case ControllerClass::CTRL_LPV_PID: return "lpv_pid";
    case ControllerClass::CTRL_FEEDBACK_GAIN: return "feedback_gain";
  }
  return "unknown";
}

ControllerClass controller_class_from_name(std::string_view name) {
  for (std::size_t i = 0; i < wire::EnumInfo<ControllerClass>::kNames.size(); ++i) {
    const auto c = static_cast<ControllerClass>(i);
    if (controller_class_name(c) == name) return c;
  }
  throw std::invalid_argument("structure must be one of p, pi, pid, linear_tf, resonant, lpv_pid, "
                              "feedback_gain (got '" + std::string(name) + "')");
}

std::uint8_t controller_class_code(ControllerClass c) { return static_cast<std::uint8_t>(static_cast<int>(c) + 1); }

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t state) {
  for (unsigned char c : bytes) {
    state ^= c;
    state *= kFnvPrime;
  }
  return state;
}

std::uint64_t gain_set_hash(std::string_view loop_id, ControllerClass controller_class, std::uint64_t version,
                            const std::vector<double>& values) {
  std::uint64_t h = fnv1a64(loop_id);
  h = fnv1a64(std::string_view("\0", 1), h);
  h ^= controller_class_code(controller_class);
  h *= kFnvPrime;
  h = mix_u64(h, version);
  h = mix_u64(h, static_cast<std::uint64_t>(values.size()));
  for (double v : values) {
    // +0.0 and −0.0 are the same gain; hash them alike.
    const double canonical = (v == 0.0) ? 0.0 : v;
    h = mix_u64(h, std::bit_cast<std::uint64_t>(canonical));
  }
  return h;
}

std::uint64_t gain_set_hash(const GainVersion& set) {
  return gain_set_hash(set.loop_id, set.controller_class, set.version, set.values);
}

}  // namespace sintonia::controller
