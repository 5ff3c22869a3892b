// Cuts along closed concave creases (method/creases.h), on surfaces of revolution whose parts
// meet at known creases: a shaft with a collar, a pedestal table (foot, column, top), a
// hemisphere on a disc, and a smooth dumbbell whose neck is no crease. Expected regions and
// areas come from the profiles: a lathe quad is a planar isosceles trapezoid.
#include "method/creases.h"
#include "method/refine.h"

#include <cefm/cefm.h>

#include "api/mesh_data.h"
#include "core/topology.h"
#include "testing/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <vector>

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSegments = 48;
using P = Eigen::Vector2d;

// The shaft meets the collar's two annuli at concave 90-degree rings; the table's column meets
// its foot and its top at concave rings (testing/shapes.h).
const std::vector<P> kCollar = collar_profile();
const std::vector<P> kTable = table_profile();

// A disc of radius 1, z in [0, 0.5], and a hemisphere of radius 0.5 on its top face.
std::vector<P> dome_profile() {
  std::vector<P> p{{1.0, 0.0}, {1.0, 0.5}, {0.5, 0.5}};
  for (int i = 1; i <= 16; ++i) {
    const double a = 0.5 * kPi * i / 16.0;
    p.emplace_back(i == 16 ? 0.0 : 0.5 * std::cos(a), 0.5 + 0.5 * std::sin(a));
  }
  return p;
}

// Radius 0.45 + 0.2 cos(pi z) over z in [0, 2]: two bulges and a smooth neck.
std::vector<P> dumbbell_profile() {
  std::vector<P> p;
  for (int i = 0; i <= 40; ++i) {
    const double z = 2.0 * i / 40.0;
    p.emplace_back(0.45 + 0.2 * std::cos(kPi * z), z);
  }
  return p;
}

TriMesh lathe_of(const std::vector<P>& profile) { return lathe(profile, kSegments, 0.05); }

// Area of the lathe surface between profile points a and b (kSegments trapezoids), or of a
// flat cap when one radius is 0.
double band_area(const P& a, const P& b) {
  const double half = kPi / kSegments;
  const double chords = std::sin(half) * (a.x() + b.x());  // (c_a + c_b) / 2
  const double height = std::hypot(b.y() - a.y(), (b.x() - a.x()) * std::cos(half));
  return kSegments * chords * height;
}
double cap_area(double r) { return 0.5 * kSegments * r * r * std::sin(2 * kPi / kSegments); }

Vec3 centroid(const TriMesh& m, int32_t f) {
  const Tri& t = m.triangle(f);
  return (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0;
}

// Faces grouped by `side` of their centroid; the groups' areas.
std::map<int, double> areas_by(const TriMesh& m, const Topology& topo,
                               const std::function<int(const Vec3&)>& side) {
  std::map<int, double> out;
  for (int32_t f = 0; f < m.num_faces(); ++f) out[side(centroid(m, f))] += topo.face_areas[f];
  return out;
}

// True when faces of one label all have the same `side` and faces of different sides never
// share a label: labels refine the partition by `side`, or equal it with `exact`.
bool labels_follow(const TriMesh& m, const std::vector<int32_t>& labels,
                   const std::function<int(const Vec3&)>& side, bool exact) {
  std::map<int32_t, int> side_of_label;
  std::map<int, std::set<int32_t>> labels_of_side;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const int s = side(centroid(m, f));
    const auto [it, inserted] = side_of_label.emplace(labels[static_cast<size_t>(f)], s);
    if (!inserted && it->second != s) return false;
    labels_of_side[s].insert(labels[static_cast<size_t>(f)]);
  }
  if (!exact) return true;
  for (const auto& [s, ls] : labels_of_side)
    if (ls.size() != 1) return false;
  return true;
}

// Label 0 below height z (by face centroid), 1 above.
std::vector<int32_t> split_at_height(const TriMesh& m, double z) {
  std::vector<int32_t> labels(static_cast<size_t>(m.num_faces()));
  for (int32_t f = 0; f < m.num_faces(); ++f) labels[f] = centroid(m, f).z() < z ? 0 : 1;
  return labels;
}

int collar_side(const Vec3& c) { return collar_part(c); }
int table_side(const Vec3& c) { return table_part(c); }
int dome_side(const Vec3& c) {
  return c.z() > 0.5 + 1e-9 ? 1 : 0;  // the annulus at z = 0.5 belongs to the disc
}

// Each face's own concavity (radius 0): the largest concave angle of its edges.
std::vector<double> own_concavity(const TriMesh& m, const Topology& topo) {
  ConcavityParams own;
  own.radius = 0.0;
  return surface_at_scale(m, topo, own).face_concavity;
}

