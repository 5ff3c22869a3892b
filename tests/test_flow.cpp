// Many meshes at once: segment_files (the flow graph) and batch give segment()'s results for
// any thread count; `cefm segment --json`, `cefm batch --format json` and the library give the
// same JSON record (seconds aside, every stage's time measured); one bad input never stops the
// others; shards partition the input list; outputs are whole.
#include <cefm/cefm.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "app/batch.h"
#include "io/mesh_io.h"
#include "test_data.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string off_text(const TriMesh& m) {
  std::string s =
      "OFF\n" + std::to_string(m.num_vertices()) + " " + std::to_string(m.num_faces()) + " 0\n";
  char buf[128];
  for (const Vec3& p : m.positions()) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z());
    s += buf;
  }
  for (const Tri& t : m.triangles()) {
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
         "\n";
  }
  return s;
}

// The command's standard output; its exit code in `status`.
std::string run_command(const std::string& command, int* status) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = pclose(p);
  *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

std::string cefm_binary() { return std::string(CEFM_BINARY_DIR) + "/cefm"; }

class FlowTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cefm_flow_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    // Shapes with parts: a dumbbell-like chain of spheres, a torus, an L, a box.
    const TriMesh chain = concatenate({icosphere(3, 1.0), icosphere(3, 0.6, Vec3(2.5, 0, 0))});
    write("a_chain.off", chain);
    write("b_torus.off", torus(2.0, 0.6, 48, 24));
    write("c_lsolid.off", l_solid(6));
    write("d_box.off", box(1, 2, 3, 8));
    std::ofstream broken(dir_ / "in" / "e_broken.off");
    broken << "OFF\n3 1 0\n0 0 0\n1 0 0\n";
    broken.close();
    ASSERT_TRUE(broken.good());
    // The PSB meshes are optional outside CI (the analytic ones suffice), required under it.
    const bool psb = fs::is_directory(test::data_path("psb/off"));
    ASSERT_TRUE(psb || !test::in_ci())
        << test::data_path("psb/off") << " is missing (required when CI is set)";
    if (psb) {
      for (const char* id : {"1", "61", "201"}) {
        inputs_.push_back(std::string(CEFM_DATA_DIR) + "/psb/off/" + id + ".off");
      }
    }
    std::sort(inputs_.begin(), inputs_.end());
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const TriMesh& m) {
    const fs::path p = dir_ / "in" / name;
    std::ofstream out(p);
    out << off_text(m);
    out.close();
    ASSERT_TRUE(out.good()) << p;
    inputs_.push_back(p.string());
  }

  // Every input through segment_files, and the broken one: results by input.
  std::map<std::string, FileResult> run(size_t threads, size_t in_flight, Stage stage) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    FilesOptions options;
    options.max_in_flight = in_flight;
    options.stage = stage;
    std::map<std::string, FileResult> results;
    std::mutex m;
    std::vector<std::string> with_broken = inputs_;
    with_broken.push_back((dir_ / "in" / "e_broken.off").string());
    segment_files(with_broken, options, [&](FileResult& out) {
      std::lock_guard<std::mutex> lock(m);
      results[out.input] = std::move(out);
    });
    return results;
  }

  fs::path dir_;
  std::vector<std::string> inputs_;
};

// Labels, part info, warnings and the loop's counters of a result.
void expect_same(const Segmentation& a, const Segmentation& b, const std::string& what) {
  EXPECT_EQ(a.labels, b.labels) << what;
  EXPECT_EQ(a.triangle_labels, b.triangle_labels) << what;
  EXPECT_EQ(a.warnings, b.warnings) << what;
  ASSERT_EQ(a.parts.size(), b.parts.size()) << what;
  for (size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].faces, b.parts[i].faces) << what;
    EXPECT_EQ(a.parts[i].area, b.parts[i].area) << what;
    EXPECT_EQ(a.parts[i].convexity, b.parts[i].convexity) << what;
    EXPECT_EQ(a.parts[i].depth, b.parts[i].depth) << what;
  }
  EXPECT_EQ(a.heuristic.generations, b.heuristic.generations) << what;
  EXPECT_EQ(a.heuristic.splits_tried, b.heuristic.splits_tried) << what;
  EXPECT_EQ(a.heuristic.splits_kept, b.heuristic.splits_kept) << what;
  EXPECT_EQ(a.heuristic.splits_rejected, b.heuristic.splits_rejected) << what;
  EXPECT_EQ(a.heuristic.depth_capped, b.heuristic.depth_capped) << what;
  EXPECT_EQ(a.heuristic.merges, b.heuristic.merges) << what;
}

