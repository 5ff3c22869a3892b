// The whole method (cefm::segment, Stage::kFull) on odd but legal inputs whose cost depends on
// a vertex's valence or a face's corner count: one regular polygon of N corners (fanned out
// from its first corner, whose valence is then N - 1) and a closed double cone over an N-gon
// (apex and base centre of valence N). Time per run should grow about linearly with N; the
// part count is a counter. Meshes are built outside the timed loop.
#include <cefm/mesh.h>
#include <cefm/segment.h>

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

namespace {

using namespace cefm;

// The polygon as what the OFF reader makes of it: triangles (0, i, i + 1).
Mesh fan_polygon(int n) {
  std::vector<std::array<double, 3>> p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    p.push_back({std::cos(a), std::sin(a), 0.0});
  }
  std::vector<std::array<int32_t, 3>> t;
  for (int i = 1; i + 1 < n; ++i) t.push_back({0, i, i + 1});
  return Mesh(p, t, "polygon");
}

Mesh double_cone(int n) {
  std::vector<std::array<double, 3>> p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    p.push_back({std::cos(a), std::sin(a), 0.0});
  }
  p.push_back({0.0, 0.0, 1.0});
  p.push_back({0.0, 0.0, 0.0});
  std::vector<std::array<int32_t, 3>> t;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    t.push_back({i, j, n});
    t.push_back({j, i, n + 1});
  }
  return Mesh(p, t, "double cone");
}

template <Mesh (*make)(int)>
const Mesh& cached(int n) {
  static std::map<int, Mesh> meshes;
  auto it = meshes.find(n);
  if (it == meshes.end()) it = meshes.emplace(n, make(n)).first;
  return it->second;
}

template <Mesh (*make)(int)>
void run(benchmark::State& state) {
  const Mesh& mesh = cached<make>(static_cast<int>(state.range(0)));
  int32_t parts = 0;
  for (auto _ : state) {
    const Segmentation s = segment(mesh);
    parts = s.num_parts;
    benchmark::DoNotOptimize(parts);
  }
  state.counters["parts"] = parts;
  state.counters["triangles"] = static_cast<double>(mesh.num_triangles());
}

void BM_FanPolygon(benchmark::State& state) { run<fan_polygon>(state); }
void BM_HubVertex(benchmark::State& state) { run<double_cone>(state); }

BENCHMARK(BM_FanPolygon)
    ->ArgName("corners")
    ->Arg(50000)
    ->Arg(200000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();
BENCHMARK(BM_HubVertex)
    ->ArgName("valence")
    ->Arg(25000)
    ->Arg(100000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

}  // namespace
