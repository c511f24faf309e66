#include "sintonia/vrft/vrft.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "sintonia/signal/filter.h"
#include "sintonia/vrft/limits.h"
#include "sintonia/vrft/streaming_least_squares.h"
#include "kernels.h"

namespace sintonia::vrft {

using signal::Filter;
using signal::Poly;

std::string to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kRankDeficient: return "rank_deficient";
    case Status::kRejected: return "rejected";
  }
  return "unknown";
}

std::string to_string(Prefilter::Kind k) {
  switch (k) {
    case Prefilter::Kind::kTdOneMinusTd: return "td_one_minus_td";
    case Prefilter::Kind::kUnity: return "unity";
    case Prefilter::Kind::kTdSquaredNormalized: return "td_squared_normalized";
    case Prefilter::Kind::kUser: return "user";
    case Prefilter::Kind::kSpectral: return "spectral";
  }
  return "unknown";
}

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string exp_name(const Experiment& e, std::size_t i) {
  return e.name.empty() ? "experiment " + std::to_string(i) : e.name;
}

void check_length(const std::vector<double>& s, const std::string& who, const char* field, std::size_t n) {
  if (s.size() != n)
    throw std::invalid_argument(who + ": " + field + " has " + std::to_string(s.size()) + " samples but u has " +
                                std::to_string(n) + " (length mismatch)");
}

void check_values(const std::vector<double>& s, const std::string& who, const char* field) {
  if (kernels::ops().all_finite(s.data(), static_cast<long>(s.size()))) return;
  for (std::size_t k = 0; k < s.size(); ++k)
    if (!std::isfinite(s[k]))
      throw std::invalid_argument(who + ": " + field + "[" + std::to_string(k) + "] is " +
                                  (std::isnan(s[k]) ? "NaN" : "Inf") + " (samples must be finite)");
}

void check_signal(const std::vector<double>& s, const std::string& who, const char* field, std::size_t n) {
  check_length(s, who, field, n);
  check_values(s, who, field);
}

// kW0/kW1: shared derived signals (one IIR filter of y or y2 per block), see Shared.
enum class Sig { kU, kY, kY2, kP, kW0, kW1 };

// The data signal s of e (kU for the derived kW0, kW1) and its name in messages.
const std::vector<double>& signal_of(const Experiment& e, Sig s) {
  switch (s) {
    case Sig::kU: return e.u;
    case Sig::kY: return e.y;
    case Sig::kY2: return e.y2;
    case Sig::kP: return e.p;
    case Sig::kW0:
    case Sig::kW1: break;
  }
  return e.u;
}
const char* field_of(Sig s) { return s == Sig::kU ? "u" : s == Sig::kY ? "y" : s == Sig::kY2 ? "y2" : "p"; }

// Every sample of experiment i's signals `read` is finite, yet filtering them overflowed to Inf
// or NaN (samples near the double range, 1e308): an input error naming the data.
[[noreturn]] void reject_overflow(const Experiment& e, std::size_t i, const std::vector<Sig>& read) {
  std::string peaks;
  for (Sig sg : read) {
    double m = 0.0;
    for (double v : signal_of(e, sg)) m = std::max(m, std::abs(v));
    peaks += (peaks.empty() ? "" : ", ") + std::string("|") + field_of(sg) + "| up to " + fmt(m);
  }
  throw std::invalid_argument(exp_name(e, i) + ": the samples are finite but too large to filter (" + peaks +
                              "): the filters overflow the double range; scale the data");
}

struct Term {
  Sig sig;
  TransferFunction f;
};
using Column = std::vector<Term>;

// A derived signal w = W src computed once per block and shared by FIR column terms (Sig::kW0 for
// shared[0], kW1 for shared[1]). With a common controller denominator D, every column
// L beta_i (1-Td)/Td = [n_i / z^M] [L (1-Td)/Td z^M/D] is an FIR of one IIR output, so the IIR
// recursion (latency-bound) runs once instead of p times.
struct Shared {
  Sig src;
  TransferFunction w;
};

// Cancels common factors that are known candidates (Td's numerator and denominator, the basis
// denominators, z - 1) by exact polynomial division, so that e.g. L = Td(1-Td) removes Td^-1
// without computing roots (repeated roots make root matching imprecise).
TransferFunction simplify(const TransferFunction& f, const std::vector<Poly>& candidates) {
  Poly n = f.num(), d = f.den();
  if (f.is_zero()) return f;
  while (n.size() > 1 && d.size() > 1 && n.back() == 0.0 && d.back() == 0.0) {
    n.pop_back();
    d.pop_back();
  }
  auto divides = [](const Poly& a, const Poly& c, Poly& q) {
    Poly rem;
    signal::poly_divide(a, c, q, rem);
    double na = 0.0, nr = 0.0;
    for (double v : a) na = std::max(na, std::abs(v));
    for (double v : rem) nr = std::max(nr, std::abs(v));
    return nr <= 1e-10 * std::max(na, 1e-300);
  };
  for (const Poly& c0 : candidates) {
    const Poly c = signal::poly_trim(c0);
    if (c.size() < 2) continue;
    bool again = true;
    while (again && n.size() >= c.size() && d.size() >= c.size()) {
      Poly qn, qd;
      again = divides(n, c, qn) && divides(d, c, qd);
      if (again) {
        n = qn;
        d = qd;
      }
    }
  }
  return TransferFunction(n, d);
}

void check_filter_stable(const TransferFunction& f, const std::string& what) {
  const auto p = f.poles();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (std::abs(p[i]) > 1.0 + 1e-9)
      throw std::invalid_argument("td: " + what + " has a pole at " + fmt(p[i].real()) +
                                  (std::abs(p[i].imag()) > 0 ? (p[i].imag() > 0 ? "+" : "") + fmt(p[i].imag()) + "j" : "") +
                                  " outside the unit circle (a zero of Td outside the unit circle is not cancelled by "
                                  "L); choose a prefilter that contains Td");
  }
}

struct EngineResult {
  StreamingLeastSquares ls;
  Eigen::MatrixXd ztphi;
  Eigen::VectorXd ztb;
  std::size_t rows = 0;
  std::size_t d = 0;
};

