#pragma once
// Who may change a loop while a job tunes it (the controller enforces it: LoopHost).
//
// A command names its job (job_id, empty for none) and the time (now_ns, any monotonic clock the
// caller keeps). While a job's lease runs, stage, commit, discard, lease and experiment starts of
// anyone else are refused kBusy naming the job; a rollback without a job id (an operator's) is
// carried out and breaks the lease, and the job whose lease was broken is refused from then on.
// A command of the holder renews its lease for lease_s from now_ns.
#include <cstdint>
#include <string>

namespace sintonia::controller {

// The longest lease a command may ask for (s): the longest experiment (3600 s) with its settle.
inline constexpr double kMaxLeaseS = 7200.0;

struct LeaseClaim {
  std::string job_id;
  double lease_s = 0.0;        // with job_id: (0, kMaxLeaseS]
  std::int64_t now_ns = 0;
};

}  // namespace sintonia::controller
