// The baseline: CGAL's SDF segmentation (CGAL 5.5, CGAL/mesh_segmentation.h) on the same
// meshes as bench_pipeline.cpp, with CGAL's documented defaults: sdf_values with a 2/3 pi cone
// and 25 rays (post-processed), then segmentation_from_sdf_values with k = 5 clusters and
// smoothing lambda 0.26. The CGAL::Surface_mesh is built from the same repaired positions
// and triangles outside the timed loop. CGAL's segmentation runs on one thread.
//
// BM_CefmVsCgal runs both methods back to back in every iteration and reports each one's
// time and their ratio, so the ratio comes from one process under the same machine load.
#include "bench/bench_common.h"
#include <cefm/params.h>
#include <cefm/segment.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>
#include <benchmark/benchmark.h>

#include <time.h>

#include <chrono>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace cefm;
using namespace cefm::bench;

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using FaceIndex = SurfaceMesh::Face_index;

// CGAL's documented defaults (CGAL 5.5 manual, Triangulated Surface Mesh Segmentation).
constexpr double kCgalConeAngle = 2.0 / 3.0 * CGAL_PI;
constexpr std::size_t kCgalRays = 25;
constexpr std::size_t kCgalClusters = 5;
constexpr double kCgalLambda = 0.26;

struct CgalInput {
  SurfaceMesh mesh;
  SurfaceMesh::Property_map<FaceIndex, double> sdf;
  SurfaceMesh::Property_map<FaceIndex, std::size_t> segment;
  std::string error;
};

