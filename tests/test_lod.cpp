// The coarse stand-in for finely meshed objects (LodParams, geometry/simplify.h): the
// simplification keeps the surface and its topology and maps every face to a stand-in face
// near it; a shape meshed far finer than its parts need is segmented on the stand-in, cut
// where its parts meet, the same for any thread count; the SDF alone stays the mesh's own.
#include <cefm/segment.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "api/mesh_data.h"
#include "core/tri_mesh.h"
#include "geometry/simplify.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

Vec3 centroid(const TriMesh& m, int32_t f) {
  const Tri& t = m.triangle(f);
  return (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0;
}

// V - E + F of a closed triangle mesh (each edge has two faces).
int64_t euler_characteristic(const TriMesh& m) {
  std::set<std::pair<int32_t, int32_t>> edges;
  for (const Tri& t : m.triangles()) {
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t[static_cast<size_t>(k)], b = t[static_cast<size_t>((k + 1) % 3)];
      edges.emplace(std::min(a, b), std::max(a, b));
    }
  }
  return static_cast<int64_t>(m.num_vertices()) - static_cast<int64_t>(edges.size()) +
         m.num_faces();
}

double median_edge(const TriMesh& m) {
  std::vector<double> l;
  for (const Tri& t : m.triangles()) {
    for (int k = 0; k < 3; ++k) {
      l.push_back((m.position(t[static_cast<size_t>(k)]) -
                   m.position(t[static_cast<size_t>((k + 1) % 3)]))
                      .norm());
    }
  }
  std::nth_element(l.begin(), l.begin() + static_cast<std::ptrdiff_t>(l.size() / 2), l.end());
  return l[l.size() / 2];
}

// Every input face's stand-in is a face of the coarse mesh within `reach` of it.
void expect_near_stand_ins(const TriMesh& fine, const Simplified& s, double reach) {
  ASSERT_EQ(s.face_of.size(), static_cast<size_t>(fine.num_faces()));
  for (int32_t f = 0; f < fine.num_faces(); ++f) {
    const int32_t g = s.face_of[static_cast<size_t>(f)];
    ASSERT_GE(g, 0);
    ASSERT_LT(g, s.mesh.num_faces());
    ASSERT_LT((centroid(fine, f) - centroid(s.mesh, g)).norm(), reach) << "face " << f;
  }
}

TEST(Simplify, ASphereStaysASphereOfLongerEdges) {
  const TriMesh fine = icosphere(5);  // 20,480 faces, edges about 0.03
  const std::optional<Simplified> s = simplify_to_edge_length(fine, 0.15);
  ASSERT_TRUE(s.has_value());
  EXPECT_LT(s->mesh.num_faces(), fine.num_faces() / 10);
  EXPECT_GE(median_edge(s->mesh), 0.15);
  EXPECT_TRUE(s->mesh.check().closed);
  EXPECT_EQ(euler_characteristic(s->mesh), 2);
  // Midpoints of chords of length l sit l^2 / 8 inside the unit sphere.
  for (const Vec3& p : s->mesh.positions()) EXPECT_NEAR(p.norm(), 1.0, 0.03);
  expect_near_stand_ins(fine, *s, 0.3);
}

TEST(Simplify, ATorusKeepsItsHole) {
  const TriMesh fine = torus(1.0, 0.3, 160, 48);
  ASSERT_EQ(euler_characteristic(fine), 0);
  const std::optional<Simplified> s = simplify_to_edge_length(fine, 0.12);
  ASSERT_TRUE(s.has_value());
  EXPECT_LT(s->mesh.num_faces(), fine.num_faces() / 4);
  EXPECT_EQ(euler_characteristic(s->mesh), 0);
  EXPECT_TRUE(s->mesh.check().closed);
  expect_near_stand_ins(fine, *s, 0.25);
}

TEST(Simplify, EveryCoarseFaceStandsForSomeInputFace) {
  const TriMesh fine = icosphere(4);
  const std::optional<Simplified> s = simplify_to_edge_length(fine, 0.2);
  ASSERT_TRUE(s.has_value());
  const std::set<int32_t> used(s->face_of.begin(), s->face_of.end());
  EXPECT_EQ(used.size(), static_cast<size_t>(s->mesh.num_faces()));
  // Nothing to collapse: the mesh as it was, every face its own stand-in.
  const std::optional<Simplified> same = simplify_to_edge_length(fine, 1e-6);
  ASSERT_TRUE(same.has_value());
  ASSERT_EQ(same->mesh.num_faces(), fine.num_faces());
  for (int32_t f = 0; f < fine.num_faces(); ++f) {
    ASSERT_EQ(same->face_of[static_cast<size_t>(f)], f);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(same->mesh.position(same->mesh.triangle(f)[static_cast<size_t>(k)]),
                fine.position(fine.triangle(f)[static_cast<size_t>(k)]));
    }
  }
}

TEST(Simplify, RefusesWhatIsNotAnOrientedManifold) {
  // Three faces on one edge.
  const TriMesh fan({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}},
                    {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}});
  EXPECT_FALSE(simplify_to_edge_length(fan, 0.5).has_value());
}

