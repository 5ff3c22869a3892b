// Granularity: the final merge's hierarchy down to one part, cut at any count. On analytic
// shapes whose parts are known: every count is reachable, cuts are nested, the threshold's
// cut is a prefix of the hierarchy, separate pieces join by proximity nearest first, and the
// public API's labels_at equals a run asking for that count.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include "api/mesh_data.h"
#include "core/topology.h"
#include "method/local_depth.h"
#include "method/merge.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

int32_t count_parts(const std::vector<int32_t>& labels) {
  return static_cast<int32_t>(std::set<int32_t>(labels.begin(), labels.end()).size());
}

// Labels 0..m-1 in order of first appearance.
bool numbered_by_first_face(const std::vector<int32_t>& labels) {
  int32_t next = 0;
  for (int32_t l : labels) {
    if (l > next) return false;
    if (l == next) ++next;
  }
  return true;
}

// Every part of `fine` lies inside one part of `coarse`.
bool nested(const std::vector<int32_t>& fine, const std::vector<int32_t>& coarse) {
  std::map<int32_t, int32_t> into;
  for (size_t f = 0; f < fine.size(); ++f) {
    const auto [it, inserted] = into.emplace(fine[f], coarse[f]);
    if (!inserted && it->second != coarse[f]) return false;
  }
  return true;
}

// A mesh and labels cut into `bands` slices along x: the slices of a smooth shape meet
// without a concave crease, so the threshold merges them; pieces far apart share nothing.
struct Labelled {
  TriMesh mesh;
  Topology topo;
  std::vector<int32_t> labels;
  std::vector<double> depth;
};

Labelled banded(TriMesh mesh, int bands) {
  Labelled l{std::move(mesh), Topology{}, {}, {}};
  l.topo = build_topology(l.mesh);
  const auto& box = l.mesh.check().bbox;
  std::vector<int32_t> raw;
  for (int32_t f = 0; f < l.mesh.num_faces(); ++f) {
    const Tri& t = l.mesh.triangle(f);
    const double x =
        (l.mesh.position(t[0]).x() + l.mesh.position(t[1]).x() + l.mesh.position(t[2]).x()) / 3.0;
    const int b = std::min(bands - 1, static_cast<int>((x - box.min.x()) /
                                                         (box.max.x() - box.min.x()) * bands));
    raw.push_back(b);
  }
  // Numbered by first face, as the merge's input is.
  std::map<int32_t, int32_t> number;
  for (int32_t b : raw) number.emplace(b, static_cast<int32_t>(number.size()));
  for (int32_t& b : raw) b = number.at(b);
  l.labels = std::move(raw);
  l.depth = local_depth(l.mesh, l.topo, {});
  return l;
}

MergeResult merge(const Labelled& l, const Params& p) {
  return merge_parts(l.mesh, l.topo, own_angles(l.topo), l.labels, l.depth, p);
}

// Three spheres along x: two close together (gap 0.5), one far away (gap 6).
TriMesh three_spheres() {
  return concatenate({icosphere(3, 1.0), icosphere(3, 1.0, Vec3(2.5, 0, 0)),
                      icosphere(3, 1.0, Vec3(10.5, 0, 0))});
}

TEST(Granularity, TheHierarchyReachesOnePartOneStepAtATime) {
  const Labelled l = banded(three_spheres(), 9);
  const MergeResult r = merge(l, Params{});
  ASSERT_EQ(r.input_parts, count_parts(l.labels));
  ASSERT_EQ(static_cast<int32_t>(r.hierarchy.size()), r.input_parts - 1);
  std::set<int32_t> live;
  for (int32_t i = 0; i < r.input_parts; ++i) live.insert(i);
  int32_t parts = r.input_parts;
  for (const MergeStep& s : r.hierarchy) {
    EXPECT_LT(s.a, s.b);
    EXPECT_TRUE(live.count(s.a) && live.count(s.b)) << s.a << " " << s.b;
    live.erase(s.b);
    EXPECT_EQ(s.parts, --parts);
  }
  EXPECT_EQ(r.merges, r.default_merges);
  EXPECT_EQ(count_parts(r.labels), r.input_parts - r.merges);
}

