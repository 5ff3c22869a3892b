// Fast marching against exact distances: Euclidean on flat sheets, great-circle on spheres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "geometry/fast_marching.h"
#include "testing/shapes.h"
#include "core/topology.h"

namespace cefm {
namespace {

int32_t nearest_vertex(const TriMesh& mesh, const Vec3& p) {
  int32_t best = 0;
  for (int32_t v = 1; v < mesh.num_vertices(); ++v) {
    if ((mesh.position(v) - p).norm() < (mesh.position(best) - p).norm()) best = v;
  }
  return best;
}

// Mean of |d - exact| / exact over vertices with exact > min_exact.
template <typename Exact>
double mean_relative_error(const TriMesh& mesh, const std::vector<double>& d, double min_exact,
                           Exact exact) {
  double sum = 0.0;
  int n = 0;
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    const double e = exact(v);
    if (e <= min_exact) continue;
    sum += std::abs(d[static_cast<size_t>(v)] - e) / e;
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

using Update = FastMarching::Update;

double grid_error(const TriMesh& mesh, int32_t src, Update update = Update::kPlaneWave) {
  const Topology topo = build_topology(mesh);
  FastMarching fm(mesh, topo, update);
  const std::vector<double> d = fm.run({src});
  const Vec3 s = mesh.position(src);
  return mean_relative_error(mesh, d, 0.25,
                             [&](int32_t v) { return (mesh.position(v) - s).norm(); });
}

double sphere_error(int levels, Update update = Update::kPlaneWave) {
  const TriMesh mesh = icosphere(levels, 1.0);
  const Topology topo = build_topology(mesh);
  FastMarching fm(mesh, topo, update);
  const std::vector<double> d = fm.run({0});
  const Vec3 s = mesh.position(0);
  return mean_relative_error(mesh, d, 0.25, [&](int32_t v) {
    return std::acos(std::clamp(mesh.position(v).dot(s), -1.0, 1.0));
  });
}

TEST(FastMarching, FlatGridMatchesEuclideanDistance) {
  // The plane wave is first order with its largest error near the point source.
  const TriMesh mesh = grid(2.0, 2.0, 160, 160);
  const int32_t src = nearest_vertex(mesh, Vec3(1.0, 1.0, 0.0));
  EXPECT_LT(grid_error(mesh, src), 0.01);
  // The point-source front is exact on a flat mesh.
  EXPECT_LT(grid_error(mesh, src, Update::kPointSource), 1e-9);
}

TEST(FastMarching, ObtuseShearedGridMatchesEuclideanDistance) {
  // A shear turns the grid's right triangles into ones with 120-degree-plus angles, so the
  // obtuse corners go through the unfolding step.
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 1) = 1.5;
  const TriMesh mesh = transformed(grid(2.0, 2.0, 80, 80), shear, 1.0, Vec3::Zero());
  const Topology topo = build_topology(mesh);
  int obtuse = 0;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Tri& t = mesh.triangle(f);
    for (int i = 0; i < 3; ++i) {
      const Vec3 p = mesh.position(t[i]);
      if ((mesh.position(t[(i + 1) % 3]) - p).dot(mesh.position(t[(i + 2) % 3]) - p) < 0) {
        ++obtuse;
      }
    }
  }
  ASSERT_GT(obtuse, mesh.num_faces() / 4);
  const int32_t src = nearest_vertex(mesh, Vec3(2.5, 1.0, 0.0));
  EXPECT_LT(grid_error(mesh, src), 0.02);
  EXPECT_LT(grid_error(mesh, src, Update::kPointSource), 1e-6);
}

TEST(FastMarching, IcosphereMatchesGreatCircleDistance) {
  EXPECT_LT(sphere_error(4), 0.02);
  EXPECT_LT(sphere_error(4, Update::kPointSource), 0.01);
}

TEST(FastMarching, ErrorShrinksUnderRefinement) {
  EXPECT_LT(sphere_error(5), sphere_error(3));
  EXPECT_LT(sphere_error(5, Update::kPointSource), sphere_error(3, Update::kPointSource));
  const TriMesh coarse = grid(2.0, 2.0, 16, 16);
  const TriMesh fine = grid(2.0, 2.0, 64, 64);
  EXPECT_LT(grid_error(fine, nearest_vertex(fine, Vec3(0.5, 0.5, 0.0))),
            grid_error(coarse, nearest_vertex(coarse, Vec3(0.5, 0.5, 0.0))));
}

TEST(FastMarching, ZeroAtSourcesAndNeverBelowEuclidean) {
  for (const TriMesh& mesh : {icosphere(3, 2.0), grid(1.0, 3.0, 10, 30), torus(2.0, 0.5, 40, 16)}) {
    for (Update update : {Update::kPlaneWave, Update::kPointSource}) {
      const Topology topo = build_topology(mesh);
      FastMarching fm(mesh, topo, update);
      const std::vector<int32_t> sources = {0, mesh.num_vertices() / 3, mesh.num_vertices() - 1};
      const std::vector<double>& d = fm.run(sources);
      for (int32_t s : sources) EXPECT_EQ(d[static_cast<size_t>(s)], 0.0);
      for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
        double euclid = std::numeric_limits<double>::infinity();
        for (int32_t s : sources) {
          euclid = std::min(euclid, (mesh.position(v) - mesh.position(s)).norm());
        }
        ASSERT_TRUE(std::isfinite(d[static_cast<size_t>(v)]));
        EXPECT_GE(d[static_cast<size_t>(v)], euclid - 1e-9) << "vertex " << v;
      }
    }
  }
}

