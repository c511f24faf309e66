// Throughput of standard VRFT (streaming blocked QR) against two baselines, on N = 1e5..1e7
// samples and p = 3..12 parameters:
//   - BM_StreamingFloor: one pass that reads u and y once (the memory-bandwidth floor);
//   - BM_NormalEquations: the straightforward way: build the full N x p regressor with the same
//     filters, then solve (Phi^T Phi) rho = Phi^T u_L by Cholesky (not numerically sound; baseline).
//   - BM_QrArithmeticFloor: the multiply-adds of a Householder QR of the N x (p+1) augmented
//     regressor, alone, at this CPU's peak rate (the compute floor of any QR-based solve).
// Peak memory: `bench_vrft --peak-memory N P` runs one design in this process and prints the peak
// RSS growth (getrusage) against the dataset size (u and y: 16 N bytes).
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "sintonia/control/controller.h"
#include "sintonia/signal/filter.h"
#include "sintonia/signal/polynomial.h"
#include "sintonia/vrft/streaming_least_squares.h"
#include "sintonia/vrft/vrft.h"
#include "kernels.h"

namespace {

using sintonia::signal::Poly;
using sintonia::signal::TransferFunction;
namespace vrft = sintonia::vrft;

// The plant and reference model of the exact-recovery test; u random steps (seed 1).
vrft::Experiment make_data(std::size_t n) {
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  vrft::Experiment e;
  e.u.resize(n);
  double lv = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k % 7 == 0) lv = d(gen);
    e.u[k] = lv;
  }
  e.y = sintonia::signal::filter(TransferFunction({0.5}, {1.0, -0.9}), e.u);
  return e;
}

const vrft::Experiment& data(std::size_t n) {
  static std::map<std::size_t, vrft::Experiment> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, make_data(n)).first;
  return it->second;
}

// A velocity-form controller with p taps: C = sum_i rho_i z^(p-i) / (z^(p-1) (z - 1)).
std::vector<TransferFunction> basis(int p) {
  Poly den{1.0, -1.0};
  for (int i = 1; i < p; ++i) den.push_back(0.0);
  std::vector<TransferFunction> b;
  for (int i = 0; i < p; ++i) {
    Poly num(static_cast<std::size_t>(p - i) + 1, 0.0);
    num[0] = 1.0;
    b.emplace_back(num, den);
  }
  return b;
}

const TransferFunction kTd({0.4}, {1.0, -0.6});

