// Mesh validation, repairs and topology on analytic meshes with known answers.
#include "core/tri_mesh.h"
#include "api/mesh_data.h"

#include <cefm/cefm.h>
#include "testing/shapes.h"
#include "core/topology.h"
#include "core/sort_sides.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>
#include <numeric>
#include <random>
#include <algorithm>

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(TriMesh, TetrahedronCounts) {
  const TriMesh m = tetrahedron();
  const MeshCheck& c = m.check();
  EXPECT_EQ(c.vertices, 4);
  EXPECT_EQ(c.faces, 4);
  EXPECT_EQ(c.edges, 6);
  EXPECT_EQ(c.euler_characteristic, 2);
  EXPECT_EQ(c.genus, 0);
  EXPECT_EQ(c.components, 1);
  EXPECT_TRUE(c.closed);
  EXPECT_TRUE(c.manifold);
  // Regular tetrahedron with edge 2*sqrt(2): volume 8/3.
  EXPECT_NEAR(signed_volume(m), 8.0 / 3.0, 1e-12);
}

TEST(TriMesh, UnitCubeVolumeAreaAndEdges) {
  for (int n : {1, 3}) {
    const TriMesh m = box(1, 1, 1, n);
    const MeshCheck& c = m.check();
    EXPECT_EQ(c.faces, 12 * n * n);
    EXPECT_EQ(c.vertices, 6 * n * n + 2);
    EXPECT_EQ(c.euler_characteristic, 2);
    EXPECT_EQ(c.genus, 0);
    EXPECT_TRUE(c.closed && c.manifold);
    EXPECT_NEAR(signed_volume(m), 1.0, 1e-12);
    EXPECT_NEAR(c.surface_area, 6.0, 1e-12);
    const Topology t = build_topology(m);
    int convex = 0, concave = 0;
    for (EdgeKind k : t.edge_kinds) {
      convex += k == EdgeKind::kConvex;
      concave += k == EdgeKind::kConcave;
    }
    EXPECT_EQ(convex, 12 * n);  // the cube's 12 edges, each split into n pieces
    EXPECT_EQ(concave, 0);
  }
}

TEST(TriMesh, IcosphereAreaAndGenus) {
  const TriMesh m = icosphere(4, 2.0);
  EXPECT_EQ(m.num_faces(), 20 * 256);
  EXPECT_EQ(m.check().genus, 0);
  EXPECT_TRUE(m.check().closed);
  EXPECT_NEAR(m.check().surface_area, 4 * kPi * 4.0, 4 * kPi * 4.0 * 0.01);
  EXPECT_NEAR(signed_volume(m), 4.0 / 3.0 * kPi * 8.0, 4.0 / 3.0 * kPi * 8.0 * 0.01);
  const Topology t = build_topology(m);
  for (int32_t v = 0; v < t.num_vertices(); ++v) {
    // Vertex normals of a sphere point outwards along the radius.
    EXPECT_GT(t.vertex_normals[v].dot(m.position(v).normalized()), 0.999);
  }
}

TEST(TriMesh, TorusHasGenusOne) {
  const TriMesh m = torus(3, 1, 80, 40);
  EXPECT_EQ(m.check().euler_characteristic, 0);
  EXPECT_EQ(m.check().genus, 1);
  EXPECT_NEAR(signed_volume(m), 2 * kPi * kPi * 3, 2 * kPi * kPi * 3 * 0.01);
}

TEST(TriMesh, LSolidHasConcaveEdgesOnlyAtTheInnerCorner) {
  const TriMesh m = l_solid(2);
  EXPECT_TRUE(m.check().closed && m.check().manifold);
  EXPECT_NEAR(signed_volume(m), 3.0, 1e-12);
  const Topology t = build_topology(m);
  int concave = 0;
  for (int32_t e = 0; e < t.num_edges(); ++e) {
    if (t.edge_kinds[e] != EdgeKind::kConcave) continue;
    ++concave;
    // The re-entrant edge is the vertical line x = y = 1.
    for (int32_t v : t.edge_vertices[e]) {
      EXPECT_DOUBLE_EQ(m.position(v).x(), 1.0);
      EXPECT_DOUBLE_EQ(m.position(v).y(), 1.0);
    }
    EXPECT_NEAR(t.edge_angles[e], kPi / 2, 1e-12);
  }
  EXPECT_EQ(concave, 2);  // height 1 split into two pieces
}

