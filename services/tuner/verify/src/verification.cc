#include "sintonia/tuner/verification.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sintonia/signal/filter.h"

namespace sintonia::tuner {

namespace {

void check_signals(const std::vector<double>& u, const std::vector<double>& y, std::size_t nb, std::size_t nk) {
  if (nb == 0) throw std::invalid_argument("nb must be >= 1 (got 0)");
  if (nk == 0) throw std::invalid_argument("nk must be >= 1 (got 0)");
  if (u.size() != y.size())
    throw std::invalid_argument("y must have as many samples as u (" + std::to_string(u.size()) + ", got " +
                                std::to_string(y.size()) + ")");
  for (std::size_t k = 0; k < u.size(); ++k) {
    if (!std::isfinite(u[k])) throw std::invalid_argument("u[" + std::to_string(k) + "] is not finite");
    if (!std::isfinite(y[k])) throw std::invalid_argument("y[" + std::to_string(k) + "] is not finite");
  }
}

// The least-squares fit over the rows t >= max(na, nk + nb - 1) with keep(t) (all when keep is
// empty), with an intercept column when `intercept`. Inputs already checked.
ArxModel fit_arx(const std::vector<double>& u, const std::vector<double>& y, std::size_t na, std::size_t nb,
                 std::size_t nk, const std::vector<bool>& keep, bool intercept) {
  const std::size_t start = std::max(na, nk + nb - 1);
  const std::size_t p = na + nb + (intercept ? 1 : 0);
  std::vector<std::size_t> rows_t;
  for (std::size_t t = start; t < u.size(); ++t)
    if (keep.empty() || keep[t]) rows_t.push_back(t);
  if (rows_t.size() < 2 * p) {
    if (!keep.empty())
      throw std::invalid_argument("p: " + std::to_string(rows_t.size()) +
                                  " regression rows lie in the schedule range, ARX(" + std::to_string(na) + "," +
                                  std::to_string(nb) + ") with an intercept needs >= " + std::to_string(2 * p));
    throw std::invalid_argument("u must have >= " + std::to_string(start + 2 * p) + " samples for ARX(" +
                                std::to_string(na) + "," + std::to_string(nb) + ") (got " + std::to_string(u.size()) +
                                ")");
  }
  const auto rows = static_cast<Eigen::Index>(rows_t.size());
  Eigen::MatrixXd phi(rows, static_cast<Eigen::Index>(p));
  Eigen::VectorXd target(rows);
  for (Eigen::Index row = 0; row < rows; ++row) {
    const std::size_t t = rows_t[static_cast<std::size_t>(row)];
    for (std::size_t i = 0; i < na; ++i) phi(row, static_cast<Eigen::Index>(i)) = -y[t - 1 - i];
    for (std::size_t i = 0; i < nb; ++i) phi(row, static_cast<Eigen::Index>(na + i)) = u[t - nk - i];
    if (intercept) phi(row, static_cast<Eigen::Index>(na + nb)) = 1.0;
    target(row) = y[t];
  }
  ArxModel m;
  m.na = na;
  m.nb = nb;
  m.nk = nk;
  m.rows = rows_t.size();
  const Eigen::VectorXd theta = phi.colPivHouseholderQr().solve(target);
  m.a = theta.head(static_cast<Eigen::Index>(na));
  m.b = theta.segment(static_cast<Eigen::Index>(na), static_cast<Eigen::Index>(nb));
  if (intercept) m.intercept = theta(static_cast<Eigen::Index>(na + nb));
  m.residual_rms = std::sqrt((target - phi * theta).squaredNorm() / static_cast<double>(rows));
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(phi);
  const auto& s = svd.singularValues();
  m.condition_number = s(s.size() - 1) > 0 ? s(0) / s(s.size() - 1) : std::numeric_limits<double>::infinity();
  // In z^-1: (b_1 z^-nk + ... + b_nb z^-(nk+nb-1)) / (1 + a_1 z^-1 + ... + a_na z^-na).
  std::vector<double> bz(nk + nb, 0.0), az(na + 1, 0.0);
  for (std::size_t i = 0; i < nb; ++i) bz[nk + i] = m.b(static_cast<Eigen::Index>(i));
  az[0] = 1.0;
  for (std::size_t i = 0; i < na; ++i) az[i + 1] = m.a(static_cast<Eigen::Index>(i));
  m.g = signal::TransferFunction::from_z_inverse(bz, az);
  return m;
}

// The smallest order n in 1..max_order whose residual is adequate (identify_arx_auto's rule).
template <class Fit>
ArxModel smallest_adequate(const Fit& fit, const std::vector<double>& y, std::size_t max_order, double rel_tol,
                           double abs_tol) {
  if (max_order == 0) throw std::invalid_argument("max_order must be >= 1 (got 0)");
  std::vector<ArxModel> fits;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t n = 1; n <= max_order; ++n) {
    fits.push_back(fit(n));
    best = std::min(best, fits.back().residual_rms);
  }
  double y_rms = 0.0;
  for (double v : y) y_rms += v * v;
  y_rms = std::sqrt(y_rms / static_cast<double>(std::max<std::size_t>(1, y.size())));
  for (auto& f : fits)
    if (f.residual_rms <= best * (1.0 + rel_tol) + abs_tol * y_rms) return f;
  return fits.back();
}

// keep(t): every schedule sample of row t's window, p(t - i) for i = 0..window, lies in [lo, hi].
std::vector<bool> rows_in_range(const std::vector<double>& p, double lo, double hi, std::size_t window) {
  std::vector<bool> keep(p.size(), false);
  std::size_t run = 0;  // consecutive samples in range ending at t
  for (std::size_t t = 0; t < p.size(); ++t) {
    run = (p[t] >= lo && p[t] <= hi) ? run + 1 : 0;
    keep[t] = run > window;
  }
  return keep;
}

void check_schedule(const std::vector<double>& u, const std::vector<double>& p) {
  if (p.size() != u.size())
    throw std::invalid_argument("p must have as many samples as u (" + std::to_string(u.size()) + ", got " +
                                std::to_string(p.size()) + ")");
  for (std::size_t k = 0; k < p.size(); ++k)
    if (!std::isfinite(p[k])) throw std::invalid_argument("p[" + std::to_string(k) + "] is not finite");
}

}  // namespace

