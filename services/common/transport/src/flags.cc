#include "sintonia/transport/flags.h"

#include <charconv>

namespace sintonia::transport {

Config parse_transport_flags(std::vector<std::string>& args) {
  Config config;
  std::vector<std::string> rest;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& flag = args[i];
    if (flag != "--vendor" && flag != "--domain" && flag != "--partition" && flag != "--dds-config") {
      rest.push_back(flag);
      continue;
    }
    if (i + 1 >= args.size()) throw TransportError(flag + " needs a value");
    const std::string& value = args[++i];
    if (flag == "--vendor") {
      config.backend = parse_backend(value);
    } else if (flag == "--domain") {
      int id = -1;
      auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), id);
      if (ec != std::errc() || end != value.data() + value.size() || id < 0 || id > kMaxDomainId) {
        throw TransportError("--domain must be an integer in 0.." + std::to_string(kMaxDomainId) +
                             " (got '" + value + "')");
      }
      config.domain_id = id;
    } else if (flag == "--partition") {
      if (value.empty()) throw TransportError("--partition must not be empty");
      config.partition = value;
    } else {
      config.vendor_config = value;
    }
  }
  args = std::move(rest);
  return config;
}

}  // namespace sintonia::transport
