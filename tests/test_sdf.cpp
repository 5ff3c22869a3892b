#include "method/sdf.h"

#include "geometry/ray_caster.h"
#include "testing/shapes.h"
#include "core/topology.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

namespace cefm {
namespace {

// The raw values before bilateral smoothing: the fill rules are defined on them.
SdfParams unsmoothed() {
  SdfParams p;
  p.smoothing_rings = 0;
  p.smoothing_radius = 0.0;
  return p;
}

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  return v.size() % 2 == 1 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// What the pattern gives on a sphere of diameter d: chord d cos(angle) per ray, then the same
// 1.5-MAD rejection and inverse-angle weighting, computed here independently. A ray whose
// deviation lies within `margin` MADs of the threshold may fall either side of it on a
// faceted sphere, so the answer is the range over keeping or dropping each such ray.
std::pair<double, double> sphere_expectation(const SdfParams& p, double d, double margin) {
  const std::vector<ConeSample> pattern = sdf_cone_pattern(p);
  std::vector<double> len;
  for (const ConeSample& s : pattern) len.push_back(d * std::cos(s.angle));
  const double med = median_of(len);
  std::vector<double> dev;
  for (double l : len) dev.push_back(std::abs(l - med));
  const double mad = median_of(dev);
  std::vector<size_t> borderline;
  for (size_t i = 0; i < len.size(); ++i) {
    if (std::abs(dev[i] / mad - p.outlier_mad) < margin) borderline.push_back(i);
  }
  EXPECT_LE(borderline.size(), 3u) << "pattern too close to the MAD threshold";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (unsigned mask = 0; mask < (1u << borderline.size()); ++mask) {
    double sum = 0.0, w = 0.0;
    for (size_t i = 0; i < len.size(); ++i) {
      const auto at = std::find(borderline.begin(), borderline.end(), i);
      const bool keep = at != borderline.end()
                            ? ((mask >> (at - borderline.begin())) & 1u) != 0
                            : dev[i] <= p.outlier_mad * mad;
      if (!keep) continue;
      const double weight =
          1.0 / std::max(pattern[i].angle, p.weight_angle_floor_deg * M_PI / 180);
      sum += len[i] * weight;
      w += weight;
    }
    lo = std::min(lo, sum / w);
    hi = std::max(hi, sum / w);
  }
  return {lo, hi};
}

void expect_finite(const SdfResult& r) {
  for (size_t f = 0; f < r.raw.size(); ++f) {
    ASSERT_TRUE(std::isfinite(r.raw[f])) << "face " << f;
    ASSERT_TRUE(std::isfinite(r.normalized[f])) << "face " << f;
    ASSERT_GE(r.normalized[f], 0.0);
    ASSERT_LE(r.normalized[f], 1.0);
  }
}

TEST(SdfPattern, ConeAnglesAndWeights) {
  SdfParams p;
  const auto pattern = sdf_cone_pattern(p);
  ASSERT_EQ(pattern.size(), 25u);
  const double half = 60.0 * M_PI / 180.0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    EXPECT_GT(pattern[i].angle, 0.0);
    EXPECT_LT(pattern[i].angle, half);
    EXPECT_NEAR(pattern[i].weight, 1.0 / std::max(pattern[i].angle, M_PI / 6), 1e-12);
    if (i > 0) {
      EXPECT_GT(pattern[i].angle, pattern[i - 1].angle);
    }
  }
  // Tangent-disk spacing: tan(angle) steps evenly, tan(h) (i + 1/2) / n.
  for (size_t i = 0; i < pattern.size(); ++i) {
    EXPECT_NEAR(std::tan(pattern[i].angle), std::tan(half) * (i + 0.5) / 25.0, 1e-12);
  }
  p.cone_spacing = SdfParams::ConeSpacing::kUniformAngle;
  const auto uniform = sdf_cone_pattern(p);
  for (size_t i = 0; i < uniform.size(); ++i) {
    EXPECT_NEAR(uniform[i].angle, half * (i + 0.5) / 25.0, 1e-12);
  }
  p.inverse_angle_weights = false;
  for (const auto& s : sdf_cone_pattern(p)) EXPECT_EQ(s.weight, 1.0);
}

// The phase turns every ray about the axis and nothing else: azimuth i is i golden angles
// (pi (3 - sqrt 5)) plus the phase, modulo a full turn, whatever the phase.
TEST(SdfPattern, PhaseTurnsTheAzimuthsOnly) {
  SdfParams p;
  const auto base = sdf_cone_pattern(p);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (double phase_deg : {0.0, 72.0, 200.0, 360.0}) {
    p.cone_phase_deg = phase_deg;
    const auto turned = sdf_cone_pattern(p);
    ASSERT_EQ(turned.size(), base.size());
    for (size_t i = 0; i < turned.size(); ++i) {
      EXPECT_EQ(turned[i].angle, base[i].angle);
      EXPECT_EQ(turned[i].weight, base[i].weight);
      const double expected = golden * static_cast<double>(i) + phase_deg * M_PI / 180.0;
      // Compare on the circle: the difference is a whole number of turns.
      const double turns = (turned[i].azimuth - expected) / (2.0 * M_PI);
      EXPECT_NEAR(turns, std::round(turns), 1e-12) << "ray " << i << ", phase " << phase_deg;
      EXPECT_GE(turned[i].azimuth, 0.0);
      EXPECT_LT(turned[i].azimuth, 2.0 * M_PI);
    }
  }
}

TEST(Sdf, IcosphereMatchesAnalyticChordMean) {
  const double radius = 1.0;
  const TriMesh mesh = icosphere(4, radius);
  const Topology topo = build_topology(mesh);
  const SdfParams p;
  const SdfResult r = compute_sdf(mesh, topo, p);
  expect_finite(r);
  EXPECT_EQ(r.faces_without_hits, 0);
  EXPECT_EQ(r.rays, 25 * static_cast<int64_t>(mesh.num_faces()));
  // Faceting moves chords by under 1%, i.e. under 0.05 MAD near the threshold.
  const auto [e_lo, e_hi] = sphere_expectation(p, 2.0 * radius, 0.05);
  const auto [lo, hi] = std::minmax_element(r.raw.begin(), r.raw.end());
  EXPECT_LT((*hi - *lo) / *lo, (e_hi - e_lo) / e_lo + 0.01);
  for (size_t f = 0; f < r.raw.size(); ++f) {
    ASSERT_GE(r.raw[f], 0.99 * e_lo) << "face " << f;
    ASSERT_LE(r.raw[f], 1.01 * e_hi) << "face " << f;
  }
  // CGAL's azimuth origin only turns each face's pattern about its axis.
  SdfParams world = p;
  world.cone_frame = SdfParams::ConeFrame::kWorldAxes;
  for (double v : compute_sdf(mesh, topo, world).raw) {
    ASSERT_GE(v, 0.99 * e_lo);
    ASSERT_LE(v, 1.01 * e_hi);
  }
  // So does the phase: on a sphere the chords do not depend on it.
  SdfParams turned = p;
  turned.cone_phase_deg = 100.0;
  const SdfResult t = compute_sdf(mesh, topo, turned);
  EXPECT_NE(t.raw, r.raw);  // other rays, so other facets hit
  for (double v : t.raw) {
    ASSERT_GE(v, 0.99 * e_lo);
    ASSERT_LE(v, 1.01 * e_hi);
  }
}

TEST(Sdf, IcosphereOtherOutlierRules) {
  const TriMesh mesh = icosphere(3, 2.0);
  const Topology topo = build_topology(mesh);
  for (auto rule : {SdfParams::Outliers::kStdDev, SdfParams::Outliers::kNone}) {
    SdfParams p;
    p.outliers = rule;
    p.inverse_angle_weights = false;
    const SdfResult r = compute_sdf(mesh, topo, p);
    expect_finite(r);
    // Without weights and outlier rejection, the mean chord is the mean of d cos(angle).
    if (rule == SdfParams::Outliers::kNone) {
      double expected = 0.0;
      for (const auto& s : sdf_cone_pattern(p)) expected += 4.0 * std::cos(s.angle);
      expected /= p.rays;
      for (double v : r.raw) ASSERT_NEAR(v, expected, 0.015 * expected);
    }
    const auto [lo, hi] = std::minmax_element(r.raw.begin(), r.raw.end());
    EXPECT_LT((*hi - *lo) / *lo, 0.02);
  }
}

// Side faces far enough from the caps that no ray can reach them.
std::vector<double> cylinder_middle(double radius, double height) {
  const TriMesh mesh = cylinder(radius, height, 48, 80);
  const Topology topo = build_topology(mesh);
  const SdfResult r = compute_sdf(mesh, topo, SdfParams{});
  expect_finite(r);
  std::vector<double> out;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3& c = topo.face_centroids[f];
    if (std::abs(topo.face_normals[f].z()) > 1e-6) continue;  // caps
    if (c.z() < 0.3 * height || c.z() > 0.7 * height) continue;
    out.push_back(r.raw[f]);
  }
  return out;
}