TEST(TriMesh, GridIsOpenWithBoundary) {
  const TriMesh m = grid(1, 1, 4, 4);
  EXPECT_FALSE(m.check().closed);
  EXPECT_EQ(m.check().boundary_edges, 16);
  EXPECT_EQ(m.check().genus, -1);
  EXPECT_EQ(m.check().euler_characteristic, 1);
  const Topology t = build_topology(m);
  for (EdgeKind k : t.edge_kinds) EXPECT_TRUE(k == EdgeKind::kFlat || k == EdgeKind::kBoundary);
}

TEST(TriMesh, ConstructorRejectsWhatNoKernelCanUse) {
  EXPECT_THROW(TriMesh({Vec3(0, 0, 0), Vec3(1, 0, 0)}, {{0, 1, 2}}), MeshError);
  EXPECT_THROW(TriMesh({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0)}, {{0, 1, -1}}), MeshError);
  EXPECT_THROW(TriMesh({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, NAN, 0)}, {{0, 1, 2}}), MeshError);
  EXPECT_THROW(TriMesh({Vec3(0, 0, 0), Vec3(INFINITY, 0, 0), Vec3(0, 1, 0)}, {{0, 1, 2}}),
               MeshError);
}

TEST(TriMesh, ReportsDegenerateDuplicateAndNonManifold) {
  // Two tetrahedra sharing one vertex (non-manifold vertex), plus a duplicate face and a
  // repeated-index face.
  TriMesh a = tetrahedron();
  TriMesh b = transformed(tetrahedron(), Eigen::Matrix3d::Identity(), 1.0, Vec3(2, 2, 2));
  TriMesh both = concatenate({a, b});
  std::vector<Vec3> p = both.positions();
  std::vector<Tri> t = both.triangles();
  for (Tri& f : t)
    for (int32_t& v : f)
      if (v == 4) v = 0;  // b's vertex (3,3,3) collapses onto a's (1,1,1)
  p[4] = p[0];
  t.push_back(t[0]);         // duplicate
  t.push_back({1, 1, 2});    // repeated index
  const TriMesh m(p, t);
  const MeshCheck& c = m.check();
  EXPECT_EQ(c.duplicate_faces, 1);
  EXPECT_EQ(c.repeated_index_faces, 1);
  EXPECT_EQ(c.degenerate_faces, 1);
  EXPECT_GE(c.non_manifold_edges, 1);  // the duplicated face's edges are used 3 times
  EXPECT_FALSE(c.manifold);

  RepairLog log;
  const Repaired r = repair_for_segmentation(m, &log);
  EXPECT_EQ(log.dropped_duplicate, 1);
  EXPECT_EQ(log.dropped_degenerate, 1);
  EXPECT_EQ(log.split_vertices, 1);
  EXPECT_EQ(r.mesh.num_faces(), 8);
  EXPECT_TRUE(r.mesh.check().manifold);
  EXPECT_TRUE(r.mesh.check().closed);
  EXPECT_EQ(r.mesh.check().components, 2);
  EXPECT_EQ(r.mesh.check().genus, 0);
  ASSERT_EQ(r.face_origin.size(), 8u);
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(r.face_origin[i], static_cast<int32_t>(i));

  // Labels return to every input face, dropped ones included.
  std::vector<int32_t> labels(8);
  for (int i = 0; i < 8; ++i) labels[i] = i < 4 ? 0 : 1;
  const std::vector<int32_t> back = labels_to_input(m, r.face_origin, labels);
  ASSERT_EQ(back.size(), 10u);
  EXPECT_EQ(back[8], 0);  // duplicate of face 0
  EXPECT_EQ(back[9], 0);  // touches vertices 1 and 2 of the first tetrahedron
}

