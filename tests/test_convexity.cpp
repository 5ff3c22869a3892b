#include "method/convexity.h"

#include "geometry/convex_hull.h"
#include "testing/shapes.h"
#include "core/topology.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <vector>

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<int32_t> all_faces(const TriMesh& m) {
  std::vector<int32_t> f(static_cast<size_t>(m.num_faces()));
  std::iota(f.begin(), f.end(), 0);
  return f;
}

std::vector<int32_t> faces_where(const TriMesh& m, const std::function<bool(const Vec3&)>& keep) {
  std::vector<int32_t> out;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Tri& t = m.triangle(f);
    const Vec3 c = (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0;
    if (keep(c)) out.push_back(f);
  }
  return out;
}

PartConvexity whole(const TriMesh& m) { return part_convexity(m, build_topology(m), all_faces(m)); }

TEST(Convexity, CubeAndIcosphereAreConvex) {
  for (int n : {1, 3}) {
    const PartConvexity c = whole(box(1, 1, 1, n));
    EXPECT_FALSE(c.degenerate);
    EXPECT_EQ(c.boundary_loops, 0);
    EXPECT_NEAR(c.volume, 1.0, 1e-12);
    EXPECT_NEAR(c.hull_volume, 1.0, 1e-12);
    EXPECT_NEAR(c.convexity, 1.0, 1e-3);
  }
  const TriMesh s = icosphere(3, 2.0);
  const PartConvexity c = whole(s);
  EXPECT_FALSE(c.degenerate);
  EXPECT_NEAR(c.volume, signed_volume(s), 1e-9);
  EXPECT_NEAR(c.convexity, 1.0, 1e-3);
  EXPECT_FALSE(needs_split(c, ConvexityParams{}));
}

TEST(Convexity, LSolidIsThreeOverThreeAndAHalf) {
  for (int n : {1, 2}) {
    const PartConvexity c = whole(l_solid(n));
    EXPECT_NEAR(c.volume, 3.0, 1e-9);
    EXPECT_NEAR(c.hull_volume, 3.5, 1e-9);
    EXPECT_NEAR(c.convexity, 3.0 / 3.5, 0.01 * 3.0 / 3.5);
  }
  // 0.857: kept at the paper's threshold 0.85, split at 0.9.
  const PartConvexity c = whole(l_solid(1));
  EXPECT_FALSE(needs_split(c, ConvexityParams{}));
  ConvexityParams strict;
  strict.threshold = 0.9;
  EXPECT_TRUE(needs_split(c, strict));
}

TEST(Convexity, TorusMatchesAnalyticRatio) {
  // Hull of a torus (R, r) about z: revolve the stadium |z| <= r, rho <= R + sqrt(r^2 - z^2).
  // By Pappus: rectangle [0,R]x[-r,r] gives 2 pi r R^2, the outer half disc (area pi r^2 / 2,
  // centroid at rho = R + 4r / (3 pi)) gives pi^2 R r^2 + 4/3 pi r^3.
  const double R = 2.0, r = 0.5;
  const double volume = 2 * kPi * kPi * R * r * r;
  const double hull = 2 * kPi * r * R * R + kPi * kPi * R * r * r + 4.0 / 3.0 * kPi * r * r * r;
  const PartConvexity c = whole(torus(R, r, 128, 48));
  EXPECT_FALSE(c.degenerate);
  EXPECT_EQ(c.boundary_loops, 0);
  EXPECT_NEAR(c.volume, volume, 0.01 * volume);
  EXPECT_NEAR(c.hull_volume, hull, 0.01 * hull);
  EXPECT_NEAR(c.convexity, volume / hull, 0.01 * volume / hull);
  EXPECT_TRUE(needs_split(c, ConvexityParams{}));
}

TEST(Convexity, OpenBoxIsClosedAlongItsRim) {
  // A box without its top (+z) face group: one loop, closed by a planar fan.
  const TriMesh b = box(1, 1, 1, 2);
  const auto part = faces_where(b, [](const Vec3& c) { return c.z() < 1.0 - 1e-9; });
  const PartConvexity c = part_convexity(b, build_topology(b), part);
  EXPECT_EQ(c.boundary_loops, 1);
  EXPECT_NEAR(c.volume, 1.0, 1e-12);
  EXPECT_NEAR(c.convexity, 1.0, 1e-9);
  // The lower half: the rim at z = 0.5 is planar, so the closed part is [0,1]^2 x [0,0.5].
  const auto lower = faces_where(b, [](const Vec3& q) { return q.z() < 0.5; });
  const PartConvexity h = part_convexity(b, build_topology(b), lower);
  EXPECT_EQ(h.boundary_loops, 1);
  EXPECT_NEAR(h.volume, 0.5, 1e-12);
  EXPECT_NEAR(h.hull_volume, 0.5, 1e-12);
}