TEST(Simplify, AnInterruptStopsTheCollapses) {
  const TriMesh fine = icosphere(6);  // 81,920 faces: tens of thousands of collapses
  int calls = 0;
  const std::function<void()> interrupt = [&calls] {
    if (++calls == 2) throw std::runtime_error("cancelled");
  };
  EXPECT_THROW(simplify_to_edge_length(fine, 0.15, interrupt), std::runtime_error);
  EXPECT_EQ(calls, 2);  // asked until it threw, and not after
}

// The shaft with a collar (testing/shapes.h), meshed about 40 times finer than its parts
// need: median edge under LodParams::fine_edge x sqrt(area).
TriMesh fine_collar() { return lathe(collar_profile(), 256, 0.008); }

TEST(Lod, AFinelyMeshedShapeIsCutWhereItsPartsMeetOnItsStandIn) {
  const TriMesh mesh = fine_collar();
  ASSERT_GT(mesh.num_faces(), 150000);
  Params every_face_casts;  // so that the rays count the faces the method ran on
  every_face_casts.sdf.max_casting_faces = 0;
  const Segmentation s = segment(detail::to_mesh(mesh, "fine collar"), every_face_casts);
  ASSERT_EQ(s.labels.size(), static_cast<size_t>(mesh.num_faces()));
  EXPECT_EQ(s.num_parts, 3);
  EXPECT_LT(misplaced_area(mesh, s.labels, &collar_part), 0.01);
  // The rays were cast from the stand-in's faces (about 45K, edges 0.0055 sqrt(area)):
  // 25 per face of the stand-in, a quarter of 25 per face of the mesh at most.
  EXPECT_EQ(s.rays % 25, 0);
  EXPECT_LT(s.rays, 25 * static_cast<int64_t>(mesh.num_faces()) / 4);
  // Every part is a part of the mesh's own faces, with their own area.
  double area = 0.0;
  int32_t faces = 0;
  for (const PartInfo& p : s.parts) {
    EXPECT_GT(p.faces, 0);
    area += p.area;
    faces += p.faces;
  }
  EXPECT_EQ(faces, mesh.num_faces());
  double own = 0.0;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Tri& t = mesh.triangle(f);
    own += 0.5 * (mesh.position(t[1]) - mesh.position(t[0]))
                     .cross(mesh.position(t[2]) - mesh.position(t[0]))
                     .norm();
  }
  EXPECT_NEAR(area, own, 1e-6 * own);
  // The SDF per face comes from the stand-in: defined everywhere, positive.
  for (double v : s.sdf_raw) ASSERT_GT(v, 0.0);
  // The merge hierarchy carried over cuts the mesh into exactly k parts at every count.
  for (int32_t k = s.premerge_parts; k >= 1; --k) {
    const std::vector<int32_t> cut = labels_at(s, k);
    EXPECT_EQ(std::set<int32_t>(cut.begin(), cut.end()).size(), static_cast<size_t>(k)) << k;
  }
}

// A smaller collar with a stand-in asked for at a coarser scale (median edge 0.02 under
// 0.05 sqrt(area)), to keep the tests below quick.
TriMesh medium_collar() { return lathe(collar_profile(), 96, 0.02); }
Params coarse_stand_in() {
  Params p;
  p.lod.fine_edge = 0.05;
  p.lod.edge_length = 0.012;
  p.sdf.max_casting_faces = 0;
  return p;
}

TEST(Lod, TheStandInGivesTheSameLabelsForAnyThreadCount) {
  const TriMesh mesh = medium_collar();
  const Mesh m = detail::to_mesh(mesh, "collar");
  SegmentOptions one;
  one.threads = 1;
  SegmentOptions two;
  two.threads = 2;
  const Segmentation a = segment(m, coarse_stand_in(), one);
  const Segmentation b = segment(m, coarse_stand_in(), two);
  EXPECT_LT(a.rays, 25 * static_cast<int64_t>(mesh.num_faces()) / 2);  // on the stand-in
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.sdf_raw, b.sdf_raw);
  EXPECT_EQ(a.num_parts, 3);
}

TEST(Lod, OffOrOnACoarseMeshTheMethodRunsOnTheMeshItself) {
  const TriMesh coarse = lathe(collar_profile(), 48, 0.05);
  const Mesh m = detail::to_mesh(coarse, "collar");
  Params off;
  off.lod.enabled = false;
  const Segmentation a = segment(m);
  const Segmentation b = segment(m, off);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.rays, b.rays);
  EXPECT_EQ(a.rays, 25 * static_cast<int64_t>(coarse.num_faces()));
}

TEST(Lod, TheSdfAloneIsTheMeshsOwn) {
  const TriMesh mesh = medium_collar();
  const Mesh m = detail::to_mesh(mesh, "collar");
  Params off = coarse_stand_in();
  off.lod.enabled = false;
  const SdfValues a = sdf(m, coarse_stand_in());
  const SdfValues b = sdf(m, off);
  EXPECT_EQ(a.raw, b.raw);
  EXPECT_EQ(a.rays, 25 * static_cast<int64_t>(mesh.num_faces()));
}

}  // namespace
}  // namespace cefm
