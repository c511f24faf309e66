#include "sintonia/plantsim/check.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "sintonia/text/text.h"

namespace sintonia::plantsim::detail {
namespace {

using text::num;  // shortest text that reads back as the same double: 1.6, not 1.6000000000000001

[[noreturn]] void fail(std::string_view field, std::string_view condition, double value) {
  throw std::invalid_argument(std::string(field) + " must be " + std::string(condition) +
                              " (got " + num(value) + ")");
}

}  // namespace

void require_positive(std::string_view field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) fail(field, "finite and > 0", value);
}

void require_non_negative(std::string_view field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) fail(field, "finite and >= 0", value);
}

void require_finite(std::string_view field, double value) {
  if (!std::isfinite(value)) fail(field, "finite", value);
}

void require_in_range(std::string_view field, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) fail(field, "in [" + num(lo) + ", " + num(hi) + "]", value);
}

void require_not_nan(std::string_view field, double value) {
  if (std::isnan(value)) fail(field, "a number, not NaN", value);
}

void require_less(std::string_view field_lo, double lo, std::string_view field_hi, double hi) {
  require_not_nan(field_lo, lo);
  require_not_nan(field_hi, hi);
  if (!(lo < hi)) {
    throw std::invalid_argument(std::string(field_lo) + " must be < " + std::string(field_hi) +
                                " (got " + num(lo) + " >= " + num(hi) + ")");
  }
}

void require_less_equal(std::string_view field_lo, double lo, std::string_view field_hi,
                        double hi) {
  require_not_nan(field_lo, lo);
  require_not_nan(field_hi, hi);
  if (!(lo <= hi)) {
    throw std::invalid_argument(std::string(field_lo) + " must be <= " + std::string(field_hi) +
                                " (got " + num(lo) + " > " + num(hi) + ")");
  }
}

void abort_on_size_mismatch(std::string_view what, std::size_t got, std::size_t expected) {
  std::fprintf(stderr, "plantsim: %.*s has %zu elements, expected %zu\n",
               static_cast<int>(what.size()), what.data(), got, expected);
  std::abort();
}

}  // namespace sintonia::plantsim::detail
