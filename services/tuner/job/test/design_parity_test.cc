// One design, two ways in: the offline CLI (`sintonia design`: a spec file and a CSV -> make_setup
// -> vrft::design) and the live job (a TuningRequest -> JobEngine -> vrft::design) on the same data
// and the same design, named by the same words, give bit-identical gains for every method.
// IV and joint have no recipe yet (make_recipe refuses them: IV needs two trials, joint the
// inductor current of the voltage loop's trial); their live path is the engine's converter
// (the request's prefilter and model -> RecipeStep -> design_spec) without the engine's events.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "harness.h"
#include "json_out.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/signal/filter.h"
#include "sintonia/tuner/commands.h"
#include "sintonia/tuner/step_design.h"
#include "sintonia/vrft/design.h"
#include "sintonia/vrft/limits.h"

namespace sintonia::tuner {
namespace {

using signal::TransferFunction;

constexpr double kTs = 0.1;
constexpr std::size_t kN = 1500;

// Piecewise-constant random levels in [-1, 1], held `hold` samples, fixed seed.
std::vector<double> random_steps(std::size_t n, unsigned seed, std::size_t hold) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  std::vector<double> s(n);
  for (std::size_t k = 0; k < n; ++k) s[k] = k % hold == 0 ? d(gen) : s[k - 1];
  return s;
}

// The trial both paths read: u and r random steps, y = G u (+ a little noise after the first
// sample, which stays 0: the LPV job measures from y(0)), p in [0.4, 1.6], y2 a second run of the
// same u with other noise, i_l = Gi u.
struct Trial {
  std::vector<double> u, y, r, p, y2, i_l;
  Trial() {
    u = random_steps(kN, 3, 5);
    r = random_steps(kN, 4, 40);
    const auto y0 = signal::filter(TransferFunction({0.5}, {1.0, -0.9}), u);
    const auto n1 = random_steps(kN, 5, 1), n2 = random_steps(kN, 6, 1);
    y = y2 = y0;
    for (std::size_t k = 1; k < kN; ++k) {
      y[k] += 1e-3 * n1[k];
      y2[k] += 1e-3 * n2[k];
    }
    p.resize(kN);
    for (std::size_t k = 0; k < kN; ++k) p[k] = 1.0 + 0.6 * std::sin(0.01 * static_cast<double>(k));
    i_l = signal::filter(TransferFunction({0.2, -0.1}, {1.0, -0.5}), u);
  }
};
const Trial& trial() {
  static const Trial t;
  return t;
}

// One design in both vocabularies' carriers: the spec file's lines and the request's fields.
struct Case {
  std::string name;
  std::string spec;  // method, controller, prefilter lines (reference: Td below)
  wire::TuningMethod method;
  wire::ControllerClass cls;
  wire::FilterKind filter;
  wire::TransferFunction user_filter{};
  std::int32_t ar_order = 0;
};

const wire::TransferFunction kTd{{0.4}, {1.0, -0.6}};  // Td = 0.4/(z - 0.6), unit gain
const std::string kTdSpec = "reference = explicit\ntd.num = 0.4\ntd.den = 1 -0.6\n";

// -------------------------------------------------------------------------------- offline path
class Dir {
 public:
  Dir() : path_(std::filesystem::temp_directory_path() /
                ("sintonia_design_parity_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()))) {
    std::filesystem::create_directories(path_);
  }
  ~Dir() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    const auto p = (path_ / name).string();
    std::ofstream(p) << text;
    return p;
  }

 private:
  std::filesystem::path path_;
};

std::string exact(double v) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);  // shortest round trip
}

std::string csv(const std::vector<std::pair<std::string, const std::vector<double>*>>& cols) {
  std::ostringstream os;
  os << "t";
  for (const auto& c : cols) os << "," << c.first;
  os << "\n";
  for (std::size_t k = 0; k < kN; ++k) {
    os << exact(static_cast<double>(k) * kTs);
    for (const auto& c : cols) os << "," << exact((*c.second)[k]);
    os << "\n";
  }
  return os.str();
}

