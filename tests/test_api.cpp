// The public API of include/cefm, as a program that includes <cefm/cefm.h> uses it: meshes
// from arrays of any type and layout, every failure a cefm::Error of the right kind, options
// that do what they say, writers, readers, evaluation and parameters by name.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "api/mesh_data.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The shapes of testing/shapes.h as caller-owned arrays: #V x 3 doubles, #F x 3 ints.
struct Arrays {
  std::vector<double> v;   // row-major
  std::vector<int32_t> f;  // row-major
  int64_t nv = 0, nf = 0;
};

Arrays arrays_of(const TriMesh& m) {
  Arrays a;
  a.nv = m.num_vertices();
  a.nf = m.num_faces();
  for (const Vec3& p : m.positions()) a.v.insert(a.v.end(), {p.x(), p.y(), p.z()});
  for (const Tri& t : m.triangles()) a.f.insert(a.f.end(), t.begin(), t.end());
  return a;
}

// Two spheres side by side: a shape with parts, small enough to segment quickly.
TriMesh two_spheres() {
  return concatenate({icosphere(3, 1.0), icosphere(3, 0.6, Vec3(2.5, 0, 0))});
}

Mesh spheres_mesh() { return detail::to_mesh(two_spheres(), "spheres"); }

Error::Kind kind_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.kind();
  }
  ADD_FAILURE() << "no cefm::Error was thrown";
  return Error::Kind::kInternal;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class Api : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cefm_api_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(Api, ArraysOfEveryLayoutAndTypeGiveTheSameMesh) {
  const Arrays a = arrays_of(two_spheres());
  const Mesh reference =
      Mesh::from_arrays(row_major(a.v.data(), a.nv, 3), row_major(a.f.data(), a.nf, 3), "spheres");
  ASSERT_EQ(reference.num_vertices(), a.nv);
  ASSERT_EQ(reference.num_triangles(), a.nf);
  EXPECT_EQ(reference.num_faces(), a.nf);
  // Column-major (Eigen's default) with 64-bit indices.
  std::vector<double> vc(a.v.size());
  std::vector<int64_t> fc(a.f.size());
  for (int64_t i = 0; i < a.nv; ++i)
    for (int c = 0; c < 3; ++c)
      vc[static_cast<size_t>(c * a.nv + i)] = a.v[static_cast<size_t>(3 * i + c)];
  for (int64_t i = 0; i < a.nf; ++i)
    for (int c = 0; c < 3; ++c)
      fc[static_cast<size_t>(c * a.nf + i)] = a.f[static_cast<size_t>(3 * i + c)];
  const Mesh col = Mesh::from_arrays(col_major(vc.data(), a.nv, 3), col_major(fc.data(), a.nf, 3));
  // A strided view: every other row of a 2 #V x 4 array, and unsigned 32-bit indices.
  std::vector<double> wide(static_cast<size_t>(8 * a.nv), -7.0);
  for (int64_t i = 0; i < a.nv; ++i)
    for (int c = 0; c < 3; ++c)
      wide[static_cast<size_t>(8 * i + c)] = a.v[static_cast<size_t>(3 * i + c)];
  std::vector<uint32_t> fu(a.f.begin(), a.f.end());
  ArrayView strided{wide.data(), DataType::kFloat64, a.nv, 3, 8 * sizeof(double), sizeof(double)};
  const Mesh view = Mesh::from_arrays(strided, row_major(fu.data(), a.nf, 3));
  for (const Mesh* m : {&col, &view}) {
    ASSERT_EQ(m->num_vertices(), a.nv);
    ASSERT_EQ(m->num_triangles(), a.nf);
    for (int64_t i = 0; i < 3 * a.nv; ++i)
      EXPECT_EQ(m->position_data()[i], reference.position_data()[i]);
    for (int64_t i = 0; i < 3 * a.nf; ++i)
      EXPECT_EQ(m->triangle_data()[i], reference.triangle_data()[i]);
  }
  // float32 coordinates are taken exactly: 0.1f is not 0.1, and stays 0.1f.
  const float vf[9] = {0.1f, 0, 0, 1, 0, 0, 0, 1, 0};
  const int16_t ff[3] = {0, 1, 2};
  const Mesh tri = Mesh::from_arrays(row_major(vf, 3, 3), row_major(ff, 1, 3));
  EXPECT_EQ(tri.position(0)[0], static_cast<double>(0.1f));
  // The same triangles through a file give the same segmentation as the arrays.
  std::ofstream off(path("spheres.off"));
  off.precision(17);
  off << "OFF\n" << a.nv << " " << a.nf << " 0\n";
  for (int64_t i = 0; i < a.nv; ++i) {
    off << a.v[static_cast<size_t>(3 * i)] << " " << a.v[static_cast<size_t>(3 * i + 1)] << " "
        << a.v[static_cast<size_t>(3 * i + 2)] << "\n";
  }
  for (int64_t i = 0; i < a.nf; ++i) {
    off << "3 " << a.f[static_cast<size_t>(3 * i)] << " " << a.f[static_cast<size_t>(3 * i + 1)]
        << " " << a.f[static_cast<size_t>(3 * i + 2)] << "\n";
  }
  off.close();
  const Segmentation from_file = segment(read_mesh(path("spheres.off")));
  EXPECT_EQ(segment(col).labels, from_file.labels);
  EXPECT_EQ(segment(view).labels, from_file.labels);
  EXPECT_GE(from_file.num_parts, 2);  // the two spheres at least
}