ArxModel identify_arx(const std::vector<double>& u, const std::vector<double>& y, std::size_t na, std::size_t nb,
                      std::size_t nk) {
  check_signals(u, y, nb, nk);
  return fit_arx(u, y, na, nb, nk, {}, false);
}

ArxModel identify_arx_auto(const std::vector<double>& u, const std::vector<double>& y, std::size_t max_order,
                           std::size_t nk, double rel_tol, double abs_tol) {
  return smallest_adequate([&](std::size_t n) { return identify_arx(u, y, n, n, nk); }, y, max_order, rel_tol,
                           abs_tol);
}

ArxModel identify_local_arx(const std::vector<double>& u, const std::vector<double>& y, const std::vector<double>& p,
                            double p_lo, double p_hi, std::size_t na, std::size_t nb, std::size_t nk) {
  check_signals(u, y, nb, nk);
  check_schedule(u, p);
  if (!(std::isfinite(p_lo) && std::isfinite(p_hi) && p_lo < p_hi)) {
    std::ostringstream m;
    m << "p_lo must be < p_hi, both finite (got " << p_lo << ", " << p_hi << ")";
    throw std::invalid_argument(m.str());
  }
  return fit_arx(u, y, na, nb, nk, rows_in_range(p, p_lo, p_hi, std::max(na, nk + nb - 1)), true);
}

ArxModel identify_local_arx_auto(const std::vector<double>& u, const std::vector<double>& y,
                                 const std::vector<double>& p, double p_lo, double p_hi, std::size_t max_order,
                                 std::size_t nk, double rel_tol, double abs_tol) {
  return smallest_adequate([&](std::size_t n) { return identify_local_arx(u, y, p, p_lo, p_hi, n, n, nk); }, y,
                           max_order, rel_tol, abs_tol);
}

signal::TransferFunction predicted_closed_loop(const signal::TransferFunction& g, const signal::TransferFunction& c,
                                               bool feedback_path) {
  if (feedback_path) return signal::TransferFunction::feedback(g, c);
  return signal::TransferFunction::feedback(g * c);
}

double predicted_jmr(const signal::TransferFunction& t, const signal::TransferFunction& td,
                     const std::vector<double>& r, std::size_t skip) {
  signal::Filter ft(t), fd(td);
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double d = ft.step(r[k]) - fd.step(r[k]);
    if (k >= skip) {
      s += d * d;
      ++n;
    }
  }
  return n > 0 ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

namespace {
double max_modulus(const Eigen::VectorXcd& p) {
  double m = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) m = std::max(m, std::abs(p(i)));
  return m;
}
}  // namespace