TEST(TriMesh, WeldMergesIdenticalPositionsOnly) {
  // Two triangles of a square given with unshared vertices.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const TriMesh m(p, {{0, 1, 2}, {3, 4, 5}});
  EXPECT_EQ(m.check().boundary_edges, 6);
  const Repaired r = weld_vertices(m);
  EXPECT_EQ(r.changed, 2);
  EXPECT_EQ(r.mesh.num_vertices(), 4);
  EXPECT_EQ(r.mesh.check().boundary_edges, 4);
  const Topology t = build_topology(r.mesh);
  EXPECT_EQ(t.face_neighbors[0][2], 1);
  // With a tolerance, nearly equal points merge as well.
  p[3] = Vec3(1e-9, 0, 0);
  const Repaired tol = weld_vertices(TriMesh(p, {{0, 1, 2}, {3, 4, 5}}), 1e-6);
  EXPECT_EQ(tol.mesh.num_vertices(), 4);
  EXPECT_EQ(weld_vertices(TriMesh(p, {{0, 1, 2}, {3, 4, 5}})).mesh.num_vertices(), 5);
}

TEST(Topology, AdjacencyRingsAndComponents) {
  const TriMesh m = icosphere(2);
  const Topology t = build_topology(m);
  EXPECT_EQ(t.num_components, 1);
  for (int32_t f = 0; f < t.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t g = t.face_neighbors[f][k];
      ASSERT_GE(g, 0);
      // Adjacency is symmetric and through the recorded edge.
      const int32_t e = t.face_edges[f][k];
      EXPECT_TRUE(t.edge_faces[e][0] == g || t.edge_faces[e][1] == g);
    }
  }
  std::vector<int32_t> mark(t.num_vertices(), -1), ring;
  // On an icosahedron's original vertex (valence 5) the 1-ring has 6 vertices.
  k_ring(t, 0, 1, mark, ring);
  EXPECT_EQ(ring.size(), 6u);
  k_ring(t, 0, 2, mark, ring);
  EXPECT_EQ(ring.size(), 16u);
  for (int32_t x : mark) EXPECT_EQ(x, -1);
  const TriMesh two = concatenate({icosphere(1), transformed(icosphere(1), Eigen::Matrix3d::Identity(),
                                                          1.0, Vec3(5, 0, 0))});
  const Topology t2 = build_topology(two);
  EXPECT_EQ(t2.num_components, 2);
  EXPECT_EQ(two.check().components, 2);
  EXPECT_EQ(two.check().genus, 0);
}

TEST(Topology, RigidMotionKeepsAnglesAndAreas) {
  const TriMesh m = l_solid(1);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const TriMesh r = transformed(m, R, 1.0, Vec3(10, -3, 2));
  const Topology a = build_topology(m), b = build_topology(r);
  ASSERT_EQ(a.num_edges(), b.num_edges());
  for (int32_t e = 0; e < a.num_edges(); ++e) {
    EXPECT_NEAR(a.edge_angles[e], b.edge_angles[e], 1e-9);
    EXPECT_EQ(a.edge_kinds[e], b.edge_kinds[e]);
  }
  EXPECT_NEAR(a.total_area, b.total_area, 1e-9);
}

// Each triangle of `mesh` whose index satisfies `pick` runs the other way round.
TriMesh with_flipped(const TriMesh& mesh, const std::function<bool(size_t)>& pick) {
  std::vector<Tri> t = mesh.triangles();
  for (size_t f = 0; f < t.size(); ++f)
    if (pick(f)) std::swap(t[f][1], t[f][2]);
  return TriMesh(mesh.positions(), std::move(t));
}

