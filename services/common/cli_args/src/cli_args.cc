#include "sintonia/cli_args/cli_args.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace sintonia::cli_args {
namespace {

// CLI11's help with the project's usage line first ("usage: sintonia gains [--asset A] ..."): the
// scripts and tests look for it, and it reads like the other Unix tools' help.
class Formatter : public CLI::Formatter {
 public:
  explicit Formatter(std::string synopsis) : synopsis_(std::move(synopsis)) { column_width(28); }
  std::string make_usage(const CLI::App*, std::string name) const override {
    return "usage: " + name + (synopsis_.empty() ? "" : " " + synopsis_) + "\n";
  }
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const override {
    if (mode == CLI::AppFormatMode::Sub) return make_expanded(app);
    const std::string description = make_description(app);
    return make_usage(app, name) + (description.empty() ? "" : "\n" + description) + make_positionals(app) +
           make_groups(app, mode) + make_subcommands(app, mode) + "\n" + make_footer(app);
  }

 private:
  std::string synopsis_;
};

// --complete-words: thrown by the flag's callback with the words, to end the parse like --help.
struct CallForWords : CLI::Success {
  explicit CallForWords(std::string w) : CLI::Success("--complete-words", 0), words(std::move(w)) {}
  std::string words;
};

std::string words_of(const CLI::App& app) {
  std::string out;
  for (const CLI::Option* o : app.get_options()) {
    if (o->get_group().empty() || o->get_positional()) continue;  // hidden, or an argument
    for (const auto& s : o->get_snames()) out += "-" + s + "\n";
    for (const auto& l : o->get_lnames()) out += "--" + l + "\n";
  }
  for (const CLI::App* sub : app.get_subcommands({})) out += sub->get_name() + "\n";
  return out;
}

std::string worded(const std::string& pattern, const std::string& arg) {
  const auto at = pattern.find("{}");
  return at == std::string::npos ? pattern : pattern.substr(0, at) + arg + pattern.substr(at + 2);
}

// Each occurrence of a value option is read (and checked) as it comes, in the command line's order,
// as the hand parsers did: "--domain 999 --domain 7" is an error, not domain 7. Options that keep
// every value (take_all) or refuse a second one (Throw) are read once, after the parse.
void read_in_order(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    if (!o->get_positional() && o->get_items_expected_max() > 0 &&
        o->get_multi_option_policy() == CLI::MultiOptionPolicy::TakeLast) {
      o->trigger_on_parse();
    }
  }
  for (CLI::App* sub : app.get_subcommands({})) read_in_order(*sub);
}

}  // namespace

void describe(CLI::App& app, const std::string& program, const std::string& synopsis, const std::string& footer) {
  app.formatter(std::make_shared<Formatter>(synopsis));
  if (!footer.empty()) app.footer(footer);
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.allow_extras();  // parse() words them
  app.set_help_flag("-h,--help", "print this help and exit");
  app.set_version_flag("-V,--version", program + " " + SINTONIA_VERSION, "print \"" + program + " VERSION\" and exit");
  CLI::App* self = &app;
  app.add_flag_callback(
         "--complete-words", [self] { throw CallForWords(words_of(*self)); },
         "the option and subcommand names, for shell completion")
      ->group("");
}

Parsed parse_known(CLI::App& app, const std::vector<std::string>& args, std::ostream& out,
                   std::vector<std::string>& rest) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  read_in_order(app);
  try {
    app.parse(reversed);
  } catch (const CallForWords& e) {
    out << e.words;
    return Parsed::kPrinted;
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return Parsed::kPrinted;
  } catch (const CLI::CallForVersion& e) {
    out << e.what() << "\n";
    return Parsed::kPrinted;
  } catch (const CLI::ArgumentMismatch& e) {
    // CLI11 names the option first: "--timeout: 1 required TEXT missing", "--spec: At Most 1 ...".
    const std::string what = e.what(), flag = what.substr(0, what.find(':'));
    if (what.find(": At Most ") != std::string::npos) throw std::invalid_argument(flag + " given more than once");
    if (what.size() > 8 && what.compare(what.size() - 8, 8, " missing") == 0)
      throw std::invalid_argument(flag + " needs a value");
    throw std::invalid_argument(what);
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(e.what());
  }
  rest = app.remaining(true);
  return Parsed::kRun;
}

Parsed parse(CLI::App& app, const std::vector<std::string>& args, const Wording& wording, std::ostream& out) {
  std::vector<std::string> rest;
  if (parse_known(app, args, out, rest) == Parsed::kPrinted) return Parsed::kPrinted;
  if (!rest.empty()) {
    const std::string& a = rest.front();
    throw std::invalid_argument(worded(a.size() > 1 && a[0] == '-' ? wording.unknown_flag : wording.unexpected, a));
  }
  return Parsed::kRun;
}

CLI::Option* add_repeated(CLI::App& app, const std::string& flag, std::vector<std::string>& into,
                          const std::string& help) {
  return app.add_option(flag, into, help)->allow_extra_args(false)->take_all();
}

std::vector<std::string> args_of(int argc, char** argv) { return {argv + std::min(argc, 1), argv + argc}; }

std::optional<double> finite(const std::string& text) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

double number(const std::string& flag, const std::string& text) {
  const auto v = finite(text);
  if (!v) throw std::invalid_argument(flag + " must be a finite number (got \"" + text + "\")");
  return *v;
}

}  // namespace sintonia::cli_args