// `sintonia design --spec ... --data ... --json`, its gain_vector read back exactly.
std::vector<double> offline_gains(const Case& c) {
  const Trial& t = trial();
  const Dir dir;
  std::vector<std::string> args{"--spec", dir.write("d.spec", c.spec + kTdSpec), "--json", "--data",
                                dir.write("d.csv", csv({{"u", &t.u}, {"y", &t.y}, {"r", &t.r}, {"p", &t.p},
                                                        {"i_l", &t.i_l}}))};
  if (c.method == wire::TuningMethod::METHOD_IV) {
    args.push_back("--iv-data");
    args.push_back(dir.write("iv.csv", csv({{"u", &t.u}, {"y", &t.y2}})));
  }
  std::ostringstream out, err;
  const int rc = cmd_design(args, out, err);
  EXPECT_TRUE(rc == kExitOk || rc == kExitDesignFailed) << err.str();
  const json::Json doc = sintonia::testing::document(out.str());
  if (doc.is_discarded() || !doc.contains("gain_vector")) {
    ADD_FAILURE() << "no gain_vector in " << out.str() << err.str();
    return {};
  }
  return doc["gain_vector"].get<std::vector<double>>();
}

// ----------------------------------------------------------------------------------- live path
LoopConfig loop_of_class(wire::ControllerClass cls) {
  LoopConfig l;
  l.descriptor.asset_id = "a";
  l.descriptor.loop_id = "L";
  l.descriptor.controller_class = cls;
  l.descriptor.ts_s = kTs;
  l.descriptor.allowed_requesters = {"op"};
  l.spec.loop_id = "L";
  l.spec.ts_s = kTs;
  l.spec.controller_class = cls;
  if (cls == wire::ControllerClass::CTRL_LPV_PID) {
    l.descriptor.schedule_signal = "p";
    l.spec.lpv_degree = 1;
  }
  const std::size_t n = controller::structure_gain_count(l.spec);
  for (std::size_t i = 0; i < n; ++i) l.spec.gain_names.push_back("g" + std::to_string(i));
  l.spec.bounds.assign(n, {-1e6, 1e6});
  l.spec.u_min = -1e6;
  l.spec.u_max = 1e6;
  const controller::GainBook book(l.spec, std::vector<double>(n, 0.0));
  l.active = testing::wire_set("a", *book.active(), cls);
  return l;
}

wire::TuningRequest request_of(const Case& c) {
  wire::TuningRequest r;
  r.req.request_id = "req-" + c.name;
  r.req.requester = "op";
  r.job_id = c.name;
  r.asset_id = "a";
  r.loop_ids = {"L"};
  r.recipe = c.method == wire::TuningMethod::METHOD_LPV ? "lpv" : "generic";
  r.method = c.method;
  r.controller_class = c.cls;
  r.reference_model.kind = wire::ReferenceModelKind::REF_EXPLICIT;
  r.reference_model.model = kTd;
  r.filter = c.filter;
  r.user_filter = c.user_filter;
  r.spectral_ar_order = c.ar_order;
  r.experiment.excitation = wire::ExcitationKind::EXC_STEPS;
  r.experiment.amplitude = 1.0;
  r.experiment.period_s = 0.5;
  r.experiment.duration_s = static_cast<double>(kN) * kTs;
  r.policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
  r.experiment_timeout_s = 1e3;
  r.job_timeout_s = 1e4;
  return r;
}

Dataset dataset(const std::string& id, bool schedule) {
  const Trial& t = trial();
  Dataset d;
  d.experiment_id = id;
  d.loop_id = "L";
  d.control = t.u;
  d.measurement = t.y;
  d.reference = t.r;
  if (schedule) d.schedule = t.p;
  d.expected_samples = d.received_samples = kN;
  return d;
}

