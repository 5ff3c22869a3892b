// Connected parts and the small-part merge guard on analytic meshes.
#include "method/parts.h"
#include "testing/shapes.h"
#include "core/topology.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace cefm {
namespace {

TEST(ConnectedParts, OneLabelSplitsIntoItsComponents) {
  // Two caps of a sphere share a label but not a face: three parts from two labels.
  const Topology topo = build_topology(icosphere(3));
  std::vector<int32_t> labels(static_cast<size_t>(topo.num_faces()));
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    labels[f] = std::abs(topo.face_centroids[f].z()) > 0.5 ? 7 : 3;
  }
  const auto parts = connected_parts(topo, labels);
  EXPECT_EQ(count_labels(labels), 2);
  EXPECT_EQ(count_labels(parts), 3);
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    const double z = topo.face_centroids[f].z();
    const int32_t expected_group = z > 0.5 ? 0 : (z < -0.5 ? 1 : 2);
    // Same group <=> same part.
    for (int32_t g = 0; g < f; g += 37) {
      const double zg = topo.face_centroids[g].z();
      const int32_t group_g = zg > 0.5 ? 0 : (zg < -0.5 ? 1 : 2);
      EXPECT_EQ(parts[f] == parts[g], expected_group == group_g);
    }
  }
}

TEST(ConnectedParts, NumberedBySmallestFaceIndex) {
  const Topology topo = build_topology(concatenate({box(), box(1, 1, 1, 2), tetrahedron()}));
  const std::vector<int32_t> labels(static_cast<size_t>(topo.num_faces()), 5);
  const auto parts = connected_parts(topo, labels);
  ASSERT_EQ(count_labels(parts), 3);
  int32_t next = 0;
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    ASSERT_LE(parts[f], next);  // a new part appears only at its first face, in order
    if (parts[f] == next) ++next;
  }
  EXPECT_EQ(parts.front(), 0);
  EXPECT_EQ(parts.back(), 2);
}

TEST(ConnectedParts, RejectsWrongSize) {
  const Topology topo = build_topology(tetrahedron());
  EXPECT_THROW(connected_parts(topo, {0, 0}), std::invalid_argument);
}

// Part of a grid [0,12] x [0,4] (unit quads) by the quad its centroid lies in.
std::vector<int32_t> quad_labels(const Topology& topo, int (*label)(int qx, int qy)) {
  std::vector<int32_t> out(static_cast<size_t>(topo.num_faces()));
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    const Vec3& c = topo.face_centroids[f];
    out[f] = label(static_cast<int>(std::floor(c.x())), static_cast<int>(std::floor(c.y())));
  }
  return out;
}

TEST(MergeSmallParts, SmallPartJoinsTheLongestBoundary) {
  const Topology topo = build_topology(grid(12, 4, 12, 4));
  // A = x < 6, C = x >= 6, B = quads (6,0) and (7,0): 4 faces, 1 edge shared with A and 3 with C.
  const auto labels = quad_labels(topo, [](int qx, int qy) {
    if (qy == 0 && (qx == 6 || qx == 7)) return 2;
    return qx < 6 ? 0 : 1;
  });
  const auto parts = connected_parts(topo, labels);
  ASSERT_EQ(count_labels(parts), 3);
  PartsParams params;
  EXPECT_EQ(merge_small_parts(topo, parts, params), parts);  // defaults merge nothing
  params.min_faces = 5;
  const auto merged = merge_small_parts(topo, parts, params);
  ASSERT_EQ(count_labels(merged), 2);
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    EXPECT_EQ(merged[f], topo.face_centroids[f].x() < 6.0 ? 0 : 1);
  }
}

TEST(MergeSmallParts, AreaFractionAndRepeatedMerges) {
  const Topology topo = build_topology(grid(12, 4, 12, 4));
  // Stripes of width 1, 1, 10 (x), areas 4, 4, 40 of 48: below 20% the first joins the
  // second (its only neighbour), and that, still small with area 8, joins the big one.
  const auto labels =
      quad_labels(topo, [](int qx, int) { return qx == 0 ? 0 : (qx == 1 ? 1 : 2); });
  PartsParams params;
  params.min_area_fraction = 0.2;
  const auto merged = merge_small_parts(topo, connected_parts(topo, labels), params);
  EXPECT_EQ(count_labels(merged), 1);
  params.min_area_fraction = 0.05;  // each stripe is 1/12 > 5%: nothing merges
  EXPECT_EQ(count_labels(merge_small_parts(topo, labels, params)), 3);
}

TEST(MergeSmallParts, IsolatedComponentStays) {
  const Topology topo = build_topology(concatenate({icosphere(2), tetrahedron()}));
  std::vector<int32_t> labels(static_cast<size_t>(topo.num_faces()), 0);
  const auto parts = connected_parts(topo, labels);
  ASSERT_EQ(count_labels(parts), 2);
  PartsParams params;
  params.min_faces = 10;  // the tetrahedron has 4 faces but no neighbour
  EXPECT_EQ(merge_small_parts(topo, parts, params), parts);
}

TEST(Labels, CountAndRenumber) {
  EXPECT_EQ(count_labels({}), 0);
  EXPECT_EQ(count_labels({4, 4, -1, 9}), 3);
  EXPECT_EQ(compact_labels({9, 4, 9, 2}), (std::vector<int32_t>{0, 1, 0, 2}));
  int32_t count = 0;
  EXPECT_EQ(compact_labels({7, -3, 7, 5}, &count), (std::vector<int32_t>{0, -1, 0, 1}));
  EXPECT_EQ(count, 2);
}

}  // namespace
}  // namespace cefm