TEST_F(FlowTest, SameResultsAsSegmentForOneTwoAndEightThreads) {
  const auto one = run(1, 1, Stage::kFull);
  ASSERT_EQ(one.size(), inputs_.size() + 1);
  const FileResult& broken = one.at((dir_ / "in" / "e_broken.off").string());
  EXPECT_FALSE(broken.ok);
  EXPECT_EQ(broken.error_kind, Error::Kind::kInvalidInput);
  EXPECT_NE(broken.error.find("e_broken.off"), std::string::npos) << broken.error;
  const auto two = run(2, 4, Stage::kFull);
  const auto eight = run(8, 3, Stage::kFull);
  for (const std::string& input : inputs_) {
    SCOPED_TRACE(input);
    ASSERT_TRUE(one.at(input).ok) << one.at(input).error;
    const Segmentation alone = segment(read_mesh(input));
    EXPECT_GE(alone.num_parts, 1);
    EXPECT_GT(alone.heuristic.generations, 0);  // the loop's counters are filled here too
    expect_same(one.at(input).segmentation, alone, "1 thread");
    expect_same(two.at(input).segmentation, alone, "2 threads");
    expect_same(eight.at(input).segmentation, alone, "8 threads");
  }
}

TEST_F(FlowTest, InitialStageEqualsSegment) {
  const auto results = run(2, 2, Stage::kInitial);
  SegmentOptions initial;
  initial.stage = Stage::kInitial;
  for (const std::string& input : inputs_) {
    ASSERT_TRUE(results.at(input).ok) << results.at(input).error;
    expect_same(results.at(input).segmentation, segment(read_mesh(input), Params{}, initial),
                input);
  }
}

// The JSON record without its timing values; checks that every stage took time.
json without_seconds(const std::string& text, const std::string& what) {
  json j = json::parse(text);
  for (const char* stage : {"total", "topology", "sdf", "gmm", "graph_cut", "parts", "heuristic"}) {
    EXPECT_GT(j.at("seconds").at(stage).get<double>(), 0.0) << what << ": " << stage;
  }
  j.erase("seconds");
  return j;
}

TEST_F(FlowTest, SegmentBatchAndLibraryGiveTheSameJsonAtOneTwoAndEightThreads) {
  ASSERT_TRUE(fs::exists(cefm_binary())) << cefm_binary();
  const std::vector<std::string> inputs = {inputs_.front(), inputs_.back()};
  for (int threads : {1, 2, 8}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    const fs::path out = dir_ / ("batch" + std::to_string(threads));
    std::string command = cefm_binary() + " batch --quiet --format json,seg --threads " +
                          std::to_string(threads) + " --out-dir " + out.string();
    for (const std::string& input : inputs) command += " " + input;
    int status = -1;
    run_command(command, &status);
    ASSERT_EQ(status, 0) << command;
    for (const std::string& input : inputs) {
      SCOPED_TRACE(input);
      SegmentOptions options;
      options.threads = threads;
      const json library =
          without_seconds(to_json(segment(read_mesh(input), Params{}, options)), "library");
      const std::string segment_command =
          cefm_binary() + " segment " + input + " --json --threads " + std::to_string(threads);
      const json cli = without_seconds(run_command(segment_command, &status), "cefm segment");
      EXPECT_EQ(status, 0) << segment_command;
      std::ifstream file(out / (fs::path(input).stem().string() + ".json"));
      const std::string batch_text((std::istreambuf_iterator<char>(file)),
                                   std::istreambuf_iterator<char>());
      const json batch_json = without_seconds(batch_text, "cefm batch");
      EXPECT_EQ(cli, library);
      EXPECT_EQ(batch_json, library);
      EXPECT_GE(library.at("parts").get<int>(), 1);
    }
  }
}