TEST(Creases, CreaseFacesLineTheConcaveRings) {
  const TriMesh m = lathe_of(kCollar);
  const Topology topo = build_topology(m);
  const std::vector<uint8_t> crease = crease_faces(topo, own_concavity(m, topo), CreaseParams{});
  // With each face's own edges read, the crease faces are those with an edge on one of the two
  // concave rings (r = 0.3 at z = 1 and z = 1.3): one row of the shaft and one of the annulus
  // at each.
  int count = 0;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    bool on_ring = false;
    for (int32_t e : topo.face_edges[static_cast<size_t>(f)]) {
      bool both = true;
      for (int32_t v : topo.edge_vertices[static_cast<size_t>(e)]) {
        const Vec3& p = m.position(v);
        both = both && std::abs(std::hypot(p.x(), p.y()) - 0.3) < 1e-12 &&
               (std::abs(p.z() - 1.0) < 1e-12 || std::abs(p.z() - 1.3) < 1e-12);
      }
      on_ring = on_ring || both;
    }
    EXPECT_EQ(crease[static_cast<size_t>(f)] != 0, on_ring) << f;
    count += crease[static_cast<size_t>(f)];
  }
  EXPECT_EQ(count, 4 * kSegments);
}

TEST(Creases, CollarRegionsHaveTheProfilesAreas) {
  const TriMesh m = lathe_of(kCollar);
  const Topology topo = build_topology(m);
  const std::vector<int32_t> regions =
      crease_regions(topo, own_concavity(m, topo), CreaseParams{});
  EXPECT_EQ(*std::max_element(regions.begin(), regions.end()), 2);
  EXPECT_TRUE(labels_follow(m, regions, collar_side, true));
  const std::map<int, double> area = areas_by(m, topo, collar_side);
  const P& a = kCollar[0];
  EXPECT_NEAR(area.at(0), cap_area(0.3) + band_area(a, kCollar[1]), 1e-9);
  EXPECT_NEAR(area.at(1),
              band_area(kCollar[1], kCollar[2]) + band_area(kCollar[2], kCollar[3]) +
                  band_area(kCollar[3], kCollar[4]),
              1e-9);
  EXPECT_NEAR(area.at(2), band_area(kCollar[4], kCollar[5]) + cap_area(0.3), 1e-9);
}

TEST(Creases, TableAndDomeRegions) {
  for (const auto& [profile, side, count] :
       {std::make_tuple(kTable, &table_side, 3), std::make_tuple(dome_profile(), &dome_side, 2)}) {
    const TriMesh m = lathe_of(profile);
    const Topology topo = build_topology(m);
    const std::vector<int32_t> regions =
        crease_regions(topo, own_concavity(m, topo), CreaseParams{});
    EXPECT_EQ(*std::max_element(regions.begin(), regions.end()) + 1, count);
    EXPECT_TRUE(labels_follow(m, regions, side, true));
  }
}

TEST(Creases, SmoothNeckAndOpenCreasesCutNothing) {
  // The dumbbell's neck bends each edge by about 6 degrees: concave, never a crease.
  const TriMesh dumbbell = lathe_of(dumbbell_profile());
  const Topology dt = build_topology(dumbbell);
  const std::vector<int32_t> r = crease_regions(dt, own_concavity(dumbbell, dt), CreaseParams{});
  EXPECT_EQ(*std::max_element(r.begin(), r.end()), 0);
  // An L-shaped prism's concave edge runs from one cap to the other: it does not close.
  const TriMesh l_prism = l_solid(4);
  const Topology lt = build_topology(l_prism);
  const std::vector<int32_t> l = crease_regions(lt, own_concavity(l_prism, lt), CreaseParams{});
  EXPECT_EQ(*std::max_element(l.begin(), l.end()), 0);
}

