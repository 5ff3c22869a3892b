#include "method/local_depth.h"

#include "testing/shapes.h"
#include "core/topology.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace cefm {
namespace {

// Grid [0,2]x[0,1] with 20 x 10 quads (cell 0.1), lifted to z = height(x, y). Normals +z.
template <typename Height>
TriMesh lifted_grid(const Height& height) {
  const TriMesh g = grid(2.0, 1.0, 20, 10);
  std::vector<Vec3> p = g.positions();
  for (Vec3& q : p) q.z() = height(q.x(), q.y());
  return TriMesh(p, g.triangles());
}

// N(v) reaching 0.3 along the grid's edges, three of its cells.
LocalDepthParams reach(const Topology& topo) {
  LocalDepthParams p;
  p.radius = 0.3 / std::sqrt(topo.total_area);
  return p;
}

std::vector<double> depth(const TriMesh& m) {
  const Topology topo = build_topology(m);
  return local_depth(m, topo, reach(topo));
}

bool on_crease(const Vec3& p) { return std::abs(p.x() - 1.0) < 1e-12; }

TEST(LocalDepth, VGrooveIsPositiveOnTheCrease) {
  const double slope = 0.5;
  const TriMesh m = lifted_grid([&](double x, double) { return slope * std::abs(x - 1.0); });
  const std::vector<double> ld = depth(m);
  int crease = 0;
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.position(v);
    if (on_crease(p)) {
      ++crease;
      // Three rings reach 0.3 across the crease, rising 0.15; the normal tilts by at most
      // the half-angle of the fold.
      EXPECT_GT(ld[v], 0.05) << v;
      if (p.y() > 0 && p.y() < 1) {
        EXPECT_LT(ld[v], 0.3 * slope + 1e-12) << v;
      }
    } else if (std::abs(p.x() - 1.0) > 0.35) {
      EXPECT_NEAR(ld[v], 0.0, 1e-12) << v;  // planar three-ring neighbourhood
    }
  }
  EXPECT_EQ(crease, 11);
}

TEST(LocalDepth, RidgeIsNonPositiveAndTipsAreNegative) {
  const double slope = 0.5;
  // A straight convex crease: its own neighbours lie in the tangent plane, so LD = 0 there,
  // and no vertex is positive.
  const TriMesh ridge = lifted_grid([&](double x, double) { return -slope * std::abs(x - 1.0); });
  const std::vector<double> ld = depth(ridge);
  for (int32_t v = 0; v < ridge.num_vertices(); ++v) {
    EXPECT_LE(ld[v], 1e-12) << v;
    if (on_crease(ridge.position(v))) {
      EXPECT_NEAR(ld[v], 0.0, 1e-12) << v;
    }
  }
  // A tip (convex in every direction): the apex of a pyramid roof is strictly negative, the
  // apex of the same surface mirrored (a pit) strictly positive.
  auto pyramid = [&](double x, double y) { return -slope * (std::abs(x - 1) + std::abs(y - 0.5)); };
  const TriMesh roof = lifted_grid(pyramid);
  const TriMesh pit = lifted_grid([&](double x, double y) { return -pyramid(x, y); });
  const int32_t apex = 5 * 21 + 10;
  ASSERT_NEAR(roof.position(apex).x(), 1.0, 1e-12);
  ASSERT_NEAR(roof.position(apex).y(), 0.5, 1e-12);
  EXPECT_LT(depth(roof)[apex], -0.01);
  EXPECT_GT(depth(pit)[apex], 0.05);
}