Poly shift_den(Poly den, std::size_t d) {
  for (std::size_t i = 0; i < d; ++i) den.push_back(0.0);
  return den;
}

// A shared filter and the target filter run as a pair over whole blocks, one chunk per vector lane
// (kernels.h), when both have order 1..kMaxOrder, the block splits into L lanes of L k samples, and
// the lanes agree with the sequential filter on a probe (lanes_agree).
struct LanePair {
  kernels::LaneFilter w, t;
  std::vector<double> gw, gt, scratch;
  static std::optional<LanePair> make(const TransferFunction& w, const TransferFunction& t, std::size_t block) {
    const auto lanes = static_cast<std::size_t>(kernels::ops().lanes);
    if (block % (lanes * lanes) != 0) return std::nullopt;
    std::vector<double> bw, aw, bt, at;
    w.z_inverse_coefficients(bw, aw);
    t.z_inverse_coefficients(bt, at);
    const auto order_ok = [](const std::vector<double>& bb, const std::vector<double>& aa) {
      return aa.size() >= 2 && aa.size() <= kernels::kMaxOrder + 1 && bb.size() == aa.size();
    };
    if (!order_ok(bw, aw) || !order_ok(bt, at)) return std::nullopt;
    const auto lane = static_cast<long>(block / lanes);
    const int nw = static_cast<int>(aw.size()) - 1, nt = static_cast<int>(at.size()) - 1;
    LanePair lp;
    lp.gw.resize(static_cast<std::size_t>(lane * nw));
    lp.gt.resize(static_cast<std::size_t>(lane * nt));
    lp.scratch.resize(2 * block);
    kernels::prepare(lp.w, bw.data(), aw.data(), nw, lane, lp.gw.data());
    kernels::prepare(lp.t, bt.data(), at.data(), nt, lane, lp.gt.data());
    if (!lp.lanes_agree(w, t, block)) return std::nullopt;
    return lp;
  }
  // Each lane's output is its response from rest plus its response to its initial state. When poles
  // repeat near 1 the DF2T state is far larger than the output and that sum cancels: with poles
  // 0.99117 and 0.9566 twice each, lanes are off by about 1e-6 relative and the sequential filter by
  // 1e-10. So the lanes are used only if, on two blocks of white noise, both filters agree with
  // the sequential filter to 1e-12 of the output's peak (well-placed poles give 1e-13 or less).
  bool lanes_agree(const TransferFunction& wtf, const TransferFunction& ttf, std::size_t block) {
    std::mt19937 gen(1);
    std::uniform_real_distribution<double> d(-1.0, 1.0);
    std::vector<double> x(2 * block), yw(x.size()), yt(x.size());
    for (double& v : x) v = d(gen);
    kernels::LaneFilter fw = w, ft = t;  // the probe leaves the pair's states at rest
    for (std::size_t s = 0; s < x.size(); s += block)
      kernels::ops().filter_pair(fw, x.data() + s, yw.data() + s, ft, x.data() + s, yt.data() + s, scratch.data());
    const auto close = [](const std::vector<double>& got, const std::vector<double>& want) {
      double err = 0.0, peak = 0.0;
      for (std::size_t k = 0; k < want.size(); ++k) {
        err = std::max(err, std::abs(got[k] - want[k]));
        peak = std::max(peak, std::abs(want[k]));
      }
      return err <= 1e-12 * peak;
    };
    return close(yw, signal::filter(wtf, x)) && close(yt, signal::filter(ttf, x));
  }
  LanePair() = default;
  LanePair(LanePair&& o) noexcept
      : w(o.w), t(o.t), gw(std::move(o.gw)), gt(std::move(o.gt)), scratch(std::move(o.scratch)) {
    w.g = gw.data();
    t.g = gt.data();
  }
};