TEST(Creases, HysteresisClosesASoftenedCrease) {
  // The collar's lower ring softened to 20 degrees over a sector of 40 degrees: the strong
  // test alone leaves a gap there, the weak test next to the rest of the ring closes it.
  const TriMesh m = lathe_of(kCollar);
  const Topology topo = build_topology(m);
  std::vector<double> concavity = own_concavity(m, topo);
  int softened = 0;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Vec3 c = centroid(m, f);
    const bool lower_ring = std::abs(c.z() - 1.0) < 0.05 && std::hypot(c.x(), c.y()) < 0.35;
    if (lower_ring && concavity[static_cast<size_t>(f)] > 0.5 &&
        std::abs(std::atan2(c.y(), c.x())) < 20.0 * kPi / 180.0) {
      concavity[static_cast<size_t>(f)] = 20.0 * kPi / 180.0;
      ++softened;
    }
  }
  ASSERT_GT(softened, 0);
  CreaseParams strong_only;
  strong_only.weak_angle_deg = strong_only.angle_deg;  // 30: no hysteresis
  CreaseParams hysteresis;
  hysteresis.weak_angle_deg = 15.0;
  const std::vector<int32_t> a = crease_regions(topo, concavity, strong_only);
  const std::vector<int32_t> b = crease_regions(topo, concavity, hysteresis);
  EXPECT_EQ(*std::max_element(a.begin(), a.end()) + 1, 2);  // the lower ring leaks
  EXPECT_EQ(*std::max_element(b.begin(), b.end()) + 1, 3);
  // Softened below the weak angle too, the gap stays open.
  for (double& x : concavity) {
    if (std::abs(x - 20.0 * kPi / 180.0) < 1e-12) x = 10.0 * kPi / 180.0;
  }
  const std::vector<int32_t> c = crease_regions(topo, concavity, hysteresis);
  EXPECT_EQ(*std::max_element(c.begin(), c.end()) + 1, 2);
}

TEST(Creases, BoundariesBesideACreaseMoveOntoIt) {
  const TriMesh m = lathe_of(kCollar);
  const Topology topo = build_topology(m);
  CreaseParams params;
  params.min_piece_fraction = 0.03;
  // Two parts split at z = 0.9: a band of shaft below the collar's crease is on the collar's
  // side, and the collar and the upper shaft are one part.
  const std::vector<int32_t> labels = split_at_height(m, 0.9);
  const std::vector<int32_t> out =
      split_at_creases(topo, labels, crease_regions(topo, own_concavity(m, topo), params), params);
  // The 0.1-high band (2.6% of the area) is below min_piece_fraction: it joins the lower
  // shaft's piece of its own region, not the collar across the crease.
  EXPECT_TRUE(labels_follow(m, out, collar_side, true));
  EXPECT_EQ(*std::max_element(out.begin(), out.end()), 2);
  // With slivers kept, the cut only refines the labels and the regions.
  params.min_piece_fraction = 0.0;
  const std::vector<int32_t> kept =
      split_at_creases(topo, labels, crease_regions(topo, own_concavity(m, topo), params), params);
  EXPECT_EQ(*std::max_element(kept.begin(), kept.end()), 3);
  EXPECT_TRUE(labels_follow(m, kept, collar_side, false));
  EXPECT_THROW(split_at_creases(topo, std::vector<int32_t>(3, 0), labels, params),
               std::invalid_argument);
}

// RefineParams::band_width for a band `width` wide in mesh units.
double band_of(const Topology& topo, double width) { return width / std::sqrt(topo.total_area); }

// Boundary refinement (method/refine.h): a boundary a few rows below the collar's crease
// moves onto it, since cutting the concave ring costs about a hundredth of cutting the
// shaft's flat rows; every face away from the band keeps its part.
TEST(Refine, BoundaryBesideACreaseMovesOntoIt) {
  const TriMesh m = lathe_of(kCollar);
  const Topology topo = build_topology(m);
  const std::vector<int32_t> labels = split_at_height(m, 0.9);
  RefineParams params;
  params.band_rings = 0;  // the geodesic band
  params.band_width = band_of(topo, 0.2);
  const std::vector<int32_t> out = refine_boundaries(m, topo, own_angles(topo), labels, params);
  EXPECT_TRUE(labels_follow(m, out, [](const Vec3& c) { return collar_side(c) == 0 ? 0 : 1; },
                            true));
  EXPECT_EQ(*std::max_element(out.begin(), out.end()), 1);
  // A band 0.05 wide cannot reach the crease 0.1 away: the labels stay.
  params.band_width = band_of(topo, 0.05);
  EXPECT_EQ(refine_boundaries(m, topo, own_angles(topo), labels, params), labels);
  EXPECT_THROW(refine_boundaries(m, topo, own_angles(topo), std::vector<int32_t>(3, 0), params),
               std::invalid_argument);
  params.band_width = 0.0;
  EXPECT_THROW(refine_boundaries(m, topo, own_angles(topo), labels, params), std::invalid_argument);
  // Counted in face rings, as on a surface read at its own edges: one ring cannot reach the
  // crease either, the default eight do.
  params.band_rings = 1;
  EXPECT_EQ(refine_boundaries(m, topo, own_angles(topo), labels, params), labels);
  params.band_rings = 8;
  EXPECT_TRUE(labels_follow(m, refine_boundaries(m, topo, own_angles(topo), labels, params),
                            [](const Vec3& c) { return collar_side(c) == 0 ? 0 : 1; }, true));
  params.band_rings = -1;
  EXPECT_THROW(refine_boundaries(m, topo, own_angles(topo), labels, params), std::invalid_argument);
}

