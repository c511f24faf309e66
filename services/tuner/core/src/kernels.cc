// Compiled once per instruction set, with SINTONIA_KERNEL_ISA naming it (see kernels.h and
// CMakeLists.txt). Everything here is in an ISA-named namespace and uses only builtins, so no
// function compiled for AVX-512 can be linked in place of the generic one.
#include "kernels.h"

#ifndef SINTONIA_KERNEL_ISA
#error "SINTONIA_KERNEL_ISA must name the instruction set"
#endif

namespace sintonia::vrft::kernels::SINTONIA_KERNEL_ISA {
namespace {

// Eight doubles: one zmm register with AVX-512, two ymm with AVX2, four xmm otherwise.
using V = double __attribute__((vector_size(64)));
using Idx = long long __attribute__((vector_size(64)));

#define SINTONIA_INLINE inline __attribute__((always_inline))

SINTONIA_INLINE V load(const double* p) {
  V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
SINTONIA_INLINE void store(double* p, V v) { __builtin_memcpy(p, &v, sizeof v); }
SINTONIA_INLINE V splat(double x) { return V{} + x; }
SINTONIA_INLINE double hsum(V v) {
  return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7]));
}

// ---------------------------------------------------------------------------------------------
// QR update. For reflector k: sigma = ||x_k||^2 over the block, a = R(k,k); H maps (a, x_k) to
// (beta, 0) with beta = -sign(a) sqrt(a^2 + sigma). Each trailing column j gets
// w = R(k,j) + x_k.b_j / (a - beta); R(k,j) -= tau w; b_j -= tau w / (a - beta) x_k, and the dot
// x_{k+1}.b_j that reflector k+1 needs is taken in the same pass, while b_j is in a register.

// Returns the coefficients of reflector k (0 for every column when x_k is zero: H = I).
inline void reflector(int k, int c, double* r, long ldr, const double* dots, double* coef) {
  const double sigma = dots[k];
  if (!(sigma > 0.0)) {
    for (int j = k + 1; j < c; ++j) coef[j] = 0.0;
    return;
  }
  const double a = r[k + k * ldr];
  const double beta = -__builtin_copysign(__builtin_sqrt(a * a + sigma), a);
  const double inv = 1.0 / (a - beta);
  const double tau = (beta - a) / beta;
  r[k + k * ldr] = beta;
  for (int j = k + 1; j < c; ++j) {
    const double w = r[k + j * ldr] + inv * dots[j];
    r[k + j * ldr] -= tau * w;
    coef[j] = tau * w * inv;
  }
}

// Reflector K's update of the trailing columns, and the dots reflector K+1 needs.
template <int C, int K>
SINTONIA_INLINE void qr_rows(const double* const* src, double* const* dst, long m, const double* coef,
                             double* dots) {
  constexpr int J = C - K - 1;
  const double* const x = K == 0 ? src[0] : dst[K];
  const double* in[J];
  double* out[J];
  V cv[J], acc[J], acc2[J];
  for (int j = 0; j < J; ++j) {
    in[j] = K == 0 ? src[K + 1 + j] : dst[K + 1 + j];
    out[j] = dst[K + 1 + j];
    cv[j] = splat(coef[K + 1 + j]);
    acc[j] = V{};
    acc2[j] = V{};
  }
  long i = 0;
  // Short passes (the last reflectors) take two rows of vectors per iteration with two sets of
  // accumulators: their dot products are latency-bound chains otherwise. Long ones have enough
  // independent work, and twice the registers would spill.
  if constexpr (J <= 3)
    for (; i + 2 * kLanes <= m; i += 2 * kLanes) {
      const V xv = load(x + i), xw = load(x + i + kLanes);
      V b[J], e[J];
#pragma GCC unroll 16
      for (int j = 0; j < J; ++j) {
        b[j] = load(in[j] + i) - cv[j] * xv;
        e[j] = load(in[j] + i + kLanes) - cv[j] * xw;
        store(out[j] + i, b[j]);
        store(out[j] + i + kLanes, e[j]);
      }
#pragma GCC unroll 16
      for (int j = 0; j < J; ++j) {
        acc[j] += b[0] * b[j];
        acc2[j] += e[0] * e[j];
      }
    }
  for (; i + kLanes <= m; i += kLanes) {
    const V xv = load(x + i);
    V b[J];
#pragma GCC unroll 16
    for (int j = 0; j < J; ++j) {
      b[j] = load(in[j] + i) - cv[j] * xv;
      store(out[j] + i, b[j]);
    }
#pragma GCC unroll 16
    for (int j = 0; j < J; ++j) acc[j] += b[0] * b[j];
  }
  double tail[J] = {};
  for (; i < m; ++i) {
    double b[J];
    for (int j = 0; j < J; ++j) {
      b[j] = in[j][i] - coef[K + 1 + j] * x[i];
      out[j][i] = b[j];
    }
    for (int j = 0; j < J; ++j) tail[j] += b[0] * b[j];
  }
  for (int j = 0; j < J; ++j) dots[K + 1 + j] = hsum(acc[j] + acc2[j]) + tail[j];
}

