// Shape diameter function: whole kernel (rays/s, faces/s) on PSB meshes of about 10k and 20k
// faces and on an icosphere, with one and two threads; and the bare Embree ray paths (single
// rays, 4/8/16-wide packets, 1M streams) on the same cones.
#include "bench/bench_common.h"
#include "io/mesh_io.h"
#include "geometry/ray_caster.h"
#include "method/sdf.h"
#include "testing/shapes.h"
#include "core/topology.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace cefm;

struct Prepared {
  TriMesh mesh;
  Topology topo;
  std::unique_ptr<RayCaster> caster;         // exact skip by Embree's filter (skip_offset 0)
  std::unique_ptr<RayCaster> offset_caster;  // the SDF's own: skip_offset = self_hit_offset
  std::string error;
};

// Mesh 0 is a level-5 icosphere (20,480 faces); others are PSB ids.
const Prepared& prepared(int id) {
  static std::map<int, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[id];
  if (slot) return *slot;
  slot = std::make_unique<Prepared>();
  if (id == 0) {
    slot->mesh = icosphere(5, 1.0);
  } else {
    const bench::BenchMesh& psb = bench::psb_mesh(id);
    if (!psb.error.empty()) {
      slot->error = psb.error;
      return *slot;
    }
    slot->mesh = psb.mesh;
  }
  slot->topo = build_topology(slot->mesh);
  slot->caster = std::make_unique<RayCaster>(slot->mesh);
  RayCasterOptions options;
  options.skip_offset = SdfParams{}.self_hit_offset;
  slot->offset_caster = std::make_unique<RayCaster>(slot->mesh, options);
  return *slot;
}

// Args: mesh id (0 = icosphere; 61: 10,796 faces; 2: 20,096 faces), threads, Morton order.
void BM_Sdf(benchmark::State& state) {
  const Prepared& p = prepared(static_cast<int>(state.range(0)));
  if (!p.error.empty()) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  const int threads = static_cast<int>(state.range(1));
  tbb::global_control control(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(threads));
  SdfParams params;
  params.morton_order = state.range(2) != 0;
  int64_t rays = 0;
  for (auto _ : state) {
    SdfResult r = compute_sdf(p.mesh, p.topo, params, *p.offset_caster);
    rays += r.rays;
    benchmark::DoNotOptimize(r.raw.data());
  }
  const double faces = static_cast<double>(p.mesh.num_faces()) * state.iterations();
  state.counters["faces/s"] = benchmark::Counter(faces, benchmark::Counter::kIsRate);
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(rays),
                                                benchmark::Counter::kIsRate);
  state.counters["rays/s/core"] = benchmark::Counter(static_cast<double>(rays) / threads,
                                                     benchmark::Counter::kIsRate);
  state.counters["faces"] = p.mesh.num_faces();
}
BENCHMARK(BM_Sdf)
    ->ArgNames({"mesh", "threads", "morton"})
    ->Args({61, 1, 1})
    ->Args({61, 2, 1})
    ->Args({61, 1, 0})
    ->Args({2, 1, 1})
    ->Args({2, 2, 1})
    ->Args({2, 1, 0})
    ->Args({0, 1, 1})
    ->Args({0, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The SDF's own cones (25 rays per face, Morton order as compute_sdf casts them), cast on one
// thread through each Embree path. Args: mesh id, RayPacket, how the own face is skipped
// (0: Embree's filter, exact; 1: starting at SdfParams::self_hit_offset, no filter, the
// default of compute_sdf).
void BM_SdfRays(benchmark::State& state) {
  const Prepared& p = prepared(static_cast<int>(state.range(0)));
  if (!p.error.empty()) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  const auto packet = static_cast<RayPacket>(state.range(1));
  const RayCaster& caster = state.range(2) != 0 ? *p.offset_caster : *p.caster;
  const SdfParams params;
  const auto pattern = sdf_cone_pattern(params);
  const size_t n = pattern.size();
  const double diagonal = p.mesh.check().bbox.diagonal();
  std::vector<CasterRay> rays;
  rays.reserve(n * static_cast<size_t>(p.mesh.num_faces()));
  for (int32_t f = 0; f < p.mesh.num_faces(); ++f) {
    const Vec3 axis = -p.topo.face_normals[f];
    const Vec3& c = p.topo.face_centroids[f];
    Vec3 u = p.mesh.position(p.mesh.triangle(f)[0]) - c;
    u = (u - u.dot(axis) * axis).normalized();
    const Vec3 v = axis.cross(u);
    for (const ConeSample& s : pattern) {
      CasterRay r;
      r.origin = c;
      r.direction = std::cos(s.angle) * axis +
                    std::sin(s.angle) * (std::cos(s.azimuth) * u + std::sin(s.azimuth) * v);
      r.tfar = diagonal;
      r.skip_face = f;
      rays.push_back(r);
    }
  }
  std::vector<CasterHit> hits(n);
  int64_t cast = 0;
  for (auto _ : state) {
    for (size_t start = 0; start < rays.size(); start += n) {
      caster.intersect(rays.data() + start, n, hits.data(), Facing::kFirstHitInside, packet);
      benchmark::DoNotOptimize(hits.data());
    }
    cast += static_cast<int64_t>(rays.size());
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(cast),
                                                benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SdfRays)
    ->ArgNames({"mesh", "packet", "offset"})
    ->ArgsProduct({{61, 2},
                   {static_cast<int>(RayPacket::kSingle), static_cast<int>(RayPacket::k4),
                    static_cast<int>(RayPacket::k8), static_cast<int>(RayPacket::k16),
                    static_cast<int>(RayPacket::kStream)},
                   {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Building the scene (once per mesh in compute_sdf).
void BM_RayCasterBuild(benchmark::State& state) {
  const Prepared& p = prepared(static_cast<int>(state.range(0)));
  if (!p.error.empty()) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  for (auto _ : state) {
    RayCaster caster(p.mesh);
    benchmark::DoNotOptimize(&caster);
  }
}
BENCHMARK(BM_RayCasterBuild)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