TEST(SortSides, MatchesAFullSortWithFewAndManySidesPerVertex) {
  struct Side {
    uint64_t key;
    int32_t corner;
  };
  auto key = [](uint32_t a, uint32_t b) {
    return (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
  };
  // Vertex 0 is a hub with 200 sides (sorted by std::sort), the others have a few (by
  // insertion); repeated keys, corners given out of order, vertex 3 without sides.
  std::mt19937 rng(7);
  std::vector<Side> sides;
  for (int32_t i = 0; i < 200; ++i) sides.push_back({key(0, 1 + rng() % 50), 0});
  for (int32_t i = 0; i < 600; ++i) {
    const uint32_t a = 4 + rng() % 100, b = 4 + rng() % 100;
    if (a != b) sides.push_back({key(a, b), 0});
  }
  std::vector<int32_t> corners(sides.size());
  std::iota(corners.begin(), corners.end(), 0);
  std::shuffle(corners.begin(), corners.end(), rng);
  for (size_t i = 0; i < sides.size(); ++i) sides[i].corner = corners[i];
  std::vector<Side> expected = sides;
  std::sort(expected.begin(), expected.end(), [](const Side& x, const Side& y) {
    return x.key != y.key ? x.key < y.key : x.corner < y.corner;
  });
  detail::sort_sides(sides);
  ASSERT_EQ(sides.size(), expected.size());
  for (size_t i = 0; i < sides.size(); ++i) {
    EXPECT_EQ(sides[i].key, expected[i].key) << i;
    EXPECT_EQ(sides[i].corner, expected[i].corner) << i;
  }
  std::vector<Side> one = {{key(2, 5), 3}}, none;
  detail::sort_sides(one);
  detail::sort_sides(none);
  EXPECT_EQ(one[0].corner, 3);
  EXPECT_TRUE(none.empty());
}

TEST(Orient, ScatteredFlipsComeBackToTheMajority) {
  const TriMesh sphere = icosphere(3);
  ASSERT_GT(signed_volume(sphere), 0.0);
  const TriMesh scattered = with_flipped(sphere, [](size_t f) { return f % 3 == 1; });
  Repaired r = orient_faces(scattered);
  EXPECT_EQ(r.mesh.triangles(), sphere.triangles());
  EXPECT_EQ(r.changed, (sphere.num_faces() + 1) / 3);
  // Most faces inward: the walk takes the majority, inward; which way is out is the
  // method's to decide (method/objects.h).
  const TriMesh all_in = with_flipped(sphere, [](size_t) { return true; });
  const TriMesh inverted = with_flipped(sphere, [](size_t f) { return f % 4 != 0; });
  r = orient_faces(inverted);
  EXPECT_EQ(r.mesh.triangles(), all_in.triangles());
  EXPECT_EQ(orient_faces(all_in).changed, 0);
  EXPECT_EQ(orient_faces(sphere).changed, 0);
  std::vector<int32_t> identity(static_cast<size_t>(sphere.num_faces()));
  std::iota(identity.begin(), identity.end(), 0);
  EXPECT_EQ(r.face_origin, identity);
}

TEST(Orient, OpenSheetsTakeTheirMajority) {
  // An open sheet, a third of it flipped: back to +z, the way most of its area faces.
  const TriMesh sheet = grid(1.0, 1.0, 6, 6);
  const Repaired r = orient_faces(with_flipped(sheet, [](size_t f) { return f % 3 == 0; }));
  EXPECT_EQ(r.mesh.triangles(), sheet.triangles());
}

TEST(Orient, RepairFlipsAndSaysSo) {
  RepairLog log;
  const Repaired r = repair_for_segmentation(
      with_flipped(box(1, 1, 1, 2), [](size_t f) { return f % 4 == 0; }), &log);
  EXPECT_EQ(log.flipped_faces, 12);
  EXPECT_NEAR(signed_volume(r.mesh), 1.0, 1e-12);
  const std::vector<std::string> m = log.messages();
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], "flipped 12 faces to agree with their neighbours");
}

// The whole method on a shaft with a collar, and on the same mesh inside out: one answer,
// and a warning for the turned one.
TEST(Orient, InsideOutMeshSegmentsLikeTheOriginal) {
  const TriMesh shaft = lathe(collar_profile(), 48, 0.05);
  const Segmentation plain = segment(detail::to_mesh(shaft));
  const Segmentation flipped =
      segment(detail::to_mesh(with_flipped(shaft, [](size_t) { return true; })));
  EXPECT_GE(plain.num_parts, 3);
  EXPECT_EQ(flipped.labels, plain.labels);
  EXPECT_TRUE(plain.warnings.empty());
  ASSERT_EQ(flipped.warnings.size(), 1u);
  EXPECT_EQ(flipped.warnings[0],
            "turned " + std::to_string(shaft.num_faces()) +
                " faces of 1 component to face outward (1 closed, 0 open)");
}

}  // namespace
}  // namespace cefm