// Streams every experiment through the column filters (each experiment from rest) and accumulates
// the QR of [Phi | target] (and Z^T Phi, Z^T target when instruments are given). Every sample of
// every signal it reads is checked to be finite on the way (the message names the first bad one).
EngineResult run_engine(const std::vector<Experiment>& exps, const std::vector<Column>& columns, const Column& target,
                        const std::vector<Column>* instruments, const Options& opt,
                        const std::vector<Shared>& shared = {}) {
  int adv = 0;
  std::vector<Sig> read;  // the data signals the engine reads, in the order validation names them
  auto note = [&read](Sig sg) {
    if (sg != Sig::kW0 && sg != Sig::kW1 && std::find(read.begin(), read.end(), sg) == read.end()) read.push_back(sg);
  };
  auto scan = [&adv, &shared, &note](const Column& c) {
    for (const auto& t : c) {
      int rd = t.f.relative_degree();
      if (t.sig == Sig::kW0 || t.sig == Sig::kW1) rd += shared.at(t.sig == Sig::kW0 ? 0 : 1).w.relative_degree();
      adv = std::max(adv, -rd);
      note(t.sig);
    }
  };
  for (const auto& c : columns) scan(c);
  scan(target);
  if (instruments)
    for (const auto& c : *instruments) scan(c);
  for (const auto& sh : shared) note(sh.src);
  std::sort(read.begin(), read.end());  // u and y first, as validate_experiments names them
  const auto d = static_cast<std::size_t>(adv);

  struct Fl {
    Sig sig;
    TransferFunction tf;      // delayed by d
    Filter f;
    std::vector<double> fir;  // shared terms: b_j of z^-j
  };
  auto build = [d](const Column& c) {
    std::vector<Fl> v;
    for (const auto& t : c) {
      if (t.sig == Sig::kW0 || t.sig == Sig::kW1) {
        std::vector<double> b, a;
        t.f.z_inverse_coefficients(b, a);
        for (std::size_t i = 1; i < a.size(); ++i)
          if (a[i] != 0.0) throw std::logic_error("run_engine: shared-signal terms must be FIR");
        v.push_back({t.sig, TransferFunction(), Filter(TransferFunction()), b});
      } else {
        const TransferFunction tf(t.f.num(), shift_den(t.f.den(), d));
        v.push_back({t.sig, tf, Filter(tf), {}});
      }
    }
    return v;
  };
  std::size_t fir_len = 1;
  auto scan_fir = [&fir_len](const std::vector<Fl>& c) {
    for (const auto& f : c) fir_len = std::max(fir_len, f.fir.size());
  };
  // Column p of the block is the target.
  std::vector<std::vector<Fl>> cf, zf;
  for (const auto& c : columns) cf.push_back(build(c));
  cf.push_back(build(target));
  if (instruments)
    for (const auto& c : *instruments) zf.push_back(build(c));
  for (const auto& c : cf) scan_fir(c);
  for (const auto& c : zf) scan_fir(c);
  std::vector<Filter> sf;
  std::vector<TransferFunction> stf;
  for (const auto& sh : shared) {
    if (sh.w.relative_degree() + adv < 0) throw std::logic_error("run_engine: shared filter is not causal after the shift");
    stf.emplace_back(sh.w.num(), shift_den(sh.w.den(), d));
    sf.emplace_back(stf.back());
  }
  const std::size_t hist = fir_len - 1;

  const std::size_t p = columns.size();
  EngineResult out{StreamingLeastSquares(p, opt.block_rows),
                   Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(p)),
                   Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p)), 0, d};
  const std::size_t bsz = out.ls.block_rows();
  auto buf = out.ls.buffer();  // a view of the QR buffer: columns are contiguous
  Eigen::MatrixXd zbuf(instruments ? static_cast<Eigen::Index>(bsz) : 0, static_cast<Eigen::Index>(p));
  std::vector<double> tmp(bsz);
  // Shared signals with `hist` samples of history in front of each block.
  std::vector<std::vector<double>> wext(shared.size(), std::vector<double>(hist + bsz, 0.0));
  // The target is usually one IIR filter of u: it then runs paired with the shared filter of y
  // (two independent latency-bound recursions in one loop).
  auto single_iir = [](const std::vector<Fl>& c) {
    return c.size() == 1 && c[0].fir.empty() && c[0].sig != Sig::kW0 && c[0].sig != Sig::kW1;
  };
  const bool pair_target = !shared.empty() && single_iir(cf[p]);
  std::optional<LanePair> lanes = pair_target ? LanePair::make(stf[0], cf[p][0].tf, bsz) : std::nullopt;
  // A column that is the shared signal delayed by j (one unit tap, as every column of a basis of
  // monomials over a common denominator) is handed to the QR as a view of it, without a copy.
  std::vector<long> view_delay(p, -1);
  if (!instruments)
    for (std::size_t j = 0; j < p; ++j) {
      const auto& c = cf[j];
      if (c.size() != 1 || c[0].sig != Sig::kW0) continue;
      long tap = -1, taps = 0;
      for (std::size_t i = 0; i < c[0].fir.size(); ++i)
        if (c[0].fir[i] != 0.0) {
          ++taps;
          tap = c[0].fir[i] == 1.0 ? static_cast<long>(i) : -1;
        }
      if (taps == 1) view_delay[j] = tap;
    }
  std::vector<const double*> views(p + 1);
  for (std::size_t ei = 0; ei < exps.size(); ++ei) {
    const auto& e = exps[ei];
    for (auto& c : cf)
      for (auto& f : c) f.f.reset();
    for (auto& c : zf)
      for (auto& f : c) f.f.reset();
    for (auto& f : sf) f.reset();
    for (auto& w : wext) std::fill(w.begin(), w.end(), 0.0);
    auto source = [&e](Sig s) -> const std::vector<double>& { return signal_of(e, s); };
    // Throws the validation message of the first sample that is not finite. If every sample is
    // finite, the lane filters' check (a sum of samples) or their outputs overflowed.
    auto reject_values = [&]() {
      for (Sig sg : read) check_values(source(sg), exp_name(e, ei), field_of(sg));
      reject_overflow(e, ei, read);
    };
    // Filters one column over [start, start+len) into dst (a contiguous column of length len).
    auto fill = [&](std::vector<Fl>& c, std::size_t start, std::size_t len, double* dst) {
      for (std::size_t t = 0; t < c.size(); ++t) {
        double* w = (t == 0) ? dst : tmp.data();
        if (c[t].sig == Sig::kW0 || c[t].sig == Sig::kW1) {
          const double* x = wext[c[t].sig == Sig::kW0 ? 0 : 1].data() + hist;
          const auto& b = c[t].fir;
          // The first nonzero tap writes w (no zero fill and re-read); a basis monomial is one tap.
          bool written = false;
          for (std::size_t j = 0; j < b.size(); ++j) {
            if (b[j] == 0.0) continue;
            const double bj = b[j];
            const double* xs = x - j;
            if (!written) {
              if (bj == 1.0) std::copy(xs, xs + len, w);
              else for (std::size_t k = 0; k < len; ++k) w[k] = bj * xs[k];
              written = true;
            } else {
              for (std::size_t k = 0; k < len; ++k) w[k] += bj * xs[k];
            }
          }
          if (!written) std::fill(w, w + len, 0.0);
        } else {
          const double* src = source(c[t].sig).data() + start;
          std::copy(src, src + len, w);
          c[t].f.process(std::span<double>(w, len));
        }
        if (t > 0)
          for (std::size_t k = 0; k < len; ++k) dst[k] += w[k];
      }
      if (c.empty()) std::fill(dst, dst + len, 0.0);
    };
    const std::size_t n = e.u.size();
    const std::size_t first = d + opt.skip_initial_rows;  // first row kept (stream index)
    for (std::size_t start = 0; start < n; start += bsz) {
      const std::size_t len = std::min(bsz, n - start);
      double* const target_col = buf.col(static_cast<Eigen::Index>(p)).data();
      bool lane_checked = false;  // the lane pair checks its two inputs itself
      for (std::size_t s_i = 0; s_i < shared.size(); ++s_i) {
        auto& w = wext[s_i];
        // Keep the last `hist` samples of the previous block as history.
        if (hist > 0 && start > 0) std::copy(w.begin() + static_cast<std::ptrdiff_t>(bsz), w.begin() + static_cast<std::ptrdiff_t>(bsz + hist), w.begin());
        const double* src = source(shared[s_i].src).data() + start;
        const std::span<double> ws(w.data() + hist, len);
        if (s_i == 0 && lanes && len == bsz) {
          Filter& ft = cf[p][0].f;
          std::copy(sf[0].state().begin(), sf[0].state().end(), lanes->w.s);
          std::copy(ft.state().begin(), ft.state().end(), lanes->t.s);
          if (!kernels::ops().filter_pair(lanes->w, src, ws.data(), lanes->t, source(cf[p][0].sig).data() + start,
                                          target_col, lanes->scratch.data()))
            reject_values();
          sf[0].set_state(std::span<const double>(lanes->w.s, sf[0].order()));
          ft.set_state(std::span<const double>(lanes->t.s, ft.order()));
          lane_checked = true;
          continue;
        }
        std::copy(src, src + len, ws.begin());
        if (s_i == 0 && pair_target) {
          const double* usrc = source(cf[p][0].sig).data() + start;
          std::copy(usrc, usrc + len, target_col);
          sf[s_i].process_with(ws, cf[p][0].f, std::span<double>(target_col, len));
        } else {
          sf[s_i].process(ws);
        }
      }
      for (Sig sg : read)
        if (!(lane_checked && (sg == shared[0].src || sg == cf[p][0].sig)) &&
            !kernels::ops().all_finite(source(sg).data() + start, static_cast<long>(len)))
          reject_values();
      // Columns that are single IIR filters of a data signal (no shared denominator) are filtered
      // two at a time, interleaved: p independent latency-bound recursions.
      const std::size_t ncols = pair_target ? p : p + 1;
      for (std::size_t j = 0; j < ncols;) {
        double* const dj = buf.col(static_cast<Eigen::Index>(j)).data();
        if (j < p && view_delay[j] >= 0) {
          ++j;  // a view, see below
        } else if (j + 1 < ncols && single_iir(cf[j]) && single_iir(cf[j + 1])) {
          double* const dn = buf.col(static_cast<Eigen::Index>(j + 1)).data();
          const double* sj = source(cf[j][0].sig).data() + start;
          const double* sn = source(cf[j + 1][0].sig).data() + start;
          std::copy(sj, sj + len, dj);
          std::copy(sn, sn + len, dn);
          cf[j][0].f.process_with(std::span<double>(dj, len), cf[j + 1][0].f, std::span<double>(dn, len));
          j += 2;
        } else {
          fill(cf[j], start, len, dj);
          ++j;
        }
      }
      for (std::size_t j = 0; j < zf.size(); ++j) fill(zf[j], start, len, zbuf.col(static_cast<Eigen::Index>(j)).data());
      const std::size_t off = first > start ? std::min(len, first - start) : 0;
      const std::size_t kept = len - off;
      if (kept == 0) continue;
      const auto ko = static_cast<Eigen::Index>(off), kk = static_cast<Eigen::Index>(kept);
      for (std::size_t j = 0; j < p; ++j) views[j] = view_delay[j] >= 0 ? wext[0].data() + hist - view_delay[j] : buf.col(static_cast<Eigen::Index>(j)).data();
      views[p] = target_col;
      if (off > 0) {
        // Only the first block of an experiment: materialize the views, move the kept rows to the top.
        for (std::size_t j = 0; j < p; ++j)
          if (view_delay[j] >= 0) std::copy(views[j], views[j] + len, buf.col(static_cast<Eigen::Index>(j)).data());
        Eigen::MatrixXd keep = buf.middleRows(ko, kk);
        buf.topRows(kk) = keep;
        if (instruments) {
          Eigen::MatrixXd zk = zbuf.middleRows(ko, kk);
          zbuf.topRows(kk) = zk;
        }
      }
      if (instruments) {
        out.ztphi.noalias() += zbuf.topRows(kk).transpose() * buf.topLeftCorner(kk, static_cast<Eigen::Index>(p));
        out.ztb.noalias() += zbuf.topRows(kk).transpose() * buf.col(static_cast<Eigen::Index>(p)).head(kk);
      }
      if (off > 0) out.ls.commit(kept);
      else out.ls.commit_columns(views, kept);
      out.rows += kept;
    }
  }
  // Every sample was finite (checked above), so a non-finite R means the filtered columns
  // overflowed (the sequential filters do not check their outputs): the largest data named.
  if (!out.ls.r_augmented().allFinite() || !out.ztphi.allFinite() || !out.ztb.allFinite()) {
    std::size_t worst = 0;
    double peak = -1.0;
    for (std::size_t ei = 0; ei < exps.size(); ++ei)
      for (Sig sg : read)
        for (double v : signal_of(exps[ei], sg))
          if (std::abs(v) > peak) {
            peak = std::abs(v);
            worst = ei;
          }
    reject_overflow(exps[worst], worst, read);
  }
  return out;
}

