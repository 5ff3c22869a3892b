// The fast-marching split (paper Sec. 3.2.3) and the loop of Sec. 3.2 on closed surfaces of
// revolution with known parts: a dumbbell (two balls and a neck), a chain of three balls, and
// a sphere that must stay whole.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <vector>

#include "method/convexity.h"
#include "geometry/fast_marching.h"
#include "method/heuristic.h"
#include "method/local_depth.h"
#include "testing/shapes.h"
#include "method/split.h"
#include "core/topology.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A chain of balls of radius `radius` centred on the z axis at `centers`, joined by necks of
// radius `neck` (the profile is the maximum of the balls' and the neck's radii), revolved into
// a closed manifold mesh: `rings` profile samples spaced by arc length, `segments` around.
struct Revolved {
  TriMesh mesh;
  std::vector<double> nsdf;  // per face: 1 on the balls, neck / radius on the necks
};

Revolved ball_chain(const std::vector<double>& centers, double radius, double neck, int rings,
                    int segments) {
  const double z0 = centers.front() - radius, z1 = centers.back() + radius;
  auto ball_r = [&](double z) {
    double r = 0.0;
    for (double c : centers) {
      const double dz = z - c;
      if (std::abs(dz) < radius) r = std::max(r, std::sqrt(radius * radius - dz * dz));
    }
    return r;
  };
  auto profile = [&](double z) {
    double r = ball_r(z);
    if (z > centers.front() && z < centers.back()) r = std::max(r, neck);
    return r;
  };
  // Dense polyline, then equal arc-length samples (poles excluded).
  const int dense = 20000;
  std::vector<double> zs(dense + 1), rs(dense + 1), arc(dense + 1, 0.0);
  for (int i = 0; i <= dense; ++i) {
    zs[i] = z0 + (z1 - z0) * i / dense;
    rs[i] = i == 0 || i == dense ? 0.0 : profile(zs[i]);
    if (i > 0) arc[i] = arc[i - 1] + std::hypot(zs[i] - zs[i - 1], rs[i] - rs[i - 1]);
  }
  std::vector<Vec3> pos;
  pos.emplace_back(0.0, 0.0, z0);
  int k = 0;
  for (int i = 1; i <= rings; ++i) {
    const double s = arc[dense] * i / (rings + 1);
    while (arc[k + 1] < s) ++k;
    const double t = (s - arc[k]) / (arc[k + 1] - arc[k]);
    const double z = zs[k] + t * (zs[k + 1] - zs[k]);
    const double r = rs[k] + t * (rs[k + 1] - rs[k]);
    for (int j = 0; j < segments; ++j) {
      const double a = 2.0 * kPi * j / segments;
      pos.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  pos.emplace_back(0.0, 0.0, z1);
  const int32_t top = static_cast<int32_t>(pos.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + i * segments + (j % segments); };
  std::vector<Tri> tris;
  for (int j = 0; j < segments; ++j) tris.push_back({0, ring(0, j + 1), ring(0, j)});
  for (int i = 0; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      tris.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)});
      tris.push_back({ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)});
    }
  }
  for (int j = 0; j < segments; ++j) {
    tris.push_back({top, ring(rings - 1, j), ring(rings - 1, j + 1)});
  }
  Revolved out{TriMesh(pos, tris), {}};
  if (signed_volume(out.mesh) < 0.0) {
    for (Tri& t : tris) std::swap(t[1], t[2]);
    out.mesh = TriMesh(pos, tris);
  }
  for (const Tri& t : out.mesh.triangles()) {
    const double z = (pos[t[0]].z() + pos[t[1]].z() + pos[t[2]].z()) / 3.0;
    const double r = ball_r(z);
    out.nsdf.push_back(r >= neck ? 1.0 : neck / radius);
  }
  return out;
}

// Which ball (index into centers) a face lies on, -1 for the necks and junctions.
int ball_of(const Topology& topo, int32_t f, const std::vector<double>& centers, double radius,
            double margin) {
  const Vec3& c = topo.face_centroids[static_cast<size_t>(f)];
  for (size_t b = 0; b < centers.size(); ++b) {
    if ((c - Vec3(0, 0, centers[b])).norm() < radius + 1e-9 &&
        std::abs(c.z() - centers[b]) < radius - margin) {
      return static_cast<int>(b);
    }
  }
  return -1;
}

