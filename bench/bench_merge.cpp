// The final merge (method/merge.h) on a part that borders many others: an icosphere of 81,920
// faces whose cap (z > 0.3) is cut into K Voronoi cells around K seeds, the rest one part.
// Every merge step down to one part is taken. With each contraction re-queueing only the
// boundaries it changed, time grows with K about linearly (K log K for the queue); re-queueing
// every boundary of the merged part made it quadratic in K.
#include "bench/bench_common.h"
#include "core/topology.h"
#include "method/concavity.h"
#include "method/merge.h"
#include "testing/shapes.h"
#include <cefm/params.h>

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using namespace cefm;

struct HubInput {
  TriMesh mesh;
  Topology topo;
  EdgeAngles angles;
  std::vector<double> depth;
  std::vector<int32_t> labels;
};

HubInput hub_input(int cells) {
  HubInput in{icosphere(6), {}, {}, {}, {}};
  in.topo = build_topology(in.mesh);
  in.angles = own_angles(in.topo);
  in.depth.assign(static_cast<size_t>(in.mesh.num_vertices()), 0.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  std::vector<Vec3> seeds;
  while (static_cast<int>(seeds.size()) < cells) {
    const Vec3 s = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
    if (s.z() > 0.35) seeds.push_back(s);
  }
  in.labels.assign(static_cast<size_t>(in.mesh.num_faces()), 0);
  for (int32_t f = 0; f < in.mesh.num_faces(); ++f) {
    const Vec3 c = in.topo.face_centroids[static_cast<size_t>(f)].normalized();
    if (c.z() <= 0.3) continue;
    int32_t best = 0;
    for (int32_t k = 1; k < cells; ++k) {
      if ((c - seeds[static_cast<size_t>(k)]).squaredNorm() <
          (c - seeds[static_cast<size_t>(best)]).squaredNorm()) {
        best = k;
      }
    }
    in.labels[static_cast<size_t>(f)] = 1 + best;
  }
  return in;
}

// Args: cells, shape (1: merge.patch_exponent as it defaults, which re-values a grown part's
// pairs with parts larger than it was; 0: off).
void BM_MergeHub(benchmark::State& state) {
  const HubInput in = hub_input(static_cast<int>(state.range(0)));
  Params params;
  params.merge.require_convex_union = false;  // the queue's cost, not the hull tests'
  if (state.range(1) == 0) params.merge.patch_exponent = 0.0;
  for (auto _ : state) {
    MergeResult r = merge_parts(in.mesh, in.topo, in.angles, in.labels, in.depth, params);
    benchmark::DoNotOptimize(r.labels.data());
  }
  state.counters["cells"] = static_cast<double>(state.range(0));
}
BENCHMARK(BM_MergeHub)
    ->ArgNames({"cells", "shape"})
    ->ArgsProduct({{100, 400, 1600}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