// A part the band covers whole keeps its core: a ring of the collar's outer wall two rows
// high (z in [1.1, 1.2), no crease at its edges) would cost the cut nothing to delete, and
// deleting it would save both its boundaries.
TEST(Refine, APartInsideTheBandKeepsItsCore) {
  const TriMesh m = lathe_of(kCollar);
  const Topology topo = build_topology(m);
  std::vector<int32_t> labels = split_at_height(m, 1.1);
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Vec3 c = centroid(m, f);
    if (c.z() > 1.1 && c.z() < 1.2 && std::hypot(c.x(), c.y()) > 0.59) labels[f] = 2;
  }
  RefineParams params;
  params.min_piece_area_fraction = 0.0;
  const std::vector<int32_t> out = refine_boundaries(m, topo, own_angles(topo), labels, params);
  EXPECT_EQ(*std::max_element(out.begin(), out.end()), 2);
  // The ring's middle (its faces farthest from both edges) keeps one label of its own, apart
  // from the shaft's below and above, which the band does not reach.
  std::set<int32_t> middle, below, above;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Vec3 c = centroid(m, f);
    const int32_t l = out[static_cast<size_t>(f)];
    if (std::abs(c.z() - 1.15) < 0.02 && std::hypot(c.x(), c.y()) > 0.59) middle.insert(l);
    if (c.z() < 0.8) below.insert(l);
    if (c.z() > 1.6) above.insert(l);
  }
  ASSERT_EQ(middle.size(), 1u);
  ASSERT_EQ(below.size(), 1u);
  ASSERT_EQ(above.size(), 1u);
  EXPECT_EQ((std::set<int32_t>{*middle.begin(), *below.begin(), *above.begin()}).size(), 3u);
}

// Without a crease the cut follows the shortest and most concave loop: a boundary on the
// dumbbell's flank, three rows from the neck (z = 0.85, radius 0.272), moves to one ring of
// the lathe at the neck (z = 1, radius 0.25) or beside it (z = 0.95 bends its rows as much to
// within 2% and is 1% longer: a near tie).
TEST(Refine, BoundaryOnASmoothFlankMovesToTheNeck) {
  const TriMesh m = lathe_of(dumbbell_profile());
  const Topology topo = build_topology(m);
  const std::vector<int32_t> labels = split_at_height(m, 0.85);
  RefineParams params;
  params.band_rings = 0;  // the geodesic band
  params.band_width = band_of(topo, 0.2);
  const std::vector<int32_t> out = refine_boundaries(m, topo, own_angles(topo), labels, params);
  EXPECT_EQ(*std::max_element(out.begin(), out.end()), 1);
  std::set<double> rows;
  int cut = 0;
  for (int32_t e = 0; e < topo.num_edges(); ++e) {
    const auto& ef = topo.edge_faces[static_cast<size_t>(e)];
    if (ef[1] < 0 || out[static_cast<size_t>(ef[0])] == out[static_cast<size_t>(ef[1])]) continue;
    ++cut;
    for (int32_t v : topo.edge_vertices[static_cast<size_t>(e)]) rows.insert(m.position(v).z());
  }
  EXPECT_EQ(cut, kSegments);  // one ring of the lathe's horizontal edges
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_LE(std::abs(*rows.begin() - 1.0), 0.05 + 1e-9);
}

// The whole method: the parts people see are parts, and no part crosses a crease; with the
// defaults, and without the boundary refinement at the merge threshold used without it.
TEST(Creases, SegmentSeparatesPartsMeetingAtCreases) {
  struct Case {
    const char* name;
    std::vector<P> profile;
    int (*side)(const Vec3&);
  };
  Params unrefined;
  unrefined.refine.enabled = false;
  unrefined.merge.max_concave_fraction = 0.18;
  for (const Params& params : {Params{}, unrefined}) {
    for (const Case& c : {Case{"collar", kCollar, collar_side}, Case{"table", kTable, table_side},
                          Case{"dome", dome_profile(), dome_side}}) {
      const TriMesh m = lathe_of(c.profile);
      const Segmentation s = segment(detail::to_mesh(m, c.name), params);
      const bool refine = params.refine.enabled;
      EXPECT_TRUE(labels_follow(m, s.labels, c.side, false)) << c.name << " refine " << refine;
      std::set<int> sides;
      for (int32_t f = 0; f < m.num_faces(); ++f) sides.insert(c.side(centroid(m, f)));
      EXPECT_GE(s.num_parts, static_cast<int32_t>(sides.size())) << c.name << " " << refine;
    }
  }
}

}  // namespace
}  // namespace cefm
