#pragma once
// The transport flags a test or benchmark gives the processes it starts: DDS Security from `dir`
// (made by deploy/security/sintonia-pki), or --insecure when `dir` is empty.
#include <string>
#include <vector>

namespace sintonia::testing {

inline std::vector<std::string> security_flags(const std::string& dir) {
  if (dir.empty()) return {"--insecure"};
  return {"--security", dir};
}

}  // namespace sintonia::testing
