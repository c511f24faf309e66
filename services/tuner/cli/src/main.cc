// `sintonia`: offline VRFT front end. `design` and `evaluate` are built in; any other subcommand X
// execs sintonia-X from this executable's directory (git-style), so other services add commands
// without touching this file.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"

int main(int argc, char** argv) {
  using namespace sintonia::tuner;
  if (argc < 2) {
    print_main_help(std::cerr);
    return kExitUsage;
  }
  const std::string cmd = argv[1];
  std::vector<std::string> rest(argv + 2, argv + argc);
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    print_main_help(std::cout);
    return kExitOk;
  }
  if (cmd == "design") return cmd_design(rest, std::cout, std::cerr);
  if (cmd == "evaluate") return cmd_evaluate(rest, std::cout, std::cerr);
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const auto dir = ec ? std::filesystem::path(argv[0]).parent_path() : self.parent_path();
  const std::string exe = (dir / ("sintonia-" + cmd)).string();
  std::vector<char*> av;
  std::string name = "sintonia-" + cmd;
  av.push_back(name.data());
  for (int i = 2; i < argc; ++i) av.push_back(argv[i]);
  av.push_back(nullptr);
  ::execv(exe.c_str(), av.data());
  std::cerr << "sintonia: unknown command '" << cmd << "' (no " << exe << ": " << std::strerror(errno) << ")\n";
  print_main_help(std::cerr);
  return kExitUnknownCommand;
}
