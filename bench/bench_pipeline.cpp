// The whole CEFM method (cefm::segment, Stage::kFull) and its first part alone (Stage::kInitial:
// SDF, GMM, graph cut, parts) on PSB meshes of about 10,000 and 20,000 faces and on the
// generated revolution shape, with one and two threads. Counters give each stage's time per
// run (ms) as cefm::segment measures it, and the part count. The mesh is read and repaired
// outside the timed loop (segment() checks and repairs it again inside, as every caller's
// run does); the result is checked once (bench_common.h) before timing. BM_SegmentRefine
// times the method with and without the boundary refinement (RefineParams) in one process, and
// BM_SegmentNarrowing with and without the cuts at narrowings (NarrowingParams).
#include "bench/bench_common.h"
#include <cefm/params.h>
#include <cefm/segment.h>

#include <benchmark/benchmark.h>

#include <string>

namespace {

using namespace cefm;
using namespace cefm::bench;

void add_stage_counters(benchmark::State& state, const StageSeconds& sum) {
  using benchmark::Counter;
  state.counters["topology_ms"] = Counter(sum.topology * 1e3, Counter::kAvgIterations);
  state.counters["sdf_ms"] = Counter(sum.sdf * 1e3, Counter::kAvgIterations);
  state.counters["gmm_ms"] = Counter(sum.gmm * 1e3, Counter::kAvgIterations);
  state.counters["graph_cut_ms"] = Counter(sum.graph_cut * 1e3, Counter::kAvgIterations);
  state.counters["parts_ms"] = Counter(sum.parts * 1e3, Counter::kAvgIterations);
  state.counters["heuristic_ms"] = Counter(sum.heuristic * 1e3, Counter::kAvgIterations);
}

void accumulate(StageSeconds& sum, const StageSeconds& s) {
  sum.topology += s.topology;
  sum.sdf += s.sdf;
  sum.gmm += s.gmm;
  sum.graph_cut += s.graph_cut;
  sum.parts += s.parts;
  sum.heuristic += s.heuristic;
}

// Times segment() on `m` with `params` and `stage` after checking its result once; counters
// as add_stage_counters, the part count and the face count.
void time_segment(benchmark::State& state, const BenchMesh& m, const Params& params,
                  Stage stage) {
  const std::string error = check_segmentation_once(m, stage, params);
  if (!error.empty()) {
    state.SkipWithError((m.name + ": " + error).c_str());
    return;
  }
  StageSeconds sum;
  int32_t parts = 0;
  for (auto _ : state) {
    const Segmentation s = segment(m.input, params, stage_options(stage));
    accumulate(sum, s.seconds);
    parts = s.num_parts;
    benchmark::DoNotOptimize(s.labels.data());
  }
  add_stage_counters(state, sum);
  state.counters["parts"] = parts;
  state.counters["faces"] = m.mesh.num_faces();
  state.SetLabel(mesh_label(m));
}

// Args: mesh (> 0: PSB mesh nearest that face count; < 0: revolution shape with about -arg
// faces), threads, stage (1 = full method, 0 = initial segmentation only).
void BM_Segment(benchmark::State& state) {
  const BenchMesh& m = mesh_for_arg(state.range(0));
  if (!m.error.empty()) {
    state.SkipWithError(m.error.c_str());
    return;
  }
  auto control = thread_limit(state.range(1));
  time_segment(state, m, Params{}, state.range(2) != 0 ? Stage::kFull : Stage::kInitial);
}
BENCHMARK(BM_Segment)
    ->ArgNames({"mesh", "threads", "full"})
    ->ArgsProduct({{10000, 20000, -20000}, {1, 2}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// What one of cefm's own stages costs: the whole method on one thread with the default
// parameters and the stage on or off as the second argument says (0 or 1), both in one
// process. `enable` gives the stage's switch in a Params.
template <typename Switch>
void time_stage(benchmark::State& state, Switch enable) {
  const BenchMesh& m = mesh_for_arg(state.range(0));
  if (!m.error.empty()) {
    state.SkipWithError(m.error.c_str());
    return;
  }
  auto control = thread_limit(1);
  Params params;
  enable(params) = state.range(1) != 0;
  time_segment(state, m, params, Stage::kFull);
}

// The boundary refinement (RefineParams). Args: mesh (as BM_Segment), refine (0 or 1).
void BM_SegmentRefine(benchmark::State& state) {
  time_stage(state, [](Params& p) -> bool& { return p.refine.enabled; });
}
BENCHMARK(BM_SegmentRefine)
    ->ArgNames({"mesh", "refine"})
    ->ArgsProduct({{10000, 20000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The cuts at narrowings (NarrowingParams). Args: mesh (as BM_Segment), narrowing (0 or 1).
void BM_SegmentNarrowing(benchmark::State& state) {
  time_stage(state, [](Params& p) -> bool& { return p.narrowing.enabled; });
}
BENCHMARK(BM_SegmentNarrowing)
    ->ArgNames({"mesh", "narrowing"})
    ->ArgsProduct({{10000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
