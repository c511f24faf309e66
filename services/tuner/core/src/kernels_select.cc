// Picks the kernel set of kernels.h this CPU runs, and prepares lane filters (generic code).
#include "kernels.h"

#include <cstring>

namespace sintonia::vrft::kernels {

namespace generic {
extern const Ops kOps;
}
#ifdef SINTONIA_KERNELS_X86
namespace avx2 {
extern const Ops kOps;
}
namespace avx512 {
extern const Ops kOps;
}
#endif

const Ops* ops_for(std::string_view isa) {
  if (isa == "generic") return &generic::kOps;
#ifdef SINTONIA_KERNELS_X86
  if (isa == "avx2" && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return &avx2::kOps;
  if (isa == "avx512" && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl"))
    return &avx512::kOps;
#endif
  return nullptr;
}

const Ops& ops() {
  static const Ops* const best = [] {
    for (const char* isa : {"avx512", "avx2"})
      if (const Ops* o = ops_for(isa)) return o;
    return &generic::kOps;
  }();
  return *best;
}

void prepare(LaneFilter& f, const double* b, const double* a, int n, long lane_len, double* g) {
  f = LaneFilter{};
  f.n = n;
  f.lane_len = lane_len;
  std::memcpy(f.b, b, sizeof(double) * static_cast<std::size_t>(n + 1));
  std::memcpy(f.a, a, sizeof(double) * static_cast<std::size_t>(n + 1));
  // With x = 0 the DF2T state evolves as s' = A s, A(i,0) = -a_{i+1}, A(i,i+1) = 1, and y = s_0:
  // the output at step t from the initial state is row 0 of A^t. M holds A^t, row-major.
  double m[kMaxOrder * kMaxOrder] = {}, next[kMaxOrder * kMaxOrder];
  for (int i = 0; i < n; ++i) m[i * n + i] = 1.0;
  for (long t = 0; t < lane_len; ++t) {
    for (int i = 0; i < n; ++i) g[t * n + i] = m[i];
    for (int i = 0; i < n; ++i)  // next = A m
      for (int j = 0; j < n; ++j) next[i * n + j] = -a[i + 1] * m[j] + (i + 1 < n ? m[(i + 1) * n + j] : 0.0);
    std::memcpy(m, next, sizeof(double) * static_cast<std::size_t>(n * n));
  }
  std::memcpy(f.lane_transition, m, sizeof(double) * static_cast<std::size_t>(n * n));  // A^lane_len
  f.g = g;
}

}  // namespace sintonia::vrft::kernels