TEST(FastMarching, MultiSourceIsMinimumOfSingleSources) {
  const TriMesh mesh = icosphere(3);
  const Topology topo = build_topology(mesh);
  FastMarching fm(mesh, topo);
  const std::vector<double> d0 = fm.run({5});
  const std::vector<double> d1 = fm.run({200});
  const std::vector<double> both = fm.run({5, 200});
  for (size_t v = 0; v < both.size(); ++v) {
    const double m = std::min(d0[v], d1[v]);
    EXPECT_NEAR(both[v], m, 0.02 * std::max(m, 0.1));
  }
}

TEST(FastMarching, RegionLeavesOutsideAtInfinityAndOnlyLengthens) {
  const TriMesh mesh = grid(2.0, 1.0, 40, 20);
  const Topology topo = build_topology(mesh);
  FastMarching fm(mesh, topo);
  const int32_t src = nearest_vertex(mesh, Vec3(0.2, 0.5, 0.0));
  const std::vector<double> whole = fm.run({src});
  std::vector<int32_t> left;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (topo.face_centroids[static_cast<size_t>(f)].x() < 1.0) left.push_back(f);
  }
  fm.set_region(left);
  const std::vector<double>& d = fm.run({src});
  int inside = 0;
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    const double x = mesh.position(v).x();
    if (x > 1.0 + 1e-9) {
      EXPECT_TRUE(std::isinf(d[static_cast<size_t>(v)])) << "vertex " << v;
      EXPECT_FALSE(fm.vertex_in_region(v));
      EXPECT_EQ(fm.upwind()[static_cast<size_t>(v)], -1);
    } else {
      ASSERT_TRUE(fm.vertex_in_region(v));
      ASSERT_TRUE(std::isfinite(d[static_cast<size_t>(v)]));
      EXPECT_GE(d[static_cast<size_t>(v)], whole[static_cast<size_t>(v)] - 1e-12);
      ++inside;
    }
  }
  EXPECT_EQ(static_cast<size_t>(inside), fm.accepted_order().size());
  // A source outside the region is refused.
  EXPECT_THROW(fm.run({nearest_vertex(mesh, Vec3(1.8, 0.5, 0.0))}), std::invalid_argument);
  EXPECT_THROW(fm.run({}), std::invalid_argument);
  EXPECT_THROW(fm.set_region({mesh.num_faces()}), std::invalid_argument);
}

