// Fast marching (Kimmel-Sethian plane wave and the point-source front) in vertices per second
// on a PSB mesh of ~10k faces (psb/off/1.off, 4706 vertices, 9408 faces) and on an icosphere of
// 20k faces, and one fast-marching split (paper Sec. 3.2.3) of the whole PSB mesh as a part.
// Each run is checked once: every vertex reached, and on the icosphere the great-circle error
// is below 2%.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "io/mesh_io.h"
#include "geometry/fast_marching.h"
#include "method/local_depth.h"
#include <cefm/params.h>
#include "testing/shapes.h"
#include "method/split.h"
#include "core/topology.h"

namespace {

using namespace cefm;

struct Input {
  std::string error;
  TriMesh mesh;
  Topology topo;
  std::vector<double> local_depth;
  bool sphere = false;
};

const Input& psb_input() {
  static const std::unique_ptr<Input> in = [] {
    auto out = std::make_unique<Input>();
    const bench::BenchMesh& psb = bench::psb_mesh(1);
    if (!psb.error.empty()) {
      out->error = psb.error;
      return out;
    }
    out->mesh = psb.mesh;
    out->topo = build_topology(out->mesh);
    out->local_depth = local_depth(out->mesh, out->topo, LocalDepthParams{});
    return out;
  }();
  return *in;
}

const Input& sphere_input() {
  static const std::unique_ptr<Input> in = [] {
    auto out = std::make_unique<Input>();
    out->mesh = icosphere(5);
    out->topo = build_topology(out->mesh);
    out->sphere = true;
    return out;
  }();
  return *in;
}

// Empty when the run looks right.
std::string check_run(const Input& in, const FastMarching& fm) {
  if (fm.accepted_order().size() != static_cast<size_t>(in.mesh.num_vertices())) {
    return "fast marching did not reach every vertex";
  }
  if (!in.sphere) return {};
  double sum = 0.0;
  int n = 0;
  const Vec3& s = in.mesh.position(0);
  for (int32_t v = 0; v < in.mesh.num_vertices(); ++v) {
    const double exact = std::acos(std::clamp(in.mesh.position(v).dot(s), -1.0, 1.0));
    if (exact < 0.25) continue;
    sum += std::abs(fm.distances()[static_cast<size_t>(v)] - exact) / exact;
    ++n;
  }
  return sum / n < 0.02 ? std::string() : "great-circle error above 2%";
}

void run_fast_marching(benchmark::State& state, const Input& in) {
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const auto update =
      state.range(0) == 0 ? FastMarching::Update::kPlaneWave : FastMarching::Update::kPointSource;
  FastMarching fm(in.mesh, in.topo, update);
  fm.run({0});
  const std::string bad = check_run(in, fm);
  if (!bad.empty()) {
    state.SkipWithError(bad.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(fm.run({0}).data());
  state.SetItemsProcessed(state.iterations() * in.mesh.num_vertices());
  state.counters["vertices"] = in.mesh.num_vertices();
}

void BM_FastMarchingPsb(benchmark::State& state) { run_fast_marching(state, psb_input()); }
BENCHMARK(BM_FastMarchingPsb)
    ->ArgName("point_source")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);

void BM_FastMarchingIcosphere(benchmark::State& state) { run_fast_marching(state, sphere_input()); }
BENCHMARK(BM_FastMarchingIcosphere)
    ->ArgName("point_source")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);

// Setting the region (corner geometry and unfoldings) for the whole mesh.
void BM_FastMarchingSetRegionPsb(benchmark::State& state) {
  const Input& in = psb_input();
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  FastMarching fm(in.mesh, in.topo);
  std::vector<int32_t> faces(static_cast<size_t>(in.mesh.num_faces()));
  std::iota(faces.begin(), faces.end(), 0);
  for (auto _ : state) {
    fm.set_region(faces);
    benchmark::DoNotOptimize(fm.region_vertices().data());
  }
  state.SetItemsProcessed(state.iterations() * in.mesh.num_faces());
}
BENCHMARK(BM_FastMarchingSetRegionPsb)->Unit(benchmark::kMillisecond);

// One split of the whole mesh as a part: 21 fast-marching runs for the samples, 2 for the
// seeds, and the smoothing cut. The normalised SDF is a constant here (e3 then weighs every
// edge alike), so the bench does not depend on the SDF kernel.
void BM_SplitPartPsb(benchmark::State& state) {
  const Input& in = psb_input();
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const std::vector<double> nsdf(static_cast<size_t>(in.mesh.num_faces()), 0.5);
  std::vector<int32_t> faces(static_cast<size_t>(in.mesh.num_faces()));
  std::iota(faces.begin(), faces.end(), 0);
  FastMarching fm(in.mesh, in.topo);
  const SplitParams params;
  const SplitResult first = split_part(in.mesh, in.topo, faces, in.local_depth, nsdf, params, fm);
  if (!first.split) {
    state.SkipWithError("the PSB mesh did not split");
    return;
  }
  for (auto _ : state) {
    const SplitResult r = split_part(in.mesh, in.topo, faces, in.local_depth, nsdf, params, fm);
    benchmark::DoNotOptimize(r.labels.data());
  }
  state.counters["side0_faces"] = static_cast<double>(first.faces[0].size());
  state.counters["side1_faces"] = static_cast<double>(first.faces[1].size());
  state.SetItemsProcessed(state.iterations() * in.mesh.num_faces());
}
BENCHMARK(BM_SplitPartPsb)->Unit(benchmark::kMillisecond);

}  // namespace
