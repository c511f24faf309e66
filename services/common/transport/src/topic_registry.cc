#include "sintonia/transport/topic_registry.h"

namespace sintonia::transport {

void TopicRegistry::check(const TopicSpec& spec) {
  if (spec.ops == nullptr) throw TransportError("topic '" + spec.name + "': no wire type given");
  if (spec.name.empty()) throw TransportError("topic name must not be empty");
  std::lock_guard lock(mutex_);
  auto [it, inserted] = topics_.try_emplace(spec.name, Entry{spec.ops->type_name, spec.qos});
  if (inserted) return;
  if (it->second.type_name != spec.ops->type_name) {
    throw TransportError("type mismatch on topic '" + spec.name + "': it carries " +
                         std::string(it->second.type_name) + ", not " + std::string(spec.ops->type_name));
  }
  if (it->second.qos != spec.qos) {
    throw TransportError("QoS mismatch on topic '" + spec.name + "': it is " +
                         std::string(to_string(it->second.qos)) + ", not " +
                         std::string(to_string(spec.qos)));
  }
}

}  // namespace sintonia::transport
