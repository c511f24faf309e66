// A program outside Sintonia, built against the installed VRFT library (tests/package): designs a
// PI by standard VRFT from one noise-free experiment on G(z) = 0.5/(z - 0.9) for the reference
// model Td(z) = 0.4/(z - 0.6). The ideal controller Td/(G (1 - Td)) = 0.8 (z - 0.9)/(z - 1) is in
// the class C(z) = rho + varrho z/(z - 1), so the design returns rho = 0.72, varrho = 0.08.
// Prints "rho R varrho V"; exits 1 if the design fails.
#include <cstdio>
#include <vector>

#include "sintonia/control/controller.h"
#include "sintonia/signal/filter.h"
#include "sintonia/signal/transfer_function.h"
#include "sintonia/vrft/design.h"

int main() {
  using sintonia::signal::TransferFunction;
  namespace vrft = sintonia::vrft;

  vrft::Experiment e;
  for (int k = 0; k < 400; ++k) e.u.push_back((k * 7919 % 13) < 6 ? 1.0 : -1.0);  // a rich +-1 input
  e.y = sintonia::signal::filter(TransferFunction({0.5}, {1.0, -0.9}), e.u);

  vrft::DesignSpec spec;
  spec.beta = sintonia::control::PiController().basis();
  spec.td = TransferFunction({0.4}, {1.0, -0.6});
  const vrft::VrftResult r = vrft::design(spec, {e});
  if (!r.ok()) {
    std::fprintf(stderr, "design failed: %s\n", r.reason.c_str());
    return 1;
  }
  std::printf("rho %.6f varrho %.6f\n", r.rho[0], r.rho[1]);
  return 0;
}
