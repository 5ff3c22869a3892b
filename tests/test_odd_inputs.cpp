// Odd but legal inputs, and broken node graphs: glTF node hierarchies that are not trees are
// refused naming the node, a chain of 100,000 nodes and JSON nested past any sane depth are
// handled without recursion; a polygon of 200,000 corners and a vertex of valence 100,000
// segment completely (bench/bench_odd_inputs.cpp times them), and the steps they stress give
// values that can be derived independently.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <fstream>
#include <set>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"
#include "geometry/convex_hull.h"
#include "testing/files.h"
#include "geometry/ray_caster.h"
#include "io/gltf.h"
#include "method/local_depth.h"

namespace cefm {
namespace {

using nlohmann::json;


// A document whose mesh 0 is that triangle, with the given nodes and scene roots (no scene
// when `roots` is null).
json doc_with_nodes(const json& nodes, const json& roots) {
  json j = {{"asset", {{"version", "2.0"}}},
            {"nodes", nodes},
            {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
            {"accessors",
             {{{"bufferView", 0},
               {"componentType", 5126},
               {"count", 3},
               {"type", "VEC3"},
               {"min", {0, 0, 0}},
               {"max", {1, 1, 0}}},
              {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}}},
            {"bufferViews",
             {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
              {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 6}}}},
            {"buffers", {{{"byteLength", 44}, {"uri", test_files::data_uri(test_files::triangle_buffer())}}}}};
  if (!roots.is_null()) {
    j["scene"] = 0;
    j["scenes"] = {{{"nodes", roots}}};
  }
  return j;
}


void expect_refused(const std::string& text, const std::string& fragment) {
  for (bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "glb" : "gltf");
    const auto r =
        binary ? io::parse_glb(test_files::glb_of_json(text), "doc.glb") : io::parse_gltf_json(text, "doc.gltf");
    ASSERT_FALSE(r.ok()) << "expected a refusal with '" << fragment << "'";
    EXPECT_EQ(r.error().kind, io::IoError::Kind::kInvalid);
    EXPECT_NE(r.error().message().find(fragment), std::string::npos) << r.error().message();
  }
}

TEST(GltfNodes, GraphsThatAreNotTreesAreRefusedNamingTheNode) {
  const json m = {{"mesh", 0}};
  // Reached from the scene: a cycle, a node that is its own child, missing children.
  expect_refused(
      doc_with_nodes({{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}}, {0}).dump(),
      "node 0: the node is reached twice");
  expect_refused(doc_with_nodes({{{"mesh", 0}, {"children", {0}}}}, {0}).dump(),
                 "node 0: the node is its own child");
  expect_refused(doc_with_nodes({{{"mesh", 0}, {"children", {5}}}}, {0}).dump(),
                 "node 0: child 5 does not exist");
  expect_refused(doc_with_nodes({m, {{"children", {-1}}}}, {0}).dump(),
                 "node 1: child -1 does not exist");
  expect_refused(doc_with_nodes({m}, {3}).dump(), "node 3: the node does not exist");
  // Outside the scene: a node with two parents, a cycle no scene reaches.
  expect_refused(
      doc_with_nodes({m, {{"children", {3}}}, {{"children", {3}}}, json::object()}, {0}).dump(),
      "node 3: the node is a child of both node 1 and node 2");
  expect_refused(
      doc_with_nodes({m, {{"children", {2}}}, {{"children", {3}}}, {{"children", {1}}}}, {0})
          .dump(),
      "node 1: the node is in a cycle of children");
  // No scene, and every node is some node's child.
  expect_refused(
      doc_with_nodes({{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}}, nullptr).dump(),
      "node 0: the node is in a cycle of children");
  // A forest outside the scene is fine.
  const auto ok = io::parse_gltf_json(
      doc_with_nodes({m, {{"children", {2}}}, json::object()}, {0}).dump(), "doc.gltf");
  ASSERT_TRUE(ok.ok()) << ok.error().message();
  EXPECT_EQ(ok.value().mesh.triangles.size(), 1u);
}

TEST(GltfNodes, AChainOf100000NodesIsReadWithoutRecursion) {
  const int n = 100000;
  json nodes = json::array();
  for (int i = 0; i < n; ++i) {
    json node = {{"translation", {0.001, 0.0, 0.0}}};
    if (i + 1 < n) {
      node["children"] = {i + 1};
    } else {
      node["mesh"] = 0;
    }
    nodes.push_back(node);
  }
  const std::string text = doc_with_nodes(nodes, {0}).dump();
  for (bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "glb" : "gltf");
    const auto r =
        binary ? io::parse_glb(test_files::glb_of_json(text), "chain.glb") : io::parse_gltf_json(text, "chain.gltf");
    ASSERT_TRUE(r.ok()) << r.error().message();
    const io::GltfScene& scene = r.value();
    ASSERT_EQ(scene.mesh.triangles.size(), 1u);
    ASSERT_EQ(scene.mesh.positions.size(), 3u);
    // Every ancestor's translation applies: the triangle sits 100 units along x.
    EXPECT_NEAR(scene.mesh.positions[0].x(), 0.001 * n, 1e-6);
    EXPECT_NEAR(scene.mesh.positions[1].x(), 1.0 + 0.001 * n, 1e-6);
    EXPECT_EQ(scene.origins[0].node, n - 1);
    // The labelled document (all 100,000 nodes kept) reads back.
    const auto written = io::format_gltf_labelled(scene, {7}, {}, /*binary=*/true);
    ASSERT_TRUE(written.ok()) << written.error().message();
    const auto back = io::parse_glb(written.value(), "back.glb");
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back.value().feature_ids, std::vector<int32_t>{7});
  }
}

