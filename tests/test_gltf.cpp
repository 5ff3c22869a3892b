// glTF reading and labelled writing: tiny hand-built documents with known answers (strips,
// fans, mirrored and TRS/matrix nodes, sparse and quantised accessors, every index type),
// malformed and truncated files, round trips of labels through the writer, the sample models
// of CEFM_DATA_DIR/gltf segmented and checked by the Khronos glTF-Validator, and every file of
// Debian's assimp glTF2 test models (loads, or fails with a message).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "gltf_testing.h"
#include "io/gltf.h"
#include "test_data.h"
#include "testing/shapes.h"
#include "api/mesh_data.h"
#include <cefm/cefm.h>

namespace cefm::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using namespace gltf_testing;  // NOLINT: the builder and the validator

// Parses a copy in a buffer of exactly that size, so ASan sees any overread.
Result<GltfScene> parse_exact(const std::string& bytes, const std::string& name = "test.glb") {
  std::vector<char> copy(bytes.begin(), bytes.end());
  return parse_glb(std::string_view(copy.data(), copy.size()), name);
}

GltfScene must_parse(const std::string& bytes) {
  auto r = parse_exact(bytes);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
  if (!r.ok()) return {};
  return std::move(r).value();
}

Vec3 normal(const LoadedMesh& m, size_t t) {
  const Tri& f = m.triangles[t];
  const Vec3& a = m.positions[static_cast<size_t>(f[0])];
  const Vec3& b = m.positions[static_cast<size_t>(f[1])];
  const Vec3& c = m.positions[static_cast<size_t>(f[2])];
  return (b - a).cross(c - a);
}

// The unit square as a strip (0,0) (1,0) (0,1) (1,1) and as a fan (0,0) (1,0) (1,1) (0,1).
std::string quad(int mode) {
  Builder b;
  const std::vector<float> strip = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const std::vector<float> fan = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const int p = b.positions(mode == 5 ? strip : fan);
  const int i = b.indices(std::vector<uint16_t>{0, 1, 2, 3}, kUShort);
  b.node({{"mesh", b.mesh(p, i, mode)}});
  b.scene({0});
  return b.glb();
}

TEST(GltfRead, QuadAsStripAndFanGivesTwoUpwardTriangles) {
  for (int mode : {5, 6}) {
    GltfScene s = must_parse(quad(mode));
    ASSERT_EQ(s.mesh.triangles.size(), 2u) << "mode " << mode;
    double area = 0;
    for (size_t t = 0; t < 2; ++t) {
      const Vec3 n = normal(s.mesh, t);
      EXPECT_GT(n.z(), 0) << "mode " << mode << " triangle " << t;
      area += 0.5 * n.norm();
      EXPECT_EQ(s.origins[t].triangle, static_cast<int32_t>(t));
      EXPECT_EQ(s.origins[t].node, 0);
      EXPECT_EQ(s.origins[t].mesh, 0);
      EXPECT_EQ(s.origins[t].primitive, 0);
    }
    EXPECT_NEAR(area, 1.0, 1e-12);
    EXPECT_TRUE(s.feature_ids.empty());
  }
}

std::string triangle_with_node(const json& node) {
  Builder b;
  const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  json n = node;
  n["mesh"] = b.mesh(p);
  b.node(n);
  b.scene({0});
  return b.glb();
}

TEST(GltfRead, NegativeScaleFlipsWinding) {
  // Mirrored in x, the counter-clockwise triangle must still face +z.
  GltfScene plain = must_parse(triangle_with_node(json::object()));
  GltfScene mirrored = must_parse(triangle_with_node({{"scale", {-1, 1, 1}}}));
  ASSERT_EQ(mirrored.mesh.triangles.size(), 1u);
  EXPECT_GT(normal(plain.mesh, 0).z(), 0);
  EXPECT_GT(normal(mirrored.mesh, 0).z(), 0);
  EXPECT_DOUBLE_EQ(mirrored.mesh.positions[1].x(), -1.0);
  // Same through a matrix with negative determinant.
  GltfScene m = must_parse(
      triangle_with_node({{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1}}}));
  // Mirrored in z, the flat triangle keeps its positions but its front side now faces -z.
  EXPECT_LT(normal(m.mesh, 0).z(), 0);
  EXPECT_NE(m.mesh.triangles[0], plain.mesh.triangles[0]);
}

