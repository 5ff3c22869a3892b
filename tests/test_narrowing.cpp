// Cuts at narrowings (method/narrowing.h) on shapes whose parts are known from their
// construction: a capsule with a thin neck (two halves), a dumbbell (two balls and the bar
// between them), a hand of square fingers on a flat palm (palm, four fingers, thumb), each at
// two resolutions; a flat fin on a round body, cut by its bulk (width times thickness); and
// shapes with no narrowing (a capsule, a sphere, a cone, a torus), which stay whole, with
// and without their thickness. Which face belongs to which part comes from its position
// alone; faces within a short distance of a junction may go either way and are not asked
// about.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "api/mesh_data.h"
#include "core/topology.h"
#include "method/merge.h"
#include "method/narrowing.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;
using P = Eigen::Vector2d;

NarrowingParams on() {
  NarrowingParams p;
  p.enabled = true;
  return p;
}

NarrowingCuts cuts_of(const TriMesh& mesh, const NarrowingParams& params = on()) {
  const Topology topo = build_topology(mesh);
  return cut_at_narrowings(mesh, topo, std::vector<int32_t>(mesh.num_faces(), 0), params);
}

// Every face whose centroid `region` names (>= 0) must carry the label of its region, and the
// regions' labels must differ; faces named -1 are not asked about.
void expect_regions(const TriMesh& mesh, const NarrowingCuts& cuts, int regions,
                    const std::function<int(const Vec3&)>& region) {
  std::vector<std::set<int32_t>> labels(static_cast<size_t>(regions));
  std::vector<int> faces(static_cast<size_t>(regions), 0);
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Tri& t = mesh.triangle(f);
    const Vec3 c = (mesh.position(t[0]) + mesh.position(t[1]) + mesh.position(t[2])) / 3.0;
    const int r = region(c);
    if (r < 0) continue;
    labels[static_cast<size_t>(r)].insert(cuts.labels[static_cast<size_t>(f)]);
    ++faces[static_cast<size_t>(r)];
  }
  std::set<int32_t> all;
  for (int r = 0; r < regions; ++r) {
    ASSERT_GT(faces[static_cast<size_t>(r)], 0) << "region " << r;
    ASSERT_EQ(labels[static_cast<size_t>(r)].size(), 1u) << "region " << r << " is split";
    all.insert(*labels[static_cast<size_t>(r)].begin());
  }
  EXPECT_EQ(all.size(), static_cast<size_t>(regions)) << "two regions share a part";
  EXPECT_EQ(cuts.num_labels, regions);
  EXPECT_EQ(cuts.cuts, regions - 1);
}

// A capsule of radius 1 (hemispherical ends, axis z in [0, 6]) whose radius dips to `neck`
// at z = 3 (a Gaussian dip of width 0.3).
std::vector<P> capsule_profile(double neck, double dip = 0.3) {
  std::vector<P> p;
  for (int i = 0; i <= 16; ++i) {  // the lower hemisphere, from the pole
    const double a = 0.5 * kPi * i / 16.0;
    p.emplace_back(std::sin(a), 1.0 - std::cos(a));
  }
  for (int i = 1; i <= 80; ++i) {
    const double z = 1.0 + 4.0 * i / 80.0;
    p.emplace_back(1.0 - (1.0 - neck) * std::exp(-std::pow((z - 3.0) / dip, 2.0)), z);
  }
  for (int i = 1; i <= 16; ++i) {
    const double a = 0.5 * kPi * i / 16.0;
    p.emplace_back(i == 16 ? 0.0 : std::cos(a), 5.0 + std::sin(a));
  }
  return p;
}

// Two balls of radius 1 (centres z = 1 and z = 4.5) joined by a bar of radius 0.25.
std::vector<P> dumbbell_profile() {
  const double r = 0.25, zc = std::sqrt(1.0 - r * r);
  std::vector<P> p;
  const double a0 = std::acos(zc);  // angle from the lower pole where the bar starts
  for (int i = 0; i <= 24; ++i) {
    const double a = (kPi - a0) * i / 24.0;
    p.emplace_back(std::sin(a), 1.0 - std::cos(a));
  }
  for (int i = 1; i < 12; ++i) p.emplace_back(r, 1.0 + zc + (2.5 - 2.0 * zc) * i / 12.0);
  for (int i = 0; i <= 24; ++i) {
    const double a = a0 + (kPi - a0) * i / 24.0;
    p.emplace_back(i == 24 ? 0.0 : std::sin(a), 4.5 - std::cos(a));
  }
  return p;
}

