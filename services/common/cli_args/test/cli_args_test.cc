#include "sintonia/cli_args/cli_args.h"

#include <gtest/gtest.h>

#include <sstream>

namespace sintonia::cli_args {
namespace {

struct Tool {
  CLI::App app{"Does one thing.", "sintonia tool"};
  std::string name;
  double gain = 0;
  bool json = false;
  Tool() {
    describe(app, "sintonia-tool", "--name N [--gain G] [--json]", "exit codes: 0 ok, 2 usage\n");
    app.add_option("--name", name, "who");
    app.add_option_function<std::string>("--gain", [this](const std::string& v) { gain = number("--gain", v); }, "how much");
    app.add_flag("--json", json, "machine-readable output");
  }
  std::string error(const std::vector<std::string>& args, const Wording& w = kFlagWording) {
    std::ostringstream out;
    try {
      parse(app, args, w, out);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  }
};

TEST(CliArgs, ParsesOptionsTheLastValueWinning) {
  Tool t;
  std::ostringstream out;
  EXPECT_EQ(parse(t.app, {"--name", "a", "--gain", "-1.5e-3", "--json", "--name", "b"}, kFlagWording, out), Parsed::kRun);
  EXPECT_EQ(t.name, "b");
  EXPECT_EQ(t.gain, -1.5e-3);
  EXPECT_TRUE(t.json);
  EXPECT_EQ(out.str(), "");
}

TEST(CliArgs, ErrorsInTheProgramsWords) {
  EXPECT_EQ(Tool().error({"--bogus", "1"}), "unknown flag --bogus");
  EXPECT_EQ(Tool().error({"stray"}), "unexpected argument \"stray\"");
  EXPECT_EQ(Tool().error({"--bogus"}, kArgumentWording), "unknown argument '--bogus' (see --help)");
  EXPECT_EQ(Tool().error({"--name"}), "--name needs a value");
  EXPECT_EQ(Tool().error({"--gain", "x", "--gain", "1"}), "--gain must be a finite number (got \"x\")");  // each is read
  for (const char* bad : {"", "12x", "nan", "inf", "1e999", "x"})
    EXPECT_EQ(Tool().error({"--gain", bad}), std::string("--gain must be a finite number (got \"") + bad + "\")");
}

TEST(CliArgs, HelpVersionAndCompletionWordsArePrinted) {
  for (const char* h : {"--help", "-h"}) {
    Tool t;
    std::ostringstream out;
    EXPECT_EQ(parse(t.app, {"--name", "x", h}, kFlagWording, out), Parsed::kPrinted);
    EXPECT_EQ(out.str().rfind("usage: sintonia tool --name N [--gain G] [--json]\n\nDoes one thing.\n", 0), 0u) << out.str();
    EXPECT_NE(out.str().find("--gain"), std::string::npos);
    EXPECT_NE(out.str().find("exit codes: 0 ok, 2 usage\n"), std::string::npos);
    EXPECT_EQ(out.str().find("--complete-words"), std::string::npos);  // hidden
  }
  Tool t;
  std::ostringstream version;
  EXPECT_EQ(parse(t.app, {"--version"}, kFlagWording, version), Parsed::kPrinted);
  EXPECT_EQ(version.str(), std::string("sintonia-tool ") + SINTONIA_VERSION + "\n");
  Tool w;
  w.app.add_subcommand("sub", "a subcommand");
  std::ostringstream words;
  EXPECT_EQ(parse(w.app, {"--complete-words"}, kFlagWording, words), Parsed::kPrinted);
  EXPECT_EQ(words.str(), "-h\n--help\n-V\n--version\n--name\n--gain\n--json\nsub\n");
}

TEST(CliArgs, FiniteNumbersOnly) {
  EXPECT_EQ(finite("250"), 250.0);
  EXPECT_EQ(finite("-1.5e-3"), -1.5e-3);
  for (const char* bad : {"", " 1", "12x", "nan", "inf", "-inf", "1e999"}) EXPECT_FALSE(finite(bad)) << bad;
}

}  // namespace
}  // namespace sintonia::cli_args
