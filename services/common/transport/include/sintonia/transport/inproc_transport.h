#pragma once
// In-process backend for unit tests of pure logic: one bus per (domain id, partition) in this
// process; delivery is synchronous on the writer's thread; state topics replay the last sample per key
// to late joiners. It does no serialisation and no networking.
#include <memory>

#include "sintonia/transport/transport.h"

namespace sintonia::transport {

std::unique_ptr<Transport> make_inproc_transport(const Config& config);

}  // namespace sintonia::transport
