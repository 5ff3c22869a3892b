// Segmentation metrics on small flat meshes whose answers follow from counting by hand.
#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace cefm {
namespace {

// Unit squares [0,w]x[0,h], each split into two triangles; faces are ordered row by row,
// two per square, so face f lies in column (f / 2) % w.
TriMesh unit_grid(int w, int h) {
  std::vector<Vec3> p;
  std::vector<Tri> t;
  for (int j = 0; j <= h; ++j)
    for (int i = 0; i <= w; ++i) p.emplace_back(i, j, 0.0);
  auto id = [w](int i, int j) { return j * (w + 1) + i; };
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return TriMesh(std::move(p), std::move(t));
}

// Label faces by column: label = number of `splits` at or left of the column.
std::vector<int32_t> by_columns(int w, int h, const std::vector<int>& splits) {
  std::vector<int32_t> labels(static_cast<size_t>(2 * w * h));
  for (size_t f = 0; f < labels.size(); ++f) {
    const int col = static_cast<int>(f / 2) % w;
    int32_t l = 0;
    for (int s : splits) l += col >= s ? 1 : 0;
    labels[f] = l;
  }
  return labels;
}

double pairs(double n) { return n * (n - 1.0) / 2.0; }

TEST(Metrics, IdenticalSegmentationsScoreZero) {
  const TriMesh mesh = unit_grid(10, 3);
  const SegmentationEvaluator eval(mesh);
  const auto labels = by_columns(10, 3, {3, 7});
  const SegmentationScores s = eval.compare(labels, labels);
  ASSERT_TRUE(s.cd.has_value());
  EXPECT_EQ(*s.cd, 0.0);
  EXPECT_NEAR(s.hd, 0.0, 1e-12);
  EXPECT_NEAR(s.rm, 0.0, 1e-12);
  EXPECT_NEAR(s.rf, 0.0, 1e-12);
  EXPECT_NEAR(s.ri, 0.0, 1e-12);
  EXPECT_NEAR(s.gce, 0.0, 1e-12);
  EXPECT_NEAR(s.lce, 0.0, 1e-12);
  EXPECT_NEAR(s.gce_faces, 0.0, 1e-12);
  EXPECT_NEAR(s.lce_faces, 0.0, 1e-12);
}

TEST(Metrics, RelabellingDoesNotChangeScores) {
  const TriMesh mesh = unit_grid(10, 3);
  const SegmentationEvaluator eval(mesh);
  const auto seg = by_columns(10, 3, {4});
  const auto ref = by_columns(10, 3, {2, 6});
  std::vector<int32_t> renamed(seg.size());
  for (size_t f = 0; f < seg.size(); ++f) renamed[f] = seg[f] == 0 ? 1000 : -7;
  const SegmentationScores a = eval.compare(seg, ref);
  const SegmentationScores b = eval.compare(renamed, ref);
  ASSERT_TRUE(a.cd && b.cd);
  EXPECT_DOUBLE_EQ(*a.cd, *b.cd);
  EXPECT_DOUBLE_EQ(a.hd, b.hd);
  EXPECT_DOUBLE_EQ(a.ri, b.ri);
  EXPECT_DOUBLE_EQ(a.gce, b.gce);
  EXPECT_DOUBLE_EQ(a.lce, b.lce);
}

// Ten columns; seg splits at x = 4, ref at x = 6. In column units the contingency cells are
// (0,0) = 4, (1,0) = 2, (1,1) = 4.
TEST(Metrics, TwoShiftedCutsMatchHandCounts) {
  const int w = 10, h = 3;
  const TriMesh mesh = unit_grid(w, h);
  const SegmentationEvaluator eval(mesh);
  const SegmentationScores s = eval.compare(by_columns(w, h, {4}), by_columns(w, h, {6}));

  // Hamming: each side's best match leaves 2 of 10 columns uncovered.
  EXPECT_NEAR(s.rm, 0.2, 1e-12);
  EXPECT_NEAR(s.rf, 0.2, 1e-12);
  EXPECT_NEAR(s.hd, 0.2, 1e-12);

  // Consistency: sum E12 = 2(1 - 2/6) + 4(1 - 4/6) = 8/3 = sum E21, over 10 columns;
  // the local minimum is non-zero only in cell (1,0): 2 * (1 - 2/6) = 4/3.
  EXPECT_NEAR(s.gce_faces, 8.0 / 30.0, 1e-12);
  EXPECT_NEAR(s.lce_faces, 4.0 / 30.0, 1e-12);
  EXPECT_NEAR(s.gce, 8.0 / 30.0, 1e-12);  // all triangles have equal area
  EXPECT_NEAR(s.lce, 4.0 / 30.0, 1e-12);

  // Rand: disagreeing pairs, over nFaces * floor((nFaces - 1) / 2) as segEval normalises.
  const double c = 2.0 * h, nf = 2.0 * w * h;
  const double disagree = pairs(4 * c) + pairs(6 * c) + pairs(6 * c) + pairs(4 * c) -
                          2 * (pairs(4 * c) + pairs(2 * c) + pairs(4 * c));
  EXPECT_NEAR(s.ri, disagree / nf / std::floor((nf - 1) / 2), 1e-12);
  EXPECT_NEAR(s.ri, disagree / pairs(nf), 0.05 * s.ri);  // close to the textbook value

  // Cut discrepancy: every cut vertex is 2 edges of length 1 from the other cut.
  double cx = 0, cy = 0, area = 0;
  for (const Tri& t : mesh.triangles()) {
    const Vec3 g = (mesh.position(t[0]) + mesh.position(t[1]) + mesh.position(t[2])) / 3.0;
    cx += 0.5 * g.x();
    cy += 0.5 * g.y();
    area += 0.5;
  }
  cx /= area;
  cy /= area;
  double radius = 0;
  for (const Tri& t : mesh.triangles()) {
    const Vec3 g = (mesh.position(t[0]) + mesh.position(t[1]) + mesh.position(t[2])) / 3.0;
    radius += 0.5 * std::hypot(g.x() - cx, g.y() - cy);
  }
  radius /= area;
  EXPECT_NEAR(cx, 5.0, 1e-12);
  EXPECT_NEAR(cy, 1.5, 1e-12);
  EXPECT_NEAR(eval.average_radius(), radius, 1e-12);
  EXPECT_NEAR(eval.total_area(), 30.0, 1e-12);
  ASSERT_TRUE(s.cd.has_value());
  EXPECT_NEAR(*s.cd, 2.0 / radius, 1e-12);
}

TEST(Metrics, RefinementHasNoConsistencyError) {
  const int w = 12, h = 2;
  const SegmentationEvaluator eval(unit_grid(w, h));
  const auto coarse = by_columns(w, h, {6});
  const auto fine = by_columns(w, h, {3, 6, 9});
  for (const auto& s : {eval.compare(coarse, fine), eval.compare(fine, coarse)}) {
    EXPECT_NEAR(s.gce, 0.0, 1e-12);
    EXPECT_NEAR(s.gce_faces, 0.0, 1e-12);
    EXPECT_NEAR(s.lce, 0.0, 1e-12);
    EXPECT_NEAR(s.lce_faces, 0.0, 1e-12);
    EXPECT_GT(s.ri, 0.1);
    EXPECT_NEAR(s.hd, 0.25, 1e-12);  // one side covers everything, the other half of it
    ASSERT_TRUE(s.cd.has_value());
    EXPECT_GT(*s.cd, 0.0);
  }
  // Directions: the coarse side misses half of the fine side's area (Rm is about ref).
  const SegmentationScores s = eval.compare(coarse, fine);
  EXPECT_NEAR(s.rm, 0.0, 1e-12);
  EXPECT_NEAR(s.rf, 0.5, 1e-12);
}

TEST(Metrics, NoCutOnEitherSideGivesNoCutDiscrepancy) {
  const int w = 4, h = 4;
  const SegmentationEvaluator eval(unit_grid(w, h));
  const std::vector<int32_t> one(static_cast<size_t>(2 * w * h), 5);
  const auto halves = by_columns(w, h, {2});
  EXPECT_FALSE(eval.compare(one, halves).cd.has_value());
  EXPECT_FALSE(eval.compare(halves, one).cd.has_value());
  const SegmentationScores s = eval.compare(one, one);
  EXPECT_FALSE(s.cd.has_value());
  EXPECT_NEAR(s.hd, 0.0, 1e-12);
  EXPECT_NEAR(s.ri, 0.0, 1e-12);
  // A single segment on one side: consistency errors are defined as 0 (segEval).
  const SegmentationScores t = eval.compare(one, halves);
  EXPECT_EQ(t.gce, 0.0);
  EXPECT_EQ(t.lce_faces, 0.0);
  EXPECT_NEAR(t.rm, 0.0, 1e-12);  // the one segment covers each half entirely
  EXPECT_NEAR(t.rf, 0.5, 1e-12);
}

TEST(Metrics, TwoTriangles) {
  const TriMesh mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{{0, 1, 2}}, {{0, 2, 3}}});
  const SegmentationEvaluator eval(mesh);
  const SegmentationScores s = eval.compare({0, 1}, {0, 0});
  EXPECT_NEAR(s.ri, 1.0, 1e-12);  // the one pair of faces disagrees
  EXPECT_NEAR(s.rm, 0.5, 1e-12);
  EXPECT_NEAR(s.rf, 0.0, 1e-12);
  EXPECT_NEAR(s.hd, 0.25, 1e-12);
  EXPECT_FALSE(s.cd.has_value());
  const SegmentationScores same = eval.compare({0, 1}, {3, 4});
  ASSERT_TRUE(same.cd.has_value());
  EXPECT_EQ(*same.cd, 0.0);
  EXPECT_NEAR(same.ri, 0.0, 1e-12);
}