// Eight independent sums per signal (four vectors of two), so that the loop waits on memory, not on
// one chain of adds: with one sum each it ran 30-40 % slower than the bandwidth, and the floor was
// too high.
void BM_StreamingFloor(benchmark::State& st) {
  using V2 = double __attribute__((vector_size(16)));
  const auto& e = data(static_cast<std::size_t>(st.range(0)));
  const std::size_t n = e.u.size();
  for (auto _ : st) {
    V2 su0{}, su1{}, su2{}, su3{}, sy0{}, sy1{}, sy2{}, sy3{};
    std::size_t k = 0;
    for (; k + 8 <= n; k += 8) {
      V2 u[4], y[4];
      std::memcpy(u, &e.u[k], sizeof u);
      std::memcpy(y, &e.y[k], sizeof y);
      su0 += u[0];
      su1 += u[1];
      su2 += u[2];
      su3 += u[3];
      sy0 += y[0] * y[0];
      sy1 += y[1] * y[1];
      sy2 += y[2] * y[2];
      sy3 += y[3] * y[3];
    }
    double su = (su0[0] + su1[0]) + (su2[0] + su3[0]) + (su0[1] + su1[1]) + (su2[1] + su3[1]);
    double sy = (sy0[0] + sy1[0]) + (sy2[0] + sy3[0]) + (sy0[1] + sy1[1]) + (sy2[1] + sy3[1]);
    for (; k < n; ++k) {
      su += e.u[k];
      sy += e.y[k] * e.y[k];
    }
    benchmark::DoNotOptimize(su);
    benchmark::DoNotOptimize(sy);
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
  st.SetBytesProcessed(st.iterations() * st.range(0) * 16);
}

void BM_Vrft(benchmark::State& st) {
  const auto& e = data(static_cast<std::size_t>(st.range(0)));
  const auto b = basis(static_cast<int>(st.range(1)));
  const std::vector<vrft::Experiment> exps{e};  // the copy is outside the timed loop
  for (auto _ : st) {
    const auto r = vrft::design_standard(exps, kTd, b);
    benchmark::DoNotOptimize(r.rho.data());
    if (r.rho.size() != st.range(1)) st.SkipWithError("design failed");
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

void BM_NormalEquations(benchmark::State& st) {
  const auto& e = data(static_cast<std::size_t>(st.range(0)));
  const int p = static_cast<int>(st.range(1));
  const auto b = basis(p);
  const TransferFunction l = kTd * (TransferFunction() - kTd);
  std::vector<TransferFunction> f;
  for (const auto& bi : b) f.push_back((l * bi * TransferFunction(sintonia::signal::poly_sub(kTd.den(), kTd.num()), kTd.num())).minreal(1e-9));
  const auto n = static_cast<Eigen::Index>(e.u.size());
  for (auto _ : st) {
    Eigen::MatrixXd phi(n, p);
    for (int i = 0; i < p; ++i) {
      sintonia::signal::Filter fi(f[static_cast<std::size_t>(i)]);
      for (Eigen::Index k = 0; k < n; ++k) phi(k, i) = fi.step(e.y[static_cast<std::size_t>(k)]);
    }
    sintonia::signal::Filter fl(l);
    Eigen::VectorXd ul(n);
    for (Eigen::Index k = 0; k < n; ++k) ul(k) = fl.step(e.u[static_cast<std::size_t>(k)]);
    const Eigen::MatrixXd g = phi.transpose() * phi;
    const Eigen::VectorXd rho = g.llt().solve(phi.transpose() * ul);
    benchmark::DoNotOptimize(rho.data());
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

// The block update alone (StreamingLeastSquares::commit_columns) on one block of 512 rows, with the
// columns the engine hands it for the velocity-form basis: one signal w delayed by 0..c-2 (views,
// nothing copied) and a target. All of it stays in L1: the kernel's own speed, without filtering or
// memory traffic. Second argument: 0 = Householder only, 1 = the preconditioned Gram update (what
// the engine runs once R holds enough rows).
void BM_QrBlock(benchmark::State& st) {
  const auto c = static_cast<std::size_t>(st.range(0));
  const std::size_t m = 512;
  std::mt19937 gen(3);
  std::normal_distribution<double> d;
  std::vector<double> w(m + c), t(m);
  for (double& v : w) v = d(gen);
  for (double& v : t) v = d(gen);
  std::vector<const double*> src;
  for (std::size_t j = 0; j + 1 < c; ++j) src.push_back(w.data() + c - j);
  src.push_back(t.data());
  using U = vrft::StreamingLeastSquares::Update;
  vrft::StreamingLeastSquares ls(c - 1, m, st.range(1) == 0 ? U::kHouseholder : U::kPreconditioned);
  for (std::size_t i = 0; i < 2 * c; ++i) ls.commit_columns(src, m);  // past the first blocks
  for (auto _ : st) ls.commit_columns(src, m);
  benchmark::DoNotOptimize(ls.r_augmented().data());
  if ((ls.gram_rows() > 0) != (st.range(1) == 1)) st.SkipWithError("the update was not the one asked for");
  st.SetItemsProcessed(st.iterations() * static_cast<long>(m));
}

// The lane filters alone (kernels::Ops::filter_pair) on one block of 256 samples per filter, in
// L1, as the engine runs them on the velocity-form basis: both filters of order n (the argument),
// 0.4 (z - 1) / (z - 0.6)^n (n = 2: the orders and poles of the engine's pair for Td = 0.4 / (z - 0.6)).
void BM_FilterPair(benchmark::State& st) {
  namespace k = sintonia::vrft::kernels;
  const int n = static_cast<int>(st.range(0));
  const long block = 256, lanes = k::ops().lanes;
  std::vector<double> b, a;
  TransferFunction({0.4, -0.4}, sintonia::signal::poly_pow({1.0, -0.6}, n)).z_inverse_coefficients(b, a);
  std::vector<double> g1(static_cast<std::size_t>(block / lanes * n)), g2(g1.size());
  k::LaneFilter f, h;
  k::prepare(f, b.data(), a.data(), n, block / lanes, g1.data());
  k::prepare(h, b.data(), a.data(), n, block / lanes, g2.data());
  std::mt19937 gen(4);
  std::normal_distribution<double> d;
  std::vector<double> x1(block), x2(block), y1(block), y2(block), scratch(2 * block);
  for (double& v : x1) v = d(gen);
  for (double& v : x2) v = d(gen);
  for (auto _ : st) {
    if (!k::ops().filter_pair(f, x1.data(), y1.data(), h, x2.data(), y2.data(), scratch.data()))
      st.SkipWithError("a sample was not finite");
    benchmark::DoNotOptimize(y1.data());
    benchmark::DoNotOptimize(y2.data());
  }
  st.SetItemsProcessed(st.iterations() * block);
}

// n double-precision multiply-adds in 16 independent chains of vectors V (no memory traffic, enough
// chains to cover the FMA latency). Inlined into a caller built for an instruction set, a * m + c
// compiles to one fused multiply-add, as it does in kernels.cc.
typedef double V2 __attribute__((vector_size(16)));
typedef double V4 __attribute__((vector_size(32)));
typedef double V8 __attribute__((vector_size(64)));
template <class V>
inline __attribute__((always_inline)) double fma_chains(long n) {
  constexpr int w = sizeof(V) / sizeof(double);
  const V m = V{} + 0.999999, c = V{} + 1e-9;
  V a[16];
  for (int i = 0; i < 16; ++i) a[i] = V{} + static_cast<double>(i);
  for (long k = 0; k < n; k += 16 * w)
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) a[i] = a[i] * m + c;
  for (int i = 1; i < 16; ++i) a[0] += a[i];
  double s = 0.0;
  for (int l = 0; l < w; ++l) s += a[0][l];
  return s;
}
#if defined(__x86_64__)
__attribute__((target("avx512f"))) double fma_avx512(long n) { return fma_chains<V8>(n); }
__attribute__((target("avx2,fma"))) double fma_avx2(long n) { return fma_chains<V4>(n); }
#endif

// n multiply-adds at the widest width this CPU runs: its peak multiply-add rate.
double peak_multiply_adds(long n) {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return fma_avx512(n);
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return fma_avx2(n);
#endif
  return fma_chains<V2>(n);
}

// A Householder QR of an N x c matrix costs 2 N c^2 flops, N c^2 multiply-adds (per row, reflector
// k takes one for the norm of column k and two for each later column: sum of 1 + 2 (c-1-k) = c^2).
// Any QR-based solve of VRFT with p parameters factors the N x (p+1) regressor augmented with the
// target (Givens and Gram-Schmidt cost as much or more), so its time is at least this.
void BM_QrArithmeticFloor(benchmark::State& st) {
  const long c = st.range(1) + 1;
  for (auto _ : st) benchmark::DoNotOptimize(peak_multiply_adds(st.range(0) * c * c));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

void sizes(benchmark::internal::Benchmark* b) {
  for (long n : {100000L, 1000000L, 10000000L})
    for (long p : {3L, 6L, 12L}) b->Args({n, p});
}
void dense_sizes(benchmark::internal::Benchmark* b) {
  // The dense baseline stores N x p doubles: stop at 1e6 x 12 (96 MB); 1e7 x 12 would need ~1 GB.
  for (long n : {100000L, 1000000L, 10000000L})
    for (long p : {3L, 6L, 12L})
      if (n * p <= 30000000L) b->Args({n, p});
}

BENCHMARK(BM_StreamingFloor)->Arg(100000)->Arg(1000000)->Arg(10000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Vrft)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NormalEquations)->Apply(dense_sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QrArithmeticFloor)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QrBlock)->ArgsProduct({{4, 7, 13}, {0, 1}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FilterPair)->DenseRange(1, 4)->Unit(benchmark::kMicrosecond);

long max_rss_kb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "--peak-memory") == 0) {
    const auto n = static_cast<std::size_t>(std::atol(argv[2]));
    const int p = std::atoi(argv[3]);
    const long before = max_rss_kb();
    std::vector<vrft::Experiment> exps;
    exps.push_back(make_data(n));  // moved, not copied (an initializer list would copy it)
    const long with_data = max_rss_kb();
    const auto r = vrft::design_standard(exps, kTd, basis(p));
    const long after = max_rss_kb();
    const double dataset_mb = 16.0 * static_cast<double>(n) / 1e6;
    std::printf("N = %zu, p = %d: dataset (u, y) %.1f MB; peak RSS growth: after generating the data %.1f MB, "
                "whole run %.1f MB (%.2fx the dataset; the design itself added %.1f MB); status %s, J_VR %.3g\n",
                n, p, dataset_mb, (with_data - before) / 1024.0, (after - before) / 1024.0,
                (after - before) / 1024.0 / dataset_mb, (after - with_data) / 1024.0, vrft::to_string(r.status).c_str(),
                r.diagnostics.j_vr);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