template <int C, int K>
SINTONIA_INLINE void qr_pass(double* r, long ldr, const double* const* src, double* const* dst, long m,
                             double* dots) {
  if constexpr (K < C) {
    double coef[C];
    reflector(K, C, r, ldr, dots, coef);
    if constexpr (K + 1 < C) {
      qr_rows<C, K>(src, dst, m, coef, dots);
      qr_pass<C, K + 1>(r, ldr, src, dst, m, dots);
    }
  }
}

template <int C>
void qr_fixed(double* r, long ldr, const double* const* src, double* const* dst, long m) {
  V acc[C] = {}, acc2[C] = {};
  long i = 0;
  for (; i + 2 * kLanes <= m; i += 2 * kLanes) {
    const V x0 = load(src[0] + i), x1 = load(src[0] + i + kLanes);
#pragma GCC unroll 16
    for (int j = 0; j < C; ++j) {
      acc[j] += x0 * load(src[j] + i);
      acc2[j] += x1 * load(src[j] + i + kLanes);
    }
  }
  for (; i + kLanes <= m; i += kLanes) {
    const V x0 = load(src[0] + i);
#pragma GCC unroll 16
    for (int j = 0; j < C; ++j) acc[j] += x0 * load(src[j] + i);
  }
  double tail[C] = {};
  for (; i < m; ++i)
    for (int j = 0; j < C; ++j) tail[j] += src[0][i] * src[j][i];
  double dots[C];
  for (int j = 0; j < C; ++j) dots[j] = hsum(acc[j] + acc2[j]) + tail[j];
  qr_pass<C, 0>(r, ldr, src, dst, m, dots);
}

// Any width (more columns than the unrolled versions): the same arithmetic, one column at a time.
void qr_any(int c, double* r, long ldr, const double* const* src, double* const* dst, long m, double* work) {
  double* const dots = work;
  double* const coef = work + c;
  for (int j = 0; j < c; ++j) {
    double s = 0.0;
    for (long i = 0; i < m; ++i) s += src[0][i] * src[j][i];
    dots[j] = s;
  }
  for (int k = 0; k < c; ++k) {
    reflector(k, c, r, ldr, dots, coef);
    if (k + 1 == c) break;
    const double* x = k == 0 ? src[0] : dst[k];
    const double* next = dst[k + 1];
    for (int j = k + 1; j < c; ++j) {
      const double* in = k == 0 ? src[j] : dst[j];
      double* out = dst[j];
      double s = 0.0;
      for (long i = 0; i < m; ++i) {
        out[i] = in[i] - coef[j] * x[i];
        s += next[i] * out[i];
      }
      dots[j] = s;
    }
  }
}

