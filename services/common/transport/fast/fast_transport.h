#pragma once
// Fast DDS 2.9 backend.
#include <memory>

#include "sintonia/transport/transport.h"

namespace sintonia::transport {

// `config.vendor_config` must name a Fast DDS XML profile file with a participant profile named
// "sintonia". Throws TransportError naming the file or setting on failure.
std::unique_ptr<Transport> make_fast_transport(const Config& config);

}  // namespace sintonia::transport
