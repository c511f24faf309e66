#include "sintonia/vrft/vrft.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sintonia/signal/filter.h"
#include "sintonia/vrft/limits.h"
#include "sintonia/vrft/streaming_least_squares.h"
#include "engine.h"

namespace sintonia::vrft {

using signal::Filter;
using signal::Poly;
using namespace detail;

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
    case Prefilter::Kind::kTdSquared: return "td_squared";
  }
  return "unknown";
}

namespace {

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


// values = false: the samples of u, y and y2 are left to run_engine, which checks each block as it
// reads it (one pass over the data instead of two); lengths and every other signal are checked here.
// A signal a method needs besides u and y (LPV: p, joint: i_l), or none.
enum class Needs { kNothing, kSchedule, kInductorCurrent };

void validate_experiments(Experiments exps, std::size_t min_samples, Needs needs, bool need_y2,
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
    if (needs == Needs::kSchedule && e.p.empty())
      throw std::invalid_argument(who + ": p (scheduling signal) is required by this method");
    if (needs == Needs::kInductorCurrent && e.i_l.empty())
      throw std::invalid_argument(who + ": i_l (inductor current) is required by the joint method");
    if (!e.p.empty()) check_signal(e.p, who, "p", n);
    if (!e.i_l.empty()) check_signal(e.i_l, who, "i_l", n);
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
std::string constant_input_reason(Experiments exps) {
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
                                   Experiments experiments) {
  const TransferFunction one_minus = TransferFunction() - td;
  switch (l.kind) {
    case Prefilter::Kind::kTdOneMinusTd: return td * one_minus;
    case Prefilter::Kind::kUnity: return TransferFunction();
    case Prefilter::Kind::kTdSquared: return td * td;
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

namespace {

// Standard VRFT, or with iv its instrumental-variable form (the instrument from y2).
VrftResult standard_or_iv(Experiments experiments, const TransferFunction& td, const std::vector<TransferFunction>& beta,
                          const Prefilter& l, const Options& opt, bool iv) {
  validate_reference_model(td);
  if (beta.empty()) throw std::invalid_argument("beta (controller basis) must not be empty");
  for (std::size_t i = 0; i < beta.size(); ++i)
    if (!beta[i].is_proper()) throw std::invalid_argument("beta[" + std::to_string(i) + "] must be proper");
  const std::size_t p = beta.size();
  const auto r = static_cast<std::size_t>(td.relative_degree());
  // The spectral prefilter reads u before the engine does.
  validate_experiments(experiments, p + r + 2, Needs::kNothing, iv, p, l.kind == Prefilter::Kind::kSpectral);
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

}  // namespace

VrftResult design_standard(Experiments experiments, const TransferFunction& td,
                           const std::vector<TransferFunction>& beta, const Prefilter& l, const Options& opt) {
  return standard_or_iv(experiments, td, beta, l, opt, false);
}

VrftResult design_iv(Experiments experiments, const TransferFunction& td, const std::vector<TransferFunction>& beta,
                     const Prefilter& l, const Options& opt) {
  return standard_or_iv(experiments, td, beta, l, opt, true);
}

VrftResult design_flexible(Experiments experiments, const TransferFunction& td_shape,
                           const std::vector<TransferFunction>& beta, const Prefilter& l, const Options& opt) {
  validate_reference_model(td_shape, "td_shape");
  if (l.kind == Prefilter::Kind::kTdOneMinusTd || l.kind == Prefilter::Kind::kSpectral)
    throw std::invalid_argument("prefilter must not depend on k for flexible VRFT (use td_squared_normalized, "
                                "unity or user; got " + to_string(l.kind) + ")");
  if (beta.empty()) throw std::invalid_argument("beta (controller basis) must not be empty");
  const std::size_t p = beta.size();
  const auto r = static_cast<std::size_t>(td_shape.relative_degree());
  validate_experiments(experiments, 2 * p + r + 2, Needs::kNothing, false, 2 * p, false);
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

VrftResult design_feedback_path(Experiments experiments, const TransferFunction& td,
                                const std::vector<TransferFunction>& beta, const Prefilter& l, const Options& opt) {
  validate_reference_model(td);
  if (l.kind == Prefilter::Kind::kTdOneMinusTd || l.kind == Prefilter::Kind::kSpectral)
    throw std::invalid_argument("prefilter for method feedback must be td_squared, td_squared_normalized, unity or "
                                "user (got " + to_string(l.kind) + ")");
  if (beta.empty()) throw std::invalid_argument("beta (controller basis) must not be empty");
  const std::size_t p = beta.size();
  const auto r = static_cast<std::size_t>(td.relative_degree());
  validate_experiments(experiments, p + r + 2, Needs::kNothing, false, p, false);
  const TransferFunction lf = resolve_prefilter(l, td, experiments);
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

VrftResult design_joint_voltage_current(Experiments experiments, const TransferFunction& td,
                                        const std::vector<TransferFunction>& beta_v, const Prefilter& l,
                                        const Options& opt) {
  validate_reference_model(td);
  if (beta_v.empty()) throw std::invalid_argument("beta_v (voltage controller basis) must not be empty");
  const std::size_t p = beta_v.size() + 1;
  const auto r = static_cast<std::size_t>(td.relative_degree());
  validate_experiments(experiments, p + r + 2, Needs::kInductorCurrent, false, p, l.kind == Prefilter::Kind::kSpectral);
  const TransferFunction lf = resolve_prefilter(l, td, experiments);
  const TransferFunction ebar_filter(signal::poly_sub(td.den(), td.num()), td.num());
  const auto cand = candidates_for(td, lf, beta_v);
  std::vector<Column> cols;
  for (std::size_t i = 0; i < beta_v.size(); ++i) {
    const TransferFunction f = simplify(lf * beta_v[i] * ebar_filter, cand);
    check_filter_stable(f, "L beta_" + std::to_string(i) + " (1-Td)/Td");
    cols.push_back({{Sig::kY, f}});
  }
  cols.push_back({{Sig::kIl, -1.0 * lf}});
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
VrftResult design_lpv(Experiments experiments, const TransferFunction& td,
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
  validate_experiments(experiments, p + r + s.n + 2, Needs::kSchedule, false, p);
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