void qr_update(int c, double* r, long ldr, const double* const* src, double* const* dst, long m, double* work) {
  switch (c) {
    case 1: qr_fixed<1>(r, ldr, src, dst, m); return;
    case 2: qr_fixed<2>(r, ldr, src, dst, m); return;
    case 3: qr_fixed<3>(r, ldr, src, dst, m); return;
    case 4: qr_fixed<4>(r, ldr, src, dst, m); return;
    case 5: qr_fixed<5>(r, ldr, src, dst, m); return;
    case 6: qr_fixed<6>(r, ldr, src, dst, m); return;
    case 7: qr_fixed<7>(r, ldr, src, dst, m); return;
    case 8: qr_fixed<8>(r, ldr, src, dst, m); return;
    case 9: qr_fixed<9>(r, ldr, src, dst, m); return;
    case 10: qr_fixed<10>(r, ldr, src, dst, m); return;
    case 11: qr_fixed<11>(r, ldr, src, dst, m); return;
    case 12: qr_fixed<12>(r, ldr, src, dst, m); return;
    case 13: qr_fixed<13>(r, ldr, src, dst, m); return;
    default: qr_any(c, r, ldr, src, dst, m, work);
  }
}

// ---------------------------------------------------------------------------------------------
// Lane-parallel filtering. A tile is kLanes x kLanes: row c holds kLanes consecutive samples of
// lane c; transposed, row t holds step t of every lane, so one vector step advances all lanes.

SINTONIA_INLINE void transpose(V m[kLanes]) {
  V t[kLanes], u[kLanes];
  for (int i = 0; i < 4; ++i) {
    t[2 * i] = __builtin_shuffle(m[2 * i], m[2 * i + 1], Idx{0, 8, 2, 10, 4, 12, 6, 14});
    t[2 * i + 1] = __builtin_shuffle(m[2 * i], m[2 * i + 1], Idx{1, 9, 3, 11, 5, 13, 7, 15});
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      u[4 * i + j] = __builtin_shuffle(t[4 * i + j], t[4 * i + j + 2], Idx{0, 1, 8, 9, 4, 5, 12, 13});
      u[4 * i + j + 2] = __builtin_shuffle(t[4 * i + j], t[4 * i + j + 2], Idx{2, 3, 10, 11, 6, 7, 14, 15});
    }
  for (int j = 0; j < 4; ++j) {
    m[j] = __builtin_shuffle(u[j], u[j + 4], Idx{0, 1, 2, 3, 8, 9, 10, 11});
    m[j + 4] = __builtin_shuffle(u[j], u[j + 4], Idx{4, 5, 6, 7, 12, 13, 14, 15});
  }
}

template <int N>
struct Lanes {
  V b[N + 1], a[N + 1], s[N];
  explicit Lanes(const LaneFilter& f) {
    for (int i = 0; i <= N; ++i) {
      b[i] = splat(f.b[i]);
      a[i] = splat(f.a[i]);
    }
    for (int i = 0; i < N; ++i) {
      s[i] = V{};
      s[i][0] = f.s[i];  // lane 0 starts from the true state, the others from rest
    }
  }
  SINTONIA_INLINE V step(V x) {
    const V y = b[0] * x + s[0];
    for (int i = 0; i + 1 < N; ++i) s[i] = s[i + 1] + b[i + 1] * x - a[i + 1] * y;
    s[N - 1] = b[N] * x - a[N] * y;
    return y;
  }
  // Chains the lanes: lane c's true initial state is lane c-1's true final state. Sets init[i]
  // (lane c: lane c's initial state i, lane 0: zero, already included) and f.s (lane 7's final).
  void chain(LaneFilter& f, V init[N]) const {
    double state[N];
    for (int i = 0; i < N; ++i) {
      state[i] = s[i][0];
      init[i] = V{};
    }
    for (int c = 1; c < kLanes; ++c) {
      double next[N];
      for (int i = 0; i < N; ++i) {
        init[i][c] = state[i];
        double v = s[i][c];
        for (int j = 0; j < N; ++j) v += f.lane_transition[i * N + j] * state[j];
        next[i] = v;
      }
      for (int i = 0; i < N; ++i) state[i] = next[i];
    }
    for (int i = 0; i < N; ++i) f.s[i] = state[i];
  }
};

