// The fleet file format: tokenising, and error messages naming file, line and key.
#include <gtest/gtest.h>

#include "sintonia/fleet/fleet_file.h"

namespace sintonia::fleet {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_fleet_text(text, "f.conf");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(FleetFile, ReadsSectionsKeysAndComments) {
  const FleetFile f = parse_fleet_text("# top\n[plant q]\nkind = quadcopter  # c\nts_s=0.01\n\n[loop q rate]\ngains = a b\n", "f.conf");
  ASSERT_EQ(f.sections.size(), 2u);
  EXPECT_EQ(f.sections[0].title(), "[plant q]");
  EXPECT_EQ(f.sections[0].text("kind"), "quadcopter");
  EXPECT_DOUBLE_EQ(f.sections[0].number("ts_s"), 0.01);
  EXPECT_EQ(f.sections[1].ids(), (std::vector<std::string>{"q", "rate"}));
  EXPECT_EQ(f.sections[1].words("gains"), (std::vector<std::string>{"a", "b"}));
}

TEST(FleetFile, ErrorsNameTheFileLineAndKey) {
  EXPECT_EQ(error_of("[plant q]\nkind\n"), "f.conf:2: expected 'key = value' or '[type id]' (got \"kind\")");
  EXPECT_EQ(error_of("kind = x\n"), "f.conf:1: a setting before the first [section]");
  EXPECT_EQ(error_of("[plant]\n"), "f.conf:1: a section header needs a type and an id, e.g. [plant quad-1]");
  EXPECT_EQ(error_of("[plant q]\na = 1\na = 2\n"), "f.conf:3: [plant q] a: given twice");
  const FleetFile f = parse_fleet_text("[asset q]\nbatch = 1.5\nx = nan\nextra = 1\n", "f.conf");
  const Section& s = f.sections[0];
  try {
    s.integer_or("batch", 100, 1, 10000);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.conf:2: [asset q] batch: must be an integer in [1, 10000] (got 1.5)");
  }
  EXPECT_THROW(s.number("x"), ConfigError);
  EXPECT_THROW(s.text("missing"), ConfigError);
  try {
    s.reject_unused();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.conf:4: [asset q] extra: unknown key in a asset section");
  }
}

}  // namespace
}  // namespace sintonia::fleet