// The records of an NDJSON report by input; fails on a line that is not JSON or an input
// recorded twice.
std::map<std::string, json> records_by_input(const std::string& path) {
  std::map<std::string, json> records;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << path << ": " << line;
    if (j.is_discarded()) continue;
    const std::string input = j.at("input").get<std::string>();
    EXPECT_EQ(records.count(input), 0u) << input << " is recorded twice in " << path;
    records[input] = j;
  }
  return records;
}

// A record less what differs between two runs of the same input: the seconds and the
// output folder.
json comparable(json record) {
  record.erase("seconds");
  for (json& out : record["outputs"]) out = fs::path(out.get<std::string>()).filename().string();
  return record;
}

TEST_F(FlowTest, ShardsPartitionTheSortedInputs) {
  BatchOptions all;
  all.inputs = {(dir_ / "in").string()};
  all.stage = Stage::kInitial;
  all.out_dir = (dir_ / "all").string();
  all.report = (dir_ / "all.ndjson").string();
  const BatchSummary whole = batch(all);
  EXPECT_EQ(whole.failed, 1u);  // the broken input fails, the others succeed
  EXPECT_EQ(whole.done, 4u);
  EXPECT_EQ(whole.skipped, 0u);
  // Shard i of 3 takes the sorted inputs at positions i, i + 3, ...
  const std::vector<std::string> sorted = collect_inputs(all.inputs);
  ASSERT_EQ(sorted.size(), 5u);
  std::vector<std::string> reports;
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE("shard " + std::to_string(i));
    BatchOptions s = all;
    s.out_dir = (dir_ / "sharded").string();
    s.report = (dir_ / ("shard" + std::to_string(i) + ".ndjson")).string();
    s.shard_index = i;
    s.shard_count = 3;
    const BatchSummary part = batch(s);
    std::set<std::string> mine;
    size_t broken = 0;
    for (size_t k = static_cast<size_t>(i); k < sorted.size(); k += 3) {
      mine.insert(sorted[k]);
      broken += sorted[k].find("e_broken") != std::string::npos;
    }
    EXPECT_EQ(part.inputs, mine.size());
    EXPECT_EQ(part.skipped, 0u);
    EXPECT_EQ(part.failed, broken);
    EXPECT_EQ(part.done, mine.size() - broken);
    std::set<std::string> recorded;
    for (const BatchRecord& r : part.records) recorded.insert(r.input);
    EXPECT_EQ(recorded, mine);
    std::set<std::string> reported;
    for (const auto& [input, record] : records_by_input(s.report)) reported.insert(input);
    EXPECT_EQ(reported, mine);
    reports.push_back(s.report);
  }
  // Every good input's labels, byte for byte, whichever shard made them.
  int compared = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "all")) {
    const fs::path other = dir_ / "sharded" / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    auto a = io::read_file(e.path().string()), b = io::read_file(other.string());
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a.value(), b.value());
    ++compared;
  }
  EXPECT_EQ(compared, 4);
  // No temporary file is left behind.
  for (const auto& e : fs::directory_iterator(dir_ / "sharded")) {
    EXPECT_EQ(e.path().extension(), ".seg") << e.path();
  }
  // The merged report: the whole run's records, one per input, sorted; exit 1 for the
  // broken input.
  const std::string merged = (dir_ / "merged.ndjson").string();
  EXPECT_EQ(merge_reports(reports, merged), 1);
  std::vector<std::string> order;
  std::ifstream in(merged);
  std::string line;
  while (std::getline(in, line)) order.push_back(json::parse(line).at("input").get<std::string>());
  EXPECT_EQ(order, sorted);
  const auto expected = records_by_input(all.report);
  const auto got = records_by_input(merged);
  ASSERT_EQ(got.size(), expected.size());
  for (const auto& [input, record] : expected) {
    ASSERT_TRUE(got.count(input)) << input;
    EXPECT_EQ(comparable(got.at(input)), comparable(record)) << input;
  }
  EXPECT_EQ(expected.at(sorted.back()).at("exit_code"), 3);  // e_broken.off sorts last
}