// values = false: the samples of u, y and y2 are left to run_engine, which checks each block as it
// reads it (one pass over the data instead of two); lengths and every other signal are checked here.
void validate_experiments(const std::vector<Experiment>& exps, std::size_t min_samples, bool need_p, bool need_y2,
                          std::size_t num_params, bool values = true) {
  if (exps.empty()) throw std::invalid_argument("experiments must not be empty");
  for (std::size_t i = 0; i < exps.size(); ++i) {
    const auto& e = exps[i];
    const std::string who = exp_name(e, i);
    const std::size_t n = e.u.size();
    auto engine_read = [&](const std::vector<double>& s, const char* field) {
      check_length(s, who, field, n);
      if (values) check_values(s, who, field);
    };
    engine_read(e.u, "u");
    engine_read(e.y, "y");
    if (need_p) {
      if (e.p.empty()) throw std::invalid_argument(who + ": p (scheduling signal) is required by this method");
      check_signal(e.p, who, "p", n);
    } else if (!e.p.empty()) {
      check_signal(e.p, who, "p", n);
    }
    if (need_y2) {
      if (e.y2.empty()) throw std::invalid_argument(who + ": y2 (instrument run) is required by IV");
      engine_read(e.y2, "y2");
    }
    if (!e.r.empty()) check_signal(e.r, who, "r", n);
    if (n < min_samples)
      throw std::invalid_argument(who + ": too few samples in u (" + std::to_string(n) + "; need at least " +
                                  std::to_string(min_samples) + " for " + std::to_string(num_params) +
                                  " parameters)");
  }
}

