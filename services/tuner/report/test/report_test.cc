// The report folder: report.json holds the numbers given (parsed back with protobuf's JSON
// parser into a google.protobuf.Struct), report.md exists, and the PLplot PNGs are real PNGs.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "sintonia/tuner/report_writer.h"

namespace sintonia::tuner {
namespace {

TrialTrace first_order_trial(const std::string& name) {
  TrialTrace t;
  t.name = name;
  t.loop_id = "L1";
  t.ts_s = 0.1;
  double y = 0.0, ym = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double r = (k / 50) % 2 == 0 ? 1.0 : -1.0;
    const double u = 0.2 * (r - y);
    t.reference.push_back(r);
    t.output.push_back(y);
    t.model_output.push_back(ym);
    t.control.push_back(u);
    y = 0.9 * y + 0.5 * u;
    ym = 0.5 * ym + 0.4 * r;
  }
  return t;
}

JobReport sample_report() {
  JobReport r;
  r.job_id = "job-42";
  r.asset_id = "a";
  r.recipe = "generic";
  r.requester = "op";
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.final_phase = wire::JobPhase::PHASE_DONE;
  StepReport s;
  s.name = "L1: METHOD_STANDARD";
  s.loop_id = "L1";
  s.method = "METHOD_STANDARD";
  s.outcome = "committed (guarded trial passed)";
  s.old_gains.names = {"kp"};
  s.old_gains.values = {0.2};
  s.old_gains.version = 1;
  s.new_gains.names = {"kp"};
  s.new_gains.values = {0.80000000000000004};
  s.new_gains.version = 2;
  s.jmr_before = 0.012345678901234567;
  s.jmr_after = 1.5e-20;
  s.jmr_predicted = 2.25e-21;
  s.jmr_predicted_current = 0.0123;
  s.jvr = 3.0e-7;
  s.condition_number = 17.25;
  s.k_flexible = std::numeric_limits<double>::quiet_NaN();
  s.quality.ok = true;
  s.quality.samples = 280;
  s.quality.expected_samples = 280;
  s.quality.received_samples = 280;
  s.quality.pe_order = 20;
  s.quality.regressor_condition_number = 4.5;
  s.quality.regressor_rank = 4;
  s.verified = true;
  s.verification = "ok: closed-loop poles max |z| = 0.5";
  s.max_pole_modulus = 0.5;
  s.arx_order = 1;
  s.figures = {{"envelope_worst_deviation_pct", 0.7}};
  r.steps = {s};
  r.trials = {first_order_trial("L1 trial \"1\""), first_order_trial("L1 guarded trial")};
  return r;
}

double num(const google::protobuf::Struct& s, const std::string& k) { return s.fields().at(k).number_value(); }

TEST(ReportWriter, WritesJsonWithTheNumbersMarkdownAndPngPlots) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("sintonia_report_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const JobReport rep = sample_report();
  const ReportFiles f = write_report(rep, root.string());
  EXPECT_EQ(f.dir, (root / "job-42").string());
  ASSERT_EQ(f.plots.size(), 2u);
  for (const auto& p : f.plots) {
    ASSERT_TRUE(fs::exists(p)) << p;
    std::ifstream in(p, std::ios::binary);
    char magic[8] = {};
    in.read(magic, 8);
    EXPECT_EQ(std::string(magic, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
    EXPECT_GT(fs::file_size(p), 20000u) << p;  // two panels, four curves, axes and labels
  }
  // Kept for a look with an image viewer when SINTONIA_KEEP_REPORT is set.
  if (const char* keep = std::getenv("SINTONIA_KEEP_REPORT")) fs::copy_file(f.plots[0], keep, fs::copy_options::overwrite_existing);

  std::ifstream jin(f.json);
  std::stringstream js;
  js << jin.rdbuf();
  google::protobuf::Struct doc;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(js.str(), &doc).ok()) << js.str();
  EXPECT_EQ(doc.fields().at("job_id").string_value(), "job-42");
  EXPECT_EQ(doc.fields().at("final_phase").string_value(), "PHASE_DONE");
  EXPECT_EQ(doc.fields().at("policy").string_value(), "APPLY_GUARDED_TRIAL");
  const auto& steps = doc.fields().at("steps").list_value();
  ASSERT_EQ(steps.values_size(), 1);
  const auto& s = steps.values(0).struct_value();
  EXPECT_EQ(num(s, "jmr_before"), 0.012345678901234567);  // 17 digits round-trip exactly
  EXPECT_EQ(num(s, "jmr_after"), 1.5e-20);
  EXPECT_EQ(num(s, "jmr_predicted"), 2.25e-21);
  EXPECT_EQ(num(s, "jmr_predicted_current"), 0.0123);
  EXPECT_EQ(num(s, "jvr"), 3.0e-7);
  EXPECT_EQ(num(s, "condition_number"), 17.25);
  EXPECT_EQ(s.fields().at("k_flexible").kind_case(), google::protobuf::Value::kNullValue);
  EXPECT_EQ(s.fields().at("old_gains").struct_value().fields().at("values").list_value().values(0).number_value(), 0.2);
  EXPECT_EQ(s.fields().at("new_gains").struct_value().fields().at("values").list_value().values(0).number_value(),
            0.80000000000000004);
  EXPECT_EQ(num(s.fields().at("new_gains").struct_value(), "version"), 2.0);
  const auto& q = s.fields().at("data_quality").struct_value();
  EXPECT_EQ(num(q, "pe_order"), 20.0);
  EXPECT_EQ(num(q, "regressor_condition_number"), 4.5);
  EXPECT_EQ(num(q, "gap_count"), 0.0);
  EXPECT_TRUE(s.fields().at("verified").bool_value());
  EXPECT_EQ(num(s.fields().at("figures").struct_value(), "envelope_worst_deviation_pct"), 0.7);
  EXPECT_EQ(doc.fields().at("plots").list_value().values(1).string_value(), "trial_2.png");
  const auto& trials = doc.fields().at("trials").list_value();
  ASSERT_EQ(trials.values_size(), 2);
  EXPECT_EQ(trials.values(1).struct_value().fields().at("data").string_value(), "trial_2.csv");
  EXPECT_EQ(num(trials.values(0).struct_value(), "samples"), static_cast<double>(rep.trials[0].output.size()));

  ASSERT_EQ(f.data.size(), 2u);
  std::ifstream cin(f.data[0]);
  std::string header, first;
  std::getline(cin, header);
  std::getline(cin, first);
  EXPECT_EQ(header, "k,t_s,reference,output,model_output,control");
  // The first row reads back exactly: k, t, r, y, Td r, u.
  const TrialTrace& t0 = rep.trials[0];
  std::vector<double> row;
  std::stringstream fields(first);
  for (std::string v; std::getline(fields, v, ',');) row.push_back(std::strtod(v.c_str(), nullptr));
  EXPECT_EQ(row, (std::vector<double>{0.0, 0.0, t0.reference[0], t0.output[0], t0.model_output[0], t0.control[0]}))
      << first;

  std::ifstream min(f.markdown);
  std::stringstream md;
  md << min.rdbuf();
  EXPECT_NE(md.str().find("| J_MR before (measured) | 0.0123457 |"), std::string::npos) << md.str();
  EXPECT_NE(md.str().find("| new gains | kp = 0.8 (v2, hash "), std::string::npos) << md.str();
  EXPECT_NE(md.str().find("![L1 guarded trial](trial_2.png)"), std::string::npos);
  fs::remove_all(root);
}

TEST(ReportWriter, AStepThatVerifiesNothingSaysSo) {
  JobReport rep = sample_report();
  rep.steps[0].verified = false;
  rep.steps[0].verification.clear();  // e.g. the cascade's validation trial
  const std::string md = report_markdown(rep);
  EXPECT_NE(md.find("| verification | - |"), std::string::npos) << md;
  EXPECT_EQ(md.find("not passed"), std::string::npos) << md;
}

TEST(ReportWriter, ATrialThatCannotBePlottedStillLeavesItsDataAndTheReport) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("sintonia_report_bad_" + std::to_string(::getpid()));
  fs::remove_all(root);
  JobReport rep = sample_report();
  rep.trials[1].control.pop_back();
  try {
    write_report(rep, root.string());
    ADD_FAILURE() << "expected a plot error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("written without a plot: trace:"), std::string::npos) << e.what();
  }
  const fs::path dir = root / "job-42";
  for (const char* name : {"report.json", "report.md", "trial_1.csv", "trial_1.png", "trial_2.csv"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  EXPECT_FALSE(fs::exists(dir / "trial_2.png"));
  fs::remove_all(root);
}

TEST(ReportWriter, PlotRejectsMismatchedTraces) {
  TrialTrace t = first_order_trial("x");
  t.control.pop_back();
  EXPECT_THROW(plot_trial(t, "/tmp/never.png"), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::tuner
