#include "sintonia/transport/sender.h"

namespace sintonia::transport {
namespace {
constexpr std::string_view kFrom = ".from.";
bool lower_or_digit(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); }
}  // namespace

bool valid_identity(std::string_view name) {
  if (name.empty() || name.size() > kMaxIdentityLength || !(name[0] >= 'a' && name[0] <= 'z')) return false;
  bool after_dash = false;
  for (char c : name) {
    if (c == '-') {
      if (after_dash) return false;
      after_dash = true;
    } else if (lower_or_digit(c)) {
      after_dash = false;
    } else {
      return false;
    }
  }
  return !after_dash;
}

std::string role_of(const std::string& identity) { return identity.substr(0, identity.find('-')); }

std::string sender_partition(const std::string& base, const std::string& identity) {
  return base + std::string(kFrom) + identity;
}

std::string senders_partition(const std::string& base) { return base + std::string(kFrom) + "*"; }

std::optional<std::string> sender_of(const std::string& base, std::string_view partition) {
  const std::string prefix = base + std::string(kFrom);
  if (partition.substr(0, prefix.size()) != prefix) return std::nullopt;
  const std::string_view name = partition.substr(prefix.size());
  if (!valid_identity(name)) return std::nullopt;
  return std::string(name);
}

}  // namespace sintonia::transport