// The surface of a union of unit cubes, each face cut into s x s squares (two triangles
// each), outward normals. The cells never touch along an edge or at a corner alone.
TriMesh voxels(const std::set<std::array<int, 3>>& cells, int s) {
  std::map<std::array<int, 3>, int32_t> index;
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  auto vertex = [&](const std::array<int, 3>& q) {
    const auto [it, added] = index.emplace(q, static_cast<int32_t>(positions.size()));
    if (added) positions.emplace_back(q[0] / double(s), q[1] / double(s), q[2] / double(s));
    return it->second;
  };
  for (const auto& c : cells) {
    for (int a = 0; a < 3; ++a) {
      for (int sign : {-1, 1}) {
        std::array<int, 3> n = c;
        n[static_cast<size_t>(a)] += sign;
        if (cells.count(n)) continue;
        const int u = (a + 1) % 3, v = (a + 2) % 3;
        for (int i = 0; i < s; ++i) {
          for (int j = 0; j < s; ++j) {
            std::array<std::array<int, 3>, 4> q;
            const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
            for (int k = 0; k < 4; ++k) {
              std::array<int, 3>& x = q[static_cast<size_t>(k)];
              x[static_cast<size_t>(a)] = (c[static_cast<size_t>(a)] + (sign > 0 ? 1 : 0)) * s;
              x[static_cast<size_t>(u)] = c[static_cast<size_t>(u)] * s + i + du[k];
              x[static_cast<size_t>(v)] = c[static_cast<size_t>(v)] * s + j + dv[k];
            }
            std::array<int32_t, 4> id;
            for (int k = 0; k < 4; ++k)
              id[static_cast<size_t>(k)] = vertex(q[static_cast<size_t>(k)]);
            if (sign > 0) {
              triangles.push_back({id[0], id[1], id[2]});
              triangles.push_back({id[0], id[2], id[3]});
            } else {
              triangles.push_back({id[0], id[2], id[1]});
              triangles.push_back({id[0], id[3], id[2]});
            }
          }
        }
      }
    }
  }
  return TriMesh(std::move(positions), std::move(triangles));
}

// A palm of 11 x 2 x 10 cells, four fingers of 2 x 2 x 6 on its top (x in [0, 2), [3, 5),
// [6, 8), [9, 11), z in [10, 16)) and a thumb of 6 x 2 x 2 on its side (x in [11, 17), z in
// [2, 4)).
std::set<std::array<int, 3>> hand_cells() {
  std::set<std::array<int, 3>> cells;
  auto block = [&](int x0, int x1, int z0, int z1) {
    for (int x = x0; x < x1; ++x) {
      for (int y = 0; y < 2; ++y) {
        for (int z = z0; z < z1; ++z) cells.insert({x, y, z});
      }
    }
  };
  block(0, 11, 0, 10);
  for (int x0 : {0, 3, 6, 9}) block(x0, x0 + 2, 10, 16);
  block(11, 17, 2, 4);
  return cells;
}

class AtResolution : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Narrowing, AtResolution, ::testing::Values(1, 3));

TEST_P(AtResolution, CapsuleIsCutAtItsNeck) {
  const TriMesh mesh = lathe(capsule_profile(0.4), 32 * GetParam(), 0.12 / GetParam());
  const NarrowingCuts cuts = cuts_of(mesh);
  expect_regions(mesh, cuts, 2, [](const Vec3& c) {
    return c.z() < 2.7 ? 0 : c.z() > 3.3 ? 1 : -1;
  });
}

