#pragma once
// Remembers which wire type each topic carries in this process, so that a second writer or reader
// with another type fails with a clear message instead of silently never matching.
#include <map>
#include <mutex>
#include <string>

#include "sintonia/transport/transport.h"

namespace sintonia::transport {

class TopicRegistry {
 public:
  // Throws TransportError when `spec.name` was already used with another type or QoS class.
  void check(const TopicSpec& spec);

 private:
  struct Entry {
    std::string_view type_name;
    QosClass qos;
  };
  std::mutex mutex_;
  std::map<std::string, Entry> topics_;
};

}  // namespace sintonia::transport