TEST_F(FlowTest, SkipExistingResumes) {
  BatchOptions o;
  o.inputs = {(dir_ / "in").string()};
  o.stage = Stage::kInitial;
  o.out_dir = (dir_ / "out").string();
  o.report = (dir_ / "r.ndjson").string();
  o.skip_existing = true;
  const BatchSummary first_run = batch(o);
  EXPECT_EQ(first_run.done, 4u);
  EXPECT_EQ(first_run.failed, 1u);
  EXPECT_EQ(first_run.skipped, 0u);
  const auto first = fs::last_write_time(dir_ / "out" / "b_torus.seg");
  const std::string lsolid = io::read_file((dir_ / "out" / "c_lsolid.seg").string()).value();
  ASSERT_TRUE(fs::remove(dir_ / "out" / "c_lsolid.seg"));
  const BatchSummary second_run = batch(o);
  EXPECT_EQ(second_run.done, 1u);     // c_lsolid again
  EXPECT_EQ(second_run.skipped, 3u);  // the others' outputs exist
  EXPECT_EQ(second_run.failed, 1u);   // the broken one has none, so it runs and fails again
  std::set<std::string> redone;
  for (const BatchRecord& r : second_run.records) {
    redone.insert(fs::path(r.input).filename().string());
  }
  EXPECT_EQ(redone, (std::set<std::string>{"c_lsolid.off", "e_broken.off"}));
  ASSERT_TRUE(fs::exists(dir_ / "out" / "c_lsolid.seg"));
  EXPECT_EQ(io::read_file((dir_ / "out" / "c_lsolid.seg").string()).value(), lsolid);
  EXPECT_EQ(fs::last_write_time(dir_ / "out" / "b_torus.seg"), first);
  // The report holds both runs: 5 records, then 2.
  std::ifstream in(o.report);
  size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 7u);
}

TEST_F(FlowTest, CancelFlagStopsSegment) {
  std::atomic<bool> cancel{true};
  SegmentOptions options;
  options.cancel = &cancel;
  try {
    segment(read_mesh(inputs_.front()), Params{}, options);
    ADD_FAILURE() << "a raised cancel flag was ignored";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kCancelled);
  }
}

TEST_F(FlowTest, CancelFlagSkipsFiles) {
  std::atomic<bool> cancel{true};
  FilesOptions files;
  files.cancel = &cancel;
  int seen = 0;
  segment_files(inputs_, files, [&](FileResult&) { ++seen; });
  EXPECT_EQ(seen, 0);
}

TEST(Shard, ParseAndEnvironment) {
  EXPECT_EQ(parse_shard("2/5").index, 2);
  EXPECT_EQ(parse_shard("2/5").count, 5);
  EXPECT_THROW(parse_shard("5/5"), Error);
  EXPECT_THROW(parse_shard("x/5"), Error);
  EXPECT_THROW(parse_shard("1/"), Error);
  setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  EXPECT_EQ(shard_from_environment(0).index, 3);
  EXPECT_EQ(shard_from_environment(0).count, 4);
  unsetenv("SLURM_ARRAY_TASK_ID");
  unsetenv("SLURM_ARRAY_TASK_COUNT");
  setenv("JOB_COMPLETION_INDEX", "1", 1);
  EXPECT_THROW(shard_from_environment(0), Error);
  EXPECT_EQ(shard_from_environment(2).index, 1);
  unsetenv("JOB_COMPLETION_INDEX");
  EXPECT_EQ(shard_from_environment(0).count, 1);
}

}  // namespace
}  // namespace cefm
