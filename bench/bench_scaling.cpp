// How cefm's full method grows with mesh size: the same shape at about 10K, 100K and 1M faces
// (the generated revolution shape of bench_common.h), and a PSB mesh of about 10K faces
// subdivided 1-to-4 up to three times (the same surface, 4x faces a level). Counters give the
// time per face (ns_per_face) and each stage's time; n log n growth keeps ns_per_face at 1M
// within a small factor of that at 10K. BM_SharedRays compares the SDF's shared ray sets with
// every face casting on the same mesh, in one run; BM_StandIn the coarse stand-in for finely
// meshed objects (LodParams) with the method on every face.
//
// With CEFM_BENCH_WRITE_OFF=path set, the binary also registers BM_WriteOff, which writes the
// revolution shape with CEFM_BENCH_WRITE_FACES faces (default 1,000,000) to that path as OFF,
// so `cefm segment` can be measured on exactly the benchmarked mesh (scripts/bench.sh).
#include "bench/bench_common.h"
#include <cefm/params.h>
#include <cefm/segment.h>

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

using namespace cefm;
using namespace cefm::bench;

void run_scaling(benchmark::State& state, const BenchMesh& m, const Params& params = Params{}) {
  if (!m.error.empty()) {
    state.SkipWithError(m.error.c_str());
    return;
  }
  auto control = thread_limit(state.range(1));
  // One checked run for big meshes (each costs seconds); still compared across thread counts.
  const int runs = m.mesh.num_faces() > 50000 ? 1 : 2;
  const std::string error = check_segmentation_once(m, Stage::kFull, params, runs);
  if (!error.empty()) {
    state.SkipWithError((m.name + ": " + error).c_str());
    return;
  }
  StageSeconds sum;
  double total = 0.0;
  int32_t parts = 0;
  for (auto _ : state) {
    const Segmentation s = segment(m.input, params, stage_options(Stage::kFull));
    sum.topology += s.seconds.topology;
    sum.sdf += s.seconds.sdf;
    sum.gmm += s.seconds.gmm;
    sum.graph_cut += s.seconds.graph_cut;
    sum.parts += s.seconds.parts;
    sum.heuristic += s.seconds.heuristic;
    total += s.seconds.total;
    parts = s.num_parts;
    benchmark::DoNotOptimize(s.labels.data());
  }
  using benchmark::Counter;
  const double faces = m.mesh.num_faces();
  state.counters["faces"] = faces;
  state.counters["parts"] = parts;
  state.counters["ns_per_face"] = Counter(total * 1e9 / faces, Counter::kAvgIterations);
  state.counters["topology_ms"] = Counter(sum.topology * 1e3, Counter::kAvgIterations);
  state.counters["sdf_ms"] = Counter(sum.sdf * 1e3, Counter::kAvgIterations);
  state.counters["gmm_ms"] = Counter(sum.gmm * 1e3, Counter::kAvgIterations);
  state.counters["graph_cut_ms"] = Counter(sum.graph_cut * 1e3, Counter::kAvgIterations);
  state.counters["parts_ms"] = Counter(sum.parts * 1e3, Counter::kAvgIterations);
  state.counters["heuristic_ms"] = Counter(sum.heuristic * 1e3, Counter::kAvgIterations);
  state.SetLabel(mesh_label(m));
}

// Args: faces (about), threads.
void BM_Scaling(benchmark::State& state) { run_scaling(state, revolution_mesh(state.range(0))); }
BENCHMARK(BM_Scaling)
    ->ArgNames({"faces", "threads"})
    ->ArgsProduct({{10000, 100000, 1000000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Args: subdivision levels of the PSB mesh nearest 10,000 faces, threads.
void BM_ScalingPsb(benchmark::State& state) {
  run_scaling(state, psb_subdivided(10000, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_ScalingPsb)
    ->ArgNames({"levels", "threads"})
    ->ArgsProduct({{0, 1, 2, 3}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Shared ray sets (SdfParams::max_casting_faces) against every face casting, on the PSB mesh
// nearest 10,000 faces subdivided twice (161,888 faces). Args: levels, threads, the budget
// (0: every face casts).
void BM_SharedRays(benchmark::State& state) {
  Params params;
  params.sdf.max_casting_faces = static_cast<int>(state.range(2));
  run_scaling(state, psb_subdivided(10000, static_cast<int>(state.range(0))), params);
}
BENCHMARK(BM_SharedRays)
    ->ArgNames({"levels", "threads", "casting"})
    ->ArgsProduct({{2}, {1, 2}, {0, 10000, 40000}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The coarse stand-in (LodParams) against the method on every face, on PSB 224 subdivided
// three times (647,552 faces) and the 1M-face revolution shape. Args: mesh (0 PSB, 1
// revolution), threads, lod (0 off, 1 the default).
void BM_StandIn(benchmark::State& state) {
  Params params;
  params.lod.enabled = state.range(2) != 0;
  run_scaling(state, state.range(0) == 0 ? psb_subdivided(10000, 3) : revolution_mesh(1000000),
              params);
}
BENCHMARK(BM_StandIn)
    ->ArgNames({"mesh", "threads", "lod"})
    ->ArgsProduct({{0, 1}, {2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A plain ASCII OFF, coordinates with round-trip precision.
bool write_off(const std::string& path, const TriMesh& mesh) {
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (!out) return false;
  bool ok = std::fprintf(out, "OFF\n%d %d 0\n", mesh.num_vertices(), mesh.num_faces()) > 0;
  for (const Vec3& p : mesh.positions()) {
    ok = ok && std::fprintf(out, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z()) > 0;
  }
  for (const Tri& t : mesh.triangles()) {
    ok = ok && std::fprintf(out, "3 %d %d %d\n", t[0], t[1], t[2]) > 0;
  }
  return std::fclose(out) == 0 && ok;
}

void BM_WriteOff(benchmark::State& state, std::string path, int64_t faces) {
  const BenchMesh& m = revolution_mesh(faces);
  bool ok = true;
  for (auto _ : state) ok = write_off(path, m.mesh);
  if (!ok) state.SkipWithError(("cannot write " + path).c_str());
  state.counters["faces"] = m.mesh.num_faces();
  state.SetLabel(path);
}

[[maybe_unused]] const bool kWriteOffRegistered = [] {
  const char* path = std::getenv("CEFM_BENCH_WRITE_OFF");
  if (!path || !*path) return false;
  const char* faces = std::getenv("CEFM_BENCH_WRITE_FACES");
  const int64_t n = faces && *faces ? std::atoll(faces) : 1000000;
  benchmark::RegisterBenchmark("BM_WriteOff", BM_WriteOff, std::string(path), n)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