TEST(Split, RevolvedDumbbellIsClosedManifold) {
  const Revolved d = ball_chain({-1.8, 1.8}, 1.0, 0.35, 90, 40);
  EXPECT_TRUE(d.mesh.check().closed);
  EXPECT_TRUE(d.mesh.check().manifold);
  EXPECT_EQ(d.mesh.check().genus, 0);
  EXPECT_GT(signed_volume(d.mesh), 0.0);
}

TEST(Split, DumbbellSeedsAtTheFarEndsAndCutNearTheNeck) {
  const std::vector<double> centers = {-1.8, 1.8};
  const Revolved d = ball_chain(centers, 1.0, 0.35, 90, 40);
  const Topology topo = build_topology(d.mesh);
  const std::vector<double> ld = local_depth(d.mesh, topo, LocalDepthParams{});
  std::vector<int32_t> all(static_cast<size_t>(d.mesh.num_faces()));
  for (size_t f = 0; f < all.size(); ++f) all[f] = static_cast<int32_t>(f);
  std::reverse(all.begin(), all.end());  // labels follow part_faces' order
  FastMarching fm(d.mesh, topo);
  const SplitResult r = split_part(d.mesh, topo, all, ld, d.nsdf, SplitParams{}, fm);
  ASSERT_TRUE(r.split);
  EXPECT_EQ(r.samples.size(), 20u);
  EXPECT_EQ(std::set<int32_t>(r.samples.begin(), r.samples.end()).size(), 20u);
  const double za = d.mesh.position(r.seeds[0]).z(), zb = d.mesh.position(r.seeds[1]).z();
  EXPECT_GT(std::abs(za), 1.8);
  EXPECT_GT(std::abs(zb), 1.8);
  EXPECT_LT(za * zb, 0.0) << "seeds on opposite balls";
  EXPECT_GT(r.seed_ratio, 1.0);
  ASSERT_EQ(r.labels.size(), all.size());
  EXPECT_EQ(r.faces[0].size() + r.faces[1].size(), all.size());
  // Every face of a ball (away from its junction) takes the label of that ball's seed.
  const int seed_ball0 = za < 0 ? 0 : 1;
  int wrong = 0, on_balls = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    const int b = ball_of(topo, all[k], centers, 1.0, 0.2);
    if (b < 0) continue;
    ++on_balls;
    wrong += (r.labels[k] == 0) != (b == seed_ball0) ? 1 : 0;
  }
  EXPECT_GT(on_balls, d.mesh.num_faces() / 2);
  EXPECT_EQ(wrong, 0);
  // Deterministic, and the scratch solver is reusable.
  const SplitResult again = split_part(d.mesh, topo, all, ld, d.nsdf, SplitParams{}, fm);
  EXPECT_EQ(again.labels, r.labels);
  EXPECT_EQ(again.seeds, r.seeds);
}

TEST(Split, RejectsMismatchedInputsAndHandlesTinyParts) {
  const TriMesh mesh = icosphere(2);
  const Topology topo = build_topology(mesh);
  FastMarching fm(mesh, topo);
  const std::vector<double> ld(static_cast<size_t>(mesh.num_vertices()), 0.0);
  const std::vector<double> nsdf(static_cast<size_t>(mesh.num_faces()), 0.5);
  EXPECT_THROW(split_part(mesh, topo, {0}, {}, nsdf, SplitParams{}, fm), std::invalid_argument);
  EXPECT_THROW(split_part(mesh, topo, {0}, ld, {}, SplitParams{}, fm), std::invalid_argument);
  EXPECT_THROW(split_part(mesh, topo, {mesh.num_faces()}, ld, nsdf, SplitParams{}, fm),
               std::invalid_argument);
  const SplitResult empty = split_part(mesh, topo, {}, ld, nsdf, SplitParams{}, fm);
  EXPECT_FALSE(empty.split);
  // One face: three samples at most, both labels possible only by smoothing; never a crash.
  const SplitResult one = split_part(mesh, topo, {7}, ld, nsdf, SplitParams{}, fm);
  EXPECT_FALSE(one.split);
  EXPECT_EQ(one.labels, std::vector<int32_t>{0});
}