TEST_P(AtResolution, DumbbellIsCutIntoBallsAndBar) {
  const TriMesh mesh = lathe(dumbbell_profile(), 32 * GetParam(), 0.12 / GetParam());
  const NarrowingCuts cuts = cuts_of(mesh);
  // The bar runs from z = 1.97 to 3.53; a cut may sit within a bar radius of either end.
  expect_regions(mesh, cuts, 3, [](const Vec3& c) {
    return c.z() < 1.7 ? 0 : (c.z() > 2.25 && c.z() < 3.25) ? 1 : c.z() > 3.8 ? 2 : -1;
  });
}

TEST_P(AtResolution, HandIsCutIntoPalmFingersAndThumb) {
  const TriMesh mesh = voxels(hand_cells(), 2 * GetParam());
  const NarrowingCuts cuts = cuts_of(mesh);
  // A cut may sit within a finger's width (2) of its base: the corner finger's side runs on
  // into the palm's side without a bend.
  expect_regions(mesh, cuts, 6, [](const Vec3& c) {
    if (c.z() > 12.0) return static_cast<int>(c.x() / 3.0) + 1;  // fingers 1..4
    if (c.x() > 13.0) return 5;                                  // the thumb
    if (c.z() < 8.0 && c.x() < 9.0) return 0;                    // the palm
    return -1;
  });
}

TEST_P(AtResolution, ShapesWithoutNarrowingStayWhole) {
  const int k = GetParam();
  std::vector<P> cone{{1.0, 0.0}, {0.0, 4.0}};
  const std::vector<TriMesh> shapes{
      lathe(capsule_profile(1.0), 32 * k, 0.12 / k),  // no dip
      icosphere(2 + k),
      lathe(cone, 32 * k, 0.1 / k),
      torus(2.0, 0.5, 32 * k, 12 * k),
  };
  for (size_t i = 0; i < shapes.size(); ++i) {
    const NarrowingCuts cuts = cuts_of(shapes[i]);
    EXPECT_EQ(cuts.num_labels, 1) << "shape " << i;
    EXPECT_EQ(cuts.cuts, 0) << "shape " << i;
  }
}

// Given their thickness (the diameter of the cross-section at the face's height, which a
// round part's SDF reads), the same shapes still stay whole: a round part's bulk grows as its
// width squared, and the protrusion test keeps the poles and the cone's tip.
TEST_P(AtResolution, RoundShapesStayWholeWithTheirThickness) {
  const int k = GetParam();
  // A unit circle's half-chord at height dz from its centre.
  auto circle = [](double dz) { return std::sqrt(std::max(0.0, 1.0 - dz * dz)); };
  struct Shape {
    TriMesh mesh;
    std::function<double(const Vec3&)> radius;  // of the cross-section at the centroid
  };
  std::vector<P> cone{{1.0, 0.0}, {0.0, 4.0}};
  const std::vector<Shape> shapes{
      {lathe(capsule_profile(1.0), 32 * k, 0.12 / k),
       [&](const Vec3& c) {
         return c.z() < 1.0 ? circle(1.0 - c.z()) : c.z() > 5.0 ? circle(c.z() - 5.0) : 1.0;
       }},
      {icosphere(2 + k), [&](const Vec3& c) { return circle(c.z()); }},
      {lathe(cone, 32 * k, 0.1 / k), [](const Vec3& c) { return 1.0 - c.z() / 4.0; }},
      {torus(2.0, 0.5, 32 * k, 12 * k), [](const Vec3&) { return 0.5; }},
  };
  for (size_t i = 0; i < shapes.size(); ++i) {
    const TriMesh& m = shapes[i].mesh;
    const Topology topo = build_topology(m);
    std::vector<double> thickness(static_cast<size_t>(m.num_faces()));
    for (int32_t f = 0; f < m.num_faces(); ++f) {
      thickness[static_cast<size_t>(f)] = 2.0 * shapes[i].radius(topo.face_centroids[f]);
    }
    const NarrowingCuts cuts =
        cut_at_narrowings(m, topo, std::vector<int32_t>(m.num_faces(), 0), on(), 0.0, thickness);
    EXPECT_EQ(cuts.num_labels, 1) << "shape " << i;
    EXPECT_EQ(cuts.cuts, 0) << "shape " << i;
  }
}

