#pragma once
// Who sent a request. A request is written in the partition "<base>.from.<identity>" (base: the
// configured partition). Secured, the permissions of an identity let it publish requests only in
// partitions matching "*.from.<its name>" (deploy/security/roles.conf), so the partition a request
// arrived on proves its sender; the message's own requester field is never trusted. Identity names
// are ROLE or ROLE-INSTANCE, lowercase letters and digits joined by '-', no dots, at most 64
// characters: a name cannot end another's partition pattern.
#include <optional>
#include <string>
#include <string_view>

namespace sintonia::transport {

inline constexpr std::size_t kMaxIdentityLength = 64;

// Whether `name` is a well-formed identity name.
bool valid_identity(std::string_view name);

// The role of an identity: its name up to the first '-' ("operator-alice" is an operator).
std::string role_of(const std::string& identity);

// The partition `identity` writes its requests in.
std::string sender_partition(const std::string& base, const std::string& identity);
// The partition pattern a request reader subscribes to: every sender's.
std::string senders_partition(const std::string& base);
// The identity whose partition `partition` is, or nullopt when it is not one of base's sender
// partitions (another base, a pattern, a malformed name).
std::optional<std::string> sender_of(const std::string& base, std::string_view partition);

}  // namespace sintonia::transport
