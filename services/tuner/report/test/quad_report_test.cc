// The report of a real job: the quadcopter cascade recipe run by the engine on the plantsim roll
// axis, written with write_report. The JSON's figures are the engine's own, and every trial has
// its PNG. SINTONIA_KEEP_REPORT_DIR=<dir> keeps the folder for a look.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "../../job/test/quad_world.h"
#include "sintonia/tuner/report_writer.h"

namespace sintonia::tuner {
namespace {

TEST(QuadcopterJobReport, HoldsTheEngineFiguresAndOnePngPerTrial) {
  namespace fs = std::filesystem;
  testing::QuadFixture f;
  f.h->request(testing::quad_request(wire::FilterKind::FILTER_UNITY));
  const auto reports = f.h->all<WriteReport>();
  ASSERT_EQ(reports.size(), 1u);
  const JobReport& rep = reports[0].report;
  ASSERT_EQ(rep.final_phase, wire::JobPhase::PHASE_DONE) << rep.reason;
  const char* keep = std::getenv("SINTONIA_KEEP_REPORT_DIR");
  const fs::path root = keep ? fs::path(keep) : fs::temp_directory_path() / ("sintonia_qr_" + std::to_string(::getpid()));
  const ReportFiles files = write_report(rep, root.string());
  // Trials: rate (trial + guarded), angle (trial + guarded), validation, velocity (trial + guarded).
  ASSERT_EQ(rep.trials.size(), 7u);
  ASSERT_EQ(files.plots.size(), 7u);
  for (const auto& p : files.plots) {
    std::ifstream in(p, std::ios::binary);
    char magic[8] = {};
    in.read(magic, 8);
    EXPECT_EQ(std::string(magic, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
    EXPECT_GT(fs::file_size(p), 20000u) << p;
  }
  std::ifstream jin(files.json);
  std::stringstream js;
  js << jin.rdbuf();
  google::protobuf::Struct doc;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(js.str(), &doc).ok());
  const auto& steps = doc.fields().at("steps").list_value();
  ASSERT_EQ(steps.values_size(), 4);
  for (int i = 0; i < 4; ++i) {
    const auto& s = steps.values(i).struct_value().fields();
    const StepReport& e = rep.steps[static_cast<std::size_t>(i)];
    if (std::isfinite(e.jmr_before)) {
      EXPECT_EQ(s.at("jmr_before").number_value(), e.jmr_before);
    }
    EXPECT_EQ(s.at("jmr_after").number_value(), e.jmr_after);
    EXPECT_EQ(s.at("new_gains").struct_value().fields().at("values").list_value().values(0).number_value(),
              e.new_gains.values[0]);
    EXPECT_EQ(s.at("data_quality").struct_value().fields().at("pe_order").number_value(),
              static_cast<double>(e.quality.pe_order));
  }
  if (!keep) fs::remove_all(root);
}

}  // namespace
}  // namespace sintonia::tuner