// A body (x in [0, 12), a 4 x 4 cross-section, thickness 4) ending in a flat fin (x in
// [12, 28), 6 wide across the body's 4, 1 thick). The fin's level sets are almost as long as
// the body's (14 against 16): widths alone see no narrowing. Its bulk is 14 against the
// body's 64: the fin is cut off near its root, and only with the thickness.
TEST_P(AtResolution, FlatFinIsCutByItsBulk) {
  std::set<std::array<int, 3>> cells;
  for (int x = 0; x < 28; ++x) {
    for (int y = -1; y < 5; ++y) {
      for (int z = 0; z < 4; ++z) {
        const bool body = x < 12 && y >= 0 && y < 4;
        const bool fin = x >= 12 && z == 1;
        if (body || fin) cells.insert({x, y, z});
      }
    }
  }
  const TriMesh mesh = voxels(cells, GetParam());
  const Topology topo = build_topology(mesh);
  std::vector<double> thickness(static_cast<size_t>(mesh.num_faces()));
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    thickness[static_cast<size_t>(f)] = topo.face_centroids[f].x() <= 12.0 ? 4.0 : 1.0;
  }
  const std::vector<int32_t> one(static_cast<size_t>(mesh.num_faces()), 0);
  const NarrowingCuts cuts = cut_at_narrowings(mesh, topo, one, on(), 0.0, thickness);
  // The cut may sit within two fin thicknesses of the root.
  expect_regions(mesh, cuts, 2, [](const Vec3& c) {
    return c.x() < 11.0 ? 0 : c.x() > 14.0 ? 1 : -1;
  });
  EXPECT_EQ(cut_at_narrowings(mesh, topo, one, on()).cuts, 0);  // widths alone
  NarrowingParams widths = on();
  widths.thickness_jump = 0.0;
  EXPECT_EQ(cut_at_narrowings(mesh, topo, one, widths, 0.0, thickness).cuts, 0);
  EXPECT_THROW(cut_at_narrowings(mesh, topo, one, on(), 0.0, std::vector<double>(3, 1.0)),
               std::invalid_argument);
}

// The cut edges are exactly the edges between faces the cut put in different parts, and a
// disabled pass changes nothing.
TEST(Narrowing, CutEdgesSeparateThePartsAndOffIsIdentity) {
  const TriMesh mesh = lathe(dumbbell_profile(), 48, 0.08);
  const Topology topo = build_topology(mesh);
  const NarrowingCuts cuts =
      cut_at_narrowings(mesh, topo, std::vector<int32_t>(mesh.num_faces(), 0), on());
  ASSERT_GT(cuts.cuts, 0);
  for (size_t e = 0; e < topo.edge_faces.size(); ++e) {
    const auto [f, g] = topo.edge_faces[e];
    if (f < 0 || g < 0) continue;
    const bool differ = cuts.labels[static_cast<size_t>(f)] != cuts.labels[static_cast<size_t>(g)];
    EXPECT_EQ(cuts.cut_edges[e] == 1, differ) << "edge " << e;
  }
  NarrowingParams off = on();
  off.enabled = false;
  const NarrowingCuts none =
      cut_at_narrowings(mesh, topo, std::vector<int32_t>(mesh.num_faces(), 3), off);
  EXPECT_EQ(none.cuts, 0);
  EXPECT_EQ(none.num_labels, 1);
  // Two labels in, the dumbbell's halves: each is read on its own. Half the bar is a stubby
  // protrusion (p = 1.4 by its profile, a little more where the cut crosses the bar's end).
  NarrowingParams stubby = on();
  stubby.max_protrusion = 2.0;
  std::vector<int32_t> halves(static_cast<size_t>(mesh.num_faces()));
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    halves[static_cast<size_t>(f)] = mesh.position(mesh.triangle(f)[0]).z() < 2.75 ? 0 : 1;
  }
  const NarrowingCuts two = cut_at_narrowings(mesh, topo, halves, stubby);
  EXPECT_EQ(two.num_labels, 4);  // each half: a ball and half the bar
}