// Returns a non-empty reason if u is constant in some experiment.
std::string constant_input_reason(const std::vector<Experiment>& exps) {
  for (std::size_t i = 0; i < exps.size(); ++i) {
    const auto& u = exps[i].u;
    if (std::all_of(u.begin(), u.end(), [&u](double v) { return v == u.front(); }))
      return exp_name(exps[i], i) + ": u is constant (" + fmt(u.empty() ? 0.0 : u.front()) +
             "): no excitation, the regressor is rank deficient";
  }
  return {};
}

// Fills status, rho, J_VR, rank, condition number from the engine.
VrftResult finish(EngineResult& eng, const Options& opt, std::size_t p, bool iv, const std::string& constant_reason) {
  VrftResult r;
  auto& dg = r.diagnostics;
  dg.num_params = p;
  dg.samples_used = eng.rows;
  dg.rows_dropped_per_experiment = eng.d;
  if (eng.rows < p) {
    r.status = Status::kRankDeficient;
    r.reason = "only " + std::to_string(eng.rows) + " regression rows for " + std::to_string(p) + " parameters";
    return r;
  }
  const Eigen::VectorXd sv = eng.ls.singular_values();
  const double smax = sv.size() ? sv(0) : 0.0;
  const double smin = sv.size() ? sv(sv.size() - 1) : 0.0;
  dg.condition_number = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  dg.rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i)
    if (sv(i) > opt.rank_tolerance * smax && sv(i) > 0.0) ++dg.rank;
  if (dg.rank < p || !constant_reason.empty()) {
    r.status = Status::kRankDeficient;
    r.reason = !constant_reason.empty()
                   ? constant_reason
                   : "regressor Phi is rank deficient (rank " + std::to_string(dg.rank) + " of " + std::to_string(p) +
                         ", condition number " + fmt(dg.condition_number) +
                         "): the data do not excite the controller class (check that u is not constant and is rich "
                         "enough)";
    r.rho = eng.ls.solve_min_norm(opt.rank_tolerance);
    dg.j_vr = eng.ls.residual_sum_squares(r.rho) / static_cast<double>(eng.rows);
    return r;
  }
  if (iv) {
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(eng.ztphi);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(eng.ztphi);
    const auto s = svd.singularValues();
    dg.iv_condition_number = s(s.size() - 1) > 0 ? s(0) / s(s.size() - 1) : std::numeric_limits<double>::infinity();
    if (qr.rank() < static_cast<Eigen::Index>(p)) {
      r.status = Status::kRankDeficient;
      r.reason = "Z^T Phi is singular (rank " + std::to_string(qr.rank()) + " of " + std::to_string(p) +
                 "): the instrument is not correlated with the regressor";
      return r;
    }
    r.rho = qr.solve(eng.ztb);
  } else {
    r.rho = eng.ls.solve();
  }
  dg.j_vr = eng.ls.residual_sum_squares(r.rho) / static_cast<double>(eng.rows);
  if (dg.condition_number > opt.warn_condition_number)
    dg.warnings.push_back("regressor condition number " + fmt(dg.condition_number) + " exceeds " +
                          fmt(opt.warn_condition_number) + ": the gains are sensitive to noise");
  if (!r.rho.allFinite()) {
    r.status = Status::kRejected;
    r.reason = "the solution is not finite";
  }
  return r;
}

std::vector<Poly> candidates_for(const TransferFunction& td, const TransferFunction& l,
                                 const std::vector<TransferFunction>& beta) {
  std::vector<Poly> c{td.num(), td.den(), Poly{1.0, -1.0}, l.num(), l.den()};
  for (const auto& b : beta) c.push_back(b.den());
  return c;
}

// Yule-Walker AR(n) model of x (pooled autocorrelation): returns A = [1, a1..an] and the innovation
// variance; A(z^-1) is minimum phase by construction (Levinson-Durbin).
std::vector<double> yule_walker(const std::vector<const std::vector<double>*>& xs, int n, double& sigma2) {
  std::vector<double> r(static_cast<std::size_t>(n) + 1, 0.0);
  std::size_t total = 0;
  for (const auto* x : xs) {
    double mean = 0.0;
    for (double v : *x) mean += v;
    mean /= static_cast<double>(x->size());
    for (int lag = 0; lag <= n; ++lag)
      for (std::size_t k = static_cast<std::size_t>(lag); k < x->size(); ++k)
        r[static_cast<std::size_t>(lag)] += ((*x)[k] - mean) * ((*x)[k - static_cast<std::size_t>(lag)] - mean);
    total += x->size();
  }
  for (double& v : r) v /= static_cast<double>(total);
  std::vector<double> a{1.0};
  double err = r[0];
  if (!(err > 0.0)) throw std::invalid_argument("u: spectral prefilter needs a non-constant input");
  for (int m = 1; m <= n; ++m) {
    double acc = r[static_cast<std::size_t>(m)];
    for (int j = 1; j < m; ++j) acc += a[static_cast<std::size_t>(j)] * r[static_cast<std::size_t>(m - j)];
    const double kref = -acc / err;
    std::vector<double> na(a);
    na.push_back(0.0);
    for (int j = 1; j <= m; ++j) na[static_cast<std::size_t>(j)] += kref * a[static_cast<std::size_t>(m - j)];
    a = na;
    err *= (1.0 - kref * kref);
    if (!(err > 0.0)) break;
  }
  sigma2 = err;
  return a;
}

TransferFunction fir_z_inverse(const std::vector<double>& a) {
  Poly den(a.size(), 0.0);
  den[0] = 1.0;
  return TransferFunction(a, den);
}

}  // namespace

void validate_coefficient_count(const TransferFunction& tf, const std::string& field) {
  for (const auto& [part, poly] : {std::pair{"num", &tf.num()}, std::pair{"den", &tf.den()}})
    if (poly->size() > kMaxTfCoefficients)
      throw std::invalid_argument(field + "." + part + ": " + std::to_string(poly->size()) + " coefficients, at most " +
                                  std::to_string(kMaxTfCoefficients));
}

