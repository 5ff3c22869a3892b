// The pieces of one file (method/objects.h): which way each component faces, which
// components make one object, and the whole method on files of several objects.
#include <cefm/segment.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <functional>
#include <numeric>
#include <vector>

#include "api/mesh_data.h"
#include "core/labels.h"
#include "core/topology.h"
#include "geometry/ray_caster.h"
#include "method/objects.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

TriMesh with_flipped(const TriMesh& mesh, const std::function<bool(size_t)>& pick) {
  std::vector<Tri> t = mesh.triangles();
  for (size_t f = 0; f < t.size(); ++f) {
    if (pick(f)) std::swap(t[f][1], t[f][2]);
  }
  return TriMesh(mesh.positions(), std::move(t));
}

TriMesh inside_out(const TriMesh& mesh) {
  return with_flipped(mesh, [](size_t) { return true; });
}

// The analysis prepare runs: components, their nesting, which faces turn, the objects.
struct Analysis {
  Topology topo;
  std::unique_ptr<RayCaster> caster;
  Components components;
  Outward outward;
  Objects objects;
};

Analysis analyse(const TriMesh& mesh, const ObjectParams& params = {}) {
  Analysis a;
  a.topo = build_topology(mesh);
  RayCasterOptions options;
  options.face_groups = a.topo.face_component;
  a.caster = std::make_unique<RayCaster>(mesh, options);
  a.components = file_components(mesh, a.topo, a.caster.get());
  a.outward = outward_orientation(mesh, a.topo, a.components, a.caster.get());
  a.objects = find_objects(mesh, a.topo, a.components, a.caster.get(), params);
  return a;
}

int64_t flipped_faces(const Outward& o) {
  return std::count(o.flip.begin(), o.flip.end(), uint8_t{1});
}

TEST(Outward, AnInsideOutSphereTurnsAndAnOutwardOneStays) {
  const TriMesh sphere = icosphere(2);
  const Analysis plain = analyse(sphere);
  EXPECT_EQ(plain.outward.faces, 0);
  const Analysis turned = analyse(inside_out(sphere));
  EXPECT_EQ(turned.outward.faces, sphere.num_faces());
  EXPECT_EQ(turned.outward.closed_flipped, 1);
  EXPECT_EQ(flipped_faces(turned.outward), sphere.num_faces());
  // Turned back, it is the sphere as it was.
  EXPECT_EQ(flipped(inside_out(sphere), turned.outward.flip).triangles(), sphere.triangles());
}

TEST(Outward, NestedShellsFaceByTheirDepth) {
  // Shells of radii 1, 0.6 and 0.3 about one centre: the middle one bounds a cavity (it lies
  // inside one shell), the innermost a solid again (inside two).
  const TriMesh outer = icosphere(2, 1.0), middle = icosphere(2, 0.6), inner = icosphere(2, 0.3);
  const TriMesh all_out = concatenate({outer, middle, inner});
  const Analysis a = analyse(all_out);
  ASSERT_EQ(a.components.count, 3);
  EXPECT_EQ(a.components.depth, (std::vector<int32_t>{0, 1, 2}));
  EXPECT_EQ(a.components.container, (std::vector<int32_t>{-1, 0, 1}));
  EXPECT_EQ(a.outward.faces, middle.num_faces());
  for (int32_t f = 0; f < all_out.num_faces(); ++f) {
    const bool in_middle = f >= outer.num_faces() && f < outer.num_faces() + middle.num_faces();
    EXPECT_EQ(a.outward.flip[static_cast<size_t>(f)] != 0, in_middle) << f;
  }
  // A hollow ball whose cavity faces inward already keeps every face.
  EXPECT_EQ(analyse(concatenate({outer, inside_out(middle)})).outward.faces, 0);
}

// The faces of a unit sphere above z = 0.2: an open cap, which faces outward when its normals
// point away from the centre.
TriMesh cap() {
  const TriMesh sphere = icosphere(3);
  std::vector<Tri> kept;
  for (const Tri& t : sphere.triangles()) {
    const Vec3 c = (sphere.position(t[0]) + sphere.position(t[1]) + sphere.position(t[2])) / 3.0;
    if (c.z() > 0.2) kept.push_back(t);
  }
  return TriMesh(sphere.positions(), kept);
}

TEST(Outward, AnOpenCapTurnsTowardsWhereRaysLeave) {
  const TriMesh outward = cap();
  EXPECT_EQ(analyse(outward).outward.faces, 0);
  const Analysis a = analyse(inside_out(outward));
  EXPECT_EQ(a.outward.open_flipped, 1);
  EXPECT_EQ(a.outward.faces, outward.num_faces());
}

TEST(Objects, SeparateShapesAreObjectsInTheOrderOfTheirFirstFace) {
  const TriMesh a = icosphere(2, 1.0), b = box(1, 1, 1, 2);
  const TriMesh two =
      concatenate({a, transformed(b, Eigen::Matrix3d::Identity(), 1.0, Vec3(3, 0, 0))});
  const Objects o = analyse(two).objects;
  ASSERT_EQ(o.faces.size(), 2u);
  EXPECT_EQ(o.faces[0].front(), 0);
  EXPECT_EQ(o.faces[0].size(), static_cast<size_t>(a.num_faces()));
  EXPECT_EQ(o.faces[1].front(), a.num_faces());
  EXPECT_EQ(o.joined, 0);
  ObjectParams off;
  off.enabled = false;
  EXPECT_EQ(analyse(two, off).objects.faces.size(), 1u);
}