TEST(GltfRead, TrsEqualsMatrixAndParentsCompose) {
  // T (1,2,3) * R (90 deg about z) * S 2, as TRS and as its column-major matrix.
  const double h = std::sqrt(0.5);
  GltfScene trs = must_parse(triangle_with_node(
      {{"translation", {1, 2, 3}}, {"rotation", {0, 0, h, h}}, {"scale", {2, 2, 2}}}));
  GltfScene mat = must_parse(triangle_with_node(
      {{"matrix", {0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1}}}));
  ASSERT_EQ(trs.mesh.positions.size(), 3u);
  ASSERT_EQ(mat.mesh.positions.size(), 3u);
  for (size_t v = 0; v < 3; ++v) {
    EXPECT_LT((trs.mesh.positions[v] - mat.mesh.positions[v]).norm(), 1e-12) << v;
  }
  // (1,0,0) -> scale 2 -> rotate to (0,2,0) -> translate (1,4,3).
  EXPECT_LT((trs.mesh.positions[1] - Vec3(1, 4, 3)).norm(), 1e-12);

  // A child under a translated parent.
  Builder b;
  const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.node({{"translation", {10, 0, 0}}, {"children", {1}}});
  b.node({{"translation", {0, 5, 0}}, {"mesh", b.mesh(p)}});
  b.scene({0});
  GltfScene child = must_parse(b.glb());
  ASSERT_EQ(child.mesh.positions.size(), 3u);
  EXPECT_LT((child.mesh.positions[0] - Vec3(10, 5, 0)).norm(), 1e-12);
  EXPECT_EQ(child.origins[0].node, 1);
}

TEST(GltfRead, SparseAccessorsReplaceElements) {
  Builder b;
  const std::vector<float> base = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int pv = b.view(base.data(), base.size() * 4, 34962);
  const int p = b.accessor(pv, kFloat, 3, "VEC3");
  const std::vector<uint8_t> sidx = {2};
  const std::vector<float> sval = {0, 7, 0};
  const int iv = b.view(sidx.data(), sidx.size());
  const int vv = b.view(sval.data(), sval.size() * 4);
  b.doc()["accessors"][static_cast<size_t>(p)]["sparse"] = {
      {"count", 1},
      {"indices", {{"bufferView", iv}, {"componentType", kUByte}}},
      {"values", {{"bufferView", vv}}}};
  // A second, all-sparse accessor (no bufferView): zeros except vertex 1.
  const int z = b.accessor(-1, kFloat, 3, "VEC3");
  const std::vector<uint8_t> zidx = {1};
  const std::vector<float> zval = {3, 0, 0};
  b.doc()["accessors"][static_cast<size_t>(z)]["sparse"] = {
      {"count", 1},
      {"indices", {{"bufferView", b.view(zidx.data(), 1)}, {"componentType", kUByte}}},
      {"values", {{"bufferView", b.view(zval.data(), 12)}}}};
  b.node({{"mesh", b.mesh(p)}});
  b.node({{"mesh", b.mesh(z)}});
  b.scene({0, 1});
  GltfScene s = must_parse(b.glb());
  ASSERT_EQ(s.mesh.positions.size(), 6u);
  EXPECT_EQ(s.mesh.positions[2], Vec3(0, 7, 0));
  EXPECT_EQ(s.mesh.positions[1], Vec3(1, 0, 0));
  EXPECT_EQ(s.mesh.positions[3], Vec3(0, 0, 0));
  EXPECT_EQ(s.mesh.positions[4], Vec3(3, 0, 0));
  EXPECT_EQ(s.origins[1].node, 1);
}

TEST(GltfRead, EveryIndexTypeAndNonIndexedGiveTheSameTriangles) {
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  std::vector<std::vector<Tri>> results;
  for (int ct : {kUByte, kUShort, kUInt}) {
    Builder b;
    const int p = b.positions(pos);
    int i = -1;
    if (ct == kUByte) i = b.indices(std::vector<uint8_t>{0, 1, 2, 0, 2, 3}, ct);
    if (ct == kUShort) i = b.indices(std::vector<uint16_t>{0, 1, 2, 0, 2, 3}, ct);
    if (ct == kUInt) i = b.indices(std::vector<uint32_t>{0, 1, 2, 0, 2, 3}, ct);
    b.node({{"mesh", b.mesh(p, i)}});
    b.scene({0});
    results.push_back(must_parse(b.glb()).mesh.triangles);
  }
  ASSERT_EQ(results[0].size(), 2u);
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]);
  EXPECT_EQ(results[0][1], (Tri{0, 2, 3}));

  Builder b;
  const int p = b.positions({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0});
  b.node({{"mesh", b.mesh(p)}});
  b.scene({0});
  GltfScene s = must_parse(b.glb());
  ASSERT_EQ(s.mesh.triangles.size(), 2u);
  EXPECT_EQ(s.mesh.triangles[1], (Tri{3, 4, 5}));
}

