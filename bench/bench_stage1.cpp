// Initial segmentation kernels (docs/METHOD.md steps 2-4): EM on 10k and 20k values,
// alpha-expansion on a PSB mesh's initial cut problem (k = 3) with each max-flow back end,
// connected parts. The two back ends are checked once to give identical labels.
#include "bench/bench_common.h"
#include "io/mesh_io.h"
#include "method/gmm.h"
#include "geometry/graph_cut.h"
#include "method/cut_energy.h"
#include <cefm/params.h>
#include "method/sdf.h"
#include "method/parts.h"
#include "method/convexity.h"
#include <cefm/segment.h>
#include "core/topology.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace cefm;

// Seeded 3-component mixture in [0,1] (Box-Muller on mt19937_64).
std::vector<double> mixture_values(int n) {
  std::mt19937_64 rng(42);
  auto unit = [&rng] { return (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0; };
  const double means[3] = {0.2, 0.5, 0.8}, sds[3] = {0.05, 0.07, 0.04};
  std::vector<double> x(static_cast<size_t>(n));
  for (auto& v : x) {
    const int c = static_cast<int>(unit() * 3.0);
    const double z = std::sqrt(-2.0 * std::log(unit())) * std::cos(6.283185307179586 * unit());
    v = std::min(1.0, std::max(0.0, means[c] + sds[c] * z));
  }
  return x;
}

void BM_FitGmm(benchmark::State& state) {
  const auto x = mixture_values(static_cast<int>(state.range(0)));
  GmmParams params;
  int iterations = 0;
  for (auto _ : state) {
    const Gmm gmm = fit_gmm(x, 3, params);
    iterations = gmm.iterations;
    benchmark::DoNotOptimize(gmm.log_likelihood);
  }
  state.counters["em_iterations"] = iterations;
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_FitGmm)->Arg(10000)->Arg(20000)->Unit(benchmark::kMillisecond);

void BM_ChooseClustersBic(benchmark::State& state) {
  const auto x = mixture_values(static_cast<int>(state.range(0)));
  GmmParams params;
  params.clusters = 0;
  for (auto _ : state) benchmark::DoNotOptimize(choose_clusters_bic(x, params));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ChooseClustersBic)->Arg(20000)->Unit(benchmark::kMillisecond);

// A PSB mesh with its SDF, GMM posteriors (k = 3) and initial cut problem.
struct Stage1Input {
  Topology topo;
  std::vector<double> nsdf;
  LabelingProblem problem;
  std::vector<int32_t> labels;  // alpha-expansion result
  std::string error;
};

const Stage1Input& stage1_input(int id) {
  static std::map<int, std::unique_ptr<Stage1Input>> cache;
  auto& slot = cache[id];
  if (slot) return *slot;
  slot = std::make_unique<Stage1Input>();
  const bench::BenchMesh& psb = bench::psb_mesh(id);
  if (!psb.error.empty()) {
    slot->error = psb.error;
    return *slot;
  }
  const TriMesh& mesh = psb.mesh;
  const Params params;
  slot->topo = build_topology(mesh);
  slot->nsdf = compute_sdf(mesh, slot->topo, params.sdf).normalized;
  const Gmm gmm = fit_gmm(slot->nsdf, 3, params.gmm);
  slot->problem = initial_cut_problem(slot->topo, slot->nsdf, gmm_posteriors(gmm, slot->nsdf), 3,
                                      params.graph_cut);
  slot->labels =
      alpha_expansion(slot->problem, {}, params.graph_cut.max_cycles, MaxFlowBackend::kCefm);
  const auto boost =
      alpha_expansion(slot->problem, {}, params.graph_cut.max_cycles, MaxFlowBackend::kBoost);
  if (boost != slot->labels) slot->error = "max-flow back ends disagree on " + psb.name;
  return *slot;
}

// Args: PSB id (61: 10,796 faces; 1: 9,408; 2: 20,096), back end (0 cefm, 1 Boost).
void BM_AlphaExpansion(benchmark::State& state) {
  const Stage1Input& in = stage1_input(static_cast<int>(state.range(0)));
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const auto backend = state.range(1) == 0 ? MaxFlowBackend::kCefm : MaxFlowBackend::kBoost;
  const int max_cycles = GraphCutParams{}.max_cycles;
  for (auto _ : state) {
    benchmark::DoNotOptimize(alpha_expansion(in.problem, {}, max_cycles, backend).data());
  }
  const auto start = argmin_labels(in.problem);
  state.counters["faces"] = in.problem.num_nodes;
  state.counters["energy_start"] = labeling_energy(in.problem, start);
  state.counters["energy_end"] = labeling_energy(in.problem, in.labels);
  state.SetItemsProcessed(state.iterations() * in.problem.num_nodes);
}
BENCHMARK(BM_AlphaExpansion)
    ->ArgsProduct({{61, 1, 2}, {0, 1}})
    ->ArgNames({"psb", "boost"})
    ->Unit(benchmark::kMillisecond);

void BM_InitialCutProblem(benchmark::State& state) {
  const Stage1Input& in = stage1_input(static_cast<int>(state.range(0)));
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const std::vector<double> post(static_cast<size_t>(in.topo.num_faces()) * 3, 1.0 / 3.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        initial_cut_problem(in.topo, in.nsdf, post, 3, GraphCutParams{}).edges.data());
  }
  state.SetItemsProcessed(state.iterations() * in.topo.num_faces());
}
BENCHMARK(BM_InitialCutProblem)->Arg(61)->Unit(benchmark::kMillisecond);

