// cefm's raw SDF against CGAL's (Surface_mesh_segmentation, CGAL::sdf_values with the same
// ray count and cone angle, no post-processing) on PSB meshes: the two differ in weights and by
// half a radial step of the ray pattern, so values differ, but they must rank faces alike.
#include "io/mesh_io.h"
#include "geometry/ray_caster.h"
#include "method/sdf.h"
#include "core/topology.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "test_data.h"

namespace cefm {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

const std::string kOffDir = std::string(CEFM_DATA_DIR) + "/psb/off";

// Per input face, CGAL's raw SDF, or -1 where CGAL has none (or could not add the face).
std::vector<double> cgal_sdf(const TriMesh& mesh, int rays, double cone_angle) {
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> vs;
  for (const Vec3& p : mesh.positions()) vs.push_back(sm.add_vertex({p.x(), p.y(), p.z()}));
  std::vector<SurfaceMesh::Face_index> faces;
  for (const Tri& t : mesh.triangles()) {
    faces.push_back(sm.add_face(vs[t[0]], vs[t[1]], vs[t[2]]));
  }
  auto map = sm.add_property_map<SurfaceMesh::Face_index, double>("f:sdf", -1.0).first;
  CGAL::sdf_values(sm, map, cone_angle, static_cast<std::size_t>(rays), false);
  std::vector<double> out(faces.size(), -1.0);
  for (size_t f = 0; f < faces.size(); ++f) {
    if (faces[f] != SurfaceMesh::null_face()) out[f] = map[faces[f]];
  }
  return out;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0.0, mb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// The bar for r with cefm's own azimuth origin (SdfParams::ConeFrame::kFaceVertex), fixed
// from these measurements (rays 25, cone 120 degrees, no smoothing; r with the world-axes
// origin and between cefm's two origins in brackets): mesh 1 0.9734 (0.9923, 0.9737), 41
// 0.9802 (0.9956, 0.9846), 61 0.9931, 81 0.9942, 101 0.9940, 141 0.8855 (0.9650, 0.8994), 201
// 0.9880, 241 0.9965, 321 0.9254 (0.9836, 0.9310), 381 0.9915. Each bar is at least 0.02 below
// its mesh's value: 0.95 for every mesh but the two with thin slabs, 0.86 for 141 and 0.90
// for 321.
double default_frame_bar(int mesh) {
  switch (mesh) {
    case 141:
      return 0.86;
    case 321:
      return 0.90;
    default:
      return 0.95;
  }
}

class SdfCgal : public ::testing::TestWithParam<int> {};

TEST_P(SdfCgal, RawValuesCorrelate) {
  const std::string path = kOffDir + "/" + std::to_string(GetParam()) + ".off";
  CEFM_REQUIRE_PATH(path, "PSB data (CEFM_DATA_DIR)");
  auto loaded = io::read_mesh(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  const TriMesh mesh(std::move(loaded.value().positions), std::move(loaded.value().triangles));
  const Topology topo = build_topology(mesh);
  const RayCaster caster(mesh);
  // cefm's raw SDF: docs/METHOD.md step 1 (cone, 1.5-MAD rejection, inverse-angle weights) with
  // no smoothing, as CGAL's post-processing is off too.
  SdfParams params;
  params.smoothing_radius = 0.0;
  const SdfResult ours = compute_sdf(mesh, topo, params, caster);
  // The same with the pattern's azimuth origin where CGAL puts it (Plane_3::base1()).
  SdfParams world = params;
  world.cone_frame = SdfParams::ConeFrame::kWorldAxes;
  const SdfResult ours_world = compute_sdf(mesh, topo, world, caster);
  const std::vector<double> theirs =
      cgal_sdf(mesh, params.rays, params.cone_angle_deg * CGAL_PI / 180.0);

  std::vector<double> a, aw, b;
  for (size_t f = 0; f < theirs.size(); ++f) {
    if (theirs[f] < 0.0) continue;
    a.push_back(ours.raw[f]);
    aw.push_back(ours_world.raw[f]);
    b.push_back(theirs[f]);
  }
  ASSERT_GT(a.size(), theirs.size() * 9 / 10) << "CGAL gave too few values";
  const double r = pearson(a, b);
  const double r_world = pearson(aw, b);
  const double r_self = pearson(a, aw);
  RecordProperty("pearson", std::to_string(r));
  RecordProperty("pearson_world_axes", std::to_string(r_world));
  std::printf("mesh %d: %d faces, Pearson r = %.4f (world-axes frame %.4f, frames with each "
              "other %.4f), faces without hits %lld\n",
              GetParam(), mesh.num_faces(), r, r_world, r_self,
              static_cast<long long>(ours.faces_without_hits));
  // With the same azimuth origin the rays differ from CGAL's only by half a radial step and
  // by the inverse-angle weights.
  EXPECT_GE(r_world, 0.95);
  // With cefm's own origin, r reaches 0.95 only where the SDF does not depend on the
  // pattern's phase. On a thin slab it does: from a rim face of mesh 141's table top, the 25
  // lengths run from the slab's thickness to its width (0.03 to 0.57), and which of them the
  // 1.5-MAD filter keeps changes with the azimuth; mesh 321 has thin parts too. Those two get
  // their own fixed bar, every other mesh 0.95.
  EXPECT_GE(r, default_frame_bar(GetParam()));
}

// About 30 s in all (CGAL's SDF dominates); mesh 21 passes too (r = 0.990) but takes 17 s.
INSTANTIATE_TEST_SUITE_P(Psb, SdfCgal,
                         ::testing::Values(1, 41, 61, 81, 101, 141, 201, 241, 321, 381));

}  // namespace
}  // namespace cefm
