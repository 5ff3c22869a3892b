// The quality gate: cefm's full method on the PSB development models must score no worse
// than the values recorded in tests/quality_baseline.json. Every metric the baseline records
// is checked: the overall means of the benchmark's seven (1 - Rand index, Hamming distance
// and its missing and false-alarm rates, cut discrepancy, global and local consistency
// error) each within `tolerance`; each category's 1 - Rand index within
// `category_tolerance`, so that one category cannot get much worse while the mean hides it;
// and the mean part count within `parts_tolerance` of the recorded one. A baseline that names
// a metric this test does not know, or lacks one, fails too. The file changes only through
// scripts/update-quality-baseline.py, which refuses to record a worse value: a looser gate is
// a deliberate edit by hand.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "eval/psb.h"
#include "test_data.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The benchmark's metrics by the names the baseline (and psb_summary_json) uses; the cut
// discrepancy is NaN when no comparison had one.
const std::map<std::string, std::function<double(const PsbScores&)>>& metrics() {
  static const std::map<std::string, std::function<double(const PsbScores&)>> m = {
      {"ri", [](const PsbScores& s) { return s.ri; }},
      {"hd", [](const PsbScores& s) { return s.hd; }},
      {"rm", [](const PsbScores& s) { return s.rm; }},
      {"rf", [](const PsbScores& s) { return s.rf; }},
      {"cd", [](const PsbScores& s) { return s.cd.value_or(std::nan("")); }},
      {"gce", [](const PsbScores& s) { return s.gce; }},
      {"lce", [](const PsbScores& s) { return s.lce; }},
  };
  return m;
}

json load_baseline() {
  std::ifstream in(fs::path(CEFM_SOURCE_DIR) / "tests" / "quality_baseline.json");
  if (!in) return json();
  return json::parse(in, nullptr, false);
}

TEST(QualityGate, BaselineRecordsEveryMetricAndCategory) {
  const json b = load_baseline();
  ASSERT_TRUE(b.is_object()) << "tests/quality_baseline.json is missing or not JSON";
  for (const char* key : {"tolerance", "category_tolerance", "parts_tolerance", "parts"}) {
    ASSERT_TRUE(b.contains(key) && b.at(key).is_number()) << key;
  }
  std::set<std::string> recorded;
  for (const auto& [name, value] : b.at("overall").items()) {
    EXPECT_TRUE(metrics().count(name)) << "the baseline records an unknown metric: " << name;
    EXPECT_TRUE(value.is_number()) << name;
    recorded.insert(name);
  }
  for (const auto& [name, getter] : metrics()) {
    EXPECT_TRUE(recorded.count(name)) << "the baseline lacks the overall " << name;
  }
  // Every category of the development set but Spring, which the benchmark leaves out.
  std::set<std::string> categories;
  for (const auto& [name, scores] : b.at("categories").items()) {
    categories.insert(name);
    ASSERT_TRUE(scores.is_object()) << name;
    EXPECT_EQ(scores.size(), 1u) << name << ": only 1 - RI is recorded per category";
    EXPECT_TRUE(scores.contains("ri") && scores.at("ri").is_number()) << name;
  }
  std::set<std::string> expected;
  for (int id = 1; id <= 400; id += 20) {
    if (psb_category(id) != "Spring") expected.insert(psb_category(id));
  }
  EXPECT_EQ(categories, expected);
}

TEST(QualityGate, DevSetScoresDoNotRegress) {
  CEFM_REQUIRE_DATA("psb/off");
  const json baseline = load_baseline();
  ASSERT_TRUE(baseline.is_object()) << "tests/quality_baseline.json is missing or not JSON";
  const double tolerance = baseline.at("tolerance").get<double>();
  const double category_tolerance = baseline.at("category_tolerance").get<double>();
  const double parts_tolerance = baseline.at("parts_tolerance").get<double>();

  PsbOptions options;
  options.benchmark_dir = test::data_path("psb").string();
  options.results_dir = (fs::temp_directory_path() / "cefm_quality_gate").string();
  options.ids = baseline.at("ids").get<std::string>();
  const PsbRun run =
      run_psb(options, [](const std::string& off) { return segment(read_mesh(off)).labels; });
  fs::remove_all(options.results_dir);
  ASSERT_EQ(run.failed, 0);
  ASSERT_EQ(static_cast<int>(run.models.size()), baseline.at("models").get<int>());
  ASSERT_TRUE(run.overall.cd.has_value());

  for (const auto& [name, recorded] : baseline.at("overall").items()) {
    ASSERT_TRUE(metrics().count(name)) << "unknown metric " << name;
    const double got = metrics().at(name)(run.overall);
    const double want = recorded.get<double>();
    std::printf("dev set %-3s %.6f (baseline %.6f)\n", name.c_str(), got, want);
    EXPECT_LE(got, want + tolerance) << "the overall " << name << " got worse";
  }
  std::map<std::string, double> category_ri;
  for (const PsbCategoryResult& c : run.categories) {
    EXPECT_EQ(c.failed, 0) << c.name;
    category_ri[c.name] = c.scores.ri;
  }
  const json& categories = baseline.at("categories");
  EXPECT_EQ(category_ri.size(), categories.size());
  for (const auto& [name, recorded] : categories.items()) {
    ASSERT_TRUE(category_ri.count(name)) << "no result for the category " << name;
    const double want = recorded.at("ri").get<double>();
    std::printf("%-9s 1-RI %.6f (baseline %.6f)\n", name.c_str(), category_ri[name], want);
    EXPECT_LE(category_ri[name], want + category_tolerance) << name << ": 1 - RI got worse";
  }
  const double parts = baseline.at("parts").get<double>();
  std::printf("parts per model %.3f (baseline %.3f)\n", run.parts, parts);
  EXPECT_NEAR(run.parts, parts, parts_tolerance) << "the mean part count moved";
}

}  // namespace
}  // namespace cefm