TEST(Sdf, LongCylinderConstantAndLinearInRadius) {
  const std::vector<double> thin = cylinder_middle(1.0, 40.0);
  const std::vector<double> thick = cylinder_middle(2.0, 40.0);
  ASSERT_FALSE(thin.empty());
  ASSERT_EQ(thin.size(), thick.size());
  const double m1 = mean_of(thin), m2 = mean_of(thick);
  for (double v : thin) ASSERT_NEAR(v, m1, 0.02 * m1);
  for (double v : thick) ASSERT_NEAR(v, m2, 0.02 * m2);
  EXPECT_NEAR(m2 / m1, 2.0, 0.04);
  // A cylinder's diameter bounds the chord from below: every ray is at least 2r cos(angle).
  EXPECT_GT(m1, 2.0 * std::cos(M_PI / 3.0));
}

TEST(Sdf, ScalesLinearlyAndIgnoresRigidMotion) {
  const TriMesh base = torus(1.0, 0.35, 48, 24);
  const Topology topo = build_topology(base);
  const SdfResult r0 = compute_sdf(base, topo, SdfParams{});
  expect_finite(r0);
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  const TriMesh moved = transformed(base, rot, 3.0, Vec3(100.0, -40.0, 7.5));
  const SdfResult r1 = compute_sdf(moved, build_topology(moved), SdfParams{});
  const double scale = mean_of(r0.raw);
  int differ = 0;
  for (size_t f = 0; f < r0.raw.size(); ++f) {
    if (std::abs(r1.raw[f] - 3.0 * r0.raw[f]) > 1e-4 * 3.0 * scale) ++differ;
    ASSERT_NEAR(r1.raw[f], 3.0 * r0.raw[f], 0.01 * 3.0 * scale) << "face " << f;
    ASSERT_NEAR(r1.normalized[f], r0.normalized[f], 0.01) << "face " << f;
  }
  // Float rounding may move a length across the outlier threshold on a few faces only.
  EXPECT_LT(differ, static_cast<int>(r0.raw.size() / 100));
}