// The request through the job engine (the generic or lpv recipe, APPLY_LOG_ONLY): the candidate's
// gains, as the job's report logs them.
std::vector<double> live_gains(const Case& c) {
  const bool lpv = c.method == wire::TuningMethod::METHOD_LPV;
  testing::Harness h({loop_of_class(c.cls)},
                     [lpv](const std::string&, const std::string& id, const std::string&, const wire::ExperimentDesign&) {
                       return dataset(id, lpv);
                     });
  const auto o = h.request(request_of(c));
  EXPECT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto reports = h.all<WriteReport>();
  if (reports.empty() || reports.back().report.steps.empty()) {
    ADD_FAILURE() << c.name << ": no report";
    return {};
  }
  const StepReport& step = reports.back().report.steps.back();
  EXPECT_EQ(step.outcome, "logged (APPLY_LOG_ONLY)") << c.name << ": " << step.verification;
  return step.new_gains.values;
}

// IV and joint: the request's design through the engine's converter, with the trial the engine
// would have (the instrument run, the inductor current).
std::vector<double> converted_gains(const Case& c) {
  const wire::TuningRequest req = request_of(c);
  RecipeStep st;
  st.method = req.method;
  st.td = reference_model_from_spec(req.reference_model, kTs);
  st.prefilter = prefilter_from_request(req);
  const vrft::DesignSpec spec = design_spec(st, loop_of_class(c.cls));
  const Trial& t = trial();
  vrft::Experiment e;
  e.u = t.u;
  e.y = t.y;
  e.r = t.r;
  if (spec.method == vrft::Method::kIv) e.y2 = t.y2;
  if (spec.method == vrft::Method::kJoint) e.i_l = t.i_l;
  const vrft::VrftResult res = vrft::design(spec, {e});
  return {res.rho.data(), res.rho.data() + res.rho.size()};
}

void expect_bit_identical(const std::vector<double>& offline, const std::vector<double>& live, const std::string& what) {
  ASSERT_EQ(offline.size(), live.size()) << what;
  ASSERT_FALSE(offline.empty()) << what;
  for (std::size_t i = 0; i < offline.size(); ++i) EXPECT_EQ(offline[i], live[i]) << what << ": gain " << i;
}

using wire::ControllerClass;
using wire::FilterKind;
using wire::TuningMethod;

const wire::TransferFunction kUserL{{0.3}, {1.0, -0.7}};

TEST(DesignParity, OfflineAndLiveGiveBitIdenticalGainsForEveryMethod) {
  const std::vector<Case> engine_cases{
      {"standard", "method = standard\ncontroller = pi\n", TuningMethod::METHOD_STANDARD, ControllerClass::CTRL_PI,
       FilterKind::FILTER_TD_ONE_MINUS_TD},
      {"standard-spectral", "method = standard\ncontroller = pi\nprefilter = spectral\nprefilter.ar_order = 3\n",
       TuningMethod::METHOD_STANDARD, ControllerClass::CTRL_PI, FilterKind::FILTER_SPECTRAL, {}, 3},
      {"flexible", "method = flexible\ncontroller = p\n", TuningMethod::METHOD_FLEXIBLE, ControllerClass::CTRL_P,
       FilterKind::FILTER_TD_SQUARED_NORMALIZED},
      {"lpv", "method = lpv\ncontroller = lpv_pid\nlpv.basis_degree = 1\n", TuningMethod::METHOD_LPV,
       ControllerClass::CTRL_LPV_PID, FilterKind::FILTER_TD_ONE_MINUS_TD},
      {"feedback", "method = feedback\n", TuningMethod::METHOD_FEEDBACK, ControllerClass::CTRL_FEEDBACK_GAIN,
       FilterKind::FILTER_TD_SQUARED},
      {"feedback-normalized", "method = feedback\nprefilter = td_squared_normalized\n", TuningMethod::METHOD_FEEDBACK,
       ControllerClass::CTRL_FEEDBACK_GAIN, FilterKind::FILTER_TD_SQUARED_NORMALIZED},
      {"feedback-user", "method = feedback\nprefilter = user\nprefilter.num = 0.3\nprefilter.den = 1 -0.7\n",
       TuningMethod::METHOD_FEEDBACK, ControllerClass::CTRL_FEEDBACK_GAIN, FilterKind::FILTER_USER, kUserL},
  };
  for (const Case& c : engine_cases) expect_bit_identical(offline_gains(c), live_gains(c), c.name);

  const std::vector<Case> converter_cases{
      {"iv", "method = iv\ncontroller = pi\n", TuningMethod::METHOD_IV, ControllerClass::CTRL_PI,
       FilterKind::FILTER_TD_ONE_MINUS_TD},
      {"joint", "method = joint\ncontroller = pi\nprefilter = unity\n", TuningMethod::METHOD_JOINT,
       ControllerClass::CTRL_PI, FilterKind::FILTER_UNITY},
  };
  for (const Case& c : converter_cases) expect_bit_identical(offline_gains(c), converted_gains(c), c.name);
}