template <int N1, int N2>
bool pair_fixed(LaneFilter& f, const double* x1, double* y1, LaneFilter& h, const double* x2, double* y2,
                double* scratch) {
  const long len = f.lane_len;
  double* const t1 = scratch;
  double* const t2 = scratch + kLanes * len;
  Lanes<N1> lf(f);
  Lanes<N2> lh(h);
  V finite[2] = {};
  for (long t = 0; t < len; t += kLanes) {
    V a[kLanes], b[kLanes];
#pragma GCC unroll 8
    for (int c = 0; c < kLanes; ++c) {
      a[c] = load(x1 + c * len + t);
      b[c] = load(x2 + c * len + t);
    }
#pragma GCC unroll 8
    for (int c = 0; c < kLanes; c += 2) {
      finite[0] += (a[c] + a[c + 1]) * 0.0;  // NaN in some lane iff some sample is NaN or Inf
      finite[1] += (b[c] + b[c + 1]) * 0.0;
    }
    transpose(a);
    transpose(b);
#pragma GCC unroll 8
    for (int s = 0; s < kLanes; ++s) {
      store(t1 + (t + s) * kLanes, lf.step(a[s]));
      store(t2 + (t + s) * kLanes, lh.step(b[s]));
    }
  }
  const V bad = finite[0] + finite[1];
  for (int c = 0; c < kLanes; ++c)
    if (bad[c] != 0.0) return false;
  V i1[N1], i2[N2];
  lf.chain(f, i1);
  lh.chain(h, i2);
  for (long t = 0; t < len; t += kLanes) {
    V a[kLanes], b[kLanes];
#pragma GCC unroll 8
    for (int s = 0; s < kLanes; ++s) {
      a[s] = load(t1 + (t + s) * kLanes);
      b[s] = load(t2 + (t + s) * kLanes);
      const double* g1 = f.g + (t + s) * N1;
      const double* g2 = h.g + (t + s) * N2;
      for (int i = 0; i < N1; ++i) a[s] += g1[i] * i1[i];
      for (int i = 0; i < N2; ++i) b[s] += g2[i] * i2[i];
    }
    transpose(a);
    transpose(b);
#pragma GCC unroll 8
    for (int c = 0; c < kLanes; ++c) {
      store(y1 + c * len + t, a[c]);
      store(y2 + c * len + t, b[c]);
    }
  }
  return true;
}

template <int N1>
bool pair_first(LaneFilter& f, const double* x1, double* y1, LaneFilter& h, const double* x2, double* y2,
                double* scratch) {
  switch (h.n) {
    case 1: return pair_fixed<N1, 1>(f, x1, y1, h, x2, y2, scratch);
    case 2: return pair_fixed<N1, 2>(f, x1, y1, h, x2, y2, scratch);
    case 3: return pair_fixed<N1, 3>(f, x1, y1, h, x2, y2, scratch);
    default: return pair_fixed<N1, 4>(f, x1, y1, h, x2, y2, scratch);
  }
}

bool filter_pair(LaneFilter& f, const double* x1, double* y1, LaneFilter& h, const double* x2, double* y2,
                 double* scratch) {
  switch (f.n) {
    case 1: return pair_first<1>(f, x1, y1, h, x2, y2, scratch);
    case 2: return pair_first<2>(f, x1, y1, h, x2, y2, scratch);
    case 3: return pair_first<3>(f, x1, y1, h, x2, y2, scratch);
    default: return pair_first<4>(f, x1, y1, h, x2, y2, scratch);
  }
}

bool all_finite(const double* x, long n) {
  V acc[4] = {};  // x * 0 is NaN exactly when x is NaN or infinite
  long i = 0;
  for (; i + 4 * kLanes <= n; i += 4 * kLanes)
    for (int j = 0; j < 4; ++j) acc[j] += load(x + i + j * kLanes) * 0.0;
  double tail = 0.0;
  for (; i < n; ++i) tail += x[i] * 0.0;
  const V sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
  return hsum(sum) + tail == 0.0;
}

}  // namespace

#define SINTONIA_STR2(x) #x
#define SINTONIA_STR(x) SINTONIA_STR2(x)
extern const Ops kOps{SINTONIA_STR(SINTONIA_KERNEL_ISA), qr_update, filter_pair, all_finite};

}  // namespace sintonia::vrft::kernels::SINTONIA_KERNEL_ISA