TEST(Sdf, OpenSheetTakesMinimumOfValuedFaces) {
  // A sphere with a distant open sheet: the sheet's rays all escape, and its component has no
  // valued neighbour, so every sheet face takes the minimum raw value of the mesh.
  const TriMesh sphere = icosphere(2, 1.0);
  const TriMesh sheet = transformed(grid(2.0, 2.0, 6, 6), Eigen::Matrix3d::Identity(), 1.0,
                                 Vec3(5.0, 0.0, 0.0));
  const TriMesh mesh = concatenate({sphere, sheet});
  const Topology topo = build_topology(mesh);
  const SdfResult r = compute_sdf(mesh, topo, unsmoothed());
  expect_finite(r);
  EXPECT_EQ(r.faces_without_hits, sheet.num_faces());
  const double lowest = *std::min_element(r.raw.begin(), r.raw.begin() + sphere.num_faces());
  for (int32_t f = sphere.num_faces(); f < mesh.num_faces(); ++f) {
    EXPECT_EQ(r.raw[f], lowest);
  }
}

TEST(Sdf, SheetAloneIsZeroNotNaN) {
  const TriMesh mesh = grid(1.0, 1.0, 4, 4);
  const SdfResult r = compute_sdf(mesh, build_topology(mesh), SdfParams{});
  expect_finite(r);
  EXPECT_EQ(r.faces_without_hits, mesh.num_faces());
  for (double v : r.raw) EXPECT_EQ(v, 0.0);
  for (double v : r.normalized) EXPECT_EQ(v, 0.0);
}