TEST(Narrowing, RejectsLabelsThatDoNotMatch) {
  const TriMesh mesh = icosphere(1);
  const Topology topo = build_topology(mesh);
  EXPECT_THROW(cut_at_narrowings(mesh, topo, std::vector<int32_t>(3, 0), on()),
               std::invalid_argument);
  std::vector<int32_t> bad(static_cast<size_t>(mesh.num_faces()), 0);
  bad[4] = -1;
  EXPECT_THROW(cut_at_narrowings(mesh, topo, bad, on()), std::invalid_argument);
}

// The merge's steps after a cut: four old labels, steps (0, 1) and (2, 3) by the threshold,
// then (0, 2). Old label 1 is cut into pieces 0 and 1; new labels in order: 0 (old 0, piece
// 0), 1 (old 1, piece 0), 2 (old 1, piece 1), 3 (old 2, piece 2), 4 (old 3, piece 2). The
// threshold's answer is then {0, 1}, {2}, {3, 4}; the cut undoes next, then the old (0, 2).
TEST(Narrowing, MergeStepsReplayAroundTheCut) {
  BoundaryMerges before;
  before.labels = 4;
  before.input_parts = 4;
  before.steps = {{0, 1, 0.1, MergeStep::Kind::kBoundary, 3},
                  {2, 3, 0.2, MergeStep::Kind::kBoundary, 2},
                  {0, 2, 0.7, MergeStep::Kind::kBoundary, 1}};
  before.default_merges = 2;
  const BoundaryMerges after =
      replay_merges(before, {0, 1, 1, 2, 3}, {0, 0, 1, 2, 2}, {0.0, 1.3, 0.0}, {5.0, 1.0, 4.0});
  ASSERT_EQ(after.steps.size(), 4u);
  EXPECT_EQ(after.default_merges, 2);
  EXPECT_EQ(after.labels, 5);
  const std::vector<std::array<double, 4>> expected{
      {0, 1, 0.1, 4}, {3, 4, 0.2, 3}, {0, 2, 1.3, 2}, {0, 3, 0.7, 1}};
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(after.steps[i].a, expected[i][0]) << "step " << i;
    EXPECT_EQ(after.steps[i].b, expected[i][1]) << "step " << i;
    EXPECT_DOUBLE_EQ(after.steps[i].score, expected[i][2]) << "step " << i;
    EXPECT_EQ(after.steps[i].parts, expected[i][3]) << "step " << i;
  }
  EXPECT_THROW(replay_merges(before, {0, 5}, {0, 0}, {0.0}, {1.0}), std::invalid_argument);
}

// The whole method on the hand, whose fingers meet the palm without a closed concave crease
// (their faces run on into the palm's): with the pass on, the four fingers and the thumb are
// five parts, each whole; off, the threshold's merges join some of them. A part count of one
// still gives one part.
TEST(Narrowing, SegmentSeparatesTheFingers) {
  const TriMesh m = voxels(hand_cells(), 2);
  auto digits = [&m](const Segmentation& s) {
    std::vector<std::set<int32_t>> labels(5);
    for (int32_t f = 0; f < m.num_faces(); ++f) {
      const Tri& t = m.triangle(f);
      const Vec3 c = (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0;
      const int k = c.z() > 12.0 ? static_cast<int>(c.x() / 3.0) : c.x() > 13.0 ? 4 : -1;
      if (k >= 0) labels[static_cast<size_t>(k)].insert(s.labels[static_cast<size_t>(f)]);
    }
    return labels;
  };
  Params params;
  params.narrowing.enabled = true;
  const std::vector<std::set<int32_t>> on = digits(segment(detail::to_mesh(m, "hand"), params));
  std::set<int32_t> distinct;
  for (const std::set<int32_t>& d : on) {
    ASSERT_EQ(d.size(), 1u);
    distinct.insert(*d.begin());
  }
  EXPECT_EQ(distinct.size(), 5u);
  params.narrowing.enabled = false;
  distinct.clear();
  for (const std::set<int32_t>& d : digits(segment(detail::to_mesh(m, "hand"), params))) {
    distinct.insert(d.begin(), d.end());
  }
  EXPECT_LT(distinct.size(), 5u);
  params.narrowing.enabled = true;
  params.merge.parts = 1;
  EXPECT_EQ(segment(detail::to_mesh(m, "hand"), params).num_parts, 1);
}

}  // namespace
}  // namespace cefm