TEST(GltfRead, QuantisedNormalisedPositions) {
  Builder b;
  const std::vector<int16_t> q = {0, 0, 0, 32767, 0, 0, 0, -32767, 0, 0, 0, 0};  // padded rows
  // VEC3 SHORT is 6 bytes: stride 8 as KHR_mesh_quantization requires 4-byte alignment.
  std::vector<int16_t> strided;
  for (size_t v = 0; v < 3; ++v) {
    for (size_t c = 0; c < 3; ++c) strided.push_back(q[v * 3 + c]);
    strided.push_back(0);
  }
  const int pv = b.view(strided.data(), strided.size() * 2, 34962);
  b.doc()["bufferViews"][static_cast<size_t>(pv)]["byteStride"] = 8;
  const int p = b.accessor(pv, kShort, 3, "VEC3", true);
  b.node({{"mesh", b.mesh(p)}, {"scale", {4, 4, 4}}});
  b.scene({0});
  b.doc()["extensionsUsed"] = {"KHR_mesh_quantization"};
  b.doc()["extensionsRequired"] = {"KHR_mesh_quantization"};
  GltfScene s = must_parse(b.glb());
  ASSERT_EQ(s.mesh.positions.size(), 3u);
  EXPECT_NEAR(s.mesh.positions[1].x(), 4.0, 1e-12);
  EXPECT_NEAR(s.mesh.positions[2].y(), -4.0, 1e-12);
}

TEST(GltfRead, NonTriangleModesAreSkippedWithAWarning) {
  Builder b;
  const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const int lines = b.mesh(p, -1, 1);
  b.doc()["meshes"][static_cast<size_t>(lines)]["primitives"].push_back(
      {{"attributes", {{"POSITION", p}}}});
  b.node({{"mesh", lines}});
  b.scene({0});
  GltfScene s = must_parse(b.glb());
  EXPECT_EQ(s.mesh.triangles.size(), 1u);
  EXPECT_EQ(s.origins[0].primitive, 1);
  ASSERT_FALSE(s.mesh.warnings.empty());
  EXPECT_NE(s.mesh.warnings[0].find("mode 1"), std::string::npos) << s.mesh.warnings[0];
}

void expect_invalid(const std::string& bytes, const std::string& needle) {
  auto r = parse_exact(bytes);
  ASSERT_FALSE(r.ok()) << "expected an error mentioning " << needle;
  EXPECT_EQ(r.error().kind, IoError::Kind::kInvalid);
  EXPECT_NE(r.error().message().find(needle), std::string::npos) << r.error().message();
}

TEST(GltfRead, BrokenDocumentsGiveClearErrors) {
  {
    Builder b;
    const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
    b.node({{"mesh", b.mesh(p, b.indices(std::vector<uint16_t>{0, 1, 3}, kUShort))}});
    b.scene({0});
    expect_invalid(b.glb(), "out of range");
  }
  {
    Builder b;
    const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
    b.doc()["accessors"][static_cast<size_t>(p)]["count"] = 300;
    b.node({{"mesh", b.mesh(p)}});
    b.scene({0});
    expect_invalid(b.glb(), "accessor 0");
  }
  {
    Builder b;
    const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
    b.doc()["bufferViews"][0]["byteLength"] = 4000;
    b.node({{"mesh", b.mesh(p)}});
    b.scene({0});
    expect_invalid(b.glb(), "bufferView 0");
  }
  for (const char* ext : {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}) {
    Builder b;
    const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
    b.node({{"mesh", b.mesh(p)}});
    b.scene({0});
    b.doc()["extensionsUsed"] = {ext};
    b.doc()["extensionsRequired"] = {ext};
    expect_invalid(b.glb(), ext);
  }
  {
    Builder b;  // a cycle in the node tree
    const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
    b.node({{"mesh", b.mesh(p)}, {"children", {1}}});
    b.node({{"children", {0}}});
    b.scene({0});
    expect_invalid(b.glb(), "node");
  }
}

