#pragma once
// Cyclone DDS 0.10 backend (C API).
#include <memory>

#include "sintonia/transport/transport.h"

namespace sintonia::transport {

// `config.vendor_config` must name a Cyclone DDS XML configuration file. One Cyclone domain is
// created per domain id in a process; later transports on the same id share the first one's
// configuration. Throws TransportError naming the file or setting on failure.
std::unique_ptr<Transport> make_cyclone_transport(const Config& config);

}  // namespace sintonia::transport
