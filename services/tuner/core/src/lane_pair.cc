#include "lane_pair.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "sintonia/signal/filter.h"

namespace sintonia::vrft::detail {

std::optional<LanePair> LanePair::make(const TransferFunction& w, const TransferFunction& t, std::size_t block) {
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

bool LanePair::lanes_agree(const TransferFunction& wtf, const TransferFunction& ttf, std::size_t block) {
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

}  // namespace sintonia::vrft::detail