TEST(GltfNodes, JsonNestedTooDeepIsRefusedWithoutOverflow) {
  // tinygltf converts `extras` recursively: 100,000 levels would overflow its stack.
  for (int depth : {io::kMaxJsonDepth, 100000}) {
    SCOPED_TRACE(depth);
    json j = doc_with_nodes({{{"mesh", 0}}}, {0});
    j["extras"] = 0;
    std::string text = j.dump();
    const std::string nested = std::string(static_cast<size_t>(depth), '[') + "0" +
                               std::string(static_cast<size_t>(depth), ']');
    text.replace(text.find("\"extras\":0") + 9, 1, nested);
    expect_refused(text, "the JSON nests deeper than " + std::to_string(io::kMaxJsonDepth));
  }
  // Just inside the limit (the document itself and the extras array count as levels).
  json j = doc_with_nodes({{{"mesh", 0}}}, {0});
  json nested = 0;
  for (int i = 0; i < io::kMaxJsonDepth - 1; ++i) nested = json::array({nested});
  j["extras"] = nested;
  const auto r = io::parse_gltf_json(j.dump(), "doc.gltf");
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().mesh.triangles.size(), 1u);
}


// A regular n-gon of radius 1 in the plane z = 0, as one OFF polygon (the reader fans it out
// from its first corner, whose valence is then n - 1).
std::string polygon_off(int n) {
  std::string text = "OFF\n" + std::to_string(n) + " 1 0\n";
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    text += std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
  }
  text += std::to_string(n);
  for (int i = 0; i < n; ++i) text += " " + std::to_string(i);
  return text + "\n";
}

// A closed double cone over a regular n-gon of radius 1: apex (0,0,1) and base centre
// (0,0,0), each joined to all n rim vertices (valence n). Outward-oriented.
TriMesh double_cone(int n) {
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    p.emplace_back(std::cos(a), std::sin(a), 0.0);
  }
  p.emplace_back(0.0, 0.0, 1.0);
  p.emplace_back(0.0, 0.0, 0.0);
  std::vector<Tri> t;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    t.push_back({i, j, n});
    t.push_back({j, i, n + 1});
  }
  return TriMesh(p, t);
}

void expect_complete(const Segmentation& s, int64_t faces, int64_t triangles) {
  ASSERT_EQ(s.faces, faces);
  ASSERT_EQ(s.triangles, triangles);
  ASSERT_EQ(s.labels.size(), static_cast<size_t>(faces));
  ASSERT_EQ(s.triangle_labels.size(), static_cast<size_t>(triangles));
  ASSERT_GE(s.num_parts, 1);
  ASSERT_EQ(s.parts.size(), static_cast<size_t>(s.num_parts));
  std::set<int32_t> used;
  for (int32_t l : s.triangle_labels) {
    ASSERT_GE(l, 0);
    ASSERT_LT(l, s.num_parts);
    used.insert(l);
  }
  // Labels are 0..num_parts-1 with none unused.
  EXPECT_EQ(used.size(), static_cast<size_t>(s.num_parts));
}