void validate_reference_model(const TransferFunction& td, const std::string& field) {
  validate_coefficient_count(td, field);  // before its poles: O(n^3)
  if (td.is_zero()) throw std::invalid_argument(field + " must not be zero");
  if (!td.is_proper())
    throw std::invalid_argument(field + " must be proper (relative degree " + std::to_string(td.relative_degree()) +
                                " < 0): " + td.to_string());
  const auto p = td.poles();
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (!(std::abs(p[i]) < 1.0))
      throw std::invalid_argument(field + " must be stable: pole at |z| = " + fmt(std::abs(p[i])) +
                                  " is not inside the unit circle: " + td.to_string());
  const TransferFunction one_minus = TransferFunction() - td;
  if (one_minus.is_zero()) throw std::invalid_argument(field + " must not be 1 (then 1 - Td = 0)");
}

TransferFunction resolve_prefilter(const Prefilter& l, const TransferFunction& td,
                                   const std::vector<Experiment>& experiments) {
  const TransferFunction one_minus = TransferFunction() - td;
  switch (l.kind) {
    case Prefilter::Kind::kTdOneMinusTd: return td * one_minus;
    case Prefilter::Kind::kUnity: return TransferFunction();
    case Prefilter::Kind::kTdSquaredNormalized: {
      const double g = td.dc_gain();
      if (!std::isfinite(g) || g == 0.0)
        throw std::invalid_argument("prefilter: Td^2/Td(1)^2 needs a finite, nonzero Td(1) (got " + fmt(g) + ")");
      return (1.0 / (g * g)) * (td * td);
    }
    case Prefilter::Kind::kUser:
      validate_coefficient_count(l.user, "prefilter");
      if (!l.user.is_proper()) throw std::invalid_argument("prefilter: user L must be proper");
      if (!l.user.is_stable()) throw std::invalid_argument("prefilter: user L must be stable");
      if (l.user.is_zero()) throw std::invalid_argument("prefilter: user L must not be zero");
      return l.user;
    case Prefilter::Kind::kSpectral: {
      if (l.ar_order < 1 || l.ar_order > kMaxSpectralArOrder)
        throw std::invalid_argument("prefilter.ar_order must be in [1, " + std::to_string(kMaxSpectralArOrder) +
                                    "] (got " + std::to_string(l.ar_order) + ")");
      std::vector<const std::vector<double>*> us, rs;
      for (const auto& e : experiments) {
        us.push_back(&e.u);
        if (!e.r.empty()) rs.push_back(&e.r);
      }
      double su = 1.0, sr = 1.0;
      // Phi_u = su / |A_u|^2  =>  1/sqrt(Phi_u) ~ |A_u|: the whitening FIR A_u.
      TransferFunction w = fir_z_inverse(yule_walker(us, l.ar_order, su));
      if (!rs.empty()) w = w * fir_z_inverse(yule_walker(rs, l.ar_order, sr)).inverse();
      return std::sqrt(sr / su) * (td * one_minus * w);
    }
  }
  throw std::invalid_argument("prefilter: unknown kind");
}

TransferFunction controller_transfer_function(const std::vector<TransferFunction>& beta, const Eigen::VectorXd& rho) {
  TransferFunction c = TransferFunction::gain(0.0);
  bool first = true;
  for (std::size_t i = 0; i < beta.size(); ++i) {
    const TransferFunction t = rho(static_cast<Eigen::Index>(i)) * beta[i];
    if (first) {
      c = t;
      first = false;
    } else {
      c = c + t;
    }
  }
  return c;
}

void check_controller(VrftResult& r, const std::vector<TransferFunction>& beta, const Options& opt) {
  if (r.rho.size() != static_cast<Eigen::Index>(beta.size()) || !r.rho.allFinite()) return;
  const TransferFunction c = controller_transfer_function(beta, r.rho);
  auto& dg = r.diagnostics;
  dg.controller_zeros = c.zeros();
  dg.controller_poles = c.poles();
  bool bad = false;
  for (Eigen::Index i = 0; i < dg.controller_zeros.size(); ++i) {
    const auto z = dg.controller_zeros[i];
    if (std::abs(z) >= 1.0) {
      dg.warnings.push_back("controller zero at " + fmt(z.real()) + (z.imag() != 0 ? "+" + fmt(z.imag()) + "j" : "") +
                            " is outside the unit circle");
      bad = true;
    } else if (z.real() < 0.0) {
      dg.warnings.push_back("controller zero at " + fmt(z.real()) + (z.imag() != 0 ? "+" + fmt(z.imag()) + "j" : "") +
                            " has a negative real part");
      bad = true;
    }
  }
  for (Eigen::Index i = 0; i < dg.controller_poles.size(); ++i)
    if (std::abs(dg.controller_poles[i]) > 1.0 + 1e-9)
      dg.warnings.push_back("unexpected unstable controller pole at |z| = " + fmt(std::abs(dg.controller_poles[i])));
  if (bad && opt.reject_bad_zeros && r.status == Status::kOk) {
    r.status = Status::kRejected;
    r.reason = "controller has zeros outside the unit circle or with negative real part (reject_bad_zeros)";
  }
}

