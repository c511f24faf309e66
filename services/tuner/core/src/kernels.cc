// Compiled once per instruction set, with SINTONIA_KERNEL_ISA naming it (see kernels.h and
// CMakeLists.txt). Everything here is in an ISA-named namespace and uses only builtins, so no
// function compiled for AVX-512 can be linked in place of the generic one.
#include "kernels.h"

#include <type_traits>
#include <vector>

#if !defined(SINTONIA_KERNEL_ISA) || !defined(SINTONIA_KERNEL_LANES)
#error "SINTONIA_KERNEL_ISA must name the instruction set and SINTONIA_KERNEL_LANES its doubles per vector"
#endif

namespace sintonia::vrft::kernels::SINTONIA_KERNEL_ISA {
namespace {

// One register of the instruction set: 8 doubles (AVX-512), 4 (AVX2) or 2 (SSE2, NEON), for the QR.
// The lane filters use at most 4 lanes: an 8 x 8 transpose does not fit the registers with the rest.
constexpr int kLanes = SINTONIA_KERNEL_LANES;
using V = double __attribute__((vector_size(8 * kLanes)));

#define SINTONIA_INLINE inline __attribute__((always_inline))

template <class T = V>
SINTONIA_INLINE T load(const double* p) {
  T v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
SINTONIA_INLINE void store(double* p, T v) { __builtin_memcpy(p, &v, sizeof v); }
SINTONIA_INLINE V splat(double x) { return V{} + x; }
SINTONIA_INLINE double hsum(V v) {
  double s = 0.0;
  for (int i = 0; i < kLanes; ++i) s += v[i];
  return s;
}

// The block updates are unrolled for c = 1..kUnrolled columns: fixed(std::integral_constant<int, c>)
// runs for those, any() for wider blocks.
constexpr int kUnrolled = 13;
template <int C = 1, class Fixed, class Any>
SINTONIA_INLINE auto by_width(int c, Fixed fixed, Any any) {
  if constexpr (C > kUnrolled) {
    return any();
  } else {
    if (c == C) return fixed(std::integral_constant<int, C>{});
    return by_width<C + 1>(c, fixed, any);
  }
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
    // A NaN sum (columns that overflowed to Inf in the filters) poisons R instead of being taken
    // for a zero column, so that the engine reports the data (run_engine checks R at the end).
    if (sigma != sigma) r[k + k * ldr] = sigma;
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

// Reflector K's update of the trailing columns K+1+G0 .. K+G0+GN, and the dots reflector K+1
// needs (x_{K+1} . b_j, where x_{K+1} is the updated column K+1: computed here when G0 = 0, read
// back after the first group otherwise).
template <int C, int K, int G0, int GN>
SINTONIA_INLINE void qr_rows(const double* const* src, double* const* dst, long m, const double* coef,
                             double* dots) {
  constexpr int J = GN;
  constexpr int J0 = K + 1 + G0;  // first column of the group
  const double* const x = K == 0 ? src[0] : dst[K];
  const double* const next = dst[K + 1];
  const double* in[J];
  double* out[J];
  V cv[J], acc[J], acc2[J];
  for (int j = 0; j < J; ++j) {
    in[j] = K == 0 ? src[J0 + j] : dst[J0 + j];
    out[j] = dst[J0 + j];
    cv[j] = splat(coef[J0 + j]);
    acc[j] = V{};
    acc2[j] = V{};
  }
  long i = 0;
  // Short passes (the last reflectors) take two rows of vectors per iteration with two sets of
  // accumulators: their dot products are latency-bound chains otherwise. Long ones have enough
  // independent work, and twice the registers would spill.
  if constexpr (G0 == 0 && J <= 3)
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
    const V nv = G0 == 0 ? b[0] : load(next + i);
#pragma GCC unroll 16
    for (int j = 0; j < J; ++j) acc[j] += nv * b[j];
  }
  double tail[J] = {};
  for (; i < m; ++i) {
    double b[J];
    for (int j = 0; j < J; ++j) {
      b[j] = in[j][i] - coef[J0 + j] * x[i];
      out[j][i] = b[j];
    }
    for (int j = 0; j < J; ++j) tail[j] += next[i] * b[j];
  }
  for (int j = 0; j < J; ++j) dots[J0 + j] = hsum(acc[j] + acc2[j]) + tail[j];
}

// Groups of at most 6 trailing columns per pass over the rows: more would not fit the registers.
template <int C, int K, int G0>
SINTONIA_INLINE void qr_groups(const double* const* src, double* const* dst, long m, const double* coef,
                               double* dots) {
  constexpr int left = C - K - 1 - G0;
  if constexpr (left > 0) {
    constexpr int GN = left < 6 ? left : 6;
    qr_rows<C, K, G0, GN>(src, dst, m, coef, dots);
    qr_groups<C, K, G0 + GN>(src, dst, m, coef, dots);
  }
}

template <int C, int K>
SINTONIA_INLINE void qr_pass(double* r, long ldr, const double* const* src, double* const* dst, long m,
                             double* dots) {
  if constexpr (K < C) {
    double coef[C];
    reflector(K, C, r, ldr, dots, coef);
    if constexpr (K + 1 < C) {
      qr_groups<C, K, 0>(src, dst, m, coef, dots);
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
  by_width(
      c, [&](auto w) { qr_fixed<w()>(r, ldr, src, dst, m); }, [&] { qr_any(c, r, ldr, src, dst, m, work); });
}

// ---------------------------------------------------------------------------------------------
// Preconditioned Gram update. Pass 1 solves S = B R^-1 D (A = B R^-1 scaled by R's diagonal D)
// row by row by forward substitution into the scratch columns; then the upper triangle of S^T S is
// summed over the rows, a group of columns per pass, as many as keep the group's accumulators in
// registers, and scaled by D^-1 on both sides.

// Vector registers: AVX-512 has 32, SSE2 and AVX2 16 (aarch64's 32 are left partly unused).
constexpr int kRegs = kLanes == 8 ? 32 : 16;

// Entry (i, j), i <= j, of a packed upper triangle, column by column.
constexpr int tri(int i, int j) { return j * (j + 1) / 2 + i; }

// The end of the column group that starts at j0: column j adds j + 1 accumulators and a register
// of its own; two registers stay free for the loads of the earlier columns.
constexpr int group_end(int j0, int c) {
  int j1 = j0 + 1, acc = j0 + 1;
  while (j1 < c && acc + (j1 + 1) + (j1 + 1 - j0) + 2 <= kRegs) {
    acc += j1 + 1;
    ++j1;
  }
  return j1;
}

template <int C>
SINTONIA_INLINE void gram_solve(const double* r, long ldr, const double* rinv, const double* const* src, double* a,
                                long lda, long m) {
  // With R = D U, D its diagonal and U(k,j) = R(k,j) / R(k,k) unit upper triangular, the scaled
  // row s = a D solves s U = b: s_j = b_j - sum_{k<j} s_k U(k,j), one multiply-add per step of the
  // chain s_0 -> s_1 -> ... and none for the diagonal (gram_fixed scales the sums by D^-1 instead).
  // Local copies: stores to a could alias r and src as far as the compiler knows.
  double u[tri(0, C)];
  const double* in[C];
  for (int j = 0; j < C; ++j) {
    in[j] = src[j];
    for (int k = 0; k < j; ++k) u[tri(k, j)] = r[k + j * ldr] * rinv[k];
  }
  long i = 0;
  for (; i + kLanes <= m; i += kLanes) {
    V v[C];
#pragma GCC unroll 16
    for (int j = 0; j < C; ++j) {
      V s = load(in[j] + i);
#pragma GCC unroll 16
      for (int k = 0; k < j; ++k) s -= v[k] * u[tri(k, j)];
      v[j] = s;
      store(a + j * lda + i, v[j]);
    }
  }
  for (; i < m; ++i)
    for (int j = 0; j < C; ++j) {
      double s = in[j][i];
      for (int k = 0; k < j; ++k) s -= a[k * lda + i] * u[tri(k, j)];
      a[j * lda + i] = s;
    }
}

// The entries of columns J0 .. J1-1 of A^T A: vector sums into blk, the rows after the last full
// vector into lane 0.
template <int C, int J0, int J1>
SINTONIA_INLINE void gram_group(const double* a, long lda, long m, V* blk) {
  constexpr int P0 = tri(0, J0), NP = tri(0, J1) - P0;
  V acc[NP];
  for (int q = 0; q < NP; ++q) acc[q] = V{};
  long i = 0;
  for (; i + kLanes <= m; i += kLanes) {
    V col[J1];
#pragma GCC unroll 16
    for (int j = 0; j < J1; ++j) col[j] = load(a + j * lda + i);
#pragma GCC unroll 16
    for (int j = J0; j < J1; ++j)
#pragma GCC unroll 16
      for (int k = 0; k <= j; ++k) acc[tri(k, j) - P0] += col[k] * col[j];
  }
  for (; i < m; ++i)
    for (int j = J0; j < J1; ++j)
      for (int k = 0; k <= j; ++k) acc[tri(k, j) - P0][0] += a[k * lda + i] * a[j * lda + i];
  for (int q = 0; q < NP; ++q) blk[P0 + q] = acc[q];
}

template <int C, int J0>
SINTONIA_INLINE void gram_groups(const double* a, long lda, long m, V* blk) {
  if constexpr (J0 < C) {
    constexpr int J1 = group_end(J0, C);
    gram_group<C, J0, J1>(a, lda, m, blk);
    gram_groups<C, J1>(a, lda, m, blk);
  }
}

template <int C>
double gram_fixed(const double* r, long ldr, const double* rinv, const double* const* src, long m, double* a,
                  long lda, double* acc, double budget) {
  constexpr int NP = tri(0, C);
  gram_solve<C>(r, ldr, rinv, src, a, lda, m);
  V blk[NP];
  gram_groups<C, 0>(a, lda, m, blk);  // the sums of S^T S, S = A D
  V diag = V{};
  for (int j = 0; j < C; ++j)
    for (int k = 0; k <= j; ++k) {
      blk[tri(k, j)] *= rinv[k] * rinv[j];  // D^-1 S^T S D^-1 = A^T A
      if (k == j) diag += blk[tri(j, j)];
    }
  const double trace = hsum(diag);
  if (trace <= budget)
    for (int q = 0; q < NP; ++q) store(acc + q * kLanes, load(acc + q * kLanes) + blk[q]);
  return trace;
}

// Any width: the same arithmetic, one row at a time, into lane 0 of acc.
double gram_any(int c, const double* r, long ldr, const double* rinv, const double* const* src, long m, double* a,
                long lda, double* acc, double budget) {
  std::vector<double> sum(static_cast<std::size_t>(tri(0, c)), 0.0);
  for (long i = 0; i < m; ++i)
    for (int j = 0; j < c; ++j) {
      double s = src[j][i];
      for (int k = 0; k < j; ++k) s -= a[k * lda + i] * (r[k + j * ldr] * rinv[k]);
      a[j * lda + i] = s;
      for (int k = 0; k <= j; ++k) sum[static_cast<std::size_t>(tri(k, j))] += a[k * lda + i] * a[j * lda + i];
    }
  double trace = 0.0;
  for (int j = 0; j < c; ++j)
    for (int k = 0; k <= j; ++k) {
      sum[static_cast<std::size_t>(tri(k, j))] *= rinv[k] * rinv[j];
      if (k == j) trace += sum[static_cast<std::size_t>(tri(j, j))];
    }
  if (trace <= budget)
    for (int q = 0; q < tri(0, c); ++q) acc[q * kLanes] += sum[static_cast<std::size_t>(q)];
  return trace;
}

double gram_update(int c, const double* r, long ldr, const double* rinv, const double* const* src, long m,
                   double* a, long lda, double* acc, double budget) {
  return by_width(
      c, [&](auto w) { return gram_fixed<w()>(r, ldr, rinv, src, m, a, lda, acc, budget); },
      [&] { return gram_any(c, r, ldr, rinv, src, m, a, lda, acc, budget); });
}

// ---------------------------------------------------------------------------------------------
#define SINTONIA_FILTER_LANES (SINTONIA_KERNEL_LANES < 4 ? SINTONIA_KERNEL_LANES : 4)
constexpr int kFl = SINTONIA_FILTER_LANES;
using F = double __attribute__((vector_size(8 * kFl)));
SINTONIA_INLINE F fsplat(double x) { return F{} + x; }

// Lane-parallel filtering. A tile is kFl x kFl: row c holds kFl consecutive samples of
// lane c; transposed, row t holds step t of every lane, so one vector step advances all lanes.

SINTONIA_INLINE void transpose(F m[kFl]) {
#if SINTONIA_FILTER_LANES == 4
  const F t0 = __builtin_shufflevector(m[0], m[1], 0, 4, 2, 6), t1 = __builtin_shufflevector(m[0], m[1], 1, 5, 3, 7);
  const F t2 = __builtin_shufflevector(m[2], m[3], 0, 4, 2, 6), t3 = __builtin_shufflevector(m[2], m[3], 1, 5, 3, 7);
  m[0] = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
  m[1] = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
  m[2] = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
  m[3] = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
#elif SINTONIA_FILTER_LANES == 2
  const F t0 = __builtin_shufflevector(m[0], m[1], 0, 2);
  m[1] = __builtin_shufflevector(m[0], m[1], 1, 3);
  m[0] = t0;
#else
#error "the filter lanes must be 2 or 4"
#endif
}

// Each lane runs from rest as a direct-form recursion of the DF2T state s_0: with
// c_i = b_i - a_i b_0, s_0(t+1) = sum_k c_{k+1} x(t-k) - sum_k a_{k+1} s_0(t-k), and y(t) = b_0 x(t)
// + s_0(t). The newest s_0 enters last, so the loop-carried chain is one multiply-add per step (the
// DF2T update, evaluated as written, is two). Every lane's response to its true initial state,
// lane 0's included, is added in pass 2.
template <int N>
struct Lanes {
  F b0, a[N + 1], c[N + 1];
  F hx[N] = {}, hs[N] = {};  // x(t-k) and s_0(t+1-k), k = 0..N-1, of the last step t (rest before)
  explicit Lanes(const LaneFilter& f) : b0(fsplat(f.b[0])) {
    for (int i = 0; i <= N; ++i) {
      a[i] = fsplat(f.a[i]);
      c[i] = fsplat(f.b[i] - f.a[i] * f.b[0]);
    }
  }
  SINTONIA_INLINE F step(F x) {
    const F y = b0 * x + hs[0];
    F u = c[1] * x;
    for (int k = 1; k < N; ++k) u += c[k + 1] * hx[k - 1];
    for (int k = N - 1; k >= 0; --k) u -= a[k + 1] * hs[k];
    for (int k = N - 1; k > 0; --k) {
      hx[k] = hx[k - 1];
      hs[k] = hs[k - 1];
    }
    hx[0] = x;
    hs[0] = u;
    return y;
  }
  // The DF2T state after the last step, from rest, of lane l.
  void rest_final(int l, double* s) const {
    s[0] = hs[0][l];
    for (int i = 1; i < N; ++i) {
      double v = 0.0;
      for (int k = 0; k + i < N; ++k) v += c[i + 1 + k][l] * hx[k][l] - a[i + 1 + k][l] * hs[1 + k][l];
      s[i] = v;
    }
  }
  // Chains the lanes: lane 0's initial state is f.s, lane c's is lane c-1's true final state (its
  // final state from rest plus A^lane_len times its initial state). Sets init[i] (lane c's initial
  // state i) and f.s (the last lane's final state).
  void chain(LaneFilter& f, F init[N]) const {
    double state[N];
    for (int i = 0; i < N; ++i) state[i] = f.s[i];
    for (int l = 0; l < kFl; ++l) {
      double next[N];
      rest_final(l, next);
      for (int i = 0; i < N; ++i) {
        init[i][l] = state[i];
        for (int j = 0; j < N; ++j) next[i] += f.lane_transition[i * N + j] * state[j];
      }
      for (int i = 0; i < N; ++i) state[i] = next[i];
    }
    for (int i = 0; i < N; ++i) f.s[i] = state[i];
  }
};

// Pass 1 on one tile of one filter: steps t .. t+7 of every lane from x into the lane-major
// scratch, each lane from its own state. fin turns NaN if a sample is NaN or infinite.
template <int N>
SINTONIA_INLINE void lanes_forward(Lanes<N>& f, const double* x, double* tmp, long len, long t, F& fin) {
  F a[kFl];
#pragma GCC unroll 8
  for (int c = 0; c < kFl; ++c) a[c] = load<F>(x + c * len + t);
  F sum = a[0];
  for (int c = 1; c < kFl; ++c) sum += a[c];
  fin += sum * 0.0;
  transpose(a);
#pragma GCC unroll 8
  for (int s = 0; s < kFl; ++s) store(tmp + (t + s) * kFl, f.step(a[s]));
}

// Pass 2 on one tile: adds each lane's initial-state response and writes y in sample order.
template <int N>
SINTONIA_INLINE void lanes_correct(const LaneFilter& f, const F* init, const double* tmp, double* y, long len,
                                   long t) {
  F a[kFl];
#pragma GCC unroll 8
  for (int s = 0; s < kFl; ++s) {
    a[s] = load<F>(tmp + (t + s) * kFl);
    const double* g = f.g + (t + s) * N;
#pragma GCC unroll 4
    for (int i = 0; i < N; ++i) a[s] += g[i] * init[i];
  }
  transpose(a);
#pragma GCC unroll 8
  for (int c = 0; c < kFl; ++c) store(y + c * len + t, a[c]);
}

// Each lane reads its own kFl-th of the block, too short a stream for the hardware prefetcher to
// follow (profiled: the first use of each input line stalled pass 1). So pass 1 asks for the cache
// line of the next block that each lane will read at this step, one block ahead, into L2. Past the
// last block the addresses are only hints: a prefetch never faults.
SINTONIA_INLINE void prefetch_next_block(const double* x1, const double* x2, long len, long t) {
  const auto ahead = [len, t](const double* x, int c) {
    return reinterpret_cast<const void*>(reinterpret_cast<__UINTPTR_TYPE__>(x) +
                                         sizeof(double) * static_cast<unsigned long>((kFl + c) * len + t));
  };
  for (int c = 0; c < kFl; ++c) {
    __builtin_prefetch(ahead(x1, c), 0, 2);
    __builtin_prefetch(ahead(x2, c), 0, 2);
  }
}

template <int N1, int N2>
bool pair_fixed(LaneFilter& f, const double* x1, double* y1, LaneFilter& h, const double* x2, double* y2,
                double* scratch) {
  const long len = f.lane_len;
  double* const t1 = scratch;
  double* const t2 = scratch + kFl * len;
  Lanes<N1> lf(f);
  Lanes<N2> lh(h);
  F fin1 = F{}, fin2 = F{};
  // The two filters' tiles alternate: independent recursions, which the CPU overlaps.
  for (long t = 0; t < len; t += kFl) {
    if (t % 8 == 0) prefetch_next_block(x1, x2, len, t);
    lanes_forward<N1>(lf, x1, t1, len, t, fin1);
    lanes_forward<N2>(lh, x2, t2, len, t, fin2);
  }
  const F bad = fin1 + fin2;
  for (int c = 0; c < kFl; ++c)
    if (bad[c] != 0.0) return false;
  F i1[N1], i2[N2];
  lf.chain(f, i1);
  lh.chain(h, i2);
  for (long t = 0; t < len; t += kFl) {
    lanes_correct<N1>(f, i1, t1, y1, len, t);
    lanes_correct<N2>(h, i2, t2, y2, len, t);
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
extern const Ops kOps{SINTONIA_STR(SINTONIA_KERNEL_ISA), kFl, kLanes, qr_update, gram_update, filter_pair, all_finite};

}  // namespace sintonia::vrft::kernels::SINTONIA_KERNEL_ISA