TEST_F(Api, BadArraysAreInvalidInputNamingTheProblem) {
  const double v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int32_t f[3] = {0, 1, 2};
  auto make = [](const ArrayView& pv, const ArrayView& fv) {
    return [pv, fv] { Mesh::from_arrays(pv, fv, "arr"); };
  };
  EXPECT_NO_THROW(make(row_major(v, 3, 3), row_major(f, 1, 3))());
  EXPECT_NE(message_of(make(row_major(v, 4, 2), row_major(f, 1, 3))).find("n x 3"),
            std::string::npos);
  EXPECT_EQ(kind_of(make(row_major(v, 4, 2), row_major(f, 1, 3))), Error::Kind::kInvalidInput);
  const int32_t out_of_range[3] = {0, 1, 3};
  EXPECT_NE(message_of(make(row_major(v, 3, 3), row_major(out_of_range, 1, 3))).find("index 3"),
            std::string::npos);
  const int64_t negative[3] = {0, -1, 2};
  EXPECT_NE(message_of(make(row_major(v, 3, 3), row_major(negative, 1, 3))).find("-1"),
            std::string::npos);
  const uint64_t huge[3] = {0, 1, std::numeric_limits<uint64_t>::max()};
  EXPECT_EQ(kind_of(make(row_major(v, 3, 3), row_major(huge, 1, 3))), Error::Kind::kInvalidInput);
  double nan[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  nan[4] = std::nan("");
  EXPECT_EQ(kind_of(make(row_major(nan, 3, 3), row_major(f, 1, 3))), Error::Kind::kInvalidInput);
  const double fidx[3] = {0, 1, 2};
  EXPECT_NE(message_of(make(row_major(v, 3, 3), row_major(fidx, 1, 3))).find("integers"),
            std::string::npos);
  EXPECT_EQ(kind_of(make(ArrayView{nullptr, DataType::kFloat64, 3, 3, 24, 8}, row_major(f, 1, 3))),
            Error::Kind::kInvalidInput);
  // An empty mesh is a mesh; segmenting it is invalid input.
  const Mesh empty;
  EXPECT_EQ(empty.num_triangles(), 0);
  EXPECT_EQ(kind_of([&] { segment(empty); }), Error::Kind::kInvalidInput);
  // All faces degenerate: nothing to segment.
  const double line[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const Mesh flat = Mesh::from_arrays(row_major(line, 3, 3), row_major(f, 1, 3), "line");
  EXPECT_NE(message_of([&] { segment(flat); }).find("line: every face is degenerate"),
            std::string::npos);
}

TEST_F(Api, FilesThatCannotBeReadOrParsedHaveTheirKinds) {
  EXPECT_EQ(kind_of([&] { read_mesh(path("missing.off")); }), Error::Kind::kIo);
  EXPECT_NE(message_of([&] { read_mesh(path("missing.off")); }).find("missing.off"),
            std::string::npos);
  std::ofstream(path("bad.off")) << "OFF\n3 1 0\n0 0 0\n1 0 0\n";
  EXPECT_EQ(kind_of([&] { read_mesh(path("bad.off")); }), Error::Kind::kInvalidInput);
  std::ofstream(path("x.stl")) << "solid x\n";
  EXPECT_EQ(kind_of([&] { read_mesh(path("x.stl")); }), Error::Kind::kInvalidInput);
  EXPECT_EQ(kind_of([&] { read_labels(path("none.seg")); }), Error::Kind::kIo);
  write_labels(path("three.seg"), {0, 1, 1});
  EXPECT_EQ(read_labels(path("three.seg")), (std::vector<int32_t>{0, 1, 1}));
  EXPECT_EQ(kind_of([&] { read_labels(path("three.seg"), 4); }), Error::Kind::kInvalidInput);
}

TEST_F(Api, PolygonsGetOneLabelPerInputFace) {
  const Mesh cube = read_mesh(std::string(CEFM_SOURCE_DIR) + "/tests/bad_inputs/cube_quads.off");
  EXPECT_EQ(cube.num_faces(), 6);
  EXPECT_EQ(cube.num_triangles(), 12);
  const Segmentation s = segment(cube);
  EXPECT_EQ(s.labels.size(), 6u);
  EXPECT_EQ(s.triangle_labels.size(), 12u);
  for (int64_t t = 0; t < 12; ++t) {
    // Both triangles of a quad carry the quad's label.
    EXPECT_EQ(s.triangle_labels[static_cast<size_t>(t)],
              s.labels[static_cast<size_t>(cube.triangle_faces()[static_cast<size_t>(t)])]);
  }
}

TEST_F(Api, OptionsAreCheckedAndDoWhatTheySay) {
  const Mesh m = spheres_mesh();
  SegmentOptions bad;
  bad.clusters = 17;
  EXPECT_EQ(kind_of([&] { segment(m, Params{}, bad); }), Error::Kind::kUsage);
  bad.clusters = -1;
  EXPECT_EQ(kind_of([&] { segment(m, Params{}, bad); }), Error::Kind::kUsage);
  bad.clusters.reset();
  bad.threads = -2;
  EXPECT_EQ(kind_of([&] { segment(m, Params{}, bad); }), Error::Kind::kUsage);

  SegmentOptions two;
  two.clusters = 2;
  two.stage = Stage::kInitial;
  const Segmentation initial = segment(m, Params{}, two);
  EXPECT_EQ(initial.clusters, 2);
  EXPECT_EQ(initial.params.gmm.clusters, 2);
  EXPECT_EQ(initial.stage, Stage::kInitial);
  EXPECT_EQ(initial.num_parts, initial.initial_parts);
  EXPECT_EQ(initial.heuristic.generations, 0);
  EXPECT_EQ(initial.seconds.heuristic, 0.0);

  // Any thread count, and two callers at once, give the same labels.
  const Segmentation all = segment(m);
  for (int threads : {1, 2, 3}) {
    SegmentOptions o;
    o.threads = threads;
    EXPECT_EQ(segment(m, Params{}, o).labels, all.labels) << threads;
  }
  std::vector<int32_t> a, b;
  std::thread t1([&] { a = segment(m).labels; });
  std::thread t2([&] { b = segment(m).labels; });
  t1.join();
  t2.join();
  EXPECT_EQ(a, all.labels);
  EXPECT_EQ(b, all.labels);
}

TEST_F(Api, ProgressGrowsToOneAndCancelStopsBetweenSteps) {
  const Mesh m = spheres_mesh();
  std::vector<std::string> steps;
  std::vector<double> fractions;
  SegmentOptions o;
  o.progress = [&](const Progress& p) {
    steps.push_back(p.step);
    fractions.push_back(p.fraction);
  };
  segment(m, Params{}, o);
  ASSERT_GE(steps.size(), 5u);
  EXPECT_EQ(steps.front(), "prepare");
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_EQ(fractions.back(), 1.0);
  const std::set<std::string> names(steps.begin(), steps.end());
  EXPECT_EQ(names, (std::set<std::string>{"prepare", "sdf", "initial", "parts", "merge"}));

  // Raised after the SDF: the next step throws kCancelled.
  std::atomic<bool> cancel{false};
  SegmentOptions c;
  c.cancel = &cancel;
  std::vector<std::string> seen;
  c.progress = [&](const Progress& p) {
    seen.push_back(p.step);
    if (std::string(p.step) == "sdf") cancel = true;
  };
  EXPECT_EQ(kind_of([&] { segment(m, Params{}, c); }), Error::Kind::kCancelled);
  // The file's objects cast their rays side by side: each may finish its SDF, but no later
  // step runs.
  ASSERT_GE(seen.size(), 2u);
  EXPECT_EQ(seen.front(), "prepare");
  for (size_t i = 1; i < seen.size(); ++i) EXPECT_EQ(seen[i], "sdf") << i;
  // A callback that throws stops the run with its own exception.
  SegmentOptions t;
  t.progress = [](const Progress&) { throw std::runtime_error("stop here"); };
  EXPECT_THROW(segment(m, Params{}, t), std::runtime_error);
}

TEST_F(Api, SdfAloneMatchesTheSegmentationsSdf) {
  const Mesh sphere = detail::to_mesh(icosphere(3, 1.0), "sphere");
  const SdfValues v = sdf(sphere);
  ASSERT_EQ(v.raw.size(), static_cast<size_t>(sphere.num_triangles()));
  EXPECT_EQ(v.faces_without_hits, 0);
  const Segmentation s = segment(sphere);
  EXPECT_EQ(v.raw, s.sdf_raw);
  EXPECT_EQ(v.normalized, s.sdf_normalized);
  // A unit sphere's chords inside a 120-degree cone about the normal are 2 cos(a) long,
  // a <= 60 degrees: between 1 and 2.
  for (double x : v.raw) {
    EXPECT_GT(x, 1.0);
    EXPECT_LE(x, 2.0 + 1e-9);
  }
  for (double x : v.normalized) {
    EXPECT_GE(x, 0.0);
    EXPECT_LE(x, 1.0);
  }
}

TEST_F(Api, WritersFollowTheExtensionAndRefuseWhatTheyCannotWrite) {
  const Mesh m = spheres_mesh();
  const Segmentation s = segment(m);
  for (const char* name : {"o.seg", "o.ply", "o.obj", "o.json", "o.glb", "o.gltf", "O.SEG"}) {
    write(path(name), m, s);
    EXPECT_GT(fs::file_size(path(name)), 0u) << name;
  }
  EXPECT_TRUE(fs::exists(path("o.mtl")));
  EXPECT_EQ(read_labels(path("o.seg")), s.labels);
  std::ifstream in(path("o.json"));
  EXPECT_EQ(json::parse(in), json::parse(to_json(s)));
  EXPECT_EQ(kind_of([&] { write(path("o.stl"), m, s); }), Error::Kind::kUsage);
  EXPECT_EQ(kind_of([&] { write(path("no/such/dir/o.seg"), m, s); }), Error::Kind::kIo);
  // Labels alone: per triangle, any non-negative values.
  std::vector<int32_t> halves(static_cast<size_t>(m.num_triangles()), 0);
  for (size_t t = halves.size() / 2; t < halves.size(); ++t) halves[t] = 5;
  write(path("h.seg"), m, halves);
  EXPECT_EQ(read_labels(path("h.seg")), halves);
  EXPECT_EQ(kind_of([&] { write(path("h.json"), m, halves); }), Error::Kind::kUsage);
  halves.pop_back();
  EXPECT_EQ(kind_of([&] { write(path("h.ply"), m, halves); }), Error::Kind::kInvalidInput);
  // No temporary file is left behind by any of it.
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

TEST_F(Api, JsonRecordHasTheCommandLinesKeys) {
  const json j = json::parse(to_json(segment(spheres_mesh())));
  std::set<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.insert(k);
  EXPECT_EQ(keys, (std::set<std::string>{"input", "faces", "triangles", "stage", "objects",
                                         "objects_at_scale", "clusters", "initial_parts", "rays", "parts", "seconds",
                                         "part_list", "warnings", "parameters", "premerge_parts",
                                         "threshold_merges", "merges_applied", "merges"}));
  EXPECT_EQ(j.at("input"), "spheres");
  EXPECT_EQ(j.at("part_list").size(), j.at("parts").get<size_t>());
  EXPECT_EQ(j.at("parameters"), json::parse(params_to_json(Params{})));
  // Every face of the two spheres casts the default 25 rays.
  EXPECT_EQ(j.at("rays").get<int64_t>(), 25 * j.at("triangles").get<int64_t>());
}

TEST_F(Api, EvaluationScoresAgainstReferences) {
  const Mesh m = spheres_mesh();
  // Upper and lower halves (by the height of each triangle's first vertex): a cut on both.
  std::vector<int32_t> halves(static_cast<size_t>(m.num_triangles()));
  for (int64_t t = 0; t < m.num_triangles(); ++t) {
    halves[static_cast<size_t>(t)] = m.position(m.triangle(t)[0])[2] > 0 ? 1 : 0;
  }
  const std::vector<int32_t> one(static_cast<size_t>(m.num_triangles()), 0);
  const Evaluation e = evaluate(m, halves, {halves, one});
  ASSERT_EQ(e.references.size(), 2u);
  // Identical labellings score 0 everywhere (up to the evaluator's rounding).
  const Scores& same = e.references[0];
  ASSERT_TRUE(same.cd.has_value());
  EXPECT_EQ(*same.cd, 0.0);
  for (double x : {same.hd, same.rm, same.rf, same.ri, same.gce, same.lce})
    EXPECT_NEAR(x, 0.0, 1e-12);
  // One segment has no cut: no cut discrepancy, so the mean's is the first one's alone.
  EXPECT_FALSE(e.references[1].cd.has_value());
  ASSERT_TRUE(e.mean.cd.has_value());
  EXPECT_EQ(*e.mean.cd, 0.0);
  EXPECT_DOUBLE_EQ(e.mean.ri, (same.ri + e.references[1].ri) / 2);
  EXPECT_GT(e.references[1].ri, 0.0);
  EXPECT_EQ(kind_of([&] { evaluate(m, one, std::vector<std::vector<int32_t>>{}); }),
            Error::Kind::kInvalidInput);
  EXPECT_EQ(kind_of([&] { evaluate(m, {0, 1}, one); }), Error::Kind::kInvalidInput);
  const json j = json::parse(to_json(e.references[1]));
  EXPECT_TRUE(j.at("cd").is_null());
}

TEST(ApiParams, ByNameWithUsageErrorsNamingTheParameter) {
  Params p;
  set_param(p, "sdf.rays", "12");
  EXPECT_EQ(p.sdf.rays, 12);
  set_param(p, "graph_cut.lambda=0.5");
  EXPECT_EQ(p.graph_cut.lambda, 0.5);
  set_param(p, "merge.enabled", "false");
  EXPECT_FALSE(p.merge.enabled);
  try {
    set_param(p, "sdf.no_such", "1");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kUsage);
    EXPECT_NE(std::string(e.what()).find("sdf.no_such"), std::string::npos);
  }
  EXPECT_THROW(set_param(p, "sdf.rays", "1.5"), Error);
  EXPECT_THROW(set_param(p, "sdf.rays", "many"), Error);
  EXPECT_THROW(set_param(p, "no_equals_sign"), Error);
  const std::vector<std::string> names = param_names();
  const json all = json::parse(params_to_json(Params{}));
  size_t count = 0;
  for (const auto& [stage, members] : all.items()) count += members.size();
  EXPECT_EQ(names.size(), count);
  EXPECT_NE(std::find(names.begin(), names.end(), "split.geodesic_update"), names.end());
  EXPECT_STREQ(version(), CEFM_VERSION_STRING);
  EXPECT_EQ(exit_code(Error::Kind::kUsage), 2);
  EXPECT_EQ(exit_code(Error::Kind::kInvalidInput), 3);
  EXPECT_EQ(exit_code(Error::Kind::kIo), 4);
  EXPECT_EQ(exit_code(Error::Kind::kInternal), 5);
}

}  // namespace
}  // namespace cefm