TEST(Sdf, FaceWithoutHitsTakesMeanOfNeighbours) {
  // An injected caster that answers the Embree caster's hits, except that face 7's rays miss.
  const TriMesh mesh = icosphere(2, 1.0);
  const Topology topo = build_topology(mesh);
  const RayCaster caster(mesh);
  const int32_t blind = 7;
  const SdfRayFunction fake = [&](const CasterRay* rays, std::size_t n, CasterHit* hits) {
    caster.intersect(rays, n, hits, Facing::kFirstHitInside);
    if (rays[0].skip_face == blind) {
      for (std::size_t i = 0; i < n; ++i) hits[i] = CasterHit{};
    }
  };
  const SdfResult r = compute_sdf(mesh, topo, unsmoothed(), fake);
  const SdfResult full = compute_sdf(mesh, topo, unsmoothed(), caster);
  EXPECT_EQ(r.faces_without_hits, 1);
  double sum = 0.0;
  for (int32_t g : topo.face_neighbors[blind]) sum += full.raw[g];
  EXPECT_DOUBLE_EQ(r.raw[blind], sum / 3.0);
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (f != blind) {
      EXPECT_EQ(r.raw[f], full.raw[f]);
    }
  }
}

TEST(Sdf, ThreadCountDoesNotChangeResults) {
  const TriMesh mesh = torus(1.0, 0.3, 64, 32);
  const Topology topo = build_topology(mesh);
  SdfParams p;
  p.smoothing_rings = 0;  // the geodesic disk's walk, the longer of the two
  p.smoothing_radius = 0.05;
  SdfResult one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = compute_sdf(mesh, topo, p);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = compute_sdf(mesh, topo, p);
  }
  ASSERT_EQ(one.raw.size(), two.raw.size());
  for (size_t f = 0; f < one.raw.size(); ++f) {
    ASSERT_EQ(one.raw[f], two.raw[f]) << "face " << f;
    ASSERT_EQ(one.normalized[f], two.normalized[f]) << "face " << f;
  }
  p.morton_order = false;
  const SdfResult unordered = compute_sdf(mesh, topo, p);
  for (size_t f = 0; f < one.raw.size(); ++f) ASSERT_EQ(one.raw[f], unordered.raw[f]);
  // Shared ray sets choose and assign casting faces the same way at any thread count.
  p.morton_order = true;
  p.max_casting_faces = mesh.num_faces() / 3;
  SdfResult shared_one, shared_two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    shared_one = compute_sdf(mesh, topo, p);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    shared_two = compute_sdf(mesh, topo, p);
  }
  EXPECT_EQ(shared_one.raw, shared_two.raw);
  EXPECT_LT(shared_one.rays, one.rays);
}

TEST(Sdf, SharedRaySetsCastForTheBudgetOnly) {
  const double radius = 1.0;
  const TriMesh mesh = icosphere(4, radius);  // 5120 faces
  const Topology topo = build_topology(mesh);
  SdfParams p = unsmoothed();
  p.max_casting_faces = 1000;
  const SdfResult r = compute_sdf(mesh, topo, p);
  expect_finite(r);
  EXPECT_EQ(r.faces_without_hits, 0);
  // One casting face per run of 5120 / 1000 faces along the curve: every face has a cone.
  EXPECT_EQ(r.rays, 25 * 1000);
  std::vector<double> distinct = r.raw;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  EXPECT_LE(distinct.size(), 1000u);
  EXPECT_GT(distinct.size(), 100u);  // not one value copied everywhere
  // Every face holds some casting face's own value, so the sphere's bounds hold everywhere.
  const auto [e_lo, e_hi] = sphere_expectation(p, 2.0 * radius, 0.05);
  for (size_t f = 0; f < r.raw.size(); ++f) {
    ASSERT_GE(r.raw[f], 0.99 * e_lo) << "face " << f;
    ASSERT_LE(r.raw[f], 1.01 * e_hi) << "face " << f;
  }
  // A budget of at least the face count casts from every face, as 0 does.
  p.max_casting_faces = mesh.num_faces();
  SdfParams all = p;
  all.max_casting_faces = 0;
  EXPECT_EQ(compute_sdf(mesh, topo, p).raw, compute_sdf(mesh, topo, all).raw);
}

