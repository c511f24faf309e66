#include "cyclone/cyclone_transport.h"
#include "fast/fast_transport.h"
#include <iostream>

#include "sintonia/transport/inproc_transport.h"
#include "sintonia/transport/sender.h"
#include "sintonia/transport/transport.h"

namespace sintonia::transport {

std::unique_ptr<Transport> make_transport(const Config& config) {
  if (config.domain_id < 0 || config.domain_id > kMaxDomainId) {
    throw TransportError("domain id must be in 0.." + std::to_string(kMaxDomainId) + " (got " +
                         std::to_string(config.domain_id) + ")");
  }
  if (config.partition.empty()) throw TransportError("partition must not be empty");
  if (!valid_identity(config.identity)) {
    throw TransportError("identity '" + config.identity +
                         "' must be ROLE or ROLE-INSTANCE: lowercase letters and digits joined by '-', at most " +
                         std::to_string(kMaxIdentityLength) + " characters");
  }
  if (config.backend != Backend::kInproc) {
    if (config.insecure && !config.security_dir.empty()) {
      throw TransportError("--security and --insecure exclude each other");
    }
    if (!config.insecure && config.security_dir.empty()) {
      throw TransportError(
          "no DDS Security material: give --security DIR (made by deploy/security/sintonia-pki), or --insecure to "
          "run without authentication, access control or encryption");
    }
    if (config.insecure) {
      std::cerr << "warning: DDS Security is off (--insecure): anyone on domain " << config.domain_id
                << " can read every loop and change gains as any identity\n";
    }
  }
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
