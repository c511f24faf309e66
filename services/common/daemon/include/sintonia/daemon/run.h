#pragma once
// The daemons' main: run() reads the transport flags and the service's own, prints --help and
// --version, installs the stop signals and runs the service, mapping what it throws to exit codes.
// A daemon's main.cc is then its flags, its configuration and its node.
#include <functional>
#include <string>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/transport/transport.h"

namespace sintonia::daemon {

struct Service {
  std::string program;      // "sintonia-tuner": --version's name and every error line's prefix
  std::string synopsis;     // the help's usage line after the program name
  std::string description;  // the help's text between the usage line and the flags
  // Declares the service's own flags; their callbacks throw std::invalid_argument naming the flag.
  std::function<void(CLI::App&)> flags;
  // After the flags are read: checks them together and reads the configuration (throws: exit 2).
  std::function<void()> configure;
  // With the stop signals installed: makes the transport of `transport` (its participant name
  // still to set), runs the node until stop_requested(), prints the READY/STOPPED lines. Returns
  // the exit code.
  std::function<int(transport::Config& transport)> serve;
};

// Exit codes: 0 after --help or --version, else what serve returns; 2 a bad flag, configure threw,
// or serve threw std::invalid_argument (a bad configuration found late); 1 serve threw anything
// else (a TransportError: the transport did not start). An error is one line through
// sintonia/log: "PROGRAM: what".
int run(const Service& service, int argc, char** argv);

}  // namespace sintonia::daemon
