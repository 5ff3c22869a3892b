// The flow graph and the batch driver: same labels as segment_mesh for any thread count,
// one bad input never stops the others, shards partition the input list, outputs are whole.
#include "io/mesh_io.h"
#include "io/writers.h"
#include "testing/shapes.h"
#include "app/batch.h"
#include "app/flow.h"
#include "app/segment_job.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

namespace cefm {
namespace {

namespace fs = std::filesystem;

std::string off_text(const TriMesh& m) {
  std::string s = "OFF\n" + std::to_string(m.num_vertices()) + " " +
                  std::to_string(m.num_faces()) + " 0\n";
  char buf[128];
  for (const Vec3& p : m.positions()) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z());
    s += buf;
  }
  for (const Tri& t : m.triangles()) {
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  }
  return s;
}

class FlowTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cefm_flow_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    // Shapes with parts: a dumbbell-like chain of spheres, a torus, an L, a box.
    const TriMesh chain = concatenate({icosphere(3, 1.0), icosphere(3, 0.6, Vec3(2.5, 0, 0))});
    write("a_chain.off", chain);
    write("b_torus.off", torus(2.0, 0.6, 48, 24));
    write("c_lsolid.off", l_solid(6));
    write("d_box.off", box(1, 2, 3, 8));
    std::ofstream(dir_ / "in" / "e_broken.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n";
    if (fs::is_directory(std::string(CEFM_DATA_DIR) + "/psb/off")) {
      for (const char* id : {"1", "61", "201"}) {
        inputs_.push_back(std::string(CEFM_DATA_DIR) + "/psb/off/" + id + ".off");
      }
    }
    std::sort(inputs_.begin(), inputs_.end());
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const TriMesh& m) {
    const fs::path p = dir_ / "in" / name;
    std::ofstream(p) << off_text(m);
    inputs_.push_back(p.string());
  }

  std::map<std::string, std::vector<int32_t>> run(size_t threads, size_t in_flight,
                                                  std::map<std::string, std::string>* errors) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    FlowOptions options;
    options.max_in_flight = in_flight;
    std::map<std::string, std::vector<int32_t>> labels;
    std::mutex m;
    std::vector<std::string> with_broken = inputs_;
    with_broken.push_back((dir_ / "in" / "e_broken.off").string());
    run_flow(with_broken, options, [&](MeshOutcome& out) {
      std::lock_guard<std::mutex> lock(m);
      if (out.ok) {
        labels[out.input] = out.job.face_labels;
      } else if (errors) {
        (*errors)[out.input] = out.error;
      }
    });
    return labels;
  }

  fs::path dir_;
  std::vector<std::string> inputs_;
};

TEST_F(FlowTest, SameLabelsAsSegmentFileForOneTwoAndEightThreads) {
  std::map<std::string, std::string> errors;
  const auto one = run(1, 1, &errors);
  ASSERT_EQ(one.size(), inputs_.size());
  ASSERT_EQ(errors.size(), 1u);  // the broken file, and only it
  EXPECT_NE(errors.begin()->second.find("e_broken.off"), std::string::npos);
  EXPECT_EQ(run(2, 4, nullptr), one);
  EXPECT_EQ(run(8, 3, nullptr), one);
  for (const std::string& input : inputs_) {
    const JobResult job = segment_file(input, Params{}, Stage::kFull);
    EXPECT_EQ(job.face_labels, one.at(input)) << input;
    EXPECT_GE(job.segmentation.num_parts, 1);
  }
}

TEST_F(FlowTest, InitialStageEqualsSegmentFile) {
  FlowOptions options;
  options.stage = Stage::kInitial;
  std::map<std::string, std::vector<int32_t>> labels;
  std::mutex m;
  run_flow(inputs_, options, [&](MeshOutcome& out) {
    std::lock_guard<std::mutex> lock(m);
    ASSERT_TRUE(out.ok) << out.error;
    labels[out.input] = out.job.face_labels;
  });
  for (const std::string& input : inputs_) {
    EXPECT_EQ(segment_file(input, Params{}, Stage::kInitial).face_labels, labels.at(input));
  }
}

TEST_F(FlowTest, ShardsPartitionTheSortedInputs) {
  BatchOptions all;
  all.inputs = {(dir_ / "in").string()};
  all.quiet = true;
  all.stage = Stage::kInitial;
  all.out_dir = (dir_ / "all").string();
  all.report = (dir_ / "all.ndjson").string();
  all.shard = Shard{0, 1};
  EXPECT_EQ(run_batch(all), 1);  // the broken input fails, the others succeed
  std::vector<std::string> reports;
  for (int i = 0; i < 3; ++i) {
    BatchOptions s = all;
    s.out_dir = (dir_ / "sharded").string();
    s.report = (dir_ / ("shard" + std::to_string(i) + ".ndjson")).string();
    s.shard = Shard{i, 3};
    run_batch(s);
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
  const std::string merged = (dir_ / "merged.ndjson").string();
  EXPECT_EQ(merge_reports(reports, merged), 1);
  std::ifstream in(merged);
  std::string line;
  std::set<std::string> seen;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 5);
}

TEST_F(FlowTest, SkipExistingResumes) {
  BatchOptions o;
  o.inputs = {(dir_ / "in").string()};
  o.quiet = true;
  o.stage = Stage::kInitial;
  o.out_dir = (dir_ / "out").string();
  o.report = (dir_ / "r.ndjson").string();
  o.skip_existing = true;
  run_batch(o);
  const auto first = fs::last_write_time(dir_ / "out" / "b_torus.seg");
  fs::remove(dir_ / "out" / "c_lsolid.seg");
  run_batch(o);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "c_lsolid.seg"));
  EXPECT_EQ(fs::last_write_time(dir_ / "out" / "b_torus.seg"), first);
}

TEST(Shard, ParseAndEnvironment) {
  EXPECT_EQ(parse_shard("2/5").index, 2);
  EXPECT_EQ(parse_shard("2/5").count, 5);
  EXPECT_THROW(parse_shard("5/5"), JobError);
  EXPECT_THROW(parse_shard("x/5"), JobError);
  EXPECT_THROW(parse_shard("1/"), JobError);
  setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  EXPECT_EQ(shard_from_environment(0).index, 3);
  EXPECT_EQ(shard_from_environment(0).count, 4);
  unsetenv("SLURM_ARRAY_TASK_ID");
  unsetenv("SLURM_ARRAY_TASK_COUNT");
  setenv("JOB_COMPLETION_INDEX", "1", 1);
  EXPECT_THROW(shard_from_environment(0), JobError);
  EXPECT_EQ(shard_from_environment(2).index, 1);
  unsetenv("JOB_COMPLETION_INDEX");
  EXPECT_EQ(shard_from_environment(0).count, 1);
}

}  // namespace
}  // namespace cefm
