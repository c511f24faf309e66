#include "engine.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sintonia/signal/filter.h"
#include "kernels.h"
#include "lane_pair.h"

namespace sintonia::vrft::detail {

using signal::Filter;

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

// The data signal s of e (kU for the derived kW0, kW1) and its name in messages.
const std::vector<double>& signal_of(const Experiment& e, Sig s) {
  switch (s) {
    case Sig::kU: return e.u;
    case Sig::kY: return e.y;
    case Sig::kY2: return e.y2;
    case Sig::kP: return e.p;
    case Sig::kIl: return e.i_l;
    case Sig::kW0:
    case Sig::kW1: break;
  }
  return e.u;
}
const char* field_of(Sig s) {
  return s == Sig::kU ? "u" : s == Sig::kY ? "y" : s == Sig::kY2 ? "y2" : s == Sig::kIl ? "i_l" : "p";
}

Poly shift_den(Poly den, std::size_t d) {
  for (std::size_t i = 0; i < d; ++i) den.push_back(0.0);
  return den;
}

namespace {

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

// A column term's filter, delayed by the plan's d (tf, f), or a shared-signal term's FIR taps.
struct Fl {
  Sig sig;
  TransferFunction tf;      // delayed by d
  Filter f;
  std::vector<double> fir;  // shared terms: b_j of z^-j
};

bool single_iir(const std::vector<Fl>& c) {
  return c.size() == 1 && c[0].fir.empty() && c[0].sig != Sig::kW0 && c[0].sig != Sig::kW1;
}

// What the engine knows before it reads a sample: the delay d of the rows (the largest advance of
// any column), the data signals it reads, every column's filters (cf[p] is the target's, zf the
// instruments'), the shared filters and the FIR history a block of a shared signal needs.
struct Plan {
  std::size_t d = 0;
  std::vector<Sig> read;  // in the order validation names them
  std::vector<std::vector<Fl>> cf, zf;
  std::vector<Filter> sf;
  std::vector<TransferFunction> stf;
  std::size_t hist = 0;
};

Plan make_plan(const std::vector<Column>& columns, const Column& target, const std::vector<Column>* instruments,
               const std::vector<Shared>& shared) {
  Plan pl;
  int adv = 0;
  std::vector<Sig>& read = pl.read;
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
  pl.d = static_cast<std::size_t>(adv);
  const std::size_t d = pl.d;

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
  auto& cf = pl.cf;
  auto& zf = pl.zf;
  for (const auto& c : columns) cf.push_back(build(c));
  cf.push_back(build(target));
  if (instruments)
    for (const auto& c : *instruments) zf.push_back(build(c));
  for (const auto& c : cf) scan_fir(c);
  for (const auto& c : zf) scan_fir(c);
  for (const auto& sh : shared) {
    if (sh.w.relative_degree() + adv < 0) throw std::logic_error("run_engine: shared filter is not causal after the shift");
    pl.stf.emplace_back(sh.w.num(), shift_den(sh.w.den(), d));
    pl.sf.emplace_back(pl.stf.back());
  }
  pl.hist = fir_len - 1;
  return pl;
}

// The buffers of one run, and each experiment streamed through the plan's filters into out.
class Stream {
 public:
  Stream(Plan& pl, const std::vector<Shared>& shared, bool instruments, const Options& opt, EngineResult& out)
      : pl_(pl), shared_(shared), instruments_(instruments), opt_(opt), out_(out), p_(pl.cf.size() - 1),
        bsz_(out.ls.block_rows()), buf_(out.ls.buffer()),
        zbuf_(instruments ? static_cast<Eigen::Index>(bsz_) : 0, static_cast<Eigen::Index>(p_)), tmp_(bsz_),
        wext_(shared.size(), std::vector<double>(pl.hist + bsz_, 0.0)),
        // The target is usually one IIR filter of u: it then runs paired with the shared filter of
        // y (two independent latency-bound recursions in one loop).
        pair_target_(!shared.empty() && single_iir(pl.cf[p_])),
        lanes_(pair_target_ ? LanePair::make(pl.stf[0], pl.cf[p_][0].tf, bsz_) : std::nullopt), views_(p_ + 1) {
    const auto& cf = pl.cf;
    const std::size_t p = p_;
    view_delay_.assign(p, -1);
    std::vector<long>& view_delay = view_delay_;
    if (!instruments_)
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
  }

