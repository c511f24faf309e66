#pragma once
// The hot loops of the VRFT engine, on raw arrays, in SIMD:
//  - qr_update: the structured Householder update R <- qr([R; B]).R of StreamingLeastSquares;
//  - gram_update: its preconditioned Gram update, the sums of (B R^-1)^T (B R^-1);
//  - filter_pair: two DF2T filters over one block each, one chunk of the block per vector lane;
//  - all_finite: the NaN/Inf check of the data.
// kernels.cc is compiled once per instruction set (generic x86-64 or aarch64, AVX2, AVX-512) into
// its own namespace; ops() picks the best one this CPU runs. Only plain data crosses this header,
// so no inline function is compiled with two instruction sets.
#include <string_view>

namespace sintonia::vrft::kernels {

inline constexpr int kMaxOrder = 4;

/// A DF2T filter of order 1..kMaxOrder (see signal/filter.h for the recursion), prepared for blocks
/// of lanes * lane_len samples (lane_len a multiple of lanes, see Ops). Lane c filters samples
/// [c lane_len, (c+1) lane_len) from rest; the exact response to its true initial state is added
/// afterwards, so the result equals the sequential filter up to rounding, amplified where that sum
/// cancels (poles repeated near 1; the engine probes for it, see LanePair in lane_pair.h).
struct LaneFilter {
  int n = 0;
  long lane_len = 0;
  double b[kMaxOrder + 1] = {}, a[kMaxOrder + 1] = {};  // z^-1 coefficients, a[0] = 1
  double s[kMaxOrder] = {};                            // state, carried from block to block
  const double* g = nullptr;         // lane_len x n: g[t n + i] = output at step t from unit state i
  double lane_transition[kMaxOrder * kMaxOrder] = {};  // A^lane_len, row-major n x n
};

struct Ops {
  const char* isa;
  int lanes;  // filter_pair's lanes: 4 (AVX2, AVX-512), 2 (baseline x86-64, aarch64)
  int width;  // doubles per vector register: 8 (AVX-512), 4 (AVX2), 2 (baseline)
  /// R (c x c, upper triangular, column-major with leading dimension ldr) <- R of [R; B], where
  /// column j of the m-row block B is read from src[j] and written, updated, to dst[j] (src[j] may
  /// equal dst[j]; dst[0] is not written: column 0 is final after its own reflector). work: 2 c doubles.
  void (*qr_update)(int c, double* r, long ldr, const double* const* src, double* const* dst, long m,
                    double* work);
  /// Forms A = B R^-1 (R c x c upper triangular as in qr_update, rinv[j] = 1 / R(j,j); column j of
  /// the m-row block B read from src[j]), scaled by R's diagonal into the scratch a (column j at
  /// a + j lda: column j of A times R(j,j)), and returns trace(A^T A).
  /// If that is <= budget (false for NaN), adds the upper triangle of A^T A to acc: entry (i, j),
  /// i <= j, is the sum of the `width` doubles at acc + (j (j+1) / 2 + i) width. acc is otherwise
  /// unchanged.
  double (*gram_update)(int c, const double* r, long ldr, const double* rinv, const double* const* src, long m,
                        double* a, long lda, double* acc, double budget);
  /// y1 = f x1 and y2 = h x2 over lanes * lane_len samples each (y may alias x), advancing f.s
  /// and h.s. Returns false, with y unspecified, if any input sample is NaN or infinite.
  bool (*filter_pair)(LaneFilter& f, const double* x1, double* y1, LaneFilter& h, const double* x2, double* y2,
                      double* scratch);  // scratch: 2 lanes lane_len doubles
  /// True if no x[0, n) is NaN or infinite.
  bool (*all_finite)(const double* x, long n);
};

/// Fills f for the DF2T coefficients b, a (z^-1 powers, a[0] = 1, order n in 1..kMaxOrder) and
/// blocks of lanes * lane_len samples, state at rest; g (lane_len n doubles) receives the table f.g
/// points to.
void prepare(LaneFilter& f, const double* b, const double* a, int n, long lane_len, double* g);

/// The fastest set this CPU supports.
const Ops& ops();
/// The set for one instruction set ("generic", "avx2", "avx512"), or nullptr if it was not built
/// or this CPU lacks it (for tests that compare them).
const Ops* ops_for(std::string_view isa);

}  // namespace sintonia::vrft::kernels
