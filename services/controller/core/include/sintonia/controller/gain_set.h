#pragma once
// A loop's complete gain set and its stable identity (version, hash).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sintonia/wire/types.h"

namespace sintonia::controller {

// The controller classes a loop can host are the wire's (issue 4): p (u = kp·e), pi and pid
// (velocity form), linear_tf (C(z) = β(z)ᵀρ), resonant (poles on e^(±jΩ₀)), lpv_pid (scheduled on
// a measured signal), feedback_gain (u = r − K·y).
using ControllerClass = wire::ControllerClass;

// "p", "pi", "pid", "linear_tf", "resonant", "lpv_pid", "feedback_gain": the fleet file's and the
// gain store's word for each class.
std::string_view controller_class_name(ControllerClass c);
// Inverse of controller_class_name; throws std::invalid_argument naming "structure" (the fleet
// file's key) on an unknown name.
ControllerClass controller_class_from_name(std::string_view name);
// The class's code in the hashed bytes: its wire value + 1 (1 = p ... 7 = feedback_gain). Part of
// every stored hash: never renumber.
std::uint8_t controller_class_code(ControllerClass c);

// One version of a loop's complete gain set, as the gain book holds it (committed, or staged as the
// next version) and the loop runs it. The wire's GainSet carries it to and from other services.
struct GainVersion {
  std::string loop_id;
  ControllerClass controller_class = ControllerClass::CTRL_P;
  std::vector<std::string> names;  // one per value, fixed by the loop's declaration
  std::vector<double> values;
  std::uint64_t version = 0;       // 1, 2, ... in commit order (0: never committed)
  std::uint64_t hash = 0;          // gain_set_hash(*this)
  std::uint64_t rollback_of = 0;   // version whose values this commit restored (0: none)
  std::string committed_by;        // the identity whose request committed it ("" for version 1); not hashed
};

// Stable 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3) over the canonical
// bytes, in this order:
//   loop_id bytes, one 0x00 byte,
//   controller_class_code (1 byte),
//   version as 8 bytes little-endian,
//   the number of values as 8 bytes little-endian,
//   each value's IEEE-754 binary64 bit pattern as 8 bytes little-endian (−0.0 is hashed as +0.0).
// Names and rollback_of are not hashed: they are fixed by the loop's declaration / audit only.
// The result is independent of host endianness and of the process.
std::uint64_t gain_set_hash(std::string_view loop_id, ControllerClass controller_class, std::uint64_t version,
                            const std::vector<double>& values);
std::uint64_t gain_set_hash(const GainVersion& set);

// FNV-1a 64 over raw bytes, continuing from `state` (the offset basis by default).
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t state = 0xcbf29ce484222325ULL);

}  // namespace sintonia::controller
