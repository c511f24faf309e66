#pragma once
// The bounds on the work one design may ask for. A request (wire::TuningRequest, checked by
// tuner::request_bounds_problem before any work) or a spec (`sintonia design`, checked as it is
// read) beyond one of them is refused, naming its field or key; each figure is far above what the
// theses' designs use, and small enough that the work it allows is bounded (the table in
// services/tuner/README.md). One definition each: the live path and the CLI read these.
#include <cstddef>

namespace sintonia::vrft {

/// Coefficients of one polynomial (num or den) of a transfer function a request or spec gives:
/// an explicit Td, a user prefilter L, an LPV controller's Q. The theses' models have at most 6
/// (the UPS's T_diL, z (z - p0)^4). The engine forms products of these (L = Td (1 - Td), a column
/// L beta (1 - Td)/Td, of order ~3x Td's) and finds their roots by companion-matrix eigenvalues,
/// O(n^3): 2 ms at 64 coefficients, 20 ms at 192, 1.8 s at 1000, and minutes and 0.6 GB for a
/// 5001-order den. Beyond a few tens of coefficients the roots of a polynomial in double are lost
/// to rounding anyway.
inline constexpr std::size_t kMaxTfCoefficients = 64;

/// Poles at the origin a reference-model designer adds (the second-order model's delay: spec
/// so.delay, request reference_model.params.delay_samples). Its Td's den is a second-order one
/// times z^delay, so the delay is bounded by the coefficient cap, not by a figure of its own: a
/// delay of 10^4 samples would make Td's den a 10^4-order polynomial whose roots take minutes.
inline constexpr int kMaxDesignerDelaySamples = static_cast<int>(kMaxTfCoefficients) - 3;

/// A reference model's time constant in samples (spec so.settling_time_s / so.ts_s and
/// quad.t_m_s / quad.ts_s; request reference_model.params settling_time_s and t_m_s over the
/// loop's ts_s). A model that settles in more samples than a live dataset holds cannot be seen
/// settling in any dataset; its poles are then within 1e-5 of z = 1.
inline constexpr double kMaxModelHorizonSamples = 1e6;

/// Yule-Walker AR order of the spectral prefilter's fits (spec prefilter.ar_order): O(N order)
/// per experiment; the default 8 already resolves Phi_u far finer than L needs.
inline constexpr int kMaxSpectralArOrder = 64;

/// Parameters of a controller basis (the regression's columns p; spec lpv.n x (lpv.basis_degree
/// + 1)): the least squares cost O(N p^2) and O(block_rows p) memory. The theses' largest is 9
/// (the CSTR's LPV PID with a quadratic basis).
inline constexpr std::size_t kMaxControllerParameters = 64;

/// Samples of one offline design: the rows of every --data file together (and of each --iv-data
/// file), and the samples `sintonia evaluate` simulates. 10^7 rows of t,u,y are 240 MB as
/// doubles (the CSV is read a line at a time); the design's engine takes ~0.1 s over them
/// (BENCHMARKS.md, 10^7 x 6), parsing the text a few seconds.
inline constexpr std::size_t kMaxDatasetSamples = 10'000'000;
/// Columns of one CSV file: a design reads at most five (u, y, p, r, t).
inline constexpr std::size_t kMaxCsvColumns = 64;

/// Samples of one live dataset (an experiment's duration_s over its loop's ts_s, and the samples
/// the recorder returns). Lower than offline: the tuner daemon serves several jobs at once and
/// keeps each step's dataset (four signals, 32 MB at this cap) with its verification's
/// simulations. It is 46 s at the UPS's 21.6 kHz, 68 min at the quadcopter's 244 Hz; the
/// recipes' longest trial is 4.9 s (UPS) and 360 s at 10 Hz (CSTR).
inline constexpr std::size_t kMaxLiveDatasetSamples = 1'000'000;

/// An experiment design's times (duration_s, settle_s, period_s, load_step_at_s,
/// load_step_duration_s, max_saturation_s; a steps design without duration: levels x period_s).
/// The controller caps each loop's experiments lower (its experiment_max_duration_s, 60 s by
/// default); this is the tuner's own bound before anything is sent.
inline constexpr double kMaxExcitationDurationS = 3600.0;
/// Tones of a multisine: the controller evaluates every tone at every sample, in real time.
inline constexpr std::size_t kMaxExcitationTones = 64;
/// Levels of a steps design (each held period_s).
inline constexpr std::size_t kMaxExcitationLevels = 10'000;

/// A request's experiment_timeout_s (covers settle_s + duration_s of one experiment and the
/// dataset's retrieval) and job_timeout_s (the job holds its loops' leases until it ends).
inline constexpr double kMaxExperimentTimeoutS = 2.0 * kMaxExcitationDurationS;
inline constexpr double kMaxJobTimeoutS = 86400.0;

/// A request's job_id becomes part of file names (the report directory, the journal) and of
/// request and experiment ids: 1 to this many characters from [A-Za-z0-9._-], the first a letter
/// or a digit (no ".", "..", hidden or option-like names).
inline constexpr std::size_t kMaxJobIdLength = 64;
/// A request's loop_ids (the largest recipe, the quadcopter cascade, tunes 3) and
/// reference_model.params (the designers read at most 6).
inline constexpr std::size_t kMaxLoopsPerJob = 8;
inline constexpr std::size_t kMaxModelParams = 16;

}  // namespace sintonia::vrft
