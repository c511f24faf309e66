#pragma once
// The regression engine's lane probe: may a shared filter and the target filter run as a pair
// on the vector lanes?
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "sintonia/signal/transfer_function.h"
#include "kernels.h"

namespace sintonia::vrft::detail {

using signal::TransferFunction;

// The shared filter and the target filter run as a pair over whole blocks, one chunk per vector lane
// (kernels.h), when both have order 1..kMaxOrder, the block splits into L lanes of L k samples, and
// the lanes agree with the sequential filter on a probe (lanes_agree).
struct LanePair {
  kernels::LaneFilter w, t;
  std::vector<double> gw, gt, scratch;
  /// The pair for filters w and t on blocks of `block` samples, or none when their orders or the
  /// block do not fit the lanes or the probe finds the lanes inaccurate.
  static std::optional<LanePair> make(const TransferFunction& w, const TransferFunction& t, std::size_t block);
  // Each lane's output is its response from rest plus its response to its initial state. When poles
  // repeat near 1 the DF2T state is far larger than the output and that sum cancels: with poles
  // 0.99117 and 0.9566 twice each, lanes are off by about 1e-6 relative and the sequential filter by
  // 1e-10. So the lanes are used only if, on two blocks of white noise, both filters agree with
  // the sequential filter to 1e-12 of the output's peak (well-placed poles give 1e-13 or less).
  bool lanes_agree(const TransferFunction& wtf, const TransferFunction& ttf, std::size_t block);
  LanePair() = default;
  LanePair(LanePair&& o) noexcept
      : w(o.w), t(o.t), gw(std::move(o.gw)), gt(std::move(o.gt)), scratch(std::move(o.scratch)) {
    w.g = gw.data();
    t.g = gt.data();
  }
};

}  // namespace sintonia::vrft::detail
