#include "sintonia/text/text.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>

#include "sintonia/text/wall_clock.h"

namespace sintonia::text {
namespace {

TEST(Text, TrimDropsSurroundingWhitespaceOnly) {
  EXPECT_EQ(trim("  a b \t\r\n"), "a b");
  EXPECT_EQ(trim("x"), "x");
  EXPECT_EQ(trim(" \t\r "), "");
  EXPECT_EQ(trim(""), "");
}

TEST(Text, NumbersReadBackExactly) {
  for (const double v : {0.1, 0.80000000000000004, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.0897}) {
    EXPECT_EQ(std::strtod(num(v).c_str(), nullptr), v) << num(v);
  }
  EXPECT_EQ(num(0.5), "0.5");
  EXPECT_EQ(num(3.0), "3");
  EXPECT_EQ(num(-0.001), "-0.001");
  EXPECT_EQ(num(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(num(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Text, SignificantDigitsAsPrintfG) {
  EXPECT_EQ(num(3.6e6, 6), "3.6e+06");
  EXPECT_EQ(num(1.0 / 3.0, 6), "0.333333");
  EXPECT_EQ(num(0.1 + 0.2, 6), "0.3");
  EXPECT_EQ(num(1234.5678, 10), "1234.5678");
  EXPECT_EQ(num(2.0, 6), "2");
  EXPECT_EQ(num(std::numeric_limits<double>::quiet_NaN(), 6), "nan");
}

TEST(Text, HexIsSixteenPaddedDigits) {
  EXPECT_EQ(hex(0x00abcdef01234567ULL), "00abcdef01234567");
  EXPECT_EQ(hex(0), "0000000000000000");
  EXPECT_EQ(hex(~0ULL), "ffffffffffffffff");
}

TEST(WallClock, IsNanosecondsSinceTheEpoch) {
  EXPECT_GT(wall_ns(), 1'700'000'000'000'000'000LL);  // after 2023-11
}

}  // namespace
}  // namespace sintonia::text