TEST(LargeFans, APolygonOf200000CornersSegments) {
  const int n = 200000;
  const std::string path = ::testing::TempDir() + "/cefm_polygon_200000.off";
  {
    std::ofstream out(path);
    out << polygon_off(n);
  }
  const Mesh mesh = read_mesh(path);
  std::filesystem::remove(path);
  ASSERT_EQ(mesh.num_faces(), 1);
  ASSERT_EQ(mesh.num_triangles(), n - 2);
  const Segmentation s = segment(mesh);
  expect_complete(s, 1, n - 2);
  EXPECT_EQ(s.labels[0], 0);  // the polygon takes its triangles' majority label
}

TEST(LargeFans, AVertexOfValence100000Segments) {
  const int n = 100000;
  const TriMesh cone = double_cone(n);
  std::vector<std::array<double, 3>> p;
  for (int32_t v = 0; v < cone.num_vertices(); ++v) {
    const Vec3 q = cone.position(v);
    p.push_back({q.x(), q.y(), q.z()});
  }
  std::vector<std::array<int32_t, 3>> t;
  for (int32_t f = 0; f < cone.num_faces(); ++f) {
    const Tri& tri = cone.triangle(f);
    t.push_back({tri[0], tri[1], tri[2]});
  }
  const Segmentation s = segment(Mesh(p, t, "double cone"));
  expect_complete(s, 2 * n, 2 * n);
}

TEST(LargeFans, LocalDepthOfAConvexFanIsNeverPositive) {
  // Every vertex of a convex closed surface sees all others on or below its tangent plane
  // (up to the normal's error on the sharp rim), so LD <= 0 up to rounding.
  const TriMesh cone = double_cone(100000);
  const Topology topo = build_topology(cone);
  const std::vector<double> ld = local_depth(cone, topo, LocalDepthParams{});
  ASSERT_EQ(ld.size(), static_cast<size_t>(cone.num_vertices()));
  for (double d : ld) {
    ASSERT_TRUE(std::isfinite(d));
    ASSERT_LE(d, 1e-9);
  }
}

TEST(LargeFans, HullVolumeOfACone) {
  // The hull of the double cone's vertices is the cone itself: base area (a regular n-gon,
  // n/2 sin(2 pi / n)) times height 1, over 3. Its rim is 100,000 coplanar hull points.
  const int n = 100000;
  const TriMesh cone = double_cone(n);
  std::vector<Vec3> points(cone.positions().begin(), cone.positions().end());
  const double expected = n / 2.0 * std::sin(2.0 * M_PI / n) / 3.0;
  EXPECT_NEAR(convex_hull_volume(points), expected, 1e-9);
}

TEST(LargeFans, RaysHitTheSameFacesWithAndWithoutTheFanHierarchy) {
  // The faces around both hubs go into cone hierarchies by default; with fan_valence past
  // every valence they are plain Embree triangles. Rays from every 997th face, inward along
  // random directions and with the face skipped, must hit the same faces at the same t.
  const TriMesh cone = double_cone(20000);
  RayCasterOptions plain;
  plain.fan_valence = std::numeric_limits<int32_t>::max();
  const RayCaster fans(cone), embree(cone, plain);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  std::vector<CasterRay> rays;
  for (int32_t f = 0; f < cone.num_faces(); f += 997) {
    const Tri& t = cone.triangle(f);
    CasterRay r;
    r.origin = (cone.position(t[0]) + cone.position(t[1]) + cone.position(t[2])) / 3.0;
    for (int k = 0; k < 8; ++k) {
      r.direction = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
      r.skip_face = f;
      rays.push_back(r);
    }
  }
  for (Facing facing : {Facing::kAny, Facing::kInsideOnly, Facing::kFirstHitInside}) {
    std::vector<CasterHit> a(rays.size()), b(rays.size());
    fans.intersect(rays.data(), rays.size(), a.data(), facing);
    embree.intersect(rays.data(), rays.size(), b.data(), facing);
    int hits = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_EQ(a[i].face, b[i].face) << "ray " << i;
      if (b[i].face >= 0) {
        ++hits;
        EXPECT_NEAR(a[i].t, b[i].t, 1e-5) << "ray " << i;
      }
    }
    EXPECT_GT(hits, 0);
  }
}

}  // namespace
}  // namespace cefm