TEST(Granularity, EveryCountIsExactNestedAndNumberedLikeTheMerge) {
  const Labelled l = banded(three_spheres(), 9);
  const int32_t n = count_parts(l.labels);
  std::vector<int32_t> finer;
  for (int32_t k = n; k >= 1; --k) {
    Params p;
    p.merge.parts = k;
    const MergeResult r = merge(l, p);
    EXPECT_EQ(count_parts(r.labels), k);
    EXPECT_TRUE(numbered_by_first_face(r.labels)) << k;
    EXPECT_TRUE(r.warnings.empty()) << k;
    if (!finer.empty()) {
      EXPECT_TRUE(nested(finer, r.labels)) << k;
    }
    finer = r.labels;
  }
}

TEST(Granularity, TheThresholdsCutIsThePlainAnswer) {
  const Labelled l = banded(cylinder(1.0, 6.0, 32, 24), 6);
  const MergeResult plain = merge(l, Params{});
  Params p;
  p.merge.parts = count_parts(plain.labels);
  EXPECT_EQ(merge(l, p).labels, plain.labels);
  // Only boundary steps before the threshold's cut, each within the threshold, in order.
  for (int i = 0; i < plain.default_merges; ++i) {
    EXPECT_EQ(plain.hierarchy[static_cast<size_t>(i)].kind, MergeStep::Kind::kBoundary);
    EXPECT_LE(plain.hierarchy[static_cast<size_t>(i)].score, Params{}.merge.max_concave_fraction);
  }
}

TEST(Granularity, SeparatePiecesJoinByProximityNearestFirst) {
  const TriMesh m = three_spheres();
  Labelled l = banded(m, 1);
  const int32_t per_sphere = m.num_faces() / 3;  // concatenated in order
  for (int32_t f = 0; f < m.num_faces(); ++f) l.labels[static_cast<size_t>(f)] = f / per_sphere;
  ASSERT_EQ(count_parts(l.labels), 3);
  const MergeResult r = merge(l, Params{});
  ASSERT_EQ(r.hierarchy.size(), 2u);
  EXPECT_EQ(r.default_merges, 0);  // nothing shares a boundary
  for (const MergeStep& s : r.hierarchy) EXPECT_EQ(s.kind, MergeStep::Kind::kProximity);
  // The two close spheres first (labels 0 and 1), then the far one.
  EXPECT_EQ(r.hierarchy[0].a, 0);
  EXPECT_EQ(r.hierarchy[0].b, 1);
  EXPECT_EQ(r.hierarchy[1].a, 0);
  EXPECT_EQ(r.hierarchy[1].b, 2);
  // Score: (vertex gap + the smaller side's bounding-box diagonal) / the mesh's diagonal. The
  // surfaces are 0.5 apart, vertices at least that; a unit sphere's box diagonal is
  // 2 sqrt(3) (its vertices' a bit less); the mesh spans x in [-1, 11.5], y and z in [-1, 1].
  const double size = 2.0 * std::sqrt(3.0);
  const double diagonal = std::sqrt(12.5 * 12.5 + 8.0);
  EXPECT_GE(r.hierarchy[0].score, (0.5 + 0.95 * size) / diagonal);
  EXPECT_LE(r.hierarchy[0].score, (0.6 + size) / diagonal);
  // The far sphere: 6 from the nearer one; the union's box is larger but min() takes the
  // sphere's.
  EXPECT_GE(r.hierarchy[1].score, (6.0 + 0.95 * size) / diagonal);
  EXPECT_LE(r.hierarchy[1].score, (6.1 + size) / diagonal);
  Params p;
  p.merge.max_parts = 1;
  EXPECT_EQ(count_parts(merge(l, p).labels), 1);
  p.merge.max_parts = 2;
  const std::vector<int32_t> two = merge(l, p).labels;
  EXPECT_EQ(count_parts(two), 2);
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    EXPECT_EQ(two[static_cast<size_t>(f)], l.labels[static_cast<size_t>(f)] == 2 ? 1 : 0);
  }
}

