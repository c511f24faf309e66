// `sintonia`: the project's one command. `sintonia X ARGS...` runs sintonia-X ARGS... from this
// executable's directory (git-style): each service installs its own commands beside it.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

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
    {"gains", "live gain sets and history of every loop"},
    {"rollback", "roll a loop back to an earlier gain version"},
    {"mode", "a quadcopter's flight mode: rate, stabilized or position"},
    {"record", "recordings: info, export, recover, dataset"},
};

void print_help(std::ostream& out) {
  out << "usage: sintonia [--help] [--version] <command> [options]\n\ncommands:\n";
  for (const Command& c : kCommands) out << "  " << c.name << std::string(10 - c.name.size(), ' ') << c.summary << "\n";
  out << "\n`sintonia <command> --help` shows a command's options. Any other <command> runs\n"
         "sintonia-<command> from this executable's directory.\n"
         "exit codes: each command's own (0 ok, 2 usage or input error, ...); 127 unknown command\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_help(std::cerr);
    return kExitUsage;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    print_help(std::cout);
    return 0;
  }
  if (cmd == "--version" || cmd == "-V") {
    std::cout << "sintonia " << SINTONIA_VERSION << "\n";
    return 0;
  }
  if (cmd.empty() || cmd[0] == '-') {
    std::cerr << "sintonia: unknown option '" << cmd << "'\n";
    print_help(std::cerr);
    return kExitUsage;
  }
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const auto dir = ec ? std::filesystem::path(argv[0]).parent_path() : self.parent_path();
  const std::string exe = (dir / ("sintonia-" + cmd)).string();
  std::string name = "sintonia-" + cmd;
  std::vector<char*> av{name.data()};
  for (int i = 2; i < argc; ++i) av.push_back(argv[i]);
  av.push_back(nullptr);
  ::execv(exe.c_str(), av.data());
  std::cerr << "sintonia: unknown command '" << cmd << "' (no " << exe << ": " << std::strerror(errno) << ")\n";
  print_help(std::cerr);
  return kExitUnknownCommand;
}