TEST(Sdf, SharedRaySetsGiveEveryPieceItsOwnValues) {
  // Two spheres far apart, and a budget of one face: the piece the one run's face misses gets
  // a casting face of its own instead of the other sphere's value or a fill.
  const TriMesh mesh = concatenate({icosphere(3, 1.0), icosphere(3, 2.0, Vec3(10.0, 0.0, 0.0))});
  const Topology topo = build_topology(mesh);
  SdfParams p = unsmoothed();
  p.max_casting_faces = 1;
  const SdfResult r = compute_sdf(mesh, topo, p);
  expect_finite(r);
  EXPECT_EQ(r.rays, 2 * 25);
  EXPECT_EQ(r.faces_without_hits, 0);
  const auto [small_lo, small_hi] = sphere_expectation(p, 2.0, 0.05);
  const auto [big_lo, big_hi] = sphere_expectation(p, 4.0, 0.05);
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const bool big = topo.face_centroids[f].x() > 5.0;
    ASSERT_GE(r.raw[f], 0.99 * (big ? big_lo : small_lo)) << "face " << f;
    ASSERT_LE(r.raw[f], 1.01 * (big ? big_hi : small_hi)) << "face " << f;
  }
}

TEST(Sdf, SharedRaySetsFollowTheShape) {
  // A thick and a thin cylinder joined end to end along z (radius 2 for z < 20, 1 above):
  // with a quarter of the faces casting, each face away from the step keeps its own
  // cylinder's value within 2% of what casting from every face gives.
  const std::vector<Eigen::Vector2d> profile = {
      {0.0, 0.0}, {2.0, 0.0}, {2.0, 20.0}, {1.0, 20.0}, {1.0, 40.0}, {0.0, 40.0}};
  const TriMesh mesh = lathe(profile, 48, 0.5);
  const Topology topo = build_topology(mesh);
  SdfParams p;
  p.max_casting_faces = 0;
  const SdfResult full = compute_sdf(mesh, topo, p);
  p.max_casting_faces = mesh.num_faces() / 4;
  const SdfResult shared = compute_sdf(mesh, topo, p);
  expect_finite(shared);
  EXPECT_LE(shared.rays, 25 * static_cast<int64_t>(p.max_casting_faces));
  int checked = 0;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3& c = topo.face_centroids[f];
    if (std::abs(topo.face_normals[f].z()) > 1e-6) continue;  // the flat ends and the step
    const double z = c.z();
    if (!((z > 6.0 && z < 14.0) || (z > 26.0 && z < 34.0))) continue;
    ASSERT_NEAR(shared.raw[f], full.raw[f], 0.02 * full.raw[f]) << "face " << f << ", z " << z;
    ++checked;
  }
  EXPECT_GT(checked, mesh.num_faces() / 4);
  // The thick part's values are about twice the thin part's, as the radii are.
  double thick = 0.0, thin = 0.0;
  int n_thick = 0, n_thin = 0;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (std::abs(topo.face_normals[f].z()) > 1e-6) continue;
    const double z = topo.face_centroids[f].z();
    if (z > 6.0 && z < 14.0) thick += shared.raw[f], ++n_thick;
    if (z > 26.0 && z < 34.0) thin += shared.raw[f], ++n_thin;
  }
  EXPECT_NEAR((thick / n_thick) / (thin / n_thin), 2.0, 0.06);
}

