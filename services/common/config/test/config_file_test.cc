// The key = value reader: sections, comments, line numbers, and every error in the one form
// "FILE:LINE: [section] key: problem".
#include <gtest/gtest.h>

#include "sintonia/config/config_file.h"

namespace sintonia::config {
namespace {

const Format kSections{};
const Format kFlat{false, {}};

std::string error_of(const std::string& text, const Format& format = kSections) {
  try {
    parse_config_text(text, "f.conf", format);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

template <class F>
std::string error_of_call(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigFile, ReadsSectionsKeysCommentsAndLines) {
  const ConfigFile f = parse_config_text("# top\n[plant q]\nkind = quadcopter  # c\nts_s=0.01\n\n[loop q rate]\ngains = a b\n",
                                         "f.conf", kSections);
  ASSERT_EQ(f.sections.size(), 2u);
  EXPECT_EQ(f.sections[0].title(), "[plant q]");
  EXPECT_EQ(f.sections[0].text("kind"), "quadcopter");
  EXPECT_EQ(f.sections[0].entries()[1].where(), "f.conf:4");
  EXPECT_DOUBLE_EQ(f.sections[0].number("ts_s"), 0.01);
  EXPECT_EQ(f.sections[1].ids(), (std::vector<std::string>{"q", "rate"}));
  EXPECT_EQ(f.sections[1].words("gains"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(f.of_type("loop").size(), 1u);
}

TEST(ConfigFile, BadLinesNameTheFileAndLine) {
  EXPECT_EQ(error_of("[plant q]\nkind\n"), "f.conf:2: expected 'key = value' or '[type id]' (got \"kind\")");
  EXPECT_EQ(error_of("kind\n", kFlat), "f.conf:1: expected 'key = value' (got \"kind\")");
  EXPECT_EQ(error_of("[plant q]\n = 1\n"), "f.conf:2: empty key");
  EXPECT_EQ(error_of("[plant q\n"), "f.conf:1: a section header must end with ']'");
  EXPECT_EQ(error_of("[plant]\n"), "f.conf:1: a section header needs a type and an id, e.g. [plant quad-1]");
  EXPECT_EQ(error_of("kind = x\n"), "f.conf:1: a setting before the first [section]");
}

TEST(ConfigFile, AKeyGivenTwiceIsAnErrorUnlessRepeatable) {
  EXPECT_EQ(error_of("[plant q]\na = 1\na = 2\n"), "f.conf:3: [plant q] a: given twice");
  EXPECT_EQ(error_of("a = 1\na = 2\n", kFlat), "f.conf:2: a: given twice");
  const ConfigFile f = parse_config_text("p = x=1\np = y=2\n", "f.conf", Format{false, {"p"}});
  ASSERT_EQ(f.sections.size(), 1u);
  ASSERT_EQ(f.sections[0].entries().size(), 2u);
  EXPECT_EQ(f.sections[0].entries()[1].value, "y=2");
}

TEST(ConfigFile, TypedValueErrorsNameTheKeysLine) {
  const ConfigFile f = parse_config_text("[asset q]\nbatch = 1.5\nx = nan\nlist = 1, 2 x\nflag = maybe\n", "f.conf", kSections);
  const Section& s = f.sections[0];
  EXPECT_EQ(error_of_call([&] { s.integer_or("batch", 100, 1, 10000); }),
            "f.conf:2: [asset q] batch: must be an integer in [1, 10000] (got 1.5)");
  EXPECT_EQ(error_of_call([&] { s.number("x"); }), "f.conf:3: [asset q] x: must be a finite number (got \"nan\")");
  EXPECT_EQ(error_of_call([&] { s.numbers("list"); }),
            "f.conf:4: [asset q] list: must be finite numbers separated by spaces or commas (got \"x\")");
  EXPECT_EQ(error_of_call([&] { s.boolean_or("flag", false); }),
            "f.conf:5: [asset q] flag: must be true or false (got \"maybe\")");
  EXPECT_EQ(error_of_call([&] { s.text("missing"); }), "f.conf:1: [asset q] missing: is required");
  try {
    s.number("x");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.where(), "f.conf:3");
    EXPECT_EQ(e.key(), "x");
    EXPECT_EQ(e.problem(), "must be a finite number (got \"nan\")");
  }
}

TEST(ConfigFile, UnusedKeysAreRefusedNamingTheFirst) {
  const ConfigFile f = parse_config_text("[asset q]\nbatch = 2\nextra = 1\n", "f.conf", kSections);
  EXPECT_EQ(f.sections[0].integer_or("batch", 1, 1, 10), 2);
  EXPECT_EQ(error_of_call([&] { f.sections[0].reject_unused(); }), "f.conf:3: [asset q] extra: unknown key in a asset section");
  const ConfigFile flat = parse_config_text("a = 1\nb = 2\n", "f.spec", kFlat);
  flat.sections[0].mark_used("a");
  EXPECT_EQ(error_of_call([&] { flat.sections[0].reject_unused(); }), "f.spec:2: b: unknown key");
}

TEST(ConfigFile, ASettingFromTheCommandLineReplacesTheFilesAndNamesItsOrigin) {
  ConfigFile f = parse_config_text("a = 1\n", "f.spec", kFlat);
  Section& s = f.sections[0];
  s.set({"a", "x", "--set", 0});
  s.set({"b", "2", "--set", 0});
  EXPECT_EQ(s.entries().size(), 2u);
  EXPECT_EQ(error_of_call([&] { s.number("a"); }), "--set: a: must be a finite number (got \"x\")");
  EXPECT_EQ(s.integer_or("b", 0, 0, 9), 2);
  EXPECT_EQ(error_of_call([&] { s.text("c"); }), "f.spec: c: is required");
  EXPECT_EQ(s.where("a"), "--set");
  EXPECT_EQ(s.where("c"), "f.spec");
}

TEST(ConfigFile, AnUnreadableFileIsNamed) {
  EXPECT_EQ(error_of_call([] { read_config_file("/nonexistent/x.conf", kSections); }),
            "/nonexistent/x.conf: cannot read the configuration file");
}

}  // namespace
}  // namespace sintonia::config
