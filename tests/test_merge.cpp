// The final merge: parts split across a smooth or convex boundary become one, parts that meet
// at a concave crease stay apart, labels come out 0..m-1 by smallest face, and a second pass
// changes nothing.
#include "method/merge.h"
#include "method/steps.h"

#include "method/local_depth.h"
#include "testing/shapes.h"
#include "core/topology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <vector>

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 centroid(const TriMesh& m, int32_t f) {
  const Tri& t = m.triangle(f);
  return (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0;
}

std::vector<int32_t> label_by(const TriMesh& m, const std::function<int32_t(const Vec3&)>& label) {
  std::vector<int32_t> out(static_cast<size_t>(m.num_faces()));
  for (int32_t f = 0; f < m.num_faces(); ++f) out[static_cast<size_t>(f)] = label(centroid(m, f));
  return out;
}

// A wide cylinder (radius 1, z in [0, 2]) with a narrow one (radius 0.5, z in [2, 4]) on its
// top: the ring where the narrow one meets the annulus z = 2 is a 90-degree concave crease.
TriMesh stepped_cylinder() {
  const TriMesh c = cylinder(1.0, 4.0, 32, 4);
  std::vector<Vec3> p = c.positions();
  for (Vec3& v : p) {
    if (v.z() > 2.5) {
      v.x() *= 0.5;
      v.y() *= 0.5;
    }
    if (std::abs(v.z() - 3.0) < 1e-9) v.z() = 2.0;
  }
  return TriMesh(std::move(p), c.triangles());
}

bool is_narrow(const Vec3& c) { return c.z() > 2.0 + 1e-6; }

Params merge_on(MergeParams::Criterion criterion) {
  Params p;
  p.merge.enabled = true;
  p.merge.criterion = criterion;
  return p;
}

const MergeParams::Criterion kCriteria[] = {MergeParams::Criterion::kConcaveFraction,
                                            MergeParams::Criterion::kLocalDepth,
                                            MergeParams::Criterion::kSignedAngle};

struct Fixture {
  explicit Fixture(TriMesh m)
      : mesh(std::move(m)), topo(build_topology(mesh)), ld(local_depth(mesh, topo, {})) {}
  MergeResult merge(const std::vector<int32_t>& labels, const Params& p) const {
    return merge_parts(mesh, topo, own_angles(topo), labels, ld, p);
  }
  TriMesh mesh;
  Topology topo;
  std::vector<double> ld;
};

int32_t count(const std::vector<int32_t>& labels) {
  return labels.empty() ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
}

// Labels 0..m-1, each first met in increasing order.
void expect_ordered(const std::vector<int32_t>& labels) {
  int32_t next = 0;
  for (int32_t l : labels) {
    ASSERT_LE(l, next);
    if (l == next) ++next;
  }
}

TEST(Merge, HemispheresOfASphereBecomeOne) {
  const Fixture fx(icosphere(3, 1.0));
  const std::vector<int32_t> halves = label_by(fx.mesh, [](const Vec3& c) {
    return c.z() > 0 ? 1 : 0;
  });
  ASSERT_EQ(std::set<int32_t>(halves.begin(), halves.end()).size(), 2u);
  for (auto criterion : kCriteria) {
    const MergeResult r = fx.merge(halves, merge_on(criterion));
    EXPECT_EQ(r.merges, 1) << static_cast<int>(criterion);
    EXPECT_EQ(r.labels, std::vector<int32_t>(halves.size(), 0));
    ASSERT_EQ(r.merged.size(), 1u);
    EXPECT_EQ(r.merged[0], 1);
    EXPECT_NEAR(r.convexity[0].convexity, 1.0, 1e-3);  // the union is the whole sphere
    // With the union's convexity required as well: a sphere is convex.
    Params p = merge_on(criterion);
    p.merge.require_convex_union = true;
    EXPECT_EQ(fx.merge(halves, p).merges, 1);
  }
}

TEST(Merge, DisabledOnlyRenumbers) {
  const Fixture fx(icosphere(2, 1.0));
  const std::vector<int32_t> halves = label_by(fx.mesh, [](const Vec3& c) {
    return c.z() > 0 ? 5 : 2;
  });
  Params p = merge_on(MergeParams::Criterion::kConcaveFraction);
  p.merge.enabled = false;
  const MergeResult r = fx.merge(halves, p);
  EXPECT_EQ(r.merges, 0);
  EXPECT_EQ(count(r.labels), 2);
  expect_ordered(r.labels);
  for (size_t f = 0; f < halves.size(); ++f) {
    EXPECT_EQ(r.labels[f] == r.labels[0], halves[f] == halves[0]);
  }
}

TEST(Merge, ConcaveCreaseKeepsTwoParts) {
  const Fixture fx(stepped_cylinder());
  ASSERT_TRUE(fx.topo.num_components == 1);
  const std::vector<int32_t> two = label_by(fx.mesh, [](const Vec3& c) {
    return is_narrow(c) ? 1 : 0;
  });
  for (auto criterion : kCriteria) {
    const MergeResult r = fx.merge(two, merge_on(criterion));
    EXPECT_EQ(r.merges, 0) << static_cast<int>(criterion);
    EXPECT_EQ(count(r.labels), 2);
    for (size_t f = 0; f < two.size(); ++f) EXPECT_EQ(r.labels[f], two[f]);
  }
}

TEST(Merge, SmoothSplitsMergeButTheCreaseStaysAndLabelsAreOrdered) {
  const Fixture fx(stepped_cylinder());
  // The wide part cut in four around the axis (across smooth walls, flat annulus and flat
  // cap), the narrow part in two by height; labels scrambled.
  const std::vector<int32_t> pieces = label_by(fx.mesh, [](const Vec3& c) {
    if (is_narrow(c)) return c.z() > 3.0 ? 1 : 6;
    return (c.x() > 0 ? 3 : 0) + (c.y() > 0 ? 2 : 4);
  });
  ASSERT_EQ(std::set<int32_t>(pieces.begin(), pieces.end()).size(), 6u);
  for (auto criterion : kCriteria) {
    const MergeResult r = fx.merge(pieces, merge_on(criterion));
    ASSERT_EQ(count(r.labels), 2) << static_cast<int>(criterion);
    EXPECT_EQ(r.merges, 4);
    expect_ordered(r.labels);
    // One part is exactly the narrow cylinder.
    const int32_t narrow = r.labels[static_cast<size_t>(
        std::find_if(pieces.begin(), pieces.end(), [](int32_t l) { return l == 1 || l == 6; }) -
        pieces.begin())];
    for (int32_t f = 0; f < fx.mesh.num_faces(); ++f) {
      EXPECT_EQ(r.labels[static_cast<size_t>(f)] == narrow, is_narrow(centroid(fx.mesh, f)));
    }
    // Every input label maps to the output label of its faces.
    for (size_t f = 0; f < pieces.size(); ++f) {
      EXPECT_EQ(r.part_of[static_cast<size_t>(pieces[f])], r.labels[f]);
    }
  }
}

TEST(Merge, SecondPassChangesNothing) {
  for (const TriMesh& m : {stepped_cylinder(), icosphere(3, 1.0), l_solid(4)}) {
    const Fixture fx(m);
    // Many small pieces: a coarse grid of cells over the face centroids.
    const std::vector<int32_t> cells = label_by(fx.mesh, [](const Vec3& c) {
      const auto cell = [](double x) { return static_cast<int32_t>(std::floor(x * 1.3 + 4.0)); };
      return cell(c.x()) + 10 * cell(c.y()) + 100 * cell(c.z());
    });
    for (auto criterion : kCriteria) {
      const Params p = merge_on(criterion);
      const MergeResult once = fx.merge(cells, p);
      EXPECT_GT(once.merges, 0);
      expect_ordered(once.labels);
      const MergeResult twice = fx.merge(once.labels, p);
      EXPECT_EQ(twice.merges, 0) << static_cast<int>(criterion);
      EXPECT_EQ(twice.labels, once.labels);
    }
  }
}

TEST(Merge, AssembledPartsKeepTheirLogConsistent) {
  const Fixture fx(stepped_cylinder());
  const std::vector<int32_t> pieces = label_by(fx.mesh, [](const Vec3& c) {
    if (is_narrow(c)) return 0;
    return c.x() > 0 ? 1 : 2;
  });
  std::vector<HeuristicPart> finals(3);
  for (int32_t f = 0; f < fx.mesh.num_faces(); ++f) {
    HeuristicPart& p = finals[static_cast<size_t>(pieces[static_cast<size_t>(f)])];
    p.faces.push_back(f);
    p.area += fx.topo.face_areas[static_cast<size_t>(f)];
  }
  for (size_t i = 0; i < finals.size(); ++i) {
    finals[i].depth = static_cast<int>(i) + 1;
    finals[i].convexity = 0.5;
  }
  HeuristicLog log;
  const std::vector<int32_t> labels = assemble_parts(fx.mesh.num_faces(), finals, &log);
  const Params p = merge_on(MergeParams::Criterion::kConcaveFraction);
  const MergeResult result = merge_parts(fx.mesh, fx.topo, own_angles(fx.topo), labels, fx.ld, p);
  const std::vector<int32_t>& merged = result.labels;
  log.parts = steps::join_merged_parts(std::move(log.parts), result);
  ASSERT_EQ(log.parts.size(), 2u);
  ASSERT_EQ(count(merged), 2);
  double total = 0.0;
  for (size_t l = 0; l < log.parts.size(); ++l) {
    const HeuristicPart& part = log.parts[l];
    EXPECT_TRUE(std::is_sorted(part.faces.begin(), part.faces.end()));
    double area = 0.0;
    for (int32_t f : part.faces) {
      EXPECT_EQ(merged[static_cast<size_t>(f)], static_cast<int32_t>(l));
      area += fx.topo.face_areas[static_cast<size_t>(f)];
    }
    EXPECT_NEAR(part.area, area, 1e-9);
    total += part.area;
  }
  EXPECT_NEAR(total, fx.topo.total_area, 1e-9);
  // The wide halves (depths 2 and 3) joined: depth 2, convexity of the whole wide cylinder.
  const size_t a_wide_face =
      static_cast<size_t>(std::find(pieces.begin(), pieces.end(), 1) - pieces.begin());
  const HeuristicPart& wide = log.parts[static_cast<size_t>(merged[a_wide_face])];
  EXPECT_EQ(wide.depth, 2);
  EXPECT_GT(wide.convexity, 0.9);
}

// The granularity that follows the shape (MergeParams::patch_exponent): a boundary's value is
// its concave fraction times (patch_reference / p)^patch_exponent, p = the boundary's length
// over the square root of the smaller side's area. Two lathes whose parts meet along a whole
// 90-degree concave ring (fraction 1): a knob of radius 0.5 and height 2 standing on a
// cylinder of radius 1 (p = pi / sqrt(2 pi + pi / 4) = 1.18, a protrusion), and a recess of
// radius 0.5 and depth 0.2 sunk into its top, whose floor disc is the smaller side (p =
// pi / sqrt(pi / 4) = 2 sqrt(pi) = 3.54, a patch).
struct Lathed {
  TriMesh mesh;
  std::vector<int32_t> labels;  // 1 on the knob or the recess floor, else 0
  double p = 0.0;               // analytic length over sqrt(area)
};

Lathed knob(int segments) {
  Lathed l;
  l.mesh = lathe({{1.0, 0.0}, {1.0, 2.0}, {0.5, 2.0}, {0.5, 4.0}}, segments, 0.1);
  l.labels = label_by(l.mesh, [](const Vec3& c) { return c.z() > 2.0 + 1e-9 ? 1 : 0; });
  l.p = kPi * 0.5 * 2.0 / std::sqrt(2.0 * kPi * 0.5 * 2.0 + kPi * 0.25);
  return l;
}

Lathed recess(int segments) {
  Lathed l;
  l.mesh = lathe({{1.0, 0.0}, {1.0, 2.0}, {0.5, 2.0}, {0.5, 1.8}}, segments, 0.1);
  l.labels = label_by(l.mesh, [](const Vec3& c) {
    return std::abs(c.z() - 1.8) < 1e-9 && std::hypot(c.x(), c.y()) < 0.5 ? 1 : 0;
  });
  l.p = 2.0 * std::sqrt(kPi);
  return l;
}

Params patch_weighted(double exponent) {
  Params p = merge_on(MergeParams::Criterion::kConcaveFraction);
  p.merge.max_concave_fraction = 0.9;  // a full concave ring (1) stays apart unweighted
  p.merge.patch_exponent = exponent;
  p.merge.patch_reference = 2.0;
  return p;
}

TEST(Merge, PatchesMergeWhereProtrusionsStay) {
  for (int segments : {32, 96}) {
    for (const Lathed& l : {knob(segments), recess(segments)}) {
      const Fixture fx(l.mesh);
      ASSERT_EQ(count(l.labels), 2);
      // Unweighted, both boundaries are wholly concave and stay.
      const MergeResult plain = fx.merge(l.labels, patch_weighted(0.0));
      EXPECT_EQ(plain.merges, 0) << segments;
      ASSERT_FALSE(plain.hierarchy.empty());
      EXPECT_NEAR(plain.hierarchy[0].score, 1.0, 1e-12);
      // Weighted: the score is the analytic factor, whatever the tessellation (the polygon's
      // perimeter and area differ from the circle's by under 1% at 32 segments).
      const MergeResult weighted = fx.merge(l.labels, patch_weighted(0.5));
      ASSERT_FALSE(weighted.hierarchy.empty());
      const double expected = std::sqrt(2.0 / l.p);
      EXPECT_NEAR(weighted.hierarchy[0].score, expected, 0.01 * expected) << segments;
      // The recess floor (a patch, 0.75) joins; the knob (a protrusion, 1.30) stays.
      EXPECT_EQ(weighted.merges, l.p > 2.0 ? 1 : 0) << segments << " p " << l.p;
    }
  }
}

TEST(Merge, RejectsMismatchedInput) {
  const Fixture fx(icosphere(1, 1.0));
  const Params p = merge_on(MergeParams::Criterion::kConcaveFraction);
  EXPECT_THROW(fx.merge(std::vector<int32_t>(3, 0), p), std::invalid_argument);
  std::vector<int32_t> bad(static_cast<size_t>(fx.mesh.num_faces()), 0);
  bad[1] = -1;
  EXPECT_THROW(fx.merge(bad, p), std::invalid_argument);
  EXPECT_THROW(merge_parts(fx.mesh, fx.topo, own_angles(fx.topo),
                           std::vector<int32_t>(bad.size(), 0), {}, p),
               std::invalid_argument);
  Params unknown;
  unknown.merge.concave_test = static_cast<MergeParams::ConcaveTest>(7);
  EXPECT_THROW(fx.merge(std::vector<int32_t>(bad.size(), 0), unknown),
               std::invalid_argument);
}

}  // namespace
}  // namespace cefm