TEST(GltfRead, EveryTruncationFailsCleanly) {
  const std::string full = quad(5);
  ASSERT_TRUE(parse_exact(full).ok());
  // The header's length field gives the file's size: every strict prefix is refused as
  // invalid, with a reason.
  for (size_t n = 0; n < full.size(); ++n) {
    auto r = parse_exact(full.substr(0, n));
    ASSERT_FALSE(r.ok()) << "a GLB cut to " << n << " of " << full.size() << " bytes was read";
    EXPECT_EQ(r.error().kind, IoError::Kind::kInvalid) << n;
    EXPECT_FALSE(r.error().reason.empty()) << n;
  }
  // A corrupted byte anywhere: an error with a message, or a mesh whose every index is in
  // range and every position finite; never a crash.
  for (size_t n = 0; n < full.size(); n += 3) {
    std::string bad = full;
    bad[n] = static_cast<char>(bad[n] ^ 0x5A);
    auto r = parse_exact(bad);
    if (!r.ok()) {
      EXPECT_FALSE(r.error().reason.empty()) << n;
      continue;
    }
    const LoadedMesh& m = r.value().mesh;
    const auto nv = static_cast<int32_t>(m.positions.size());
    for (const Vec3& p : m.positions) EXPECT_TRUE(p.allFinite()) << n;
    for (const Tri& t : m.triangles) {
      for (int32_t v : t) EXPECT_TRUE(v >= 0 && v < nv) << n;
    }
    EXPECT_EQ(r.value().origins.size(), m.triangles.size()) << n;
  }
}

// Two primitives, the second mesh instanced by two nodes, one strip.
std::string two_mesh_document() {
  Builder b;
  const int grid = b.positions({0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0});
  const int gi = b.indices(std::vector<uint16_t>{0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4}, kUShort);
  const int m0 = b.mesh(grid, gi);
  const int strip = b.positions({0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1});
  b.doc()["meshes"][static_cast<size_t>(m0)]["primitives"].push_back(
      {{"attributes", {{"POSITION", strip}}},
       {"indices", b.indices(std::vector<uint8_t>{0, 1, 2, 3}, kUByte)},
       {"mode", 5}});
  const int tri = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const int m1 = b.mesh(tri);
  b.node({{"mesh", m0}, {"children", {1, 2}}});
  b.node({{"mesh", m1}, {"translation", {5, 0, 0}}});
  b.node({{"mesh", m1}, {"scale", {-1, 1, 1}}});
  b.scene({0});
  return b.glb();
}

TEST(GltfWrite, LabelsRoundTripFaceByFace) {
  GltfScene s = must_parse(two_mesh_document());
  ASSERT_EQ(s.mesh.triangles.size(), 8u);  // 4 + 2 strip + 1 + 1
  const std::vector<int32_t> labels = {0, 1, 1, 2, 3, 0, 4, 5};
  for (bool color : {false, true}) {
    GltfWriteOptions o;
    o.color_parts = color;
    for (bool binary : {true, false}) {
      auto bytes = format_gltf_labelled(s, labels, o, binary);
      ASSERT_TRUE(bytes.ok()) << bytes.error().message();
      auto back = binary ? parse_exact(bytes.value())
                         : parse_gltf_json(bytes.value(), "labelled.gltf");
      ASSERT_TRUE(back.ok()) << back.error().message();
      const GltfScene& r = back.value();
      ASSERT_EQ(r.feature_ids, labels);
      ASSERT_EQ(r.mesh.triangles.size(), s.mesh.triangles.size());
      for (size_t t = 0; t < labels.size(); ++t) {
        for (int c = 0; c < 3; ++c) {
          const Vec3& a = s.mesh.positions[static_cast<size_t>(s.mesh.triangles[t][c])];
          const Vec3& b = r.mesh.positions[static_cast<size_t>(r.mesh.triangles[t][c])];
          EXPECT_LT((a - b).norm(), 1e-6) << "triangle " << t << " corner " << c;
        }
        EXPECT_EQ(r.origins[t].node, s.origins[t].node);
      }
      // The instanced mesh is duplicated, so both instances keep their own labels.
      EXPECT_NE(r.origins[6].mesh, r.origins[7].mesh);
      const json doc = binary ? json() : json::parse(bytes.value());
      if (!binary) {
        EXPECT_EQ(doc["extensionsUsed"], json::array({"EXT_mesh_features"}));
        EXPECT_FALSE(doc.contains("extensionsRequired"));
        const json& prim = doc["meshes"][0]["primitives"][0];
        EXPECT_EQ(prim["extensions"]["EXT_mesh_features"]["featureIds"][0]["featureCount"], 3);
        EXPECT_EQ(prim["attributes"].contains("COLOR_0"), color);
        for (const json& a : doc["accessors"]) EXPECT_NE(a["componentType"], 5124);
      }
    }
  }
}

