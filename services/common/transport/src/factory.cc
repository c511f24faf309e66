#include "cyclone/cyclone_transport.h"
#include "fast/fast_transport.h"
#include "sintonia/transport/inproc_transport.h"
#include "sintonia/transport/transport.h"

namespace sintonia::transport {

std::unique_ptr<Transport> make_transport(const Config& config) {
  if (config.domain_id < 0 || config.domain_id > kMaxDomainId) {
    throw TransportError("domain id must be in 0.." + std::to_string(kMaxDomainId) + " (got " +
                         std::to_string(config.domain_id) + ")");
  }
  if (config.partition.empty()) throw TransportError("partition must not be empty");
  Config c = config;
  switch (config.backend) {
    case Backend::kInproc:
      return make_inproc_transport(c);
    case Backend::kFast:
      if (c.vendor_config.empty()) c.vendor_config = SINTONIA_DEPLOY_DIR "/fastdds_loopback.xml";
      return make_fast_transport(c);
    case Backend::kCyclone:
      if (c.vendor_config.empty()) c.vendor_config = SINTONIA_DEPLOY_DIR "/cyclonedds_loopback.xml";
      return make_cyclone_transport(c);
  }
  throw TransportError("unknown backend");
}

}  // namespace sintonia::transport
