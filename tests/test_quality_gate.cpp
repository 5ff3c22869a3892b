// The quality gate: cefm's full method on the PSB development models must score no worse
// than the values recorded in tests/quality_baseline.json (1 - Rand index, cut discrepancy
// and Hamming distance, each within 0.005). A change that improves them records the new
// values in that file in the same commit, so quality only goes up.
#include "eval/psb.h"
#include <cefm/cefm.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "test_data.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;

TEST(QualityGate, DevSetScoresDoNotRegress) {
  const fs::path psb = fs::path(CEFM_DATA_DIR) / "psb";
  CEFM_REQUIRE_DATA("psb/off");
  std::ifstream in(fs::path(CEFM_SOURCE_DIR) / "tests" / "quality_baseline.json");
  ASSERT_TRUE(in) << "tests/quality_baseline.json is missing";
  const nlohmann::json baseline = nlohmann::json::parse(in);
  const double tolerance = baseline.at("tolerance").get<double>();

  PsbOptions options;
  options.benchmark_dir = psb.string();
  options.results_dir = (fs::temp_directory_path() / "cefm_quality_gate").string();
  options.ids = baseline.at("ids").get<std::string>();
  const PsbRun run = run_psb(options, [](const std::string& off) {
    return segment(read_mesh(off)).labels;
  });
  fs::remove_all(options.results_dir);
  ASSERT_EQ(run.failed, 0);
  ASSERT_EQ(static_cast<int>(run.models.size()), baseline.at("models").get<int>());
  ASSERT_TRUE(run.overall.cd.has_value());

  const auto& b = baseline.at("overall");
  const double ri = run.overall.ri, hd = run.overall.hd, cd = *run.overall.cd;
  std::printf("dev set: 1-RI %.4f (baseline %.4f), HD %.4f (%.4f), CD %.4f (%.4f), parts %.1f\n",
              ri, b.at("ri").get<double>(), hd, b.at("hd").get<double>(), cd,
              b.at("cd").get<double>(), run.parts);
  EXPECT_LE(ri, b.at("ri").get<double>() + tolerance) << "1 - Rand index got worse";
  EXPECT_LE(hd, b.at("hd").get<double>() + tolerance) << "Hamming distance got worse";
  EXPECT_LE(cd, b.at("cd").get<double>() + tolerance) << "cut discrepancy got worse";
}

}  // namespace
}  // namespace cefm
