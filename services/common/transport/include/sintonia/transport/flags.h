#pragma once
// The transport flags every daemon and tool accepts:
//   --vendor fast|cyclone|inproc   (default fast)
//   --domain N                     (0..232, default 0)
//   --partition NAME               (default "sintonia")
//   --dds-config FILE              (vendor XML; default: the loopback-only file in deploy/)
//   --security DIR                 (DDS Security material; fast and cyclone need it or --insecure)
//   --identity NAME                (this program's identity; default: config.identity when declared)
//   --insecure                     (without DDS Security, with a warning)
#include <string>
#include <vector>

#include "sintonia/transport/transport.h"

namespace CLI {
class App;
}

namespace sintonia::transport {

// Declares the transport flags on `app` (group "transport flags"), each setting its field of
// `config` (which must outlive the parse). A malformed value throws TransportError naming the flag,
// e.g. "--domain must be an integer in 0..232 (got '300')".
void add_transport_flags(CLI::App& app, Config& config);

// For the tools that read their other arguments themselves: removes the transport flags from
// `args` (the rest keep their order) and returns the config they describe. Throws TransportError
// naming the flag when a value is missing or malformed.
Config parse_transport_flags(std::vector<std::string>& args);

// The transport flags' lines of a help text, as add_transport_flags describes them.
std::string transport_flags_help();

}  // namespace sintonia::transport