TEST(Convexity, CylinderCutAndTubeWithTwoLoops) {
  const int seg = 32;
  const double polygon = 0.5 * seg * std::sin(2 * kPi / seg);  // area of the inscribed 32-gon
  const TriMesh cyl = cylinder(1.0, 2.0, seg, 4);
  const Topology topo = build_topology(cyl);
  const auto lower = faces_where(cyl, [](const Vec3& c) { return c.z() < 1.0; });
  const PartConvexity h = part_convexity(cyl, topo, lower);
  EXPECT_EQ(h.boundary_loops, 1);
  EXPECT_NEAR(h.volume, polygon * 1.0, 1e-9);
  EXPECT_NEAR(h.convexity, 1.0, 1e-9);
  // Both caps removed: two loops, each closed by a fan to its centre, i.e. the caps again.
  const auto tube =
      faces_where(cyl, [](const Vec3& c) { return c.z() > 1e-9 && c.z() < 2 - 1e-9; });
  const PartConvexity t = part_convexity(cyl, topo, tube);
  EXPECT_EQ(t.boundary_loops, 2);
  EXPECT_NEAR(t.volume, polygon * 2.0, 1e-9);
  EXPECT_NEAR(t.convexity, 1.0, 1e-9);
}

TEST(Convexity, PinchedBoundarySplitsIntoTwoLoops) {
  // Remove two diagonally opposite top quads of a 2x2-split box: the holes touch at the top
  // centre vertex, so the boundary visits it twice.
  const TriMesh b = box(1, 1, 1, 2);
  const auto part = faces_where(b, [](const Vec3& c) {
    if (c.z() < 1.0 - 1e-9) return true;
    return (c.x() < 0.5) != (c.y() < 0.5);
  });
  const PartConvexity c = part_convexity(b, build_topology(b), part);
  EXPECT_EQ(c.boundary_loops, 2);
  EXPECT_NEAR(c.volume, 1.0, 1e-12);
  EXPECT_NEAR(c.convexity, 1.0, 1e-9);
}

TEST(Convexity, IcosphereHemispheres) {
  const TriMesh s = icosphere(3, 1.0);
  const Topology topo = build_topology(s);
  const double total = signed_volume(s);
  const auto upper = faces_where(s, [](const Vec3& c) { return c.z() > 1e-12; });
  const auto lower = faces_where(s, [](const Vec3& c) { return c.z() < -1e-12; });
  std::vector<int32_t> rest_of_upper;  // the complement of `upper`
  {
    std::vector<char> in(static_cast<size_t>(s.num_faces()), 0);
    for (int32_t f : upper) in[f] = 1;
    for (int32_t f = 0; f < s.num_faces(); ++f)
      if (!in[f]) rest_of_upper.push_back(f);
  }
  const PartConvexity u = part_convexity(s, topo, upper);
  const PartConvexity l = part_convexity(s, topo, lower);
  const PartConvexity q = part_convexity(s, topo, rest_of_upper);
  EXPECT_EQ(u.boundary_loops, 1);
  EXPECT_EQ(q.boundary_loops, 1);
  // The icosphere is symmetric under z -> -z, so the two hemispheres agree.
  EXPECT_NEAR(u.volume, l.volume, 1e-12);
  EXPECT_NEAR(u.hull_volume, l.hull_volume, 1e-12);
  // A part and its complement share the cut and its cap: their volumes add to the whole.
  EXPECT_NEAR(u.volume + q.volume, total, 1e-12);
  // The strict hemisphere leaves out the equatorial band, its complement includes it.
  EXPECT_LT(u.volume, total / 2);
  EXPECT_GT(q.volume, total / 2);
  EXPECT_NEAR(u.volume, total / 2, 0.05 * total);
  // The cut zig-zags around the equator, so its fan cap is not flat and the closed
  // hemisphere is slightly non-convex, yet well above the split threshold.
  EXPECT_GT(u.convexity, 0.95);
  EXPECT_LT(u.convexity, 1.0);
}

TEST(Convexity, FlatAndTinyPartsAreDegenerate) {
  const TriMesh g = grid(2, 1, 8, 4);
  const Topology topo = build_topology(g);
  const PartConvexity c = part_convexity(g, topo, all_faces(g));
  EXPECT_TRUE(c.degenerate);
  EXPECT_EQ(c.hull_volume, 0.0);
  EXPECT_EQ(c.convexity, 1.0);
  EXPECT_EQ(c.boundary_loops, 1);
  EXPECT_FALSE(needs_split(c, ConvexityParams{}));
  const PartConvexity one = part_convexity(g, topo, {3});
  EXPECT_TRUE(one.degenerate);
  EXPECT_EQ(one.convexity, 1.0);
  const PartConvexity none = part_convexity(g, topo, {});
  EXPECT_TRUE(none.degenerate);
  // A sheet bent by 1e-12 of its size is still flat for the default ratio (hull ~7e-13,
  // threshold 1e-12 * diag^3 ~ 1.1e-11); bent by 1e-6 it is not.
  std::vector<Vec3> p = g.positions();
  p[10].z() = 1e-12;
  const TriMesh bent(p, g.triangles());
  const PartConvexity b = part_convexity(bent, build_topology(bent), all_faces(bent));
  EXPECT_TRUE(b.degenerate);
  p[10].z() = 1e-6;
  const TriMesh tent(p, g.triangles());
  EXPECT_FALSE(part_convexity(tent, build_topology(tent), all_faces(tent)).degenerate);
  EXPECT_THROW(part_convexity(g, topo, {g.num_faces()}), std::invalid_argument);
}

