#pragma once
// The regression engine of the LTI methods (run_engine): plan the column filters, then stream every
// experiment through them into the QR of [Phi | target]; and the input checks it shares with the
// designers (vrft.cc).
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/signal/polynomial.h"
#include "sintonia/signal/transfer_function.h"
#include "sintonia/vrft/streaming_least_squares.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft::detail {

using signal::Poly;
using signal::TransferFunction;

std::string fmt(double v);
/// e.name, or "experiment <i>".
std::string exp_name(const Experiment& e, std::size_t i);
/// Throw std::invalid_argument naming who and field: s has not n samples / a sample is not finite.
void check_length(const std::vector<double>& s, const std::string& who, const char* field, std::size_t n);
void check_values(const std::vector<double>& s, const std::string& who, const char* field);
void check_signal(const std::vector<double>& s, const std::string& who, const char* field, std::size_t n);

// kW0/kW1: shared derived signals (one IIR filter of y or y2 per block), see Shared.
enum class Sig { kU, kY, kY2, kP, kIl, kW0, kW1 };

/// The data signal s of e (kU for the derived kW0, kW1) and its name in messages.
const std::vector<double>& signal_of(const Experiment& e, Sig s);
const char* field_of(Sig s);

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

// The engine's QR (and the instrument products), the rows it kept and their delay d.
struct EngineResult {
  StreamingLeastSquares ls;
  Eigen::MatrixXd ztphi;
  Eigen::VectorXd ztb;
  std::size_t rows = 0;
  std::size_t d = 0;
};

/// den with d more zeros at the end: the filter delayed by d samples.
Poly shift_den(Poly den, std::size_t d);

/// Streams every experiment through the column filters (each experiment from rest) and accumulates
/// the QR of [Phi | target] (and Z^T Phi, Z^T target when instruments are given). Every sample of
/// every signal it reads is checked to be finite on the way (the message names the first bad one).
EngineResult run_engine(Experiments exps, const std::vector<Column>& columns, const Column& target,
                        const std::vector<Column>* instruments, const Options& opt,
                        const std::vector<Shared>& shared = {});

}  // namespace sintonia::vrft::detail