// SplitParams::geodesic_update reaches the solver: a split on a solver left with the other
// update equals one on a solver built with the requested update.
TEST(Split, GeodesicUpdateParameterSetsTheSolversUpdate) {
  const Revolved d = ball_chain({-1.8, 1.8}, 1.0, 0.35, 40, 20);
  const Topology topo = build_topology(d.mesh);
  const std::vector<double> ld = local_depth(d.mesh, topo, LocalDepthParams{});
  std::vector<int32_t> all(static_cast<size_t>(d.mesh.num_faces()));
  for (size_t f = 0; f < all.size(); ++f) all[f] = static_cast<int32_t>(f);
  using Update = FastMarching::Update;
  FastMarching plane_fm(d.mesh, topo, Update::kPlaneWave);
  FastMarching point_fm(d.mesh, topo, Update::kPointSource);
  SplitParams params;
  params.geodesic_update = SplitParams::GeodesicUpdate::kPointSource;
  const SplitResult point_a = split_part(d.mesh, topo, all, ld, d.nsdf, params, plane_fm);
  EXPECT_EQ(plane_fm.update(), Update::kPointSource);
  const SplitResult point_b = split_part(d.mesh, topo, all, ld, d.nsdf, params, point_fm);
  EXPECT_EQ(point_a.samples, point_b.samples);
  EXPECT_EQ(point_a.labels, point_b.labels);
  params.geodesic_update = SplitParams::GeodesicUpdate::kPlaneWave;
  const SplitResult plane_a = split_part(d.mesh, topo, all, ld, d.nsdf, params, point_fm);
  EXPECT_EQ(point_fm.update(), Update::kPlaneWave);
  FastMarching fresh(d.mesh, topo);
  const SplitResult plane_b = split_part(d.mesh, topo, all, ld, d.nsdf, params, fresh);
  EXPECT_EQ(plane_a.samples, plane_b.samples);
  EXPECT_EQ(plane_a.labels, plane_b.labels);
}

// The chains' balls are meshed coarsely (40 faces around): local depth reaches about three
// rings of them at 0.06 of the square root of the area.
Params test_params() {
  Params p;
  p.iteration.min_part_faces = 50;
  p.iteration.min_part_area_fraction = 0.01;
  p.local_depth.radius = 0.06;
  return p;
}

// Every ball's faces (away from the junctions) in one part, different balls in different parts.
void expect_balls_separated(const Topology& topo, const std::vector<int32_t>& labels,
                            const std::vector<double>& centers) {
  std::vector<std::set<int32_t>> parts(centers.size());
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    const int b = ball_of(topo, f, centers, 1.0, 0.25);
    if (b >= 0) parts[static_cast<size_t>(b)].insert(labels[static_cast<size_t>(f)]);
  }
  std::set<int32_t> seen;
  for (size_t b = 0; b < centers.size(); ++b) {
    EXPECT_EQ(parts[b].size(), 1u) << "ball " << b << " is cut";
    if (!parts[b].empty()) {
      EXPECT_TRUE(seen.insert(*parts[b].begin()).second) << "ball " << b << " shares a part";
    }
  }
}

TEST(Heuristic, DumbbellSplitsIntoItsBalls) {
  const std::vector<double> centers = {-1.8, 1.8};
  const Revolved d = ball_chain(centers, 1.0, 0.35, 90, 40);
  const Topology topo = build_topology(d.mesh);
  const Params params = test_params();
  std::vector<int32_t> all(static_cast<size_t>(d.mesh.num_faces()));
  for (size_t f = 0; f < all.size(); ++f) all[f] = static_cast<int32_t>(f);
  ASSERT_TRUE(needs_split(part_convexity(d.mesh, topo, all, params.convexity), params.convexity));
  HeuristicLog log;
  const std::vector<int32_t> labels = heuristic_segmentation(
      d.mesh, topo, std::vector<int32_t>(static_cast<size_t>(d.mesh.num_faces()), 0), d.nsdf,
      params, &log);
  const int32_t n = *std::max_element(labels.begin(), labels.end()) + 1;
  EXPECT_GE(n, 2);
  EXPECT_LE(n, 3);
  ASSERT_EQ(log.parts.size(), static_cast<size_t>(n));
  expect_balls_separated(topo, labels, centers);
  double area = 0.0;
  for (size_t p = 0; p < log.parts.size(); ++p) {
    const HeuristicPart& part = log.parts[p];
    EXPECT_GE(part.depth, 1);
    EXPECT_GE(part.convexity, params.convexity.threshold);  // every final part is convex enough
    EXPECT_EQ(labels[static_cast<size_t>(part.faces.front())], static_cast<int32_t>(p));
    if (p > 0) {
      EXPECT_LT(log.parts[p - 1].faces.front(), part.faces.front());
    }
    area += part.area;
  }
  EXPECT_NEAR(area, topo.total_area, 1e-9 * topo.total_area);
  EXPECT_GE(log.splits_kept, 1);
}