VrftResult design_standard(const std::vector<Experiment>& experiments, const TransferFunction& td,
                           const std::vector<TransferFunction>& beta, const Prefilter& l, const Options& opt,
                           bool iv) {
  validate_reference_model(td);
  if (beta.empty()) throw std::invalid_argument("beta (controller basis) must not be empty");
  for (std::size_t i = 0; i < beta.size(); ++i)
    if (!beta[i].is_proper()) throw std::invalid_argument("beta[" + std::to_string(i) + "] must be proper");
  const std::size_t p = beta.size();
  const auto r = static_cast<std::size_t>(td.relative_degree());
  // The spectral prefilter reads u before the engine does.
  validate_experiments(experiments, p + r + 2, false, iv, p, l.kind == Prefilter::Kind::kSpectral);
  const TransferFunction lf = resolve_prefilter(l, td, experiments);
  const TransferFunction ebar_filter(signal::poly_sub(td.den(), td.num()), td.num());  // (1-Td)/Td
  const auto cand = candidates_for(td, lf, beta);
  std::vector<Column> cols, inst;
  std::vector<Shared> shared;
  // Fast path: a common denominator D (as every LinearController basis has) and one biproper
  // element, so that the shared filter's advance equals the largest column advance.
  const Poly d0 = beta[0].normalized().den();
  bool common = true;
  int max_num = 0;
  for (const auto& b : beta) {
    common = common && b.normalized().den() == d0;
    max_num = std::max(max_num, b.num_degree());
  }
  const int m = static_cast<int>(d0.size()) - 1;
  if (common && max_num == m && !beta[0].is_zero()) {
    Poly zm(static_cast<std::size_t>(m) + 1, 0.0);
    zm[0] = 1.0;
    const TransferFunction w = simplify(lf * ebar_filter * TransferFunction(zm, d0), cand);
    check_filter_stable(w, "L (1-Td)/Td / D");
    shared.push_back({Sig::kY, w});
    if (iv) shared.push_back({Sig::kY2, w});
    for (std::size_t i = 0; i < p; ++i) {
      const TransferFunction bn = beta[i].normalized();
      const TransferFunction fir(bn.num(), zm);
      cols.push_back({{Sig::kW0, fir}});
      inst.push_back({{Sig::kW1, fir}});
    }
  } else {
    for (std::size_t i = 0; i < p; ++i) {
      const TransferFunction f = simplify(lf * beta[i] * ebar_filter, cand);
      check_filter_stable(f, "L beta_" + std::to_string(i) + " (1-Td)/Td");
      cols.push_back({{Sig::kY, f}});
      inst.push_back({{Sig::kY2, f}});
    }
  }
  const Column target{{Sig::kU, lf}};
  EngineResult eng = run_engine(experiments, cols, target, iv ? &inst : nullptr, opt, shared);
  VrftResult res = finish(eng, opt, p, iv, constant_input_reason(experiments));
  check_controller(res, beta, opt);
  return res;
}

VrftResult design_iv(const Experiment& trial, const std::vector<double>& y_instrument, const TransferFunction& td,
                     const std::vector<TransferFunction>& beta, const Prefilter& l, const Options& opt) {
  Experiment e = trial;
  e.y2 = y_instrument;
  return design_standard({e}, td, beta, l, opt, true);
}

VrftResult design_flexible(const std::vector<Experiment>& experiments, const TransferFunction& td_shape,
                           const std::vector<TransferFunction>& beta, const Prefilter& l, const Options& opt) {
  validate_reference_model(td_shape, "td_shape");
  if (l.kind == Prefilter::Kind::kTdOneMinusTd || l.kind == Prefilter::Kind::kSpectral)
    throw std::invalid_argument("prefilter must not depend on k for flexible VRFT (use td_squared_normalized, "
                                "unity or user; got " + to_string(l.kind) + ")");
  if (beta.empty()) throw std::invalid_argument("beta (controller basis) must not be empty");
  const std::size_t p = beta.size();
  const auto r = static_cast<std::size_t>(td_shape.relative_degree());
  validate_experiments(experiments, 2 * p + r + 2, false, false, 2 * p, false);
  const TransferFunction lf = resolve_prefilter(l, td_shape, experiments);
  const auto cand = candidates_for(td_shape, lf, beta);
  std::vector<Column> cols;
  for (std::size_t i = 0; i < p; ++i) {
    const TransferFunction f = simplify(lf * beta[i] * td_shape.inverse(), cand);
    check_filter_stable(f, "L beta_" + std::to_string(i) + " / Td");
    cols.push_back({{Sig::kY, f}});
  }
  for (std::size_t i = 0; i < p; ++i) cols.push_back({{Sig::kY, -1.0 * simplify(lf * beta[i], cand)}});
  EngineResult eng = run_engine(experiments, cols, Column{{Sig::kU, lf}}, nullptr, opt);
  VrftResult res = finish(eng, opt, 2 * p, false, constant_input_reason(experiments));
  res.diagnostics.num_params = 2 * p;
  if (res.rho.size() == static_cast<Eigen::Index>(2 * p)) {
    const auto pp = static_cast<Eigen::Index>(p);
    const Eigen::VectorXd th1 = res.rho.head(pp), th2 = res.rho.tail(pp);
    const double den = th1.squaredNorm();
    res.k = den > 0.0 ? th1.dot(th2) / den : std::numeric_limits<double>::quiet_NaN();
    res.rho = th2;
    if (res.ok() && !(std::isfinite(res.k) && res.k > 0.0)) {
      res.status = Status::kRejected;
      res.reason = "estimated static gain k = " + fmt(res.k) + " is not positive";
    }
  }
  check_controller(res, beta, opt);
  return res;
}

VrftResult design_feedback_path(const std::vector<Experiment>& experiments, const TransferFunction& td,
                                const std::vector<TransferFunction>& beta, std::optional<TransferFunction> l,
                                const Options& opt) {
  validate_reference_model(td);
  if (beta.empty()) throw std::invalid_argument("beta (controller basis) must not be empty");
  const std::size_t p = beta.size();
  const auto r = static_cast<std::size_t>(td.relative_degree());
  validate_experiments(experiments, p + r + 2, false, false, p, false);
  if (l) validate_coefficient_count(*l, "prefilter");
  const TransferFunction lf = l ? *l : td * td;
  if (!lf.is_proper() || !lf.is_stable()) throw std::invalid_argument("prefilter: L must be proper and stable");
  const auto cand = candidates_for(td, lf, beta);
  std::vector<Column> cols;
  for (std::size_t i = 0; i < p; ++i) cols.push_back({{Sig::kY, simplify(lf * beta[i], cand)}});
  const TransferFunction ly = simplify(lf * td.inverse(), cand);
  check_filter_stable(ly, "L/Td");
  const Column target{{Sig::kY, ly}, {Sig::kU, -1.0 * lf}};
  EngineResult eng = run_engine(experiments, cols, target, nullptr, opt);
  VrftResult res = finish(eng, opt, p, false, constant_input_reason(experiments));
  check_controller(res, beta, opt);
  return res;
}

