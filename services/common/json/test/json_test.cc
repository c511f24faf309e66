#include "sintonia/json/json.h"

#include <gtest/gtest.h>

#include <limits>

namespace sintonia::json {
namespace {

TEST(Json, KeepsKeyOrderEscapesAndWritesNonFiniteAsNull) {
  Json j;
  j["z"] = "a\"b\\c\n\x01";
  j["a"] = 0.5;
  j["n"] = std::numeric_limits<double>::quiet_NaN();
  j["i"] = -std::numeric_limits<double>::infinity();
  j["k"] = 3;
  EXPECT_EQ(dump(j), R"({"z":"a\"b\\c\n\u0001","a":0.5,"n":null,"i":null,"k":3})");
  EXPECT_EQ(dump(Json{{"Ω", "≥ 5 %"}}), R"({"Ω":"≥ 5 %"})");  // UTF-8 passes through
}

TEST(Json, NumbersReadBackExactly) {
  for (const double v : {0.1, 0.80000000000000004, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.0897}) {
    EXPECT_EQ(Json::parse(dump(Json(v))).get<double>(), v) << dump(Json(v));
  }
}

TEST(Json, InvalidUtf8IsReplacedNotThrown) {
  EXPECT_EQ(dump(Json(std::string("a\xff" "b"))), "\"a\xEF\xBF\xBD" "b\"");
}

}  // namespace
}  // namespace sintonia::json
