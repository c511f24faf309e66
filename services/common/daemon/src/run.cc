#include "sintonia/daemon/run.h"

#include <iostream>
#include <stdexcept>

#include "sintonia/daemon/daemon.h"
#include "sintonia/log/log.h"
#include "sintonia/transport/flags.h"

namespace sintonia::daemon {

int run(const Service& service, int argc, char** argv) {
  const auto fail = [&](const std::exception& e, int code) {
    log::error(service.program + ": " + e.what());
    return code;
  };
  transport::Config tconfig;
  // A daemon's identity is its role by default: "sintonia-tuner" is "tuner" (deploy/security).
  const std::string prefix = "sintonia-";
  if (service.program.rfind(prefix, 0) == 0) tconfig.identity = service.program.substr(prefix.size());
  try {
    CLI::App app(service.description, service.program);
    cli_args::describe(app, service.program, service.synopsis);
    service.flags(app);
    transport::add_transport_flags(app, tconfig);
    if (cli_args::parse(app, cli_args::args_of(argc, argv), cli_args::kFlagWording, std::cout) ==
        cli_args::Parsed::kPrinted) {
      return 0;
    }
    service.configure();
  } catch (const std::exception& e) {
    return fail(e, 2);
  }
  install_stop_signals();
  try {
    return service.serve(tconfig);
  } catch (const std::invalid_argument& e) {
    return fail(e, 2);
  } catch (const std::exception& e) {
    return fail(e, 1);
  }
}

}  // namespace sintonia::daemon
