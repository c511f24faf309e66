#include "sintonia/transport/flags.h"

#include <charconv>
#include <iostream>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/transport/sender.h"

namespace sintonia::transport {

void add_transport_flags(CLI::App& app, Config& config) {
  const std::string group = "transport flags";
  app.add_option_function<std::string>(
         "--vendor", [&config](const std::string& v) { config.backend = parse_backend(v); },
         "DDS implementation: fast, cyclone or inproc (default fast)")
      ->type_name("fast|cyclone|inproc")
      ->group(group);
  app.add_option_function<std::string>(
         "--domain",
         [&config](const std::string& v) {
           int id = -1;
           const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), id);
           if (ec != std::errc() || end != v.data() + v.size() || id < 0 || id > kMaxDomainId) {
             throw TransportError("--domain must be an integer in 0.." + std::to_string(kMaxDomainId) + " (got '" + v +
                                  "')");
           }
           config.domain_id = id;
         },
         "DDS domain id, 0.." + std::to_string(kMaxDomainId) + " (default 0)")
      ->type_name("N")
      ->group(group);
  app.add_option_function<std::string>(
         "--partition",
         [&config](const std::string& v) {
           if (v.empty()) throw TransportError("--partition must not be empty");
           config.partition = v;
         },
         "DDS partition (default sintonia)")
      ->type_name("NAME")
      ->group(group);
  app.add_option("--dds-config", config.vendor_config, "vendor XML file (default: loopback-only file in deploy/)")
      ->type_name("FILE")
      ->group(group);
  app.add_option("--security", config.security_dir,
                 "DDS Security material (deploy/security/sintonia-pki); required unless --insecure")
      ->type_name("DIR")
      ->group(group);
  app.add_option_function<std::string>(
         "--identity",
         [&config](const std::string& v) {
           if (!valid_identity(v)) {
             throw TransportError("--identity must be ROLE or ROLE-INSTANCE, lowercase letters and digits joined by "
                                  "'-' (got '" + v + "')");
           }
           config.identity = v;
         },
         "who this program is: its certificate in DIR/identities/, and the sender of its requests (default " +
             config.identity + ")")
      ->type_name("NAME")
      ->group(group);
  app.add_flag("--insecure", config.insecure, "run without DDS Security: anyone on the domain is trusted (warns)")
      ->group(group);
}

Config parse_transport_flags(std::vector<std::string>& args) {
  Config config;
  CLI::App app;
  app.set_help_flag();  // --help is the tool's
  app.allow_extras();
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  add_transport_flags(app, config);
  try {
    std::vector<std::string> rest;
    cli_args::parse_known(app, args, std::cout, rest);  // the app has no --help: nothing is printed
    args = std::move(rest);
  } catch (const std::invalid_argument& e) {
    throw TransportError(e.what());
  }
  return config;
}

std::string transport_flags_help() {
  Config unused;
  CLI::App app;
  add_transport_flags(app, unused);
  CLI::Formatter f;
  f.column_width(30);
  return f.make_groups(&app, CLI::AppFormatMode::Normal);
}

}  // namespace sintonia::transport