TEST(LocalDepth, ClosedConvexShapesAreNegativeAndFlipSign) {
  const TriMesh tet = tetrahedron();
  const std::vector<double> ld = depth(tet);
  std::vector<Tri> flipped;
  for (Tri t : tet.triangles()) flipped.push_back({t[0], t[2], t[1]});
  const TriMesh inside_out(tet.positions(), flipped);
  const std::vector<double> inv = depth(inside_out);
  for (int v = 0; v < 4; ++v) {
    // Regular tetrahedron of edge 2 sqrt 2: each neighbour lies one edge's height below v
    // along n_v (the axis through the opposite face): n . (u - v) = -4/sqrt(3).
    EXPECT_NEAR(ld[v], -4.0 / std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(inv[v], 4.0 / std::sqrt(3.0), 1e-12);
  }
  const std::vector<double> sphere = depth(icosphere(2));
  for (double d : sphere) EXPECT_LT(d, 0.0);
}

TEST(LocalDepth, FlatGridIsZero) {
  const TriMesh g = grid(3.0, 2.0, 12, 8);
  for (double d : depth(g)) EXPECT_NEAR(d, 0.0, 1e-12);
}

TEST(LocalDepth, RigidMotionInvariantAndLinearInScale) {
  // The neighbourhood's radius is relative to the mesh's size, so LD scales with the mesh.
  auto relative = [](const TriMesh& m) {
    return local_depth(m, build_topology(m), LocalDepthParams{});
  };
  const TriMesh t = torus(2.0, 0.5, 32, 16);
  const std::vector<double> ld = relative(t);
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const std::vector<double> moved = relative(transformed(t, rot, 1.0, Vec3(5, -3, 2)));
  const std::vector<double> scaled = relative(transformed(t, Eigen::Matrix3d::Identity(), 2.5,
                                                          Vec3::Zero()));
  ASSERT_EQ(moved.size(), ld.size());
  bool positive = false, negative = false;
  for (size_t v = 0; v < ld.size(); ++v) {
    EXPECT_NEAR(moved[v], ld[v], 1e-9) << v;
    EXPECT_NEAR(scaled[v], 2.5 * ld[v], 1e-9) << v;
    positive |= ld[v] > 1e-3;
    negative |= ld[v] < -1e-3;
  }
  // The torus's inner equator is saddle-shaped, its outer equator convex.
  EXPECT_TRUE(positive);
  EXPECT_TRUE(negative);
}

TEST(LocalDepth, IsolatedVertexGetsZeroAndABadRadiusThrows) {
  const TriMesh tet = tetrahedron();
  std::vector<Vec3> p = tet.positions();
  p.emplace_back(9, 9, 9);
  const TriMesh m(p, tet.triangles());
  const Topology topo = build_topology(m);
  const std::vector<double> ld = local_depth(m, topo, LocalDepthParams{});
  EXPECT_EQ(ld[4], 0.0);
  EXPECT_LT(ld[0], 0.0);
  LocalDepthParams bad;
  bad.radius = -1.0;
  EXPECT_THROW(local_depth(m, topo, bad), std::invalid_argument);
}

TEST(LocalDepth, RestrictedToAPart) {
  // Flat for x < 1, rising beyond: the crease is concave because of its right-hand side.
  const TriMesh m = lifted_grid(
      [](double x, double y) { return 0.5 * std::max(x - 1.0, 0.0) + 0.2 * y * y; });
  const Topology topo = build_topology(m);
  const std::vector<double> full = local_depth(m, topo, reach(topo));
  std::vector<int32_t> all(static_cast<size_t>(m.num_faces()));
  std::iota(all.begin(), all.end(), 0);
  EXPECT_EQ(local_depth_in_part(m, topo, reach(topo), all), full);
  // The left part x <= 1: far from its cut its rings are the mesh's; outside it, 0.
  std::vector<int32_t> left;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Tri& t = m.triangle(f);
    const double cx = m.position(t[0]).x() + m.position(t[1]).x() + m.position(t[2]).x();
    if (cx < 3.0) left.push_back(f);
  }
  const std::vector<double> part = local_depth_in_part(m, topo, reach(topo), left);
  int shallower = 0;
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.position(v);
    if (p.x() > 1.0 + 1e-9) {
      EXPECT_EQ(part[v], 0.0) << v;
      continue;
    }
    // The part's rings are subsets of the mesh's and the normals are the same.
    EXPECT_LE(part[v], full[v]) << v;
    if (p.x() < 1.0 - 0.35) {
      EXPECT_EQ(part[v], full[v]) << v;
    }
    // On the crease the rising side is cut away: shallower seen from inside the part.
    if (on_crease(p)) shallower += part[v] < full[v] - 1e-3;
  }
  EXPECT_GT(shallower, 0);
}

}  // namespace
}  // namespace cefm
