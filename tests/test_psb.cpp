// The benchmark runner on the PSB development subset: id lists, categories, human mode, and
// reuse mode scoring a human segmentation copied into a results folder.
#include "io/mesh_io.h"
#include "eval/metrics.h"
#include "eval/psb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

#include "test_data.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;

fs::path psb_dir() { return fs::path(CEFM_DATA_DIR) / "psb"; }

TEST(Psb, ParsesIdLists) {
  EXPECT_EQ(parse_id_list("1-4,21-24,381"),
            (std::vector<int>{1, 2, 3, 4, 21, 22, 23, 24, 381}));
  EXPECT_EQ(parse_id_list(" 3 , 1-2,2 "), (std::vector<int>{1, 2, 3}));
  EXPECT_THROW(parse_id_list("4-1"), std::invalid_argument);
  EXPECT_THROW(parse_id_list("1,,2"), std::invalid_argument);
  EXPECT_THROW(parse_id_list("a"), std::invalid_argument);
  EXPECT_THROW(parse_id_list("-3"), std::invalid_argument);
  EXPECT_EQ(filter_ids({1, 2, 3, 21, 400}, "2-21"), (std::vector<int>{2, 3, 21}));
  EXPECT_EQ(filter_ids({1, 2}, ""), (std::vector<int>{1, 2}));
}

TEST(Psb, Categories) {
  EXPECT_EQ(psb_category(1), "Human");
  EXPECT_EQ(psb_category(20), "Human");
  EXPECT_EQ(psb_category(21), "Cup");
  EXPECT_EQ(psb_category(270), "Spring");
  EXPECT_EQ(psb_category(281), "Armadillo");
  EXPECT_EQ(psb_category(400), "FourLeg");
  EXPECT_EQ(psb_category_index(401), -1);
  EXPECT_EQ(psb_category_index(0), -1);
}

TEST(Psb, LocatesBothLayouts) {
  const fs::path tmp = fs::temp_directory_path() / ("cefm_psb_layout_" + std::to_string(getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp / "full" / "data" / "off");
  fs::create_directories(tmp / "full" / "data" / "seg" / "Benchmark" / "1");
  fs::create_directories(tmp / "small" / "off");
  fs::create_directories(tmp / "small" / "seg");
  for (const char* name : {"1.off", "261.off", "12.off", "x.off", "3.ply"}) {
    std::ofstream((tmp / "full" / "data" / "off" / name).string()) << "OFF\n0 0 0\n";
  }
  const auto full = locate_psb((tmp / "full").string());
  ASSERT_TRUE(full.has_value());
  EXPECT_TRUE(full->full);
  EXPECT_EQ(list_psb_models(*full), (std::vector<int>{1, 12}));  // Spring and non-ids skipped
  const auto data = locate_psb((tmp / "full" / "data").string());
  ASSERT_TRUE(data.has_value());
  EXPECT_TRUE(data->full);
  const auto small = locate_psb((tmp / "small").string());
  ASSERT_TRUE(small.has_value());
  EXPECT_FALSE(small->full);
  EXPECT_FALSE(locate_psb((tmp / "nothing").string()).has_value());
  PsbOptions options;
  options.benchmark_dir = (tmp / "nothing").string();
  options.human = true;
  EXPECT_THROW(run_psb(options, nullptr), std::runtime_error);
  fs::remove_all(tmp);
}

TEST(Psb, HumanModeOnFirstHumans) {
  CEFM_REQUIRE_DATA("psb/off");
  PsbOptions options;
  options.benchmark_dir = psb_dir().string();
  options.ids = "1-4,5,261";
  options.human = true;
  const PsbRun run = run_psb(options, nullptr);
  ASSERT_EQ(run.models.size(), 4u);
  EXPECT_EQ(run.missing, (std::vector<int>{5}));  // Spring is not "missing"
  EXPECT_EQ(run.failed, 0);
  ASSERT_EQ(run.categories.size(), 1u);
  EXPECT_EQ(run.categories[0].name, "Human");

  // Independent mean of the per-model values, and each model's value against its pairs.
  double ri = 0.0, cd = 0.0;
  for (const PsbModelResult& m : run.models) {
    ASSERT_TRUE(m.ok()) << m.error;
    EXPECT_GE(m.references, 2);
    const int pairs = m.references * (m.references - 1) / 2;
    EXPECT_EQ(m.scores.count, pairs);
    EXPECT_NEAR(m.scores.rm, m.scores.rf, 1e-12);  // both directions of every pair
    ASSERT_TRUE(m.scores.cd.has_value());
    ri += m.scores.ri;
    cd += *m.scores.cd;
  }
  EXPECT_NEAR(run.overall.ri, ri / 4, 1e-12);
  EXPECT_NEAR(*run.overall.cd, cd / 4, 1e-12);
  EXPECT_NEAR(run.categories[0].scores.ri, run.overall.ri, 1e-12);
  // Humans largely agree on people: a small but non-zero 1 - RI.
  EXPECT_GT(run.overall.ri, 0.01);
  EXPECT_LT(run.overall.ri, 0.25);

  // Model 1 by hand: the mean over its unordered pairs.
  const auto layout = locate_psb(psb_dir().string());
  const auto refs = psb_human_segmentations(*layout, 1);
  auto loaded = io::read_mesh((psb_dir() / "off" / "1.off").string());
  ASSERT_TRUE(loaded.ok());
  const TriMesh mesh(loaded.value().positions, loaded.value().triangles);
  const SegmentationEvaluator eval(mesh);
  std::vector<SegmentationEvaluator::Prepared> p;
  for (const auto& path : refs) p.push_back(eval.prepare(io::read_seg(path).value()));
  double sum = 0.0;
  int n = 0;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j, ++n) sum += eval.compare(p[j], p[i]).ri;
  EXPECT_NEAR(run.models[0].scores.ri, sum / n, 1e-9);

  const std::string table = format_psb_table(run);
  EXPECT_NE(table.find("Human"), std::string::npos);
  EXPECT_NE(table.find("Average"), std::string::npos);
  const std::string json = psb_summary_json(run);
  EXPECT_NE(json.find("\"category_average\""), std::string::npos);
  EXPECT_NE(json.find("\"mode\": \"human\""), std::string::npos);
}

