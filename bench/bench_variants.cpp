// What the changed versions of a mesh cost (testing/variants.h): the whole method on one
// thread on the PSB mesh nearest 10,000 faces as it is and changed (light scan noise, one
// 1-to-4 subdivision, every face reversed, three copies in one file, turned, scaled and moved
// far away, faces and vertices shuffled). Each change is made once, outside the timed loop;
// the counters give the faces, the parts and the objects found, and the method's time per
// face, so that the changed versions compare with the mesh as it is in the same run.
#include <benchmark/benchmark.h>
#include <cefm/params.h>
#include <cefm/segment.h>

#include <map>
#include <memory>
#include <string>

#include "bench/bench_common.h"
#include "testing/variants.h"

namespace {

using namespace cefm;
using namespace cefm::bench;

// Arg: 0 as it is, 1 noise, 2 subdivided, 3 reversed, 4 three copies, 5 moved, 6 shuffled.
const char* const kChanges[] = {"clean",  "noise", "subdivided", "reversed",
                                "copies", "moved", "shuffled"};

// The PSB mesh nearest 10,000 faces, changed (cached).
const BenchMesh& changed_mesh(int change) {
  static std::map<int, std::unique_ptr<BenchMesh>> cache;
  std::unique_ptr<BenchMesh>& slot = cache[change];
  if (slot) return *slot;
  const BenchMesh& base = psb_mesh_near(10000);
  slot = std::make_unique<BenchMesh>();
  slot->name = base.name + " " + kChanges[change];
  slot->error = base.error;
  if (!base.error.empty()) return *slot;
  switch (change) {
    case 0:
      slot->mesh = base.mesh;
      break;
    case 1:
      slot->mesh = with_noise(base.mesh, 0.001, 1).mesh;
      break;
    case 2:
      slot->mesh = subdivided(base.mesh).mesh;
      break;
    case 3:
      slot->mesh = reversed(base.mesh).mesh;
      break;
    case 4:
      slot->mesh = copies(base.mesh, 3).mesh;
      break;
    case 5:
      slot->mesh = moved(base.mesh).mesh;
      break;
    default:
      slot->mesh = shuffled(base.mesh, 1).mesh;
      break;
  }
  slot->input = detail::to_mesh(slot->mesh, slot->name);
  return *slot;
}

void BM_Variant(benchmark::State& state) {
  const int change = static_cast<int>(state.range(0));
  const BenchMesh& m = changed_mesh(change);
  if (!m.error.empty()) {
    state.SkipWithError(m.error.c_str());
    return;
  }
  auto control = thread_limit(1);
  int32_t parts = 0, objects = 0;
  for (auto _ : state) {
    const Segmentation s = segment(m.input);
    parts = s.num_parts;
    objects = s.objects;
    benchmark::DoNotOptimize(s.labels.data());
  }
  const double faces = m.mesh.num_faces();
  state.counters["faces"] = faces;
  state.counters["parts"] = parts;
  state.counters["objects"] = objects;
  // Seconds per iteration over (faces / 1e6): microseconds per face.
  state.counters["us_per_face"] = benchmark::Counter(
      1e-6 * faces, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(m.name);
}
BENCHMARK(BM_Variant)
    ->ArgName("change")
    ->DenseRange(0, 6)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