TEST(FastMarching, RegionAroundAHoleGoesAround) {
  // A square hole in the middle of a sheet: the distance across it grows to the detour.
  const TriMesh mesh = grid(3.0, 3.0, 60, 60);
  const Topology topo = build_topology(mesh);
  std::vector<int32_t> faces;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3& c = topo.face_centroids[static_cast<size_t>(f)];
    if (!(c.x() > 1.0 && c.x() < 2.0 && c.y() > 0.5 && c.y() < 3.0)) faces.push_back(f);
  }
  FastMarching fm(mesh, topo);
  fm.set_region(faces);
  const int32_t a = nearest_vertex(mesh, Vec3(0.5, 2.5, 0.0));
  const int32_t b = nearest_vertex(mesh, Vec3(2.5, 2.5, 0.0));
  const double d = fm.run({a})[static_cast<size_t>(b)];
  // Shortest detour: via the hole's lower corners (1, 0.5) and (2, 0.5).
  const double detour = 2.0 * std::hypot(0.5, 2.0) + 1.0;
  EXPECT_NEAR(d, detour, 0.03 * detour);
}

TEST(FastMarching, AcceptedOrderAndUpwindAreCausal) {
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 1) = 1.2;
  for (const bool sheared : {false, true}) {
    const TriMesh mesh =
        sheared ? transformed(grid(1.0, 1.0, 20, 20), shear, 1.0, Vec3::Zero()) : icosphere(3);
    int neighbours = 0;
    const Topology topo = build_topology(mesh);
    FastMarching fm(mesh, topo);
    const std::vector<double>& d = fm.run({0, 7});
    const std::vector<int32_t>& order = fm.accepted_order();
    ASSERT_EQ(order.size(), static_cast<size_t>(mesh.num_vertices()));
    std::vector<int32_t> rank(static_cast<size_t>(mesh.num_vertices()), -1);
    for (size_t i = 0; i < order.size(); ++i) {
      rank[static_cast<size_t>(order[i])] = static_cast<int32_t>(i);
      if (i > 0) {
        EXPECT_GE(d[static_cast<size_t>(order[i])], d[static_cast<size_t>(order[i - 1])]);
      }
    }
    for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
      const int32_t u = fm.upwind()[static_cast<size_t>(v)];
      if (v == 0 || v == 7) {
        EXPECT_EQ(u, -1);
        continue;
      }
      ASSERT_GE(u, 0) << "vertex " << v;
      const int32_t* nb = topo.vertex_neighbors.begin(v);
      const bool neighbour =
          std::find(nb, topo.vertex_neighbors.end(v), u) != topo.vertex_neighbors.end(v);
      // Without obtuse angles (the icosphere) no unfolding happens: always a neighbour.
      if (!sheared) {
        EXPECT_TRUE(neighbour) << "vertex " << v;
      }
      neighbours += neighbour ? 1 : 0;
      EXPECT_LT(rank[static_cast<size_t>(u)], rank[static_cast<size_t>(v)]);
      EXPECT_LE(d[static_cast<size_t>(u)], d[static_cast<size_t>(v)]);
    }
    // Virtual (unfolded) upwind vertices stay the exception.
    EXPECT_GT(neighbours, mesh.num_vertices() * 3 / 4);
  }
}

TEST(FastMarching, ReusedSolverGivesIdenticalRuns) {
  const TriMesh mesh = torus(2.0, 0.7, 30, 12);
  const Topology topo = build_topology(mesh);
  FastMarching fm(mesh, topo);
  const std::vector<double> first = fm.run({3});
  std::vector<int32_t> half;
  for (int32_t f = 0; f < mesh.num_faces() / 2; ++f) half.push_back(f);
  fm.set_region(half);
  fm.run({fm.region_vertices().front()});
  fm.set_whole_mesh();
  EXPECT_EQ(fm.run({3}), first);
}

}  // namespace
}  // namespace cefm