TEST(Metrics, PreparedComparisonsMatchOneOff) {
  const TriMesh mesh = unit_grid(8, 5);
  const SegmentationEvaluator eval(mesh);
  const auto a = by_columns(8, 5, {1, 5});
  const auto b = by_columns(8, 5, {3});
  const auto pa = eval.prepare(a);
  const auto pb = eval.prepare(b);
  const SegmentationScores x = eval.compare(pa, pb);
  const SegmentationScores y = evaluate_segmentation(mesh, a, b);
  ASSERT_TRUE(x.cd && y.cd);
  EXPECT_EQ(*x.cd, *y.cd);
  EXPECT_EQ(x.ri, y.ri);
  EXPECT_EQ(x.gce, y.gce);
  EXPECT_EQ(pa.num_segments(), 3);
  EXPECT_TRUE(pa.has_cut);
}

TEST(Metrics, WrongLabelCountThrows) {
  const SegmentationEvaluator eval(unit_grid(3, 3));
  const std::vector<int32_t> good(18, 0), bad(17, 0);
  EXPECT_THROW(eval.compare(good, bad), std::invalid_argument);
  EXPECT_THROW(eval.compare(bad, good), std::invalid_argument);
  EXPECT_THROW(eval.prepare({}), std::invalid_argument);
  EXPECT_NO_THROW(eval.compare(good, good));
}

}  // namespace
}  // namespace cefm