const CgalInput& cgal_input(const BenchMesh& m) {
  static std::map<const BenchMesh*, std::unique_ptr<CgalInput>> cache;
  auto& slot = cache[&m];
  if (slot) return *slot;
  slot = std::make_unique<CgalInput>();
  std::vector<SurfaceMesh::Vertex_index> vertices;
  vertices.reserve(m.mesh.positions().size());
  for (const Vec3& p : m.mesh.positions()) {
    vertices.push_back(slot->mesh.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
  }
  for (const Tri& t : m.mesh.triangles()) {
    const FaceIndex f = slot->mesh.add_face(vertices[static_cast<size_t>(t[0])],
                                            vertices[static_cast<size_t>(t[1])],
                                            vertices[static_cast<size_t>(t[2])]);
    if (f == SurfaceMesh::null_face()) {
      slot->error = m.name + ": CGAL::Surface_mesh rejected a face (not a 2-manifold)";
      return *slot;
    }
  }
  slot->sdf = slot->mesh.add_property_map<FaceIndex, double>("f:cefm_bench_sdf", 0.0).first;
  slot->segment =
      slot->mesh.add_property_map<FaceIndex, std::size_t>("f:cefm_bench_segment", 0).first;
  return *slot;
}

struct CgalRun {
  std::size_t segments = 0;
  double sdf_seconds = 0.0;
  double segmentation_seconds = 0.0;
};

CgalRun run_cgal(const CgalInput& in) {
  using Clock = std::chrono::steady_clock;
  CgalRun run;
  const auto t0 = Clock::now();
  CGAL::sdf_values(in.mesh, in.sdf, kCgalConeAngle, kCgalRays, true);
  const auto t1 = Clock::now();
  run.segments =
      CGAL::segmentation_from_sdf_values(in.mesh, in.sdf, in.segment, kCgalClusters, kCgalLambda);
  const auto t2 = Clock::now();
  run.sdf_seconds = std::chrono::duration<double>(t1 - t0).count();
  run.segmentation_seconds = std::chrono::duration<double>(t2 - t1).count();
  return run;
}

// One checked CGAL run per mesh before timing: a segment id for every face, a sane count.
std::string check_cgal_once(const BenchMesh& m, const CgalInput& in) {
  static std::map<const BenchMesh*, std::string> checked;
  auto [it, inserted] = checked.try_emplace(&m);
  if (!inserted) return it->second;
  const CgalRun run = run_cgal(in);
  std::vector<int32_t> labels;
  labels.reserve(in.mesh.number_of_faces());
  for (FaceIndex f : in.mesh.faces()) labels.push_back(static_cast<int32_t>(in.segment[f]));
  it->second = check_labels(labels, static_cast<int32_t>(run.segments), m.mesh.num_faces());
  if (!it->second.empty()) it->second = "CGAL: " + it->second;
  return it->second;
}

// CPU seconds of the whole process (all threads): on a shared machine, less sensitive to
// other load than wall time for one-thread runs.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Prepares and checks a mesh for CGAL; returns false (after SkipWithError) when unusable.
const CgalInput* prepare(benchmark::State& state, const BenchMesh& m) {
  if (!m.error.empty()) {
    state.SkipWithError(m.error.c_str());
    return nullptr;
  }
  const CgalInput& in = cgal_input(m);
  std::string error = in.error.empty() ? check_cgal_once(m, in) : in.error;
  if (!error.empty()) {
    state.SkipWithError(error.c_str());
    return nullptr;
  }
  return &in;
}

// Args: mesh (as BM_Segment), threads (CGAL's segmentation is serial; the limit is set
// only so the arguments match BM_Segment's).
void BM_Cgal(benchmark::State& state) {
  const BenchMesh& m = mesh_for_arg(state.range(0));
  auto control = thread_limit(state.range(1));
  const CgalInput* in = prepare(state, m);
  if (!in) return;
  double sdf = 0.0, segmentation = 0.0;
  std::size_t segments = 0;
  for (auto _ : state) {
    const CgalRun run = run_cgal(*in);
    sdf += run.sdf_seconds;
    segmentation += run.segmentation_seconds;
    segments = run.segments;
  }
  using benchmark::Counter;
  state.counters["sdf_ms"] = Counter(sdf * 1e3, Counter::kAvgIterations);
  state.counters["segmentation_ms"] = Counter(segmentation * 1e3, Counter::kAvgIterations);
  state.counters["parts"] = static_cast<double>(segments);
  state.counters["faces"] = m.mesh.num_faces();
  state.SetLabel(mesh_label(m));
}
BENCHMARK(BM_Cgal)
    ->ArgNames({"mesh", "threads"})
    ->ArgsProduct({{10000, 20000, -20000}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Both methods back to back per iteration. Counters: cefm_ms (full method, `threads`
// threads), cgal_ms (wall), cgal_over_cefm = cgal time / cefm time (the speed-up), and the
// same from process CPU time (*_cpu_ms, cgal_over_cefm_cpu; with 2 threads cefm's CPU time
// is the work summed over both).
void run_cefm_vs_cgal(benchmark::State& state, const BenchMesh& m) {
  auto control = thread_limit(state.range(1));
  const CgalInput* in = prepare(state, m);
  if (!in) return;
  const Params params;
  const std::string error = check_segmentation_once(m, Stage::kFull, params);
  if (!error.empty()) {
    state.SkipWithError((m.name + ": " + error).c_str());
    return;
  }
  using Clock = std::chrono::steady_clock;
  double cefm_seconds = 0.0, cgal_seconds = 0.0, cefm_cpu = 0.0, cgal_cpu = 0.0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = process_cpu_seconds();
    const Segmentation s = segment(m.input, params, stage_options(Stage::kFull));
    benchmark::DoNotOptimize(s.labels.data());
    const auto t1 = Clock::now();
    const double c1 = process_cpu_seconds();
    const CgalRun run = run_cgal(*in);
    benchmark::DoNotOptimize(run.segments);
    const auto t2 = Clock::now();
    const double c2 = process_cpu_seconds();
    cefm_seconds += std::chrono::duration<double>(t1 - t0).count();
    cgal_seconds += std::chrono::duration<double>(t2 - t1).count();
    cefm_cpu += c1 - c0;
    cgal_cpu += c2 - c1;
  }
  using benchmark::Counter;
  state.counters["cefm_ms"] = Counter(cefm_seconds * 1e3, Counter::kAvgIterations);
  state.counters["cgal_ms"] = Counter(cgal_seconds * 1e3, Counter::kAvgIterations);
  state.counters["cgal_over_cefm"] = cefm_seconds > 0 ? cgal_seconds / cefm_seconds : 0.0;
  state.counters["cefm_cpu_ms"] = Counter(cefm_cpu * 1e3, Counter::kAvgIterations);
  state.counters["cgal_cpu_ms"] = Counter(cgal_cpu * 1e3, Counter::kAvgIterations);
  state.counters["cgal_over_cefm_cpu"] = cefm_cpu > 0 ? cgal_cpu / cefm_cpu : 0.0;
  state.counters["faces"] = m.mesh.num_faces();
  state.SetLabel(mesh_label(m));
}
void BM_CefmVsCgal(benchmark::State& state) { run_cefm_vs_cgal(state, mesh_for_arg(state.range(0))); }
BENCHMARK(BM_CefmVsCgal)
    ->ArgNames({"mesh", "threads"})
    ->ArgsProduct({{10000, 20000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same on the PSB mesh nearest 10,000 faces after `levels` midpoint 1-to-4 subdivisions
// (levels 1: PSB 224, 40,472 faces): the same shape, four times the faces.
void BM_CefmVsCgalSubdivided(benchmark::State& state) {
  run_cefm_vs_cgal(state, psb_subdivided(10000, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_CefmVsCgalSubdivided)
    ->ArgNames({"levels", "threads"})
    ->ArgsProduct({{1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
