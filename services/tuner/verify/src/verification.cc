#include "sintonia/tuner/verification.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sintonia/signal/filter.h"

namespace sintonia::tuner {

ArxModel identify_arx(const std::vector<double>& u, const std::vector<double>& y, std::size_t na, std::size_t nb,
                      std::size_t nk) {
  if (nb == 0) throw std::invalid_argument("nb must be >= 1 (got 0)");
  if (nk == 0) throw std::invalid_argument("nk must be >= 1 (got 0)");
  if (u.size() != y.size())
    throw std::invalid_argument("y must have as many samples as u (" + std::to_string(u.size()) + ", got " +
                                std::to_string(y.size()) + ")");
  for (std::size_t k = 0; k < u.size(); ++k) {
    if (!std::isfinite(u[k])) throw std::invalid_argument("u[" + std::to_string(k) + "] is not finite");
    if (!std::isfinite(y[k])) throw std::invalid_argument("y[" + std::to_string(k) + "] is not finite");
  }
  const std::size_t start = std::max(na, nk + nb - 1);
  const std::size_t p = na + nb;
  if (u.size() < start + 2 * p)
    throw std::invalid_argument("u must have >= " + std::to_string(start + 2 * p) + " samples for ARX(" +
                                std::to_string(na) + "," + std::to_string(nb) + ") (got " +
                                std::to_string(u.size()) + ")");
  const auto rows = static_cast<Eigen::Index>(u.size() - start);
  Eigen::MatrixXd phi(rows, static_cast<Eigen::Index>(p));
  Eigen::VectorXd target(rows);
  for (std::size_t t = start; t < u.size(); ++t) {
    const auto row = static_cast<Eigen::Index>(t - start);
    for (std::size_t i = 0; i < na; ++i) phi(row, static_cast<Eigen::Index>(i)) = -y[t - 1 - i];
    for (std::size_t i = 0; i < nb; ++i) phi(row, static_cast<Eigen::Index>(na + i)) = u[t - nk - i];
    target(row) = y[t];
  }
  ArxModel m;
  m.na = na;
  m.nb = nb;
  m.nk = nk;
  const Eigen::VectorXd theta = phi.colPivHouseholderQr().solve(target);
  m.a = theta.head(static_cast<Eigen::Index>(na));
  m.b = theta.tail(static_cast<Eigen::Index>(nb));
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

ArxModel identify_arx_auto(const std::vector<double>& u, const std::vector<double>& y, std::size_t max_order,
                           std::size_t nk, double rel_tol, double abs_tol) {
  if (max_order == 0) throw std::invalid_argument("max_order must be >= 1 (got 0)");
  std::vector<ArxModel> fits;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t n = 1; n <= max_order; ++n) {
    fits.push_back(identify_arx(u, y, n, n, nk));
    best = std::min(best, fits.back().residual_rms);
  }
  double y_rms = 0.0;
  for (double v : y) y_rms += v * v;
  y_rms = std::sqrt(y_rms / static_cast<double>(std::max<std::size_t>(1, y.size())));
  for (auto& f : fits)
    if (f.residual_rms <= best * (1.0 + rel_tol) + abs_tol * y_rms) return f;
  return fits.back();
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

}  // namespace sintonia::tuner