void BM_ConnectedParts(benchmark::State& state) {
  const Stage1Input& in = stage1_input(static_cast<int>(state.range(0)));
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  int32_t parts = 0;
  for (auto _ : state) {
    const auto p = connected_parts(in.topo, in.labels);
    parts = count_labels(p);
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["parts"] = parts;
  state.SetItemsProcessed(state.iterations() * in.topo.num_faces());
}
BENCHMARK(BM_ConnectedParts)->Arg(61)->Arg(2)->Unit(benchmark::kMillisecond);

// The convexity test's workload (Eq. 5, one hull per part): the parts of a PSB mesh as the
// heuristic stage first judges them (args: PSB id, 0 = the initial segmentation's connected
// parts) and as it leaves them (1 = the parts before the final merge). Checked once: every
// part's hull holds at least its volume, and a repeated call gives identical values.
void BM_PartConvexity(benchmark::State& state) {
  const int id = static_cast<int>(state.range(0));
  const bench::BenchMesh& psb = bench::psb_mesh(id);
  if (!psb.error.empty()) {
    state.SkipWithError(psb.error.c_str());
    return;
  }
  const TriMesh& mesh = psb.mesh;
  const Topology topo = build_topology(mesh);
  const Params params;
  const Segmentation s = segment(psb.input, params,
                                 bench::stage_options(state.range(1) == 0 ? Stage::kInitial
                                                                          : Stage::kFull));
  std::vector<int32_t> labels =
      state.range(1) == 0 ? connected_parts(topo, s.triangle_labels) : s.premerge_triangle_labels;
  if (labels.size() != static_cast<size_t>(mesh.num_faces())) {
    state.SkipWithError("labels do not match the repaired mesh");
    return;
  }
  const int32_t parts = count_labels(labels);
  const std::vector<PartConvexity> first =
      parts_convexity(mesh, topo, labels, parts, params.convexity);
  const std::vector<PartConvexity> again =
      parts_convexity(mesh, topo, labels, parts, params.convexity);
  for (size_t p = 0; p < first.size(); ++p) {
    const PartConvexity& c = first[p];
    if (c.hull_volume != again[p].hull_volume || c.convexity != again[p].convexity) {
      state.SkipWithError("hull volumes differ between two calls");
      return;
    }
    if (!c.degenerate && !(c.hull_volume >= c.volume * (1.0 - 1e-9))) {
      state.SkipWithError("a part's hull is smaller than the part");
      return;
    }
  }
  const auto threads = bench::thread_limit(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(parts_convexity(mesh, topo, labels, parts, params.convexity).data());
  }
  state.counters["parts"] = parts;
  state.SetItemsProcessed(state.iterations() * mesh.num_vertices());
}
BENCHMARK(BM_PartConvexity)
    ->ArgsProduct({{224, 2}, {0, 1}})
    ->ArgNames({"psb", "premerge"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