TEST(GltfWrite, PrimitivePerPartKeepsEveryFaceAndItsLabel) {
  GltfScene s = must_parse(two_mesh_document());
  const std::vector<int32_t> labels = {0, 1, 1, 2, 3, 0, 4, 5};
  GltfWriteOptions o;
  o.primitive_per_part = true;
  auto bytes = format_gltf_labelled(s, labels, o, false);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message();
  const json doc = json::parse(bytes.value());
  EXPECT_EQ(doc["meshes"][0]["primitives"].size(), 5u);  // {0,1,2} + {3,0}
  auto back = parse_gltf_json(bytes.value(), "per_part.gltf");
  ASSERT_TRUE(back.ok()) << back.error().message();
  const GltfScene& r = back.value();
  ASSERT_EQ(r.feature_ids.size(), labels.size());
  // Each face (by its centroid) keeps its label.
  std::multiset<std::pair<std::array<double, 3>, int32_t>> want, got;
  auto key = [](const LoadedMesh& m, size_t t) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 3; ++k) c += m.positions[static_cast<size_t>(m.triangles[t][k])];
    c /= 3;
    return std::array<double, 3>{std::round(c.x() * 1e4), std::round(c.y() * 1e4),
                                 std::round(c.z() * 1e4)};
  };
  for (size_t t = 0; t < labels.size(); ++t) {
    want.insert({key(s.mesh, t), labels[t]});
    got.insert({key(r.mesh, t), r.feature_ids[t]});
  }
  EXPECT_EQ(want, got);
  for (const json& p : doc["meshes"][0]["primitives"]) {
    const json& mat = doc["materials"][p["material"].get<size_t>()];
    EXPECT_EQ(mat["name"].get<std::string>().rfind("part_", 0), 0u);
  }
}

TEST(GltfWrite, PlainMeshAsGlb) {
  const TriMesh box = cefm::box(1, 2, 3);
  std::vector<int32_t> labels(static_cast<size_t>(box.num_faces()));
  for (size_t f = 0; f < labels.size(); ++f) labels[f] = static_cast<int32_t>(f % 3);
  const fs::path out = fs::path(CEFM_BINARY_DIR) / "test_gltf_box.glb";
  ASSERT_TRUE(write_glb_mesh(out.string(), box.positions(), box.triangles(), labels).ok());
  auto back = read_gltf(out.string());
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(back.value().feature_ids, labels);
  ASSERT_EQ(back.value().mesh.triangles.size(), box.triangles().size());
  for (size_t t = 0; t < labels.size(); ++t) {
    for (int c = 0; c < 3; ++c) {
      const Vec3& a = box.position(box.triangles()[t][c]);
      const auto& m = back.value().mesh;
      EXPECT_LT((a - m.positions[static_cast<size_t>(m.triangles[t][c])]).norm(), 1e-6);
    }
  }
  EXPECT_FALSE(write_glb_mesh(out.string(), box.positions(), box.triangles(), {1, 2}).ok());
}

// ---------------------------------------------------------------------------------------
// ---------------------------------------------------------------------------------------
// Real files.

