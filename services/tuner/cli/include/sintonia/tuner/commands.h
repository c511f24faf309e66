#pragma once
// The offline commands `sintonia design` and `sintonia evaluate` (the programs sintonia-design
// and sintonia-evaluate), as functions testable without a process.
//
// Exit codes (documented in services/tuner/README.md):
//   0  success
//   1  design failed or was rejected (status != ok; the reason is printed)
//   2  usage or input error (bad flag, spec, data file, invalid value: the message names the field)
//   3  evaluate: the closed loop diverged
//   4  internal error (unexpected exception)
#include <ostream>
#include <string>
#include <vector>

namespace sintonia::tuner {

constexpr int kExitOk = 0;
constexpr int kExitDesignFailed = 1;
constexpr int kExitUsage = 2;
constexpr int kExitDiverged = 3;
constexpr int kExitInternal = 4;

int cmd_design(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int cmd_evaluate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace sintonia::tuner
