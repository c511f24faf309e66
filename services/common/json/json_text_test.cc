#include "sintonia/json/json_text.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>

namespace sintonia::json {
namespace {

TEST(JsonText, QuotesAndEscapes) {
  EXPECT_EQ(quote("plain"), "\"plain\"");
  EXPECT_EQ(quote("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(quote("l1\nl2\tx\r"), "\"l1\\nl2\\tx\\r\"");
  EXPECT_EQ(quote(std::string_view("\x01\x1f", 2)), "\"\\u0001\\u001f\"");
  EXPECT_EQ(quote("Ω ≥ 5 %"), "\"Ω ≥ 5 %\"");  // UTF-8 passes through
}

TEST(JsonText, NumbersReadBackExactlyAndNonFiniteIsNull) {
  for (const double v : {0.1, 0.80000000000000004, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.0897}) {
    EXPECT_EQ(std::strtod(number(v).c_str(), nullptr), v) << number(v);
  }
  EXPECT_EQ(number(0.5), "0.5");
  EXPECT_EQ(number(3.0), "3");
  EXPECT_EQ(number(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(number(-std::numeric_limits<double>::infinity()), "null");
}

}  // namespace
}  // namespace sintonia::json
