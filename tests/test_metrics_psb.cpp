// Reproduces every row of the benchmark evaluator's reference output
// (psb/segeval-reference.tsv: segEval run on the PSB development subset and on synthetic
// edge cases) to 1e-6 in every column.
#include "io/mesh_io.h"
#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "test_data.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;

struct Row {
  std::string model, kase, seg, ref;
  std::string cd;                  // "NA" or a number
  std::vector<double> values;      // GCEf LCEf GCEa LCEa HD Rm Rf RI_complement
};

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, '\t')) out.push_back(cell);
  return out;
}

fs::path psb_dir() { return fs::path(CEFM_DATA_DIR) / "psb"; }

fs::path seg_path(const std::string& model, const std::string& name) {
  const fs::path synthetic = psb_dir() / "synthetic" / name;
  if (fs::exists(synthetic)) return synthetic;
  return psb_dir() / "seg" / model / name;
}

TEST(MetricsPsb, ReproducesSegEvalReference) {
  const fs::path tsv = psb_dir() / "segeval-reference.tsv";
  CEFM_REQUIRE_PATH(tsv, "PSB data (CEFM_DATA_DIR)");

  std::ifstream in(tsv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = split_tabs(line);
  ASSERT_EQ(header.size(), 14u);
  ASSERT_EQ(header[5], "CD");
  ASSERT_EQ(header[13], "RI_complement");
  std::map<int, std::vector<Row>> by_model;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto cells = split_tabs(line);
    ASSERT_EQ(cells.size(), 14u) << line;
    Row r{cells[0], cells[1], cells[2], cells[3], cells[5], {}};
    ASSERT_EQ(cells[4], "0") << line;  // segEval succeeded
    for (size_t c = 6; c < 14; ++c) r.values.push_back(std::stod(cells[c]));
    by_model[std::stoi(r.model)].push_back(r);
  }

  const char* names[] = {"GCEf", "LCEf", "GCEa", "LCEa", "HD", "Rm", "Rf", "RI_complement"};
  double max_err[9] = {0};
  int rows = 0, na_rows = 0;
  for (const auto& [id, model_rows] : by_model) {
    const std::string model = std::to_string(id);
    auto loaded = io::read_mesh((psb_dir() / "off" / (model + ".off")).string());
    ASSERT_TRUE(loaded.ok()) << loaded.error().message();
    const TriMesh mesh(loaded.value().positions, loaded.value().triangles);
    const SegmentationEvaluator eval(mesh);
    std::map<std::string, SegmentationEvaluator::Prepared> prepared;
    auto get = [&](const std::string& name) -> const SegmentationEvaluator::Prepared& {
      auto it = prepared.find(name);
      if (it != prepared.end()) return it->second;
      auto labels = io::read_seg(seg_path(model, name).string(), mesh.num_faces());
      if (!labels.ok()) throw std::runtime_error(labels.error().message());
      return prepared.emplace(name, eval.prepare(labels.value())).first->second;
    };
    for (const Row& r : model_rows) {
      const SegmentationScores s = eval.compare(get(r.seg), get(r.ref));
      const double got[8] = {s.gce_faces, s.lce_faces, s.gce, s.lce, s.hd, s.rm, s.rf, s.ri};
      const std::string what = model + " " + r.kase + " " + r.seg + " vs " + r.ref;
      if (r.cd == "NA") {
        EXPECT_FALSE(s.cd.has_value()) << what << ": CD " << s.cd.value_or(0);
        ++na_rows;
      } else {
        ASSERT_TRUE(s.cd.has_value()) << what << ": CD expected " << r.cd;
        const double err = std::abs(*s.cd - std::stod(r.cd));
        max_err[0] = std::max(max_err[0], err);
        EXPECT_LE(err, 1e-6) << what << ": CD " << *s.cd << " expected " << r.cd;
      }
      for (int c = 0; c < 8; ++c) {
        const double err = std::abs(got[c] - r.values[static_cast<size_t>(c)]);
        max_err[c + 1] = std::max(max_err[c + 1], err);
        EXPECT_LE(err, 1e-6) << what << ": " << names[c] << " " << got[c] << " expected "
                             << r.values[static_cast<size_t>(c)];
      }
      ++rows;
    }
  }
  EXPECT_EQ(rows, 914);
  std::ostringstream report;
  report << rows << " rows (" << na_rows << " without CD); max |error|: CD " << max_err[0];
  for (int c = 0; c < 8; ++c) report << ", " << names[c] << " " << max_err[c + 1];
  std::cout << report.str() << "\n";
  RecordProperty("summary", report.str());
}

}  // namespace
}  // namespace cefm