TEST(Sdf, SmoothingKeepsRangeAndReducesNoise) {
  const TriMesh mesh = torus(1.0, 0.3, 48, 24);
  const Topology topo = build_topology(mesh);
  // Over the faces, and with shared ray sets over the casting faces; over two face rings and
  // over a geodesic disk.
  for (int budget : {0, mesh.num_faces() / 3}) for (int rings : {2, 0}) {
    SdfParams p = unsmoothed();
    p.max_casting_faces = budget;
    const SdfResult raw = compute_sdf(mesh, topo, p);
    p.smoothing_rings = rings;
    p.smoothing_radius = 0.05;
    const SdfResult smooth = compute_sdf(mesh, topo, p);
    expect_finite(smooth);
    EXPECT_EQ(smooth.rays, raw.rays);
    const auto [lo, hi] = std::minmax_element(raw.raw.begin(), raw.raw.end());
    double rough_raw = 0.0, rough_smooth = 0.0;
    for (int32_t f = 0; f < mesh.num_faces(); ++f) {
      EXPECT_GE(smooth.raw[f], *lo - 1e-12);
      EXPECT_LE(smooth.raw[f], *hi + 1e-12);
      for (int32_t g : topo.face_neighbors[f]) {
        rough_raw += std::abs(raw.raw[f] - raw.raw[g]);
        rough_smooth += std::abs(smooth.raw[f] - smooth.raw[g]);
      }
    }
    EXPECT_LT(rough_smooth, rough_raw) << "budget " << budget << ", rings " << rings;
  }
}

TEST(Sdf, NormalizeMapsToUnitInterval) {
  const std::vector<double> raw = {2.0, 3.0, 4.0};
  const std::vector<double> n = normalize_sdf(raw, 4.0);
  EXPECT_DOUBLE_EQ(n[0], 0.0);
  EXPECT_DOUBLE_EQ(n[1], std::log(3.0) / std::log(5.0));
  EXPECT_DOUBLE_EQ(n[2], 1.0);
  for (double v : normalize_sdf({1.5, 1.5}, 4.0)) EXPECT_EQ(v, 0.0);
  EXPECT_TRUE(normalize_sdf({}, 4.0).empty());
  EXPECT_THROW(normalize_sdf(raw, 0.0), std::invalid_argument);
}

TEST(Sdf, RejectsBadParameters) {
  const TriMesh mesh = tetrahedron();
  const Topology topo = build_topology(mesh);
  SdfParams p;
  p.rays = 0;
  EXPECT_THROW(compute_sdf(mesh, topo, p), std::invalid_argument);
  p = SdfParams{};
  p.cone_angle_deg = 180.0;
  EXPECT_THROW(compute_sdf(mesh, topo, p), std::invalid_argument);
  p = SdfParams{};
  p.cone_spacing = static_cast<SdfParams::ConeSpacing>(7);
  EXPECT_THROW(compute_sdf(mesh, topo, p), std::invalid_argument);
  p = SdfParams{};
  p.cone_frame = static_cast<SdfParams::ConeFrame>(7);
  EXPECT_THROW(compute_sdf(mesh, topo, p), std::invalid_argument);
  p = SdfParams{};
  p.max_casting_faces = -1;
  EXPECT_THROW(compute_sdf(mesh, topo, p), std::invalid_argument);
  const Topology other = build_topology(icosphere(1));
  EXPECT_THROW(compute_sdf(mesh, other, SdfParams{}), std::invalid_argument);
}

// Rays from every `stride`-th face centroid, skipping that face: `per_face` directions
// tilted from the inward normal by step * k * (0.3, -0.2, 0.1), k = 0..per_face-1.
std::vector<CasterRay> centroid_rays(const TriMesh& mesh, const Topology& topo, int stride,
                                     int per_face, double step) {
  std::vector<CasterRay> rays;
  for (int32_t f = 0; f < mesh.num_faces(); f += stride) {
    for (int k = 0; k < per_face; ++k) {
      CasterRay r;
      r.origin = topo.face_centroids[f];
      r.direction = -topo.face_normals[f] + step * k * Vec3(0.3, -0.2, 0.1);
      r.skip_face = f;
      rays.push_back(r);
    }
  }
  return rays;
}