VrftResult design_joint_voltage_current(const std::vector<Experiment>& experiments, const TransferFunction& td,
                                        const std::vector<TransferFunction>& beta_v, const Prefilter& l,
                                        const Options& opt) {
  validate_reference_model(td);
  if (beta_v.empty()) throw std::invalid_argument("beta_v (voltage controller basis) must not be empty");
  const std::size_t p = beta_v.size() + 1;
  const auto r = static_cast<std::size_t>(td.relative_degree());
  validate_experiments(experiments, p + r + 2, true, false, p, l.kind == Prefilter::Kind::kSpectral);
  const TransferFunction lf = resolve_prefilter(l, td, experiments);
  const TransferFunction ebar_filter(signal::poly_sub(td.den(), td.num()), td.num());
  const auto cand = candidates_for(td, lf, beta_v);
  std::vector<Column> cols;
  for (std::size_t i = 0; i < beta_v.size(); ++i) {
    const TransferFunction f = simplify(lf * beta_v[i] * ebar_filter, cand);
    check_filter_stable(f, "L beta_" + std::to_string(i) + " (1-Td)/Td");
    cols.push_back({{Sig::kY, f}});
  }
  cols.push_back({{Sig::kP, -1.0 * lf}});
  EngineResult eng = run_engine(experiments, cols, Column{{Sig::kU, lf}}, nullptr, opt);
  VrftResult res = finish(eng, opt, p, false, constant_input_reason(experiments));
  if (res.rho.size() == static_cast<Eigen::Index>(p)) {
    VrftResult v = res;
    v.rho = res.rho.head(static_cast<Eigen::Index>(beta_v.size()));
    check_controller(v, beta_v, opt);
    res.diagnostics = v.diagnostics;
    res.status = v.status;
    res.reason = v.reason;
  }
  return res;
}

// ---------------------------------------------------------------------------------------------
VrftResult design_lpv(const std::vector<Experiment>& experiments, const TransferFunction& td,
                      const LpvStructure& s, const Prefilter& l, const Options& opt) {
  validate_reference_model(td);
  if (s.q.empty() || s.q[0] != 1.0) throw std::invalid_argument("structure.q must start with q[0] = 1");
  if (s.n < 1) throw std::invalid_argument("structure.n must be >= 1 (got 0)");
  if (s.basis.functions.empty()) throw std::invalid_argument("structure.basis must not be empty");
  if (s.q.size() > kMaxTfCoefficients)
    throw std::invalid_argument("structure.q: " + std::to_string(s.q.size()) + " coefficients, at most " +
                                std::to_string(kMaxTfCoefficients));
  const std::size_t m = s.basis.size();
  if (s.n > kMaxControllerParameters / m)
    throw std::invalid_argument("structure: n x basis = " + std::to_string(s.n) + " x " + std::to_string(m) +
                                " parameters, at most " + std::to_string(kMaxControllerParameters));
  const std::size_t p = s.n * m;
  const auto r = static_cast<std::size_t>(td.relative_degree());
  validate_experiments(experiments, p + r + s.n + 2, true, false, p);
  const TransferFunction lf = resolve_prefilter(l, td, experiments);
  // Q(z^-1) = 1 + q1 z^-1 + ... = (z^nq + q1 z^(nq-1) + ...)/z^nq, so L/Q = L z^nq / Qpos.
  Poly qpos(s.q.begin(), s.q.end());
  Poly znq(s.q.size(), 0.0);
  znq[0] = 1.0;
  const TransferFunction l_over_q = simplify(lf * TransferFunction(znq, qpos), {Poly{1.0, -1.0}, qpos, td.num(), td.den()});
  // ebar delayed by r: (1-Td)/Td z^-r, causal; needs Td's zeros inside the unit circle.
  const TransferFunction ebar_d(signal::poly_sub(td.den(), td.num()), shift_den(td.num(), r));
  check_filter_stable(ebar_d, "(1-Td)/Td (LPV: L acts after f_j(p), so Td^-1 is not cancelled)");
  const TransferFunction l_d(lf.num(), shift_den(lf.den(), r));

  StreamingLeastSquares ls(p, opt.block_rows);
  std::size_t rows = 0;
  double pmin = std::numeric_limits<double>::infinity(), pmax = -pmin;
  std::vector<double> psi(p), alpha_hist(p, 0.0), p_ring(r + 1, 0.0);
  for (const auto& e : experiments) {
    Filter fe(ebar_d), fl(l_d);
    std::vector<Filter> fa(m, Filter(l_over_q));
    std::fill(alpha_hist.begin(), alpha_hist.end(), 0.0);
    std::fill(p_ring.begin(), p_ring.end(), 0.0);
    for (double v : e.p) {
      pmin = std::min(pmin, v);
      pmax = std::max(pmax, v);
    }
    for (std::size_t k = 0; k < e.u.size(); ++k) {
      // p(k - r) from a small delay line.
      for (std::size_t i = r; i > 0; --i) p_ring[i] = p_ring[i - 1];
      p_ring[0] = e.p[k];
      const double pd = p_ring[r];
      const double ed = fe.step(e.y[k]);  // ebar(k - r)
      const double target = fl.step(e.u[k]);  // (L u)(k - r)
      // alpha history rows: alpha(k-r-i), newest first.
      for (std::size_t idx = p; idx-- > m;) alpha_hist[idx] = alpha_hist[idx - m];
      for (std::size_t j = 0; j < m; ++j) alpha_hist[j] = fa[j].step(s.basis.functions[j](pd) * ed);
      if (k < r + opt.skip_initial_rows) continue;
      for (std::size_t i = 0; i < p; ++i) psi[i] = alpha_hist[i];
      ls.add_row(psi, target);
      ++rows;
    }
  }
  EngineResult eng{std::move(ls), Eigen::MatrixXd(), Eigen::VectorXd(), rows, r};
  VrftResult res = finish(eng, opt, p, false, constant_input_reason(experiments));
  res.schedule_range = {pmin, pmax};
  if (res.rho.size() == static_cast<Eigen::Index>(p)) {
    res.theta.resize(static_cast<Eigen::Index>(s.n), static_cast<Eigen::Index>(m));
    for (std::size_t i = 0; i < s.n; ++i)
      for (std::size_t j = 0; j < m; ++j)
        res.theta(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = res.rho(static_cast<Eigen::Index>(i * m + j));
  }
  return res;
}

control::LpvController make_lpv_controller(const VrftResult& r, const LpvStructure& s) {
  if (r.theta.size() == 0) throw std::invalid_argument("result has no theta (not an LPV design or it failed)");
  return control::LpvController(s.q, s.n, s.basis, r.theta, r.schedule_range);
}

}  // namespace sintonia::vrft