// The bug of issue 21: the job solved METHOD_FEEDBACK with Td^2 whatever the request's filter.
TEST(DesignParity, FeedbackSolvesWithTheRequestedPrefilter) {
  const Case squared{"fb-squared", "", TuningMethod::METHOD_FEEDBACK, ControllerClass::CTRL_FEEDBACK_GAIN,
                     FilterKind::FILTER_TD_SQUARED};
  const Case user{"fb-user", "", TuningMethod::METHOD_FEEDBACK, ControllerClass::CTRL_FEEDBACK_GAIN,
                  FilterKind::FILTER_USER, kUserL};
  const auto a = live_gains(squared), b = live_gains(user);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NE(a[0], b[0]);
  // The user's L, as the core solves it.
  const Trial& t = trial();
  vrft::Experiment e;
  e.u = t.u;
  e.y = t.y;
  e.r = t.r;
  const auto want = vrft::design_feedback_path({e}, TransferFunction(kTd.num, kTd.den), {TransferFunction()},
                                               vrft::Prefilter::custom(TransferFunction(kUserL.num, kUserL.den)));
  EXPECT_EQ(b[0], want.rho(0));
}

// FILTER_SPECTRAL's AR order travels in the request (spectral_ar_order; 0: the default 8).
TEST(DesignParity, SpectralArOrderTravelsInTheRequest) {
  Case c{"spectral", "", TuningMethod::METHOD_STANDARD, ControllerClass::CTRL_PI, FilterKind::FILTER_SPECTRAL};
  c.ar_order = 2;
  const auto two = live_gains(c);
  c.ar_order = 0;
  const auto dflt = live_gains(c);
  c.ar_order = 8;
  const auto eight = live_gains(c);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_NE(two, eight);
  EXPECT_EQ(dflt, eight);
  c.ar_order = vrft::kMaxSpectralArOrder + 1;
  EXPECT_THROW(prefilter_from_request(request_of(c)), std::invalid_argument);
}

// The words: every wire enumerator is its prefix and the core's word, upper case.
TEST(DesignParity, WireEnumsAndCoreShareTheirWords) {
  const auto upper = [](std::string s) {
    for (char& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    return s;
  };
  const auto& methods = wire::EnumInfo<wire::TuningMethod>::kNames;
  for (std::size_t i = 0; i < methods.size(); ++i)
    EXPECT_EQ(std::string(methods[i]), "METHOD_" + upper(vrft::to_string(method_of(static_cast<wire::TuningMethod>(i)))));
  const auto& filters = wire::EnumInfo<wire::FilterKind>::kNames;
  for (std::size_t i = 0; i < filters.size(); ++i) {
    wire::TuningRequest r;
    r.filter = static_cast<wire::FilterKind>(i);
    r.user_filter = kUserL;
    EXPECT_EQ(std::string(filters[i]), "FILTER_" + upper(vrft::to_string(prefilter_from_request(r).kind)));
  }
}

}  // namespace
}  // namespace sintonia::tuner