TEST(Granularity, MinAndMaxClampTheThresholdsCount) {
  const Labelled l = banded(cylinder(1.0, 6.0, 32, 24), 6);
  const int32_t plain = count_parts(merge(l, Params{}).labels);
  ASSERT_LT(plain, 6);
  Params p;
  p.merge.min_parts = plain + 1;
  EXPECT_EQ(count_parts(merge(l, p).labels), plain + 1);
  p.merge.min_parts = 1;  // already met: the plain answer
  EXPECT_EQ(count_parts(merge(l, p).labels), plain);
  p.merge.min_parts = 0;
  p.merge.max_parts = 6;
  EXPECT_EQ(count_parts(merge(l, p).labels), plain);
  // More than the mesh has: all of them, and a warning that says so.
  p.merge.max_parts = 0;
  p.merge.parts = 50;
  const MergeResult all = merge(l, p);
  EXPECT_EQ(count_parts(all.labels), 6);
  ASSERT_EQ(all.warnings.size(), 1u);
  EXPECT_NE(all.warnings[0].find("only 6"), std::string::npos) << all.warnings[0];
}

TEST(Granularity, ConvexUnionRejectionsAreReconsideredBeyondTheThreshold) {
  const Labelled l = banded(l_solid(4), 6);
  Params p;
  p.merge.require_convex_union = true;
  p.merge.max_concave_fraction = 1.0;  // every boundary qualifies; only C(P) keeps some apart
  const MergeResult r = merge(l, p);
  EXPECT_EQ(static_cast<int32_t>(r.hierarchy.size()), r.input_parts - 1);
  p.merge.parts = 1;
  EXPECT_EQ(count_parts(merge(l, p).labels), 1);
}

TEST(Granularity, DisabledMergeHasNoHierarchy) {
  const Labelled l = banded(three_spheres(), 9);
  Params p;
  p.merge.enabled = false;
  p.merge.parts = 2;
  const MergeResult r = merge(l, p);
  EXPECT_TRUE(r.hierarchy.empty());
  EXPECT_EQ(r.labels, l.labels);
}

TEST(Granularity, ParametersAreChecked) {
  Params p;
  p.merge.min_parts = 5;
  p.merge.max_parts = 3;
  try {
    validate(p);
    FAIL() << "min above max was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kUsage);
    EXPECT_NE(std::string(e.what()).find("merge.min_parts (5)"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("merge.max_parts (3)"), std::string::npos);
  }
  p.merge.min_parts = 0;
  p.merge.parts = 4;
  EXPECT_THROW(validate(p), Error);
  EXPECT_THROW(set_param(p, "merge.parts=-1"), Error);
  EXPECT_THROW(set_param(p, "merge.max_parts=2.5"), Error);
  EXPECT_NO_THROW(set_param(p, "merge.parts=6"));
  EXPECT_EQ(p.merge.parts, 6);
}

// Through the public API: segment() with a count, and labels_at on the default result.
TEST(Granularity, LabelsAtEqualsASegmentationAskingForThatCount) {
  const Mesh mesh = detail::to_mesh(
      concatenate({icosphere(3, 1.0), cylinder(0.3, 2.0, 16, 8),
                   icosphere(2, 0.5, Vec3(4.0, 0, 0))}),
      "pieces");
  const Segmentation plain = segment(mesh);
  ASSERT_GE(plain.premerge_parts, 3);
  EXPECT_EQ(static_cast<int32_t>(plain.merges.size()), plain.premerge_parts - 1);
  EXPECT_EQ(labels_at(plain, plain.num_parts), plain.labels);
  EXPECT_EQ(triangle_labels_at(plain, plain.num_parts), plain.triangle_labels);
  EXPECT_EQ(count_parts(plain.premerge_triangle_labels), plain.premerge_parts);
  EXPECT_EQ(triangle_labels_at(plain, plain.premerge_parts), plain.premerge_triangle_labels);
  for (int32_t k : {1, 2, 3, plain.premerge_parts}) {
    Params p;
    p.merge.parts = k;
    const Segmentation s = segment(mesh, p);
    EXPECT_EQ(s.num_parts, k);
    EXPECT_EQ(s.labels, labels_at(plain, k)) << k;
    EXPECT_EQ(static_cast<int32_t>(s.parts.size()), k);
  }
  EXPECT_THROW(labels_at(plain, 0), Error);
  // The initial stage: no hierarchy, every count gives its labels.
  SegmentOptions initial;
  initial.stage = Stage::kInitial;
  const Segmentation i = segment(mesh, Params{}, initial);
  EXPECT_TRUE(i.merges.empty());
  EXPECT_EQ(labels_at(i, 1), i.labels);
}

}  // namespace
}  // namespace cefm
