// Small validation helpers shared by the plant Params::validate() functions and the step paths.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace sintonia::plantsim::detail {

// Each require_* throws std::invalid_argument "<field> must be <condition> (got <value>)" when the
// condition fails; NaN always fails.
void require_positive(std::string_view field, double value);          // value > 0, finite
void require_non_negative(std::string_view field, double value);      // value >= 0, finite
void require_finite(std::string_view field, double value);            // finite
void require_in_range(std::string_view field, double value, double lo, double hi);  // lo <= v <= hi
void require_not_nan(std::string_view field, double value);           // any value but NaN (±inf ok)
// "<field_lo> must be < <field_hi> (got lo >= hi)"; NaN in either fails.
void require_less(std::string_view field_lo, double lo, std::string_view field_hi, double hi);
// "<field_lo> must be <= <field_hi> (got lo > hi)"; NaN in either fails.
void require_less_equal(std::string_view field_lo, double lo, std::string_view field_hi, double hi);

// Aborts (prints to stderr, then std::abort) when a span handed to a real-time step path has the
// wrong size: an internal invariant, not a user error.
void abort_on_size_mismatch(std::string_view what, std::size_t got, std::size_t expected);

inline void check_size(std::string_view what, std::size_t got, std::size_t expected) {
  if (got != expected) abort_on_size_mismatch(what, got, expected);
}

}  // namespace sintonia::plantsim::detail