Verification verify_candidate(const ArxModel& model, const signal::TransferFunction& c_candidate,
                              const signal::TransferFunction& c_current, const signal::TransferFunction& td,
                              const std::vector<double>& reference, const VerificationOptions& opt) {
  Verification v;
  // A PI with a zero integral gain is z-1 over z-1: cancel such pairs in the controller first, or
  // the closed loop keeps a spurious pole on the unit circle.
  const auto t_cand = predicted_closed_loop(model.g, c_candidate.minreal(1e-9), opt.feedback_path).minreal(1e-10);
  const auto t_cur = predicted_closed_loop(model.g, c_current.minreal(1e-9), opt.feedback_path).minreal(1e-10);
  v.closed_loop_poles = t_cand.poles();
  v.max_pole_modulus = max_modulus(v.closed_loop_poles);
  const double cur_mod = max_modulus(t_cur.poles());
  v.current_max_pole_modulus = cur_mod;
  v.current_stable = cur_mod <= opt.max_pole_modulus;
  if (!(v.max_pole_modulus <= opt.max_pole_modulus)) {
    std::ostringstream m;
    Eigen::Index worst = 0;
    for (Eigen::Index i = 0; i < v.closed_loop_poles.size(); ++i)
      if (std::abs(v.closed_loop_poles(i)) > std::abs(v.closed_loop_poles(worst))) worst = i;
    m << "predicted closed loop unstable: pole " << v.closed_loop_poles(worst).real()
      << (v.closed_loop_poles(worst).imag() < 0 ? "-" : "+") << std::abs(v.closed_loop_poles(worst).imag())
      << "j with |z| = " << v.max_pole_modulus << " > " << opt.max_pole_modulus
      << " (ARX(" << model.na << "," << model.nb << ") model from the same data)";
    v.reason = m.str();
    return v;
  }
  v.jmr_predicted_candidate = predicted_jmr(t_cand, td, reference);
  if (v.current_stable) v.jmr_predicted_current = predicted_jmr(t_cur, td, reference);
  if (v.current_stable && v.jmr_predicted_candidate > v.jmr_predicted_current * (1.0 + opt.worse_tolerance)) {
    std::ostringstream m;
    m << "predicted J_MR " << v.jmr_predicted_candidate << " is worse than the current gains' "
      << v.jmr_predicted_current;
    v.reason = m.str();
    return v;
  }
  v.ok = true;
  return v;
}

ScheduledVerification verify_scheduled_candidate(const std::vector<double>& u, const std::vector<double>& y,
                                                 const std::vector<double>& p, const FrozenController& candidate_at,
                                                 const FrozenController& current_at,
                                                 const signal::TransferFunction& td,
                                                 const std::vector<double>& reference,
                                                 const ScheduledVerificationOptions& opt) {
  if (opt.points == 0) throw std::invalid_argument("points must be >= 1 (got 0)");
  if (p.empty()) throw std::invalid_argument("p must be non-empty");
  check_schedule(u, p);
  const auto [lo_it, hi_it] = std::minmax_element(p.begin(), p.end());
  const double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) {
    std::ostringstream m;
    m << "p must vary over the data to verify a scheduled controller at several operating points (constant " << lo
      << ")";
    throw std::invalid_argument(m.str());
  }
  ScheduledVerification sv;
  sv.max_pole_modulus = 0.0;
  sv.jmr_predicted_candidate = sv.jmr_predicted_current = 0.0;
  const double width = (hi - lo) / static_cast<double>(opt.points);
  // Each point checks stability only; J_MR is compared on the means below.
  VerificationOptions at_point = opt.verification;
  at_point.worse_tolerance = std::numeric_limits<double>::infinity();
  bool current_stable = true;
  for (std::size_t i = 0; i < opt.points; ++i) {
    OperatingPointCheck pc;
    pc.p_lo = lo + width * static_cast<double>(i);
    pc.p_hi = i + 1 == opt.points ? hi : lo + width * static_cast<double>(i + 1);
    pc.p = 0.5 * (pc.p_lo + pc.p_hi);
    pc.model = identify_local_arx_auto(u, y, p, pc.p_lo, pc.p_hi, opt.max_order);
    pc.v = verify_candidate(pc.model, candidate_at(pc.p), current_at(pc.p), td, reference, at_point);
    current_stable = current_stable && pc.v.current_stable;
    sv.max_pole_modulus = std::max(sv.max_pole_modulus, pc.v.max_pole_modulus);
    sv.jmr_predicted_candidate += pc.v.jmr_predicted_candidate / static_cast<double>(opt.points);
    sv.jmr_predicted_current += pc.v.jmr_predicted_current / static_cast<double>(opt.points);
    if (!pc.v.ok && sv.reason.empty()) {
      std::ostringstream m;
      m << "at schedule " << pc.p << " (local ARX(" << pc.model.na << "," << pc.model.nb << ") on [" << pc.p_lo << ", "
        << pc.p_hi << "], " << pc.model.rows << " rows): " << pc.v.reason;
      sv.reason = m.str();
    }
    sv.points.push_back(std::move(pc));
  }
  if (sv.reason.empty() && current_stable &&
      sv.jmr_predicted_candidate > sv.jmr_predicted_current * (1.0 + opt.verification.worse_tolerance)) {
    std::ostringstream m;
    m << "predicted J_MR " << sv.jmr_predicted_candidate << " (mean over " << opt.points
      << " operating points) is worse than the current gains' " << sv.jmr_predicted_current;
    sv.reason = m.str();
  }
  sv.ok = sv.reason.empty();
  return sv;
}

}  // namespace sintonia::tuner
