#include "sintonia/tuner/data_quality.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

namespace sintonia::tuner {
namespace {

double rms(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

// Eigenvalue ratio of the lagged-vector covariance of order n (0 when degenerate).
double covariance_ratio(const std::vector<double>& u, std::size_t n) {
  const std::size_t N = u.size();
  if (n == 0 || N <= n) return 0.0;
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  Eigen::VectorXd phi(static_cast<Eigen::Index>(n));
  for (std::size_t t = n; t < N; ++t) {
    for (std::size_t i = 0; i < n; ++i) phi(static_cast<Eigen::Index>(i)) = u[t - 1 - i];
    r.noalias() += phi * phi.transpose();
  }
  r /= static_cast<double>(N - n);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(r, Eigen::EigenvaluesOnly);
  const double lmax = es.eigenvalues().maxCoeff();
  if (!(lmax > 0.0)) return 0.0;
  return es.eigenvalues().minCoeff() / lmax;
}

}  // namespace

std::size_t persistence_of_excitation_order(const std::vector<double>& u, std::size_t max_order, double rel_tol) {
  std::size_t order = 0;
  // Full rank of R_n implies full rank of every R_m, m < n, so the first failure ends the search.
  for (std::size_t n = 1; n <= max_order; ++n) {
    if (covariance_ratio(u, n) > rel_tol) order = n;
    else break;
  }
  return order;
}

DataQuality check_data_quality(const std::vector<double>& u, const std::vector<double>& y, std::size_t gap_count,
                               std::size_t expected_samples, std::size_t received_samples,
                               const DataQualityOptions& opt) {
  if (opt.arx_nb == 0) throw std::invalid_argument("arx_nb must be >= 1 (got 0)");
  if (opt.arx_nk == 0) throw std::invalid_argument("arx_nk must be >= 1 (got 0)");
  DataQuality q;
  q.samples = u.size();
  q.gap_count = gap_count;
  q.expected_samples = expected_samples;
  q.received_samples = received_samples;
  auto fail = [&q](const std::string& why) {
    q.ok = false;
    q.reason = why;
    return q;
  };
  if (y.size() != u.size()) {
    std::ostringstream m;
    m << "y has " << y.size() << " samples, u has " << u.size() << " (must be equal)";
    return fail(m.str());
  }
  for (std::size_t k = 0; k < u.size(); ++k) {
    if (!std::isfinite(u[k])) return fail("u[" + std::to_string(k) + "] is not finite");
    if (!std::isfinite(y[k])) return fail("y[" + std::to_string(k) + "] is not finite");
  }
  q.u_rms = rms(u);
  q.y_rms = rms(y);
  if (u.size() < opt.min_samples) {
    std::ostringstream m;
    m << "samples: " << u.size() << " < min_samples " << opt.min_samples;
    return fail(m.str());
  }
  if (gap_count > 0 && !opt.allow_gaps) {
    std::ostringstream m;
    m << "gap_count: the recorder reported " << gap_count << " gap(s) (" << received_samples << " of "
      << expected_samples << " samples received); gaps are not allowed";
    return fail(m.str());
  }
  if (received_samples < expected_samples && !opt.allow_gaps) {  // missing at an edge: no gap between samples
    std::ostringstream m;
    m << "missing: " << received_samples << " of " << expected_samples
      << " samples received; missing samples are not allowed";
    return fail(m.str());
  }
  q.pe_order = persistence_of_excitation_order(u, opt.max_pe_order, opt.pe_rel_tolerance);
  if (q.pe_order < opt.required_pe_order) {
    std::ostringstream m;
    m << "excitation: u is persistently exciting of order " << q.pe_order << " < required "
      << opt.required_pe_order;
    return fail(m.str());
  }
  // ARX regressor [-y(t-1..na), u(t-nk .. t-nk-nb+1)].
  const std::size_t start = std::max(opt.arx_na, opt.arx_nk + opt.arx_nb - 1);
  const std::size_t p = opt.arx_na + opt.arx_nb;
  if (u.size() <= start + p) return fail("samples: too few for the ARX regressor of the gate");
  Eigen::MatrixXd phi(static_cast<Eigen::Index>(u.size() - start), static_cast<Eigen::Index>(p));
  for (std::size_t t = start; t < u.size(); ++t) {
    const auto row = static_cast<Eigen::Index>(t - start);
    for (std::size_t i = 0; i < opt.arx_na; ++i) phi(row, static_cast<Eigen::Index>(i)) = -y[t - 1 - i];
    for (std::size_t i = 0; i < opt.arx_nb; ++i)
      phi(row, static_cast<Eigen::Index>(opt.arx_na + i)) = u[t - opt.arx_nk - i];
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(phi);
  const Eigen::VectorXd s = svd.singularValues();
  q.regressor_rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > 1e-12 * s(0)) ++q.regressor_rank;
  q.regressor_condition_number =
      s(s.size() - 1) > 0.0 ? s(0) / s(s.size() - 1) : std::numeric_limits<double>::infinity();
  if (!(q.regressor_condition_number <= opt.max_condition_number)) {
    std::ostringstream m;
    m << "conditioning: ARX(" << opt.arx_na << "," << opt.arx_nb << ") regressor condition number "
      << q.regressor_condition_number << " > max_condition_number " << opt.max_condition_number << " (rank "
      << q.regressor_rank << " of " << p << ")";
    return fail(m.str());
  }
  q.ok = true;
  return q;
}

}  // namespace sintonia::tuner