TEST(Psb, ReuseModeScoresCopiedHumanSegmentation) {
  CEFM_REQUIRE_DATA("psb/off");
  const fs::path results =
      fs::temp_directory_path() / ("cefm_psb_reuse_" + std::to_string(getpid()));
  fs::remove_all(results);
  fs::create_directories(results);
  for (int id : {21, 22}) {
    const std::string m = std::to_string(id);
    fs::copy_file(psb_dir() / "seg" / m / (m + "_0.seg"), results / (m + ".seg"));
  }
  PsbOptions options;
  options.benchmark_dir = psb_dir().string();
  options.results_dir = results.string();
  options.ids = "21-23";
  options.reuse = true;
  const PsbRun run = run_psb(options, nullptr);
  ASSERT_EQ(run.models.size(), 3u);
  EXPECT_TRUE(run.models[0].ok()) << run.models[0].error;
  EXPECT_TRUE(run.models[1].ok()) << run.models[1].error;
  EXPECT_FALSE(run.models[2].ok());  // 23.seg was not copied: recorded, the others go on
  EXPECT_EQ(run.failed, 1);

  // Model 21 by hand: <id>_0 against every human segmentation, itself included.
  const auto layout = locate_psb(psb_dir().string());
  const auto refs = psb_human_segmentations(*layout, 21);
  auto loaded = io::read_mesh((psb_dir() / "off" / "21.off").string());
  ASSERT_TRUE(loaded.ok());
  const TriMesh mesh(loaded.value().positions, loaded.value().triangles);
  const auto labels = io::read_seg((results / "21.seg").string()).value();
  double hd = 0.0, ri = 0.0, gce = 0.0;
  for (const auto& path : refs) {
    const SegmentationScores s = evaluate_segmentation(mesh, labels, io::read_seg(path).value());
    hd += s.hd;
    ri += s.ri;
    gce += s.gce;
  }
  const double n = static_cast<double>(refs.size());
  const PsbModelResult& m = run.models[0];
  EXPECT_EQ(m.references, static_cast<int>(refs.size()));
  EXPECT_NEAR(m.scores.hd, hd / n, 1e-12);
  EXPECT_NEAR(m.scores.ri, ri / n, 1e-12);
  EXPECT_NEAR(m.scores.gce, gce / n, 1e-12);
  EXPECT_NEAR(run.overall.ri, (run.models[0].scores.ri + run.models[1].scores.ri) / 2, 1e-12);
  fs::remove_all(results);
}

TEST(Psb, SegmentModeWritesResultsAndRecordsFailures) {
  CEFM_REQUIRE_DATA("psb/off");
  const fs::path results =
      fs::temp_directory_path() / ("cefm_psb_segment_" + std::to_string(getpid()));
  fs::remove_all(results);
  PsbOptions options;
  options.benchmark_dir = psb_dir().string();
  options.results_dir = results.string();
  options.ids = "41,42";
  // Every face its own half by index; model 42 throws.
  auto segment = [](const std::string& off) -> std::vector<int32_t> {
    if (off.find("42.off") != std::string::npos) throw std::runtime_error("no luck");
    auto loaded = io::read_mesh(off);
    if (!loaded.ok()) throw std::runtime_error(loaded.error().message());
    const size_t n = loaded.value().triangles.size();
    std::vector<int32_t> labels(n);
    for (size_t f = 0; f < n; ++f) labels[f] = f < n / 2 ? 0 : 1;
    return labels;
  };
  const PsbRun run = run_psb(options, segment);
  ASSERT_EQ(run.models.size(), 2u);
  ASSERT_TRUE(run.models[0].ok()) << run.models[0].error;
  EXPECT_EQ(run.models[0].parts, 2.0);
  EXPECT_EQ(run.models[1].error, "no luck");
  EXPECT_TRUE(fs::exists(results / "41.seg"));
  EXPECT_FALSE(fs::exists(results / "42.seg"));
  EXPECT_GT(run.overall.ri, 0.0);
  fs::remove_all(results);
}

}  // namespace
}  // namespace cefm