TEST(GltfData, SampleModelsSegmentAndWriteValidLabelledGlb) {
  CEFM_REQUIRE_DATA("gltf");
  const std::vector<fs::path> models = sample_models();
  ASSERT_FALSE(models.empty()) << "no .glb files in " << test::data_path("gltf");
  Params params;
  params.sdf.rays = 6;  // speed: the labels only need to exist, not to be good
  std::vector<std::string> written;
  for (const fs::path& model : models) {
    SCOPED_TRACE(model.filename().string());
    const cefm::Mesh mesh = cefm::read_mesh(model.string());
    SegmentOptions initial;
    initial.stage = Stage::kInitial;
    const Segmentation seg = cefm::segment(mesh, params, initial);
    ASSERT_TRUE(mesh.has_gltf_scene());
    ASSERT_EQ(seg.triangle_labels.size(), mesh.data().gltf->origins.size());
    const std::string stem = model.stem().string();
    const fs::path out = fs::path(CEFM_BINARY_DIR) / ("test_gltf_" + stem + ".glb");
    cefm::write(out.string(), mesh, seg);
    written.push_back(out.string());
    auto back = read_gltf(out.string());
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back.value().feature_ids, seg.triangle_labels);
    EXPECT_EQ(back.value().mesh.triangles.size(), static_cast<size_t>(mesh.num_triangles()));
    // The small models also in the other two forms.
    if (mesh.num_triangles() < 5000) {
      WriteOptions colors;
      colors.color_parts = true;
      const fs::path c = fs::path(CEFM_BINARY_DIR) / ("test_gltf_" + stem + "_colors.glb");
      cefm::write(c.string(), mesh, seg, colors);
      WriteOptions per_part;
      per_part.primitive_per_part = true;
      const fs::path p = fs::path(CEFM_BINARY_DIR) / ("test_gltf_" + stem + "_parts.gltf");
      cefm::write(p.string(), mesh, seg, per_part);
      written.push_back(c.string());
      written.push_back(p.string());
      auto parts = read_gltf(p.string());
      ASSERT_TRUE(parts.ok()) << parts.error().message();
      std::vector<int32_t> a = parts.value().feature_ids, b = seg.triangle_labels;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      EXPECT_EQ(a, b);
    }
  }
  CEFM_REQUIRE(have_validator(),
               "node or node_modules/gltf-validator missing (scripts/install-deps.sh, or `npm "
               "ci` in the source folder, installs them): outputs written but not validated");
  std::string report;
  const int status = validate(written, &report);
  std::cout << report;
  EXPECT_EQ(status, 0) << report;
}

// Every glTF and GLB file of assimp-testmodels is read and written back labelled, except
// those listed here, which are refused as invalid with the reason given (the counts follow
// from the files present).
TEST(GltfData, AssimpGltf2ModelsLoadOrFailWithAMessage) {
  const fs::path dir = "/usr/share/assimp/models/glTF2";
  CEFM_REQUIRE_PATH(dir, "assimp-testmodels (Debian package)");
  const std::map<std::string, std::string> refused_as = {
      {"draco/2CylinderEngine.gltf", "requires the extension KHR_draco_mesh_compression"},
      {"SchemaFailures/sceneWrongType.gltf", "BoxTextured0.bin"},
      {"IndexOutOfRange/IndexOutOfRange.gltf", "index 255 at position 0 out of range"},
      {"IndexOutOfRange/AllIndicesOutOfRange.gltf", "index 65535 at position 0 out of range"},
      {"BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "vertex 0 is not finite"},
      {"RecursiveNodes/RecursiveNodes.gltf", "node 0"},
      {"MissingBin/BoxTextured.gltf", "BoxTextured0.bin"},
  };
  int files = 0, loaded = 0;
  std::set<std::string> refused;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".gltf" && ext != ".glb") continue;
    ++files;
    const std::string name = e.path().lexically_relative(dir).string();
    SCOPED_TRACE(name);
    const auto expected = refused_as.find(name);
    auto r = read_gltf(e.path().string());
    if (!r.ok()) {
      refused.insert(name);
      EXPECT_EQ(r.error().kind, IoError::Kind::kInvalid);
      if (expected == refused_as.end()) {
        ADD_FAILURE() << "refused: " << r.error().message();
      } else {
        EXPECT_NE(r.error().message().find(expected->second), std::string::npos)
            << r.error().message();
      }
      continue;
    }
    EXPECT_EQ(expected, refused_as.end()) << "read, though it should be refused";
    ++loaded;
    // The writer copes with whatever the reader accepted, and the labels read back.
    std::vector<int32_t> labels(r.value().origins.size());
    for (size_t t = 0; t < labels.size(); ++t) labels[t] = static_cast<int32_t>(t % 2);
    auto bytes = format_gltf_labelled(r.value(), labels, {}, true);
    ASSERT_TRUE(bytes.ok()) << bytes.error().message();
    auto back = parse_exact(bytes.value());
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back.value().feature_ids, labels);
  }
  std::cout << "assimp glTF2: " << loaded << " loaded, " << refused.size() << " refused\n";
  std::set<std::string> listed;  // those of the package's files that are here
  for (const auto& [name, reason] : refused_as) {
    if (fs::exists(dir / name)) listed.insert(name);
  }
  EXPECT_EQ(refused, listed);
  EXPECT_EQ(loaded, files - static_cast<int>(listed.size()));
}

}  // namespace
}  // namespace cefm::io
