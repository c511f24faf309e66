#pragma once
// How every command and daemon reads its arguments: a CLI11 App per program, set up by describe()
// and read by parse(). The App declares the options (their help text, their checks in the option's
// callback); this header adds what all programs share:
//   - --help generated from the App: "usage: NAME SYNOPSIS", the description, the options, the footer;
//   - -V, --version: "PROGRAM SINTONIA_VERSION";
//   - --complete-words (hidden): the App's option and subcommand names, one a line, which the
//     shell completion of `sintonia completion bash` asks each command for;
//   - parse errors in the words each program has always used (Wording).
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace sintonia::cli_args {

// The words of the two errors CLI11 leaves to the program; "{}" stands for the argument.
struct Wording {
  std::string unknown_flag;  // an argument that starts with '-' and names no option
  std::string unexpected;    // an argument the program takes no (more) positional for
};
// The daemons', the transport flags' and the job commands' words.
inline const Wording kFlagWording{"unknown flag {}", "unexpected argument \"{}\""};
// The offline and operator commands' words.
inline const Wording kArgumentWording{"unknown argument '{}' (see --help)", "unexpected argument '{}' (see --help)"};

// Sets up `app` (and call it again for each subcommand): the help's usage line is
// "usage: <app name> SYNOPSIS", `footer` (examples, exit codes) ends it; -V, --version print
// "PROGRAM SINTONIA_VERSION"; an option given twice keeps the last value (set
// app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::Throw) after describe() for
// "FLAG given more than once").
void describe(CLI::App& app, const std::string& program, const std::string& synopsis, const std::string& footer = "");

// More flags a caller declares on a command's App (the transport flags, flags.h).
using MoreFlags = std::function<void(CLI::App&)>;

enum class Parsed { kRun, kPrinted };
// Parses `args` (the arguments after the program name). --help, --version and --complete-words
// print their text to `out` and return kPrinted (exit 0). Throws std::invalid_argument: `wording`
// for an unknown flag or a stray argument, "FLAG needs a value" for a missing value, "FLAG given
// more than once", CLI11's own message for any other parse error; what an option's callback throws
// passes through.
Parsed parse(CLI::App& app, const std::vector<std::string>& args, const Wording& wording, std::ostream& out);

// parse() for a program that hands some arguments on (the `sintonia` dispatcher, the tools that
// read the rest themselves): `rest` gets the arguments no option took, in their order, instead of
// an error.
Parsed parse_known(CLI::App& app, const std::vector<std::string>& args, std::ostream& out,
                   std::vector<std::string>& rest);

// The arguments after argv[0].
std::vector<std::string> args_of(int argc, char** argv);

// The whole text as a finite double, else nullopt ("", "12x", "nan", "inf", "1e999").
std::optional<double> finite(const std::string& text);
// finite(text), else std::invalid_argument "FLAG must be a finite number (got "TEXT")".
double number(const std::string& flag, const std::string& text);

// An option whose value is a finite number (number()), stored into `into` (a double or a
// std::optional<double>, which must outlive the parse).
template <class T>
CLI::Option* add_number(CLI::App& app, const std::string& flag, T& into, const std::string& help) {
  return app.add_option_function<std::string>(flag, [&into, flag](const std::string& v) { into = number(flag, v); },
                                               help);
}

// An option given once per value (--data A --data B): every value, in order.
CLI::Option* add_repeated(CLI::App& app, const std::string& flag, std::vector<std::string>& into,
                          const std::string& help);

}  // namespace sintonia::cli_args
