#pragma once
// A loop's complete gain set and its stable identity (version, hash).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sintonia::controller {

// The controller structures a loop can host (issue 4). The code is part of the hashed bytes and of
// the store's file format: never renumber.
enum class Structure : std::uint8_t {
  kP = 1,            // u = kp·e
  kPi = 2,           // velocity-form PI
  kPid = 3,          // velocity-form PID
  kLinearTf = 4,     // generic linear-in-parameters C(z) = β(z)ᵀρ
  kResonant = 5,     // resonant controller with poles on e^(±jΩ₀)
  kLpvPid = 6,       // LPV PID scheduled on a measured signal
  kFeedbackGain = 7  // static gain in the feedback path (u = r − K·y)
};

// "p", "pi", "pid", "linear_tf", "resonant", "lpv_pid", "feedback_gain".
std::string_view structure_name(Structure s);
// Inverse of structure_name; throws std::invalid_argument naming "structure" on an unknown name.
Structure structure_from_name(std::string_view name);

// One version of a loop's complete gain set, as the gain book holds it (committed, or staged as the
// next version) and the loop runs it. The wire's GainSet carries it to and from other services.
struct GainVersion {
  std::string loop_id;
  Structure structure = Structure::kP;
  std::vector<std::string> names;  // one per value, fixed by the loop's declaration
  std::vector<double> values;
  std::uint64_t version = 0;       // 1, 2, ... in commit order (0: never committed)
  std::uint64_t hash = 0;          // gain_set_hash(*this)
  std::uint64_t rollback_of = 0;   // version whose values this commit restored (0: none)
};

// Stable 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3) over the canonical
// bytes, in this order:
//   loop_id bytes, one 0x00 byte,
//   the structure code (1 byte),
//   version as 8 bytes little-endian,
//   the number of values as 8 bytes little-endian,
//   each value's IEEE-754 binary64 bit pattern as 8 bytes little-endian (−0.0 is hashed as +0.0).
// Names and rollback_of are not hashed: they are fixed by the loop's declaration / audit only.
// The result is independent of host endianness and of the process.
std::uint64_t gain_set_hash(std::string_view loop_id, Structure structure, std::uint64_t version,
                            const std::vector<double>& values);
std::uint64_t gain_set_hash(const GainVersion& set);

// FNV-1a 64 over raw bytes, continuing from `state` (the offset basis by default).
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t state = 0xcbf29ce484222325ULL);

}  // namespace sintonia::controller