TEST(RayCaster, SkipsSourceFaceAndHonoursFacing) {
  // From the centre of a box, each ray hits a face seen from inside; from outside, the first
  // hit faces the ray, so kFirstHitInside misses and kInsideOnly goes on to the far wall.
  const TriMesh mesh = box(2.0, 2.0, 2.0, 2);
  const RayCaster caster(mesh);
  CasterRay ray;
  ray.origin = Vec3(1.0, 1.1, 1.2);
  ray.direction = Vec3(1.0, 0.0, 0.0);
  CasterHit hit;
  caster.intersect(&ray, 1, &hit, Facing::kFirstHitInside);
  EXPECT_GE(hit.face, 0);
  EXPECT_NEAR(hit.t, 1.0, 1e-6);

  ray.origin = Vec3(-1.0, 1.1, 1.2);
  caster.intersect(&ray, 1, &hit, Facing::kAny);
  EXPECT_NEAR(hit.t, 1.0, 1e-6);
  const int32_t near_face = hit.face;
  caster.intersect(&ray, 1, &hit, Facing::kFirstHitInside);
  EXPECT_EQ(hit.face, -1);
  EXPECT_TRUE(std::isinf(hit.t));
  caster.intersect(&ray, 1, &hit, Facing::kInsideOnly);
  EXPECT_NEAR(hit.t, 3.0, 1e-6);
  // Skipping the near face lets the ray reach the far wall even with kAny.
  ray.skip_face = near_face;
  caster.intersect(&ray, 1, &hit, Facing::kAny);
  EXPECT_NEAR(hit.t, 3.0, 1e-6);
  ray.tfar = 2.5;
  caster.intersect(&ray, 1, &hit, Facing::kAny);
  EXPECT_EQ(hit.face, -1);
}

TEST(RayCaster, PacketPathsAgree) {
  const TriMesh mesh = torus(1.0, 0.4, 32, 16);
  const Topology topo = build_topology(mesh);
  const RayCaster caster(mesh);
  const std::vector<CasterRay> rays = centroid_rays(mesh, topo, 7, 5, 0.2);
  std::vector<CasterHit> ref(rays.size()), got(rays.size());
  caster.intersect(rays.data(), rays.size(), ref.data(), Facing::kFirstHitInside,
                   RayPacket::kSingle);
  for (RayPacket p : {RayPacket::k4, RayPacket::k8, RayPacket::k16, RayPacket::kStream}) {
    caster.intersect(rays.data(), rays.size(), got.data(), Facing::kFirstHitInside, p);
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_EQ(got[i].face, ref[i].face) << "ray " << i;
      if (ref[i].face >= 0) {
        ASSERT_NEAR(got[i].t, ref[i].t, 1e-5 * (1.0 + ref[i].t));
      }
    }
  }
}

TEST(RayCaster, SkipOffsetMatchesTheFilterOnFaceCentroidRays) {
  // Rays from face centroids into a torus (the SDF's rays): starting them 1e-5 diagonals
  // along, with no filter, hits what the filter's exact skip hits, on every path.
  const TriMesh mesh = torus(1.0, 0.4, 32, 16);
  const Topology topo = build_topology(mesh);
  const RayCaster exact(mesh);
  RayCasterOptions options;
  options.skip_offset = 1e-5;
  const RayCaster offset(mesh, options);
  const std::vector<CasterRay> rays = centroid_rays(mesh, topo, 3, 4, 0.25);
  std::vector<CasterHit> ref(rays.size()), got(rays.size());
  exact.intersect(rays.data(), rays.size(), ref.data(), Facing::kFirstHitInside);
  size_t hits = 0;
  for (RayPacket p : {RayPacket::kSingle, RayPacket::k8, RayPacket::kStream}) {
    offset.intersect(rays.data(), rays.size(), got.data(), Facing::kFirstHitInside, p);
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_EQ(got[i].face, ref[i].face) << "ray " << i;
      ASSERT_NE(got[i].face, rays[i].skip_face);
      if (ref[i].face >= 0) {
        ASSERT_NEAR(got[i].t, ref[i].t, 1e-5 * (1.0 + ref[i].t));
        ++hits;
      }
    }
  }
  EXPECT_GT(hits, rays.size());  // most rays hit the far side of the tube
  // A ray with no face to skip starts at 0, and kInsideOnly needs the filter.
  CasterRay from_inside;
  from_inside.origin = Vec3(1.0, 0.0, 0.0);
  from_inside.direction = Vec3(1.0, 0.0, 0.0);
  CasterHit hit;
  offset.intersect(&from_inside, 1, &hit, Facing::kAny);
  EXPECT_NEAR(hit.t, 0.4, 0.02);
  EXPECT_THROW(offset.intersect(&from_inside, 1, &hit, Facing::kInsideOnly),
               std::invalid_argument);
  options.skip_offset = -1.0;
  EXPECT_THROW(RayCaster(mesh, options), std::invalid_argument);
}

}  // namespace
}  // namespace cefm