TEST(Objects, ShapesThatCutTouchOrNestAreOneObject) {
  const TriMesh ball = icosphere(2, 1.0);
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  // Two balls through each other: edges of each cross faces of the other.
  const TriMesh cutting = concatenate({ball, transformed(ball, id, 1.0, Vec3(1.5, 0, 0))});
  EXPECT_EQ(analyse(cutting).objects.faces.size(), 1u);
  // A small box standing on a large one: its corners lie on the large one's top face, far
  // from any of its vertices.
  const TriMesh stacked =
      concatenate({box(1, 1, 1, 1), transformed(box(1, 1, 1, 1), id, 0.5, Vec3(0.25, 0.25, 1.0))});
  EXPECT_EQ(analyse(stacked).objects.faces.size(), 1u);
  // A ball inside another, apart from it.
  const TriMesh nested = concatenate({ball, icosphere(2, 0.4)});
  EXPECT_EQ(analyse(nested).objects.faces.size(), 1u);
  // The same small box a gap of a tenth above: its own object.
  const TriMesh apart =
      concatenate({box(1, 1, 1, 1), transformed(box(1, 1, 1, 1), id, 0.5, Vec3(0.25, 0.25, 1.1))});
  EXPECT_EQ(analyse(apart).objects.faces.size(), 2u);
}

TEST(Objects, ASmallLoosePieceJoinsTheObjectNearIt) {
  // A bead of radius 0.05 (0.25% of the ball's area) 0.2 from a ball of radius 1, and a second
  // ball far away: the bead joins the near ball.
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const TriMesh ball = icosphere(3, 1.0);
  const TriMesh file = concatenate(
      {ball, icosphere(2, 0.05, Vec3(1.25, 0, 0)), transformed(ball, id, 1.0, Vec3(10, 0, 0))});
  const Objects o = analyse(file).objects;
  ASSERT_EQ(o.faces.size(), 2u);
  EXPECT_EQ(o.joined, 1);
  EXPECT_EQ(o.faces[0].size(), static_cast<size_t>(ball.num_faces() + icosphere(2).num_faces()));
  ObjectParams every;
  every.min_area_fraction = 0.0;
  EXPECT_EQ(analyse(file, every).objects.faces.size(), 3u);
}

// A shaft with a collar: three parts meeting at concave rings.
TriMesh collar() { return lathe(collar_profile(), 48, 0.05); }

TEST(Objects, CopiesInOneFileArePartitionedAsOneAlone) {
  const TriMesh one = collar();
  const Segmentation alone = segment(detail::to_mesh(one, "collar"));
  ASSERT_GE(alone.num_parts, 3);
  // Three copies at offsets that no power of two divides, so that their coordinates round
  // differently in the file.
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const TriMesh file = concatenate({one, transformed(one, id, 1.0, Vec3(2.7182818, 0.1, -0.3)),
                                    transformed(one, id, 1.0, Vec3(-3.1415926, 1.7, 0.0))});
  const Segmentation s = segment(detail::to_mesh(file, "collars"));
  EXPECT_EQ(s.objects, 3);
  EXPECT_EQ(s.num_parts, 3 * alone.num_parts);
  const size_t n = static_cast<size_t>(one.num_faces());
  const std::vector<int32_t> expected = compact_labels(alone.labels);
  for (size_t copy = 0; copy < 3; ++copy) {
    const std::vector<int32_t> labels(s.labels.begin() + copy * n,
                                      s.labels.begin() + (copy + 1) * n);
    EXPECT_EQ(compact_labels(labels), expected) << "copy " << copy;
  }
  bool said = false;
  for (const std::string& w : s.warnings)
    said = said || w == "3 objects, each segmented on its own";
  EXPECT_TRUE(said);
}

TEST(Objects, AnObjectsPartsDoNotDependOnItsNeighbours) {
  const TriMesh shaft = collar();
  const Segmentation alone = segment(detail::to_mesh(shaft, "collar"));
  const TriMesh file = concatenate(
      {icosphere(3, 0.8, Vec3(4, 0, 1)), shaft,
       transformed(box(2, 2, 0.5, 4), Eigen::Matrix3d::Identity(), 1.0, Vec3(-5, -1, 0))});
  const Segmentation s = segment(detail::to_mesh(file, "scene"));
  EXPECT_EQ(s.objects, 3);
  const size_t first = static_cast<size_t>(icosphere(3).num_faces());
  const std::vector<int32_t> labels(s.labels.begin() + first,
                                    s.labels.begin() + first + alone.labels.size());
  EXPECT_EQ(compact_labels(labels), compact_labels(alone.labels));
  // The hierarchy spans the file: down to one part, by proximity across the objects.
  EXPECT_EQ(static_cast<int32_t>(s.merges.size()), s.premerge_parts - 1);
  Params one_part;
  one_part.merge.parts = 1;
  const Segmentation joined = segment(detail::to_mesh(file, "scene"), one_part);
  EXPECT_EQ(joined.num_parts, 1);
  EXPECT_EQ(labels_at(s, 1), joined.labels);
}

}  // namespace
}  // namespace cefm