  /// Streams experiment ei, from rest, block by block into the QR.
  void experiment(const Experiment& e, std::size_t ei);

 private:
  /// The validation message of e's first sample that is not finite; if every sample is finite, the
  /// lane filters' check (a sum of samples) or their outputs overflowed.
  [[noreturn]] void reject_values(const Experiment& e, std::size_t ei) const;
  /// The shared signals of the block [start, start + len) (with the target, when paired); true when
  /// the lane pair checked its inputs.
  bool filter_shared(const Experiment& e, std::size_t ei, std::size_t start, std::size_t len);
  /// Every column of the block (and the instruments), into the QR buffer.
  void filter_columns(const Experiment& e, std::size_t start, std::size_t len);
  /// Filters one column over [start, start+len) into dst (a contiguous column of length len).
  void fill(const Experiment& e, std::vector<Fl>& c, std::size_t start, std::size_t len, double* dst);
  /// The block's rows from `first` on (the stream index of the first row kept) into the QR.
  void commit(std::size_t start, std::size_t len, std::size_t first);

  Plan& pl_;
  const std::vector<Shared>& shared_;
  const bool instruments_;
  const Options& opt_;
  EngineResult& out_;
  const std::size_t p_, bsz_;
  StreamingLeastSquares::Buffer buf_;  // a view of the QR buffer: columns are contiguous
  Eigen::MatrixXd zbuf_;
  std::vector<double> tmp_;
  std::vector<std::vector<double>> wext_;  // shared signals with `hist` samples of history in front of each block
  const bool pair_target_;
  std::optional<LanePair> lanes_;
  // A column that is the shared signal delayed by j (one unit tap, as every column of a basis of
  // monomials over a common denominator) is handed to the QR as a view of it, without a copy.
  std::vector<long> view_delay_;
  std::vector<const double*> views_;
};

void Stream::experiment(const Experiment& e, std::size_t ei) {
  for (auto& c : pl_.cf)
    for (auto& f : c) f.f.reset();
  for (auto& c : pl_.zf)
    for (auto& f : c) f.f.reset();
  for (auto& f : pl_.sf) f.reset();
  for (auto& w : wext_) std::fill(w.begin(), w.end(), 0.0);
  const std::size_t n = e.u.size();
  const std::size_t first = pl_.d + opt_.skip_initial_rows;  // first row kept (stream index)
  for (std::size_t start = 0; start < n; start += bsz_) {
    const std::size_t len = std::min(bsz_, n - start);
    const bool lane_checked = filter_shared(e, ei, start, len);
    for (Sig sg : pl_.read)  // the lane pair checks its two inputs itself
      if (!(lane_checked && (sg == shared_[0].src || sg == pl_.cf[p_][0].sig)) &&
          !kernels::ops().all_finite(signal_of(e, sg).data() + start, static_cast<long>(len)))
        reject_values(e, ei);
    filter_columns(e, start, len);
    commit(start, len, first);
  }
}

void Stream::reject_values(const Experiment& e, std::size_t ei) const {
  for (Sig sg : pl_.read) check_values(signal_of(e, sg), exp_name(e, ei), field_of(sg));
  reject_overflow(e, ei, pl_.read);
}

bool Stream::filter_shared(const Experiment& e, std::size_t ei, std::size_t start, std::size_t len) {
  auto& cf = pl_.cf;
  auto& sf = pl_.sf;
  const std::size_t hist = pl_.hist, p = p_, bsz = bsz_;
  const auto& shared = shared_;
  auto source = [&e](Sig s) -> const std::vector<double>& { return signal_of(e, s); };
  double* const target_col = buf_.col(static_cast<Eigen::Index>(p)).data();
  auto& lanes = lanes_;
  bool lane_checked = false;  // the lane pair checks its two inputs itself
  for (std::size_t s_i = 0; s_i < shared.size(); ++s_i) {
    auto& w = wext_[s_i];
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
        reject_values(e, ei);
      sf[0].set_state(std::span<const double>(lanes->w.s, sf[0].order()));
      ft.set_state(std::span<const double>(lanes->t.s, ft.order()));
      lane_checked = true;
      continue;
    }
    std::copy(src, src + len, ws.begin());
    if (s_i == 0 && pair_target_) {
      const double* usrc = source(cf[p][0].sig).data() + start;
      std::copy(usrc, usrc + len, target_col);
      sf[s_i].process_with(ws, cf[p][0].f, std::span<double>(target_col, len));
    } else {
      sf[s_i].process(ws);
    }
  }
  return lane_checked;
}

void Stream::filter_columns(const Experiment& e, std::size_t start, std::size_t len) {
  auto& cf = pl_.cf;
  auto& zf = pl_.zf;
  const std::size_t p = p_;
  auto& buf = buf_;
  auto source = [&e](Sig s) -> const std::vector<double>& { return signal_of(e, s); };
  // Columns that are single IIR filters of a data signal (no shared denominator) are filtered
  // two at a time, interleaved: p independent latency-bound recursions.
  const std::size_t ncols = pair_target_ ? p : p + 1;
  for (std::size_t j = 0; j < ncols;) {
    double* const dj = buf.col(static_cast<Eigen::Index>(j)).data();
    if (j < p && view_delay_[j] >= 0) {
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
      fill(e, cf[j], start, len, dj);
      ++j;
    }
  }
  for (std::size_t j = 0; j < zf.size(); ++j) fill(e, zf[j], start, len, zbuf_.col(static_cast<Eigen::Index>(j)).data());
}

void Stream::fill(const Experiment& e, std::vector<Fl>& c, std::size_t start, std::size_t len, double* dst) {
  const std::size_t hist = pl_.hist;
  auto source = [&e](Sig s) -> const std::vector<double>& { return signal_of(e, s); };
  for (std::size_t t = 0; t < c.size(); ++t) {
    double* w = (t == 0) ? dst : tmp_.data();
    if (c[t].sig == Sig::kW0 || c[t].sig == Sig::kW1) {
      const double* x = wext_[c[t].sig == Sig::kW0 ? 0 : 1].data() + hist;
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
}

void Stream::commit(std::size_t start, std::size_t len, std::size_t first) {
  const std::size_t hist = pl_.hist, p = p_;
  auto& buf = buf_;
  auto& zbuf = zbuf_;
  auto& out = out_;
  const std::size_t off = first > start ? std::min(len, first - start) : 0;
  const std::size_t kept = len - off;
  if (kept == 0) return;
  const auto ko = static_cast<Eigen::Index>(off), kk = static_cast<Eigen::Index>(kept);
  for (std::size_t j = 0; j < p; ++j) views_[j] = view_delay_[j] >= 0 ? wext_[0].data() + hist - view_delay_[j] : buf.col(static_cast<Eigen::Index>(j)).data();
  views_[p] = buf.col(static_cast<Eigen::Index>(p)).data();  // the target
  if (off > 0) {
    // Only the first block of an experiment: materialize the views, move the kept rows to the top.
    for (std::size_t j = 0; j < p; ++j)
      if (view_delay_[j] >= 0) std::copy(views_[j], views_[j] + len, buf.col(static_cast<Eigen::Index>(j)).data());
    Eigen::MatrixXd keep = buf.middleRows(ko, kk);
    buf.topRows(kk) = keep;
    if (instruments_) {
      Eigen::MatrixXd zk = zbuf.middleRows(ko, kk);
      zbuf.topRows(kk) = zk;
    }
  }
  if (instruments_) {
    out.ztphi.noalias() += zbuf.topRows(kk).transpose() * buf.topLeftCorner(kk, static_cast<Eigen::Index>(p));
    out.ztb.noalias() += zbuf.topRows(kk).transpose() * buf.col(static_cast<Eigen::Index>(p)).head(kk);
  }
  if (off > 0) out.ls.commit(kept);
  else out.ls.commit_columns(views_, kept);
  out.rows += kept;
}

}  // namespace

EngineResult run_engine(Experiments exps, const std::vector<Column>& columns, const Column& target,
                        const std::vector<Column>* instruments, const Options& opt, const std::vector<Shared>& shared) {
  Plan pl = make_plan(columns, target, instruments, shared);
  const auto& read = pl.read;
  const std::size_t p = columns.size();
  EngineResult out{StreamingLeastSquares(p, opt.block_rows),
                   Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(p)),
                   Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p)), 0, pl.d};
  Stream stream(pl, shared, instruments != nullptr, opt, out);
  for (std::size_t ei = 0; ei < exps.size(); ++ei) stream.experiment(exps[ei], ei);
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

}  // namespace sintonia::vrft::detail
