#include "sintonia/transport/transport.h"

namespace sintonia::transport {

std::string_view to_string(QosClass qos) {
  switch (qos) {
    case QosClass::kState: return "state";
    case QosClass::kStreamReliable: return "stream-reliable";
    case QosClass::kStreamBestEffort: return "stream-best-effort";
    case QosClass::kCommand: return "command";
    case QosClass::kReply: return "reply";
  }
  return "?";
}

std::string_view to_string(Backend backend) {
  switch (backend) {
    case Backend::kInproc: return "inproc";
    case Backend::kFast: return "fast";
    case Backend::kCyclone: return "cyclone";
  }
  return "?";
}

Backend parse_backend(std::string_view name) {
  if (name == "fast") return Backend::kFast;
  if (name == "cyclone") return Backend::kCyclone;
  if (name == "inproc") return Backend::kInproc;
  throw TransportError("vendor must be one of fast, cyclone, inproc (got '" + std::string(name) + "')");
}

}  // namespace sintonia::transport
