// `sintonia`: the project's one command. `sintonia X ARGS...` runs sintonia-X ARGS... from this
// executable's directory (git-style): each service installs its own commands beside it.
// `sintonia completion bash` prints the shell completion script (completion.h).
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "completion.h"
#include "sintonia/cli_args/cli_args.h"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitUnknownCommand = 127;

struct Command {
  std::string_view name, summary;
};
// The commands the project installs (sintonia X --help tells more).
constexpr Command kCommands[] = {
    {"design", "VRFT design from CSV data and a design spec (offline)"},
    {"evaluate", "closed-loop J_MR of a design against a plantsim plant (offline)"},
    {"tune", "run a tuning job on a live loop through the tuner daemon"},
    {"watch", "follow a job's progress until it ends"},
    {"jobs", "list the tuner's jobs"},
    {"abort", "abort a running job (the loop keeps its gains)"},
    {"approve", "commit a job's candidate that waits for approval"},
    {"reject", "discard a job's candidate that waits for approval"},
    {"campaign", "tune a set of assets: a canary, then waves, with a failure budget"},
    {"gains", "live gain sets and history of every loop"},
    {"rollback", "roll a loop back to an earlier gain version"},
    {"mode", "a quadcopter's flight mode: rate, stabilized or position"},
    {"record", "recordings: info, export, recover, dataset"},
};

constexpr const char* kFooter =
    "`sintonia <command> --help` shows a command's options. Any other <command> runs\n"
    "sintonia-<command> from this executable's directory.\n"
    "exit codes: each command's own (0 ok, 2 usage or input error, ...); 127 unknown command\n";

// Runs sintonia-<cmd> from this executable's directory; returns only when it cannot.
int exec_command(const char* argv0, const std::string& cmd, const std::vector<std::string>& args, const CLI::App& app) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const auto dir = ec ? std::filesystem::path(argv0).parent_path() : self.parent_path();
  const std::string exe = (dir / ("sintonia-" + cmd)).string();
  std::vector<std::string> argv{"sintonia-" + cmd};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> av;
  for (auto& a : argv) av.push_back(a.data());
  av.push_back(nullptr);
  ::execv(exe.c_str(), av.data());
  std::cerr << "sintonia: unknown command '" << cmd << "' (no " << exe << ": " << std::strerror(errno) << ")\n"
            << app.help();
  return kExitUnknownCommand;
}

}  // namespace

int main(int argc, char** argv) {
  namespace ca = sintonia::cli_args;
  CLI::App app("", "sintonia");
  ca::describe(app, "sintonia", "[--help] [--version] <command> [options]", kFooter);
  app.prefix_command();  // the first other word is a command: the rest is its
  for (const Command& c : kCommands) {
    CLI::App* sub = app.add_subcommand(std::string(c.name), std::string(c.summary));
    sub->prefix_command();  // every argument, --help included, is sintonia-<command>'s
    sub->set_help_flag();
  }
  std::string shell;
  CLI::App* completion = app.add_subcommand("completion", "print the shell completion script (bash)");
  completion->add_option("SHELL", shell, "bash")->check(CLI::IsMember({"bash"}));

  std::vector<std::string> args = ca::args_of(argc, argv), rest;
  if (args.empty()) {
    std::cerr << app.help();
    return kExitUsage;
  }
  if (args.front() == "help") args.front() = "--help";
  try {
    if (ca::parse_known(app, args, std::cout, rest) == ca::Parsed::kPrinted) return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "sintonia: " << e.what() << "\n";
    return kExitUsage;
  }
  if (completion->parsed()) {
    if (shell.empty()) {
      std::cerr << "sintonia: completion needs SHELL (bash)\n";
      return kExitUsage;
    }
    std::cout << sintonia::cli::kBashCompletion;
    return 0;
  }
  for (const CLI::App* sub : app.get_subcommands()) return exec_command(argv[0], sub->get_name(), sub->remaining(), app);
  if (rest.front()[0] == '-') {
    std::cerr << "sintonia: unknown option '" << rest.front() << "'\n" << app.help();
    return kExitUsage;
  }
  return exec_command(argv[0], rest.front(), {rest.begin() + 1, rest.end()}, app);
}