TEST(Heuristic, SphereStaysWhole) {
  const TriMesh mesh = icosphere(3);
  const Topology topo = build_topology(mesh);
  const std::vector<double> nsdf(static_cast<size_t>(mesh.num_faces()), 1.0);
  HeuristicLog log;
  const std::vector<int32_t> labels = heuristic_segmentation(
      mesh, topo, std::vector<int32_t>(static_cast<size_t>(mesh.num_faces()), 7), nsdf,
      test_params(), &log);
  EXPECT_EQ(labels, std::vector<int32_t>(static_cast<size_t>(mesh.num_faces()), 0));
  ASSERT_EQ(log.parts.size(), 1u);
  EXPECT_EQ(log.parts[0].depth, 0);
  EXPECT_GT(log.parts[0].convexity, 0.95);
  EXPECT_EQ(log.splits_tried, 0);
}

TEST(Heuristic, ThreeBallChainGivesOnePartPerBall) {
  const std::vector<double> centers = {-3.6, 0.0, 3.6};
  const Revolved d = ball_chain(centers, 1.0, 0.35, 150, 36);
  const Topology topo = build_topology(d.mesh);
  HeuristicLog log;
  const std::vector<int32_t> labels = heuristic_segmentation(
      d.mesh, topo, std::vector<int32_t>(static_cast<size_t>(d.mesh.num_faces()), 0), d.nsdf,
      test_params(), &log);
  const int32_t n = *std::max_element(labels.begin(), labels.end()) + 1;
  EXPECT_GE(n, 3);
  EXPECT_LE(n, 5);  // at most the two necks on their own besides the balls
  expect_balls_separated(topo, labels, centers);
}

TEST(Heuristic, DepthCapAndSizeGuardsKeepPartsWhole) {
  const Revolved d = ball_chain({-1.8, 1.8}, 1.0, 0.35, 90, 40);
  const Topology topo = build_topology(d.mesh);
  const std::vector<int32_t> init(static_cast<size_t>(d.mesh.num_faces()), 0);
  Params capped = test_params();
  capped.iteration.max_depth = 0;
  HeuristicLog log;
  EXPECT_EQ(heuristic_segmentation(d.mesh, topo, init, d.nsdf, capped, &log), init);
  EXPECT_EQ(log.depth_capped, 1);
  Params big = test_params();
  big.iteration.min_part_area_fraction = 0.6;  // no half can hold 60% of the area
  EXPECT_EQ(heuristic_segmentation(d.mesh, topo, init, d.nsdf, big, &log), init);
  EXPECT_EQ(log.splits_rejected, 1);
}

TEST(Heuristic, SameLabelsForOneAndTwoThreads) {
  // Two components (a dumbbell and a three-ball chain side by side) so that a round holds
  // several independent parts.
  const Revolved a = ball_chain({-1.8, 1.8}, 1.0, 0.35, 70, 30);
  const Revolved b = ball_chain({-3.6, 0.0, 3.6}, 1.0, 0.35, 120, 30);
  const TriMesh mesh = concatenate(
      {a.mesh, transformed(b.mesh, Eigen::Matrix3d::Identity(), 1.0, Vec3(5.0, 0.0, 0.0))});
  std::vector<double> nsdf = a.nsdf;
  nsdf.insert(nsdf.end(), b.nsdf.begin(), b.nsdf.end());
  const Topology topo = build_topology(mesh);
  const std::vector<int32_t> init(static_cast<size_t>(mesh.num_faces()), 0);
  std::vector<int32_t> labels[2];
  HeuristicLog logs[2];
  for (int t = 0; t < 2; ++t) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(t + 1));
    labels[t] = heuristic_segmentation(mesh, topo, init, nsdf, test_params(), &logs[t]);
  }
  EXPECT_EQ(labels[0], labels[1]);
  EXPECT_EQ(logs[0].generations, logs[1].generations);
  EXPECT_GE(*std::max_element(labels[0].begin(), labels[0].end()) + 1, 5);
}

}  // namespace
}  // namespace cefm