TEST(Convexity, InvariantUnderSimilarity) {
  const TriMesh l = l_solid(2);
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.9, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const TriMesh t = transformed(l, rot, 3.0, Vec3(10, -4, 7));
  const PartConvexity a = whole(l), b = whole(t);
  EXPECT_NEAR(a.convexity, b.convexity, 1e-9);
  EXPECT_NEAR(b.volume, 27.0 * a.volume, 1e-8);
}

TEST(Convexity, BatchEqualsSingle) {
  // Torus cut into four quadrants about z plus an L solid, as one mesh with five parts.
  const TriMesh m = concatenate({torus(2.0, 0.5, 32, 16),
                              transformed(l_solid(2), Eigen::Matrix3d::Identity(), 1.0,
                                          Vec3(5, 0, 0))});
  const Topology topo = build_topology(m);
  const int parts = 5;
  std::vector<int32_t> labels(static_cast<size_t>(m.num_faces()));
  std::vector<std::vector<int32_t>> faces(parts);
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Tri& t = m.triangle(f);
    const Vec3 c = (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0;
    const int32_t l = c.x() > 4.0 ? 4 : (c.x() > 0 ? 0 : 1) + (c.y() > 0 ? 0 : 2);
    labels[f] = l;
    faces[l].push_back(f);
  }
  const std::vector<PartConvexity> batch = parts_convexity(m, topo, labels, parts);
  ASSERT_EQ(batch.size(), static_cast<size_t>(parts));
  for (int p = 0; p < parts; ++p) {
    const PartConvexity one = part_convexity(m, topo, faces[p]);
    EXPECT_EQ(batch[p].volume, one.volume) << p;
    EXPECT_EQ(batch[p].hull_volume, one.hull_volume) << p;
    EXPECT_EQ(batch[p].convexity, one.convexity) << p;
    EXPECT_EQ(batch[p].degenerate, one.degenerate) << p;
    EXPECT_EQ(batch[p].boundary_loops, one.boundary_loops) << p;
  }
  EXPECT_EQ(batch[0].boundary_loops, 2);  // a quarter torus is a tube with two ends
  EXPECT_EQ(batch[4].boundary_loops, 0);
  EXPECT_NEAR(batch[4].convexity, 3.0 / 3.5, 1e-9);
  labels[0] = parts;
  EXPECT_THROW(parts_convexity(m, topo, labels, parts), std::invalid_argument);
}

TEST(ConvexHull, CubeFullOfPointsHasTheCubesVolume) {
  // The 8 corners of a 2 x 1 x 0.5 box, 4000 points inside it and 1000 on its faces (many
  // ties for the extremes along the axes and diagonals): the hull is the box, volume 1.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Vec3 size(2.0, 1.0, 0.5);
  std::vector<Vec3> points;
  for (int c = 0; c < 8; ++c) {
    points.emplace_back(c & 1 ? size.x() : 0.0, c & 2 ? size.y() : 0.0, c & 4 ? size.z() : 0.0);
  }
  for (int i = 0; i < 5000; ++i) {
    Vec3 p(unit(rng) * size.x(), unit(rng) * size.y(), unit(rng) * size.z());
    if (i % 5 == 0) p[i % 3] = (i / 5) % 2 == 0 ? 0.0 : size[i % 3];  // on a face
    points.push_back(p);
  }
  EXPECT_NEAR(convex_hull_volume(points), 1.0, 1e-12);
  // The hull does not depend on the order the points come in.
  std::vector<Vec3> reversed(points.rbegin(), points.rend());
  std::shuffle(points.begin(), points.end(), rng);
  EXPECT_EQ(convex_hull_volume(points), convex_hull_volume(reversed));
}

TEST(ConvexHull, PointsOnASphereAndInsideIt) {
  // An icosphere is convex, so the hull of its vertices is the icosphere itself (inscribed
  // in the unit ball, so smaller than it), and points well inside it add nothing.
  const TriMesh s = icosphere(3, 1.0);
  std::vector<Vec3> points(s.positions().begin(), s.positions().end());
  const double mesh_volume = signed_volume(s);
  EXPECT_NEAR(convex_hull_volume(points), mesh_volume, 1e-9);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 3000; ++i) {
    const Vec3 d(normal(rng), normal(rng), normal(rng));
    points.push_back(0.9 * std::cbrt(static_cast<double>(i % 97) / 97.0) * d.normalized());
  }
  EXPECT_NEAR(convex_hull_volume(points), mesh_volume, 1e-9);
  EXPECT_LT(mesh_volume, 4.0 / 3.0 * kPi);
}

}  // namespace
}  // namespace cefm
