#pragma once
// The transport flags every daemon and tool accepts:
//   --vendor fast|cyclone|inproc   (default fast)
//   --domain N                     (0..232, default 0)
//   --partition NAME               (default "sintonia")
//   --dds-config FILE              (vendor XML; default: the loopback-only file in deploy/)
#include <string>
#include <vector>

#include "sintonia/transport/transport.h"

namespace sintonia::transport {

// Removes the transport flags from `args` and returns the config they describe. Throws
// TransportError naming the flag when a value is missing or malformed.
Config parse_transport_flags(std::vector<std::string>& args);

inline constexpr const char* kTransportFlagsHelp =
    "  --vendor fast|cyclone|inproc  DDS implementation (default fast)\n"
    "  --domain N                    DDS domain id, 0..232 (default 0)\n"
    "  --partition NAME              DDS partition (default sintonia)\n"
    "  --dds-config FILE             vendor XML file (default: loopback-only file in deploy/)\n";

}  // namespace sintonia::transport
