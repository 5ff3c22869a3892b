// glTF output with one node per part (GltfWriteOptions::node_per_part, `--node-per-part`):
// every mesh instance becomes child nodes "<node>.part<N>", one per label it has. Each
// output is checked against its input by code of this file's own (a GLB/glTF decoder,
// accessors with strides and sparse substitution, strips and fans expanded by the spec):
// the node tree, names, skins, weights and animation channels; per part, the faces of
// that label in world space as cefm's reader sees both files; per part primitive, every
// vertex attribute and morph target of the input primitive with the same values at every
// corner, compacted vertices and POSITION bounds. Outputs go through the Khronos
// glTF-Validator: a hand-built skinned, morphing, quantised, sparse, instanced document;
// every sample model of CEFM_DATA_DIR/gltf, segmented by `cefm segment --node-per-part`;
// assimp's morphing and skinned test models; and a plain mesh.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "testing/files.h"
#include "api/mesh_data.h"
#include "app/cli.h"
#include "gltf_testing.h"
#include "io/gltf.h"
#include "test_data.h"
#include "testing/shapes.h"

namespace cefm::io {
namespace {

namespace fs = std::filesystem;
using gltf_testing::Builder;
using gltf_testing::kFloat;
using gltf_testing::kShort;
using gltf_testing::kUByte;
using gltf_testing::kUShort;
using nlohmann::json;

// ---------------------------------------------------------------------------------------
// The test's own reading of glTF: JSON and buffers, accessors, triangles.

struct Doc {
  json j;
  std::vector<std::string> buffers;
};

uint32_t u32_at(const std::string& s, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

// A GLB's JSON chunk and its binary chunk (buffer 0).
Doc doc_of_glb(const std::string& bytes) {
  Doc d;
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) {
    ADD_FAILURE() << "not a GLB";
    return d;
  }
  const uint32_t json_length = u32_at(bytes, 12);
  d.j = json::parse(bytes.substr(20, json_length));
  const size_t bin_at = 20 + json_length;
  if (bin_at + 8 <= bytes.size()) {
    const uint32_t bin_length = u32_at(bytes, bin_at);
    d.buffers.push_back(bytes.substr(bin_at + 8, bin_length));
  }
  return d;
}

// Decoded base64 (the alphabet of data URIs; padding and anything else ignored).
std::string from_base64(const std::string& text) {
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (char ch : text) {
    int v = -1;
    if (ch >= 'A' && ch <= 'Z') v = ch - 'A';
    if (ch >= 'a' && ch <= 'z') v = ch - 'a' + 26;
    if (ch >= '0' && ch <= '9') v = ch - '0' + 52;
    if (ch == '+') v = 62;
    if (ch == '/') v = 63;
    if (v < 0) continue;
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

// A .glb, or a .gltf with its buffers from data URIs or files beside it.
Doc load_doc(const fs::path& file) {
  const std::string bytes = test_files::read_text(file);
  if (file.extension() == ".glb") return doc_of_glb(bytes);
  Doc d;
  d.j = json::parse(bytes);
  for (const json& b : d.j.value("buffers", json::array())) {
    const std::string uri = b.value("uri", "");
    const size_t comma = uri.find(',');
    if (uri.rfind("data:", 0) == 0 && comma != std::string::npos) {
      d.buffers.push_back(from_base64(uri.substr(comma + 1)));
    } else {
      d.buffers.push_back(test_files::read_text(file.parent_path() / uri));
    }
  }
  return d;
}

int components_of(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  return 16;
}

int bytes_of(int component_type) {
  switch (component_type) {
    case 5120:
    case 5121:
      return 1;
    case 5122:
    case 5123:
      return 2;
    default:
      return 4;
  }
}

// One stored component as a number, not normalised.
double number_at(const char* p, int component_type) {
  switch (component_type) {
    case 5120:
      return static_cast<int8_t>(*p);
    case 5121:
      return static_cast<uint8_t>(*p);
    case 5122: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 5123: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 5125: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// An accessor's elements as rows of stored numbers, sparse substitutes applied.
struct Column {
  int component_type = 0;
  std::string type;
  bool normalized = false;
  std::vector<std::vector<double>> rows;
};

// The bytes of bufferView `view` of `d`, from `offset` on.
const char* view_data(const Doc& d, int view, size_t offset) {
  const json& v = d.j["bufferViews"][static_cast<size_t>(view)];
  const std::string& buffer = d.buffers.at(v.value("buffer", 0u));
  return buffer.data() + v.value("byteOffset", size_t{0}) + offset;
}

Column decode(const Doc& d, int index) {
  const json& a = d.j["accessors"][static_cast<size_t>(index)];
  Column c;
  c.component_type = a["componentType"];
  c.type = a["type"];
  c.normalized = a.value("normalized", false);
  const size_t count = a["count"];
  const int n = components_of(c.type);
  const int size = bytes_of(c.component_type);
  c.rows.assign(count, std::vector<double>(static_cast<size_t>(n), 0.0));
  if (a.contains("bufferView")) {
    const int view = a["bufferView"];
    const size_t stride = d.j["bufferViews"][static_cast<size_t>(view)].value(
        "byteStride", static_cast<size_t>(n * size));
    const char* base = view_data(d, view, a.value("byteOffset", size_t{0}));
    for (size_t i = 0; i < count; ++i) {
      for (int k = 0; k < n; ++k) {
        c.rows[i][static_cast<size_t>(k)] =
            number_at(base + i * stride + k * size, c.component_type);
      }
    }
  }
  if (a.contains("sparse")) {
    const json& s = a["sparse"];
    const size_t sc = s["count"];
    const int itype = s["indices"]["componentType"];
    const char* ip = view_data(d, s["indices"]["bufferView"], s["indices"].value("byteOffset", 0u));
    const char* vp = view_data(d, s["values"]["bufferView"], s["values"].value("byteOffset", 0u));
    for (size_t i = 0; i < sc; ++i) {
      const auto target = static_cast<size_t>(number_at(ip + i * bytes_of(itype), itype));
      for (int k = 0; k < n; ++k) {
        c.rows[target][static_cast<size_t>(k)] =
            number_at(vp + (i * n + k) * size, c.component_type);
      }
    }
  }
  return c;
}

using Corners = std::array<size_t, 3>;

// A primitive's triangles as the glTF spec defines lists, strips and fans.
std::vector<Corners> triangles_of(const Doc& d, const json& prim) {
  std::vector<size_t> v;
  if (prim.contains("indices")) {
    for (const auto& row : decode(d, prim["indices"]).rows)
      v.push_back(static_cast<size_t>(row[0]));
  } else {
    const size_t n = d.j["accessors"][prim["attributes"]["POSITION"].get<size_t>()]["count"];
    for (size_t i = 0; i < n; ++i) v.push_back(i);
  }
  const int mode = prim.value("mode", 4);
  std::vector<Corners> out;
  if (mode == 4) {
    for (size_t i = 0; i + 2 < v.size(); i += 3) out.push_back({v[i], v[i + 1], v[i + 2]});
  } else if (mode == 5) {
    for (size_t i = 0; i + 2 < v.size(); ++i) {
      out.push_back({v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]});
    }
  } else if (mode == 6) {
    for (size_t i = 0; i + 2 < v.size(); ++i) out.push_back({v[i + 1], v[i + 2], v[0]});
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// The check of one node-per-part output against its input.

// One mesh instance of the input scene: its node, and per primitive the scene's triangles
// (indices into GltfScene::origins) in primitive order.
struct Instance {
  int32_t node = -1;
  int32_t mesh = -1;
  std::map<int32_t, std::vector<size_t>> triangles;
  std::set<int32_t> labels;
};

std::vector<Instance> instances_of(const GltfScene& s, const std::vector<int32_t>& labels) {
  std::vector<Instance> out;
  for (size_t t = 0; t < s.origins.size(); ++t) {
    const GltfFaceOrigin& o = s.origins[t];
    if (out.empty() || out.back().node != o.node) out.push_back({o.node, o.mesh, {}, {}});
    out.back().triangles[o.primitive].push_back(t);
    out.back().labels.insert(labels[t]);
  }
  return out;
}

// A triangle in world space, its corners in order.
using World = std::array<double, 9>;

World world_of(const GltfScene& s, size_t t) {
  World w{};
  for (size_t c = 0; c < 3; ++c) {
    const Vec3& p = s.mesh.positions[static_cast<size_t>(s.mesh.triangles[t][c])];
    for (size_t k = 0; k < 3; ++k) w[3 * c + k] = p[static_cast<int>(k)];
  }
  return w;
}

void expect_same_worlds(std::vector<World> want, std::vector<World> got, const std::string& what) {
  ASSERT_EQ(want.size(), got.size()) << what;
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  for (size_t i = 0; i < want.size(); ++i) {
    for (size_t k = 0; k < 9; ++k) {
      ASSERT_NEAR(want[i][k], got[i][k], 1e-9 * (1 + std::abs(want[i][k])))
          << what << ": triangle " << i << " of " << want.size();
    }
  }
}

// The name part nodes of input node `node` take: the node's, else its mesh's, else node<i>.
std::string base_name(const json& j, int32_t node, int32_t mesh) {
  const json& n = j["nodes"][static_cast<size_t>(node)];
  if (n.contains("name") && !n["name"].get<std::string>().empty()) return n["name"];
  const json& m = j["meshes"][static_cast<size_t>(mesh)];
  if (m.contains("name") && !m["name"].get<std::string>().empty()) return m["name"];
  return "node" + std::to_string(node);
}

// What expect_node_per_part counted.
struct Counted {
  size_t part_nodes = 0;
  size_t faces = 0;
  size_t primitives = 0;
  std::set<std::string> attributes;  // compared, over all primitives
  size_t targets = 0;                // morph targets compared
};

// Attribute `name` of input primitive `in_prim` against `out_prim`'s: type, and the row at
// every corner of the selected input triangles and the matching output ones.
void expect_same_attribute(const Doc& in, int in_acc, const Doc& out, int out_acc,
                           const std::vector<Corners>& in_tris,
                           const std::vector<Corners>& out_tris, const std::string& what) {
  const Column a = decode(in, in_acc);
  const Column b = decode(out, out_acc);
  ASSERT_EQ(a.component_type, b.component_type) << what;
  ASSERT_EQ(a.type, b.type) << what;
  ASSERT_EQ(a.normalized, b.normalized) << what;
  for (size_t t = 0; t < in_tris.size(); ++t) {
    for (size_t c = 0; c < 3; ++c) {
      ASSERT_EQ(a.rows.at(in_tris[t][c]), b.rows.at(out_tris[t][c]))
          << what << ": triangle " << t << " corner " << c;
    }
  }
}

// Output primitive `po` as part `label` of input primitive `pi` (whose triangles in the
// instance are `in_triangles`, scene indices).
void expect_part_primitive(const Doc& in, const json& pi, const GltfScene& in_scene,
                           const std::vector<size_t>& in_triangles,
                           const std::vector<int32_t>& labels, int32_t label, const Doc& out,
                           const json& po, bool color_parts, const std::string& what,
                           Counted* counted) {
  const std::vector<Corners> all_in = triangles_of(in, pi);
  std::vector<Corners> in_tris;
  for (size_t t : in_triangles) {
    if (labels[t] == label)
      in_tris.push_back(all_in.at(static_cast<size_t>(in_scene.origins[t].triangle)));
  }
  const std::vector<Corners> out_tris = triangles_of(out, po);
  ASSERT_EQ(out_tris.size(), in_tris.size()) << what << ": faces of the part";
  counted->faces += out_tris.size();
  ++counted->primitives;
  EXPECT_EQ(po.value("material", -1), pi.value("material", -1)) << what;
  const json& ia = pi["attributes"];
  const json& oa = po["attributes"];
  for (const auto& [name, acc] : ia.items()) {
    if (name == "_FEATURE_ID_0" || (color_parts && name == "COLOR_0")) continue;
    ASSERT_TRUE(oa.contains(name)) << what << ": " << name << " is missing";
    expect_same_attribute(in, acc, out, oa[name], in_tris, out_tris, what + " " + name);
    counted->attributes.insert(name);
  }
  // Labels survive as a constant feature id.
  ASSERT_TRUE(oa.contains("_FEATURE_ID_0")) << what;
  for (const auto& row : decode(out, oa["_FEATURE_ID_0"]).rows) {
    ASSERT_EQ(row[0], label) << what << ": _FEATURE_ID_0";
  }
  EXPECT_EQ(po["extensions"]["EXT_mesh_features"]["featureIds"][0]["featureCount"], 1) << what;
  EXPECT_EQ(oa.contains("COLOR_0"), color_parts || ia.contains("COLOR_0")) << what;
  // Compacted: every vertex is used; POSITION's bounds are its values' own.
  const Column pos = decode(out, oa["POSITION"]);
  std::set<size_t> used;
  for (const Corners& c : out_tris) used.insert(c.begin(), c.end());
  EXPECT_EQ(used.size(), pos.rows.size()) << what << ": vertices not compacted";
  const json& pa = out.j["accessors"][oa["POSITION"].get<size_t>()];
  for (size_t k = 0; k < 3; ++k) {
    double lo = pos.rows[0][k], hi = lo;
    for (const auto& row : pos.rows) {
      lo = std::min(lo, row[k]);
      hi = std::max(hi, row[k]);
    }
    EXPECT_EQ(pa["min"][k].get<double>(), lo) << what << ": POSITION min";
    EXPECT_EQ(pa["max"][k].get<double>(), hi) << what << ": POSITION max";
  }
  // Morph targets, attribute by attribute.
  const json no_targets = json::array();
  const json& it = pi.contains("targets") ? pi["targets"] : no_targets;
  const json& ot = po.contains("targets") ? po["targets"] : no_targets;
  ASSERT_EQ(it.size(), ot.size()) << what << ": morph targets";
  for (size_t k = 0; k < it.size(); ++k) {
    for (const auto& [name, acc] : it[k].items()) {
      ASSERT_TRUE(ot[k].contains(name)) << what << ": target " << k << " " << name;
      expect_same_attribute(in, acc, out, ot[k][name], in_tris, out_tris,
                            what + " target " + std::to_string(k) + " " + name);
    }
    ++counted->targets;
  }
}

// Everything node_per_part promises of `out` (written from `in`, read by cefm as
// `in_scene` / `out_scene`, with one label per input triangle); fills `counted`.
void expect_node_per_part(const Doc& in, const GltfScene& in_scene,
                          const std::vector<int32_t>& labels, const Doc& out,
                          const GltfScene& out_scene, bool color_parts, Counted* counted_out) {
  Counted& counted = *counted_out;
  const std::vector<Instance> instances = instances_of(in_scene, labels);
  // Where each output triangle lies, by the part node cefm's reader found it under.
  std::map<int32_t, std::vector<World>> got_by_node;
  for (size_t t = 0; t < out_scene.origins.size(); ++t) {
    got_by_node[out_scene.origins[t].node].push_back(world_of(out_scene, t));
  }
  EXPECT_EQ(out_scene.origins.size(), in_scene.origins.size()) << "triangles in the output";
  std::set<int32_t> split;
  for (const Instance& inst : instances) {
    const std::string at = "node " + std::to_string(inst.node);
    split.insert(inst.node);
    const json& nin = in.j["nodes"][static_cast<size_t>(inst.node)];
    const json& nout = out.j["nodes"][static_cast<size_t>(inst.node)];
    for (const char* key : {"name", "matrix", "translation", "rotation", "scale"}) {
      EXPECT_EQ(nin.contains(key), nout.contains(key)) << at << " " << key;
      if (nin.contains(key) && nout.contains(key)) {
        EXPECT_EQ(nin[key], nout[key]) << at << " " << key;
      }
    }
    for (const char* key : {"mesh", "skin", "weights"})
      EXPECT_FALSE(nout.contains(key)) << at << " " << key;
    const json in_children = nin.value("children", json::array());
    const json out_children = nout.value("children", json::array());
    ASSERT_EQ(out_children.size(), in_children.size() + inst.labels.size())
        << at << ": one child per part (" << inst.labels.size() << " labels)";
    for (size_t k = 0; k < in_children.size(); ++k)
      EXPECT_EQ(out_children[k], in_children[k]) << at;
    const std::string base = base_name(in.j, inst.node, inst.mesh);
    const json& mesh_in = in.j["meshes"][static_cast<size_t>(inst.mesh)];
    size_t k = in_children.size();
    for (int32_t label : inst.labels) {
      const int32_t child = out_children[k++];
      const std::string name = base + ".part" + std::to_string(label);
      const std::string what = at + " " + name;
      ++counted.part_nodes;
      const json& c = out.j["nodes"][static_cast<size_t>(child)];
      EXPECT_EQ(c.value("name", ""), name) << what;
      for (const char* key : {"matrix", "translation", "rotation", "scale", "children"}) {
        EXPECT_FALSE(c.contains(key)) << what << " has " << key;
      }
      for (const char* key : {"skin", "weights"}) {
        EXPECT_EQ(c.contains(key), nin.contains(key)) << what << " " << key;
        if (nin.contains(key) && c.contains(key)) {
          EXPECT_EQ(c[key], nin[key]) << what << " " << key;
        }
      }
      ASSERT_TRUE(c.contains("mesh")) << what;
      const json& m = out.j["meshes"][c["mesh"].get<size_t>()];
      EXPECT_EQ(m.value("name", ""), name) << what;
      for (const char* key : {"weights", "extras"}) {
        EXPECT_EQ(m.value(key, json()), mesh_in.value(key, json())) << what << " mesh " << key;
      }
      // Per input primitive holding faces of the label, in order, one output primitive.
      size_t po = 0;
      for (const auto& [pi, tris] : inst.triangles) {
        if (std::none_of(tris.begin(), tris.end(), [&](size_t t) { return labels[t] == label; })) {
          continue;
        }
        ASSERT_LT(po, m["primitives"].size()) << what << ": too few primitives";
        expect_part_primitive(in, mesh_in["primitives"][static_cast<size_t>(pi)], in_scene, tris,
                              labels, label, out, m["primitives"][po], color_parts,
                              what + " primitive " + std::to_string(po), &counted);
        ++po;
      }
      EXPECT_EQ(po, m["primitives"].size()) << what << ": too many primitives";
      // The part's faces where the input has that label's faces of this instance.
      std::vector<World> want;
      for (const auto& [pi, tris] : inst.triangles) {
        for (size_t t : tris) {
          if (labels[t] == label) want.push_back(world_of(in_scene, t));
        }
      }
      expect_same_worlds(want, got_by_node[child], what + ": faces in world space");
    }
  }
  // Morph weight animations follow the parts; other channels stay as they were.
  const json no_animations = json::array();
  const json& ain = in.j.contains("animations") ? in.j["animations"] : no_animations;
  const json& aout = out.j.contains("animations") ? out.j["animations"] : no_animations;
  EXPECT_EQ(ain.size(), aout.size());
  for (size_t a = 0; a < std::min(ain.size(), aout.size()); ++a) {
    std::multiset<std::string> want, got;
    for (const json& ch : ain[a]["channels"]) {
      const int32_t node = ch["target"].value("node", -1);
      if (ch["target"]["path"] == "weights" && split.count(node)) {
        const json& children = out.j["nodes"][static_cast<size_t>(node)]["children"];
        const size_t first =
            in.j["nodes"][static_cast<size_t>(node)].value("children", json::array()).size();
        for (size_t k = first; k < children.size(); ++k) {
          json moved = ch;
          moved["target"]["node"] = children[k];
          want.insert(moved.dump());
        }
      } else {
        want.insert(ch.dump());
      }
    }
    for (const json& ch : aout[a]["channels"]) got.insert(ch.dump());
    EXPECT_EQ(want, got) << "animation " << a << " channels";
  }
  EXPECT_EQ(counted.faces, in_scene.origins.size()) << "faces over all part meshes";
  // Extensions: the input's still declared, required ones unchanged, labels' one added.
  const json used = out.j.value("extensionsUsed", json::array());
  for (const json& e : in.j.value("extensionsUsed", json::array())) {
    EXPECT_NE(std::find(used.begin(), used.end(), e), used.end()) << e;
  }
  EXPECT_NE(std::find(used.begin(), used.end(), json("EXT_mesh_features")), used.end());
  EXPECT_EQ(out.j.value("extensionsRequired", json()), in.j.value("extensionsRequired", json()));
  // No mesh left behind that no node uses, unless the input had it so.
  std::set<size_t> used_meshes;
  for (const json& n : out.j["nodes"]) {
    if (n.contains("mesh")) used_meshes.insert(n["mesh"].get<size_t>());
  }
  std::set<size_t> unused_in;
  for (size_t m = 0; m < in.j.value("meshes", json::array()).size(); ++m) unused_in.insert(m);
  for (const json& n : in.j["nodes"]) {
    if (n.contains("mesh")) unused_in.erase(n["mesh"].get<size_t>());
  }
  EXPECT_EQ(out.j["meshes"].size(), used_meshes.size() + unused_in.size()) << "meshes no node uses";
}

GltfScene must_parse_glb(const std::string& bytes, const std::string& name = "parts.glb") {
  auto r = parse_glb(bytes, name);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
  if (!r.ok()) return {};
  return std::move(r).value();
}

GltfScene must_read(const fs::path& file) {
  auto r = read_gltf(file.string());
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
  if (!r.ok()) return {};
  return std::move(r).value();
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out << bytes;
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(CEFM_BINARY_DIR) / "test_gltf_parts" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Validates `files`; EXPECTs no errors (skips without node, fails so under CI).
void expect_valid(const std::vector<std::string>& files, const std::string& log) {
  CEFM_REQUIRE(gltf_testing::have_validator(),
               "node or node_modules/gltf-validator missing (scripts/install-deps.sh, or `npm "
               "ci` in the source folder, installs them): outputs written but not validated");
  std::string report;
  const int status = gltf_testing::validate(files, &report, log);
  std::cout << report;
  EXPECT_EQ(status, 0) << report;
}

// ---------------------------------------------------------------------------------------
// A document with everything node_per_part must carry over.

template <typename T>
int data_accessor(Builder& b, const std::vector<T>& v, int component_type, size_t count,
                  const std::string& type, bool normalized = false, int target = 34962) {
  return b.accessor(b.view(v.data(), v.size() * sizeof(T), target), component_type, count, type,
                    normalized);
}

// A skinned, morphing mesh of two primitives (a float list with normals, normalised UVs with
// a sparse substitute, byte colours, joints, weights, a custom attribute and two morph
// targets; a quantised strip with all-sparse UVs) instanced by a named node, by a nameless
// scaled one, both skinned; a plain nameless mesh under a mirrored nameless node; morph
// weights animated on both instances, a joint's rotation too.
std::string rigged_document() {
  Builder b;
  // Primitive 0: a 4 x 2 grid, six triangles.
  std::vector<float> grid, normals, temps, weights;
  std::vector<uint16_t> uv;
  std::vector<uint8_t> colors, joints;
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      const int v = y * 4 + x;
      grid.insert(grid.end(), {static_cast<float>(x), static_cast<float>(y), 0.0f});
      normals.insert(normals.end(), {0.0f, 0.0f, 1.0f});
      uv.insert(uv.end(), {static_cast<uint16_t>(x * 20000), static_cast<uint16_t>(y * 60000)});
      colors.insert(colors.end(),
                    {static_cast<uint8_t>(40 * v), 200, static_cast<uint8_t>(255 - 9 * v), 255});
      const float w = static_cast<float>(x) / 3.0f;
      joints.insert(joints.end(), {0, static_cast<uint8_t>(x > 0 ? 1 : 0), 0, 0});
      weights.insert(weights.end(), {1.0f - w, w, 0.0f, 0.0f});
      temps.push_back(10.0f + static_cast<float>(v));
    }
  }
  const int pos0 = b.positions(grid);
  const int nrm0 = data_accessor(b, normals, kFloat, 8, "VEC3");
  const int uv0 = data_accessor(b, uv, kUShort, 8, "VEC2", true);
  {
    const std::vector<uint8_t> idx = {5};
    const std::vector<uint16_t> val = {1234, 4321};
    b.doc()["accessors"][static_cast<size_t>(uv0)]["sparse"] = {
        {"count", 1},
        {"indices", {{"bufferView", b.view(idx.data(), 1)}, {"componentType", kUByte}}},
        {"values", {{"bufferView", b.view(val.data(), 4)}}}};
  }
  const int col0 = data_accessor(b, colors, kUByte, 8, "VEC4", true);
  const int jnt0 = data_accessor(b, joints, kUByte, 8, "VEC4");
  const int wgt0 = data_accessor(b, weights, kFloat, 8, "VEC4");
  const int tmp0 = data_accessor(b, temps, kFloat, 8, "SCALAR");
  std::vector<float> up, side, bend;
  for (int v = 0; v < 8; ++v) {
    up.insert(up.end(), {0.0f, 0.0f, 0.1f * static_cast<float>(v)});
    side.insert(side.end(), {0.05f * static_cast<float>(v % 4), 0.0f, 0.0f});
    bend.insert(bend.end(), {0.0f, 0.01f * static_cast<float>(v), 0.0f});
  }
  const int up0 = b.positions(up);
  const int bend0 = data_accessor(b, bend, kFloat, 8, "VEC3");
  const int side0 = b.positions(side);
  const std::vector<uint16_t> idx0 = {0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6};
  json p0 = {
      {"attributes",
       {{"POSITION", pos0},
        {"NORMAL", nrm0},
        {"TEXCOORD_0", uv0},
        {"COLOR_0", col0},
        {"JOINTS_0", jnt0},
        {"WEIGHTS_0", wgt0},
        {"_TEMPERATURE", tmp0}}},
      {"indices", b.indices(idx0, kUShort)},
      {"material", 0},
      {"targets", json::array({{{"POSITION", up0}, {"NORMAL", bend0}}, {{"POSITION", side0}}})}};
  // Primitive 1: a quantised strip of two triangles (SHORT normalised, stride 8).
  const std::vector<int16_t> q = {0, 0, 0, 0, 32767, 0, 0, 0, 0, 32767, 0, 0, 32767, 32767, 0, 0};
  const int qv = b.view(q.data(), q.size() * 2, 34962);
  b.doc()["bufferViews"][static_cast<size_t>(qv)]["byteStride"] = 8;
  const int pos1 = b.accessor(qv, kShort, 4, "VEC3", true);
  b.doc()["accessors"][static_cast<size_t>(pos1)]["min"] = {0, 0, 0};
  b.doc()["accessors"][static_cast<size_t>(pos1)]["max"] = {32767, 32767, 0};
  const int uv1 = b.accessor(-1, kFloat, 4, "VEC2");
  {
    const std::vector<uint8_t> idx = {1, 3};
    const std::vector<float> val = {0.5f, 0.25f, 1.0f, 1.0f};
    b.doc()["accessors"][static_cast<size_t>(uv1)]["sparse"] = {
        {"count", 2},
        {"indices", {{"bufferView", b.view(idx.data(), 2)}, {"componentType", kUByte}}},
        {"values", {{"bufferView", b.view(val.data(), 16)}}}};
  }
  const std::vector<uint8_t> j1 = {1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<float> w1 = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  const int jnt1 = data_accessor(b, j1, kUByte, 4, "VEC4");
  const int wgt1 = data_accessor(b, w1, kFloat, 4, "VEC4");
  const int up1 = b.positions({0, 0, 0.5f, 0, 0, 0.5f, 0, 0, 0, 0, 0, 0});
  const int side1 = b.positions({0.1f, 0, 0, 0.2f, 0, 0, 0.3f, 0, 0, 0.4f, 0, 0});
  json p1 = {{"attributes",
              {{"POSITION", pos1}, {"TEXCOORD_0", uv1}, {"JOINTS_0", jnt1}, {"WEIGHTS_0", wgt1}}},
             {"indices", b.indices(std::vector<uint8_t>{0, 1, 2, 3}, kUByte)},
             {"mode", 5},
             {"material", 1},
             {"targets", json::array({{{"POSITION", up1}}, {{"POSITION", side1}}})}};
  b.doc()["meshes"].push_back({{"name", "Blob"},
                               {"primitives", json::array({p0, p1})},
                               {"weights", {0.5, 0.25}},
                               {"extras", {{"targetNames", {"up", "side"}}}}});
  // Mesh 1: two plain triangles.
  const int pos2 = b.positions({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  const int nrm2 = b.positions({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});
  const std::vector<uint16_t> idx2 = {0, 1, 2, 0, 2, 3};
  b.doc()["meshes"].push_back(
      {{"primitives", json::array({{{"attributes", {{"POSITION", pos2}, {"NORMAL", nrm2}}},
                                    {"indices", b.indices(idx2, kUShort)}}})}});
  b.doc()["materials"] = json::array({{{"name", "skin"}}, {{"name", "cloth"}}});
  // The skin: joints Hip (node 2) and Knee (3), identity inverse bind matrices.
  std::vector<float> ibm;
  for (int m = 0; m < 2; ++m) {
    for (int k = 0; k < 16; ++k) ibm.push_back(k % 5 == 0 ? 1.0f : 0.0f);
  }
  const int ibm_acc = data_accessor(b, ibm, kFloat, 2, "MAT4", false, 0);
  b.doc()["skins"] = json::array({{{"joints", {2, 3}}, {"inverseBindMatrices", ibm_acc}}});
  b.node({{"name", "Rig"}, {"children", {1, 2, 4}}, {"translation", {1, 2, 3}}});
  b.node({{"name", "Body"}, {"mesh", 0}, {"skin", 0}, {"weights", {0.1, 0.2}}});
  b.node({{"name", "Hip"}, {"children", {3}}, {"translation", {0, 1, 0}}});
  b.node({{"name", "Knee"}, {"translation", {0, 1, 0}}});
  b.node({{"mesh", 0}, {"skin", 0}, {"scale", {2, 2, 2}}});
  b.node({{"mesh", 1}, {"scale", {-1, 1, 1}}});
  b.scene({0, 5});
  // Animations: both instances' morph weights, and the knee's rotation.
  const std::vector<float> times = {0.0f, 1.0f};
  const int time_acc = data_accessor(b, times, kFloat, 2, "SCALAR", false, 0);
  b.doc()["accessors"][static_cast<size_t>(time_acc)]["min"] = {0.0};
  b.doc()["accessors"][static_cast<size_t>(time_acc)]["max"] = {1.0};
  const std::vector<float> morph = {0.0f, 0.0f, 1.0f, 0.5f};
  const int morph_acc = data_accessor(b, morph, kFloat, 4, "SCALAR", false, 0);
  const std::vector<float> turn = {0, 0, 0, 1, 0, 0, 0.70710677f, 0.70710677f};
  const int turn_acc = data_accessor(b, turn, kFloat, 2, "VEC4", false, 0);
  b.doc()["animations"] = json::array(
      {{{"name", "wobble"},
        {"samplers", json::array({{{"input", time_acc}, {"output", morph_acc}},
                                  {{"input", time_acc}, {"output", turn_acc}}})},
        {"channels",
         json::array({{{"sampler", 0}, {"target", {{"node", 1}, {"path", "weights"}}}},
                      {{"sampler", 1}, {"target", {{"node", 3}, {"path", "rotation"}}}},
                      {{"sampler", 0}, {"target", {{"node", 4}, {"path", "weights"}}}}})}}});
  b.doc()["extensionsUsed"] = {"KHR_mesh_quantization"};
  b.doc()["extensionsRequired"] = {"KHR_mesh_quantization"};
  return b.glb();
}

// Labels of rigged_document's 18 triangles in scene order: Body 6 + 2, the nameless instance
// 6 + 2, the plain mesh 2. Body's part 0 lies in primitive 0 only, part 3 in primitive 1 only,
// part 2 in both; the other instance has parts 5 and 7, the plain mesh one part.
const std::vector<int32_t> kRiggedLabels = {0, 0, 1, 1, 2, 2, 2, 3, 5, 5, 5, 5, 5, 5, 5, 7, 1, 1};

TEST(GltfNodePerPart, RiggedMorphingDocumentKeepsEverythingPerPart) {
  const std::string input = rigged_document();
  const GltfScene in_scene = must_parse_glb(input, "rigged.glb");
  ASSERT_EQ(in_scene.origins.size(), kRiggedLabels.size());
  const Doc in = doc_of_glb(input);
  const fs::path dir = scratch("rigged");
  std::vector<std::string> files = {(dir / "rigged_input.glb").string()};
  write_bytes(files[0], input);
  for (bool color : {false, true}) {
    SCOPED_TRACE(color ? "color_parts" : "plain");
    GltfWriteOptions o;
    o.node_per_part = true;
    o.color_parts = color;
    auto bytes = format_gltf_labelled(in_scene, kRiggedLabels, o, true);
    ASSERT_TRUE(bytes.ok()) << bytes.error().message();
    const Doc out = doc_of_glb(bytes.value());
    const GltfScene out_scene = must_parse_glb(bytes.value());
    Counted c;
    expect_node_per_part(in, in_scene, kRiggedLabels, out, out_scene, color, &c);
    EXPECT_EQ(c.part_nodes, 4u + 2u + 1u);
    EXPECT_EQ(c.primitives, 5u + 3u + 1u);
    EXPECT_EQ(c.targets, 2u * (5u + 3u));
    for (const char* a :
         {"POSITION", "NORMAL", "TEXCOORD_0", "JOINTS_0", "WEIGHTS_0", "_TEMPERATURE"}) {
      EXPECT_TRUE(c.attributes.count(a)) << a << " not compared";
    }
    // The labels read back per triangle through the feature ids.
    std::multiset<std::pair<World, int32_t>> want, got;
    for (size_t t = 0; t < kRiggedLabels.size(); ++t) {
      want.insert({world_of(in_scene, t), kRiggedLabels[t]});
      got.insert({world_of(out_scene, t), out_scene.feature_ids.at(t)});
    }
    EXPECT_EQ(want, got);
    // Names as promised: the node's, the mesh's, node<i>.
    std::set<std::string> names;
    for (const json& n : out.j["nodes"]) names.insert(n.value("name", ""));
    for (const char* n : {"Body.part0", "Body.part1", "Body.part2", "Body.part3", "Blob.part5",
                          "Blob.part7", "node5.part1"}) {
      EXPECT_TRUE(names.count(n)) << n;
    }
    // The same as JSON glTF, its buffer in a data URI.
    auto text = format_gltf_labelled(in_scene, kRiggedLabels, o, false);
    ASSERT_TRUE(text.ok()) << text.error().message();
    auto again = parse_gltf_json(text.value(), "parts.gltf");
    ASSERT_TRUE(again.ok()) << again.error().message();
    std::vector<World> a, b;
    for (size_t t = 0; t < out_scene.origins.size(); ++t) a.push_back(world_of(out_scene, t));
    for (size_t t = 0; t < again.value().origins.size(); ++t)
      b.push_back(world_of(again.value(), t));
    expect_same_worlds(a, b, "JSON glTF against GLB");
    const std::string stem = color ? "rigged_colors" : "rigged";
    files.push_back((dir / (stem + ".glb")).string());
    write_bytes(files.back(), bytes.value());
    files.push_back((dir / (stem + ".gltf")).string());
    write_bytes(files.back(), text.value());
  }
  expect_valid(files, "test_gltf_parts_rigged.log");
}

TEST(GltfNodePerPart, OnePartKeepsOneChildAndOtherModesTheirMesh) {
  // A mesh with a triangle primitive and a line primitive: one label gives one child; the
  // lines, which have no faces to label, stay on the node.
  Builder b;
  const int p = b.positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const int m = b.mesh(p);
  b.doc()["meshes"][static_cast<size_t>(m)]["primitives"].push_back(
      {{"attributes", {{"POSITION", p}}}, {"mode", 1}});
  b.doc()["meshes"][static_cast<size_t>(m)]["name"] = "wire";
  b.node({{"mesh", m}, {"translation", {0, 0, 4}}});
  b.scene({0});
  const GltfScene s = must_parse_glb(b.glb());
  ASSERT_EQ(s.origins.size(), 1u);
  GltfWriteOptions o;
  o.node_per_part = true;
  auto bytes = format_gltf_labelled(s, {3}, o, true);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message();
  const Doc out = doc_of_glb(bytes.value());
  const json& n = out.j["nodes"][0];
  ASSERT_EQ(n["children"], json::array({1}));
  EXPECT_EQ(out.j["nodes"][1]["name"], "wire.part3");
  ASSERT_TRUE(n.contains("mesh"));
  const json& kept = out.j["meshes"][n["mesh"].get<size_t>()];
  ASSERT_EQ(kept["primitives"].size(), 1u);
  EXPECT_EQ(kept["primitives"][0]["mode"], 1);
  const json& part = out.j["meshes"][out.j["nodes"][1]["mesh"].get<size_t>()];
  ASSERT_EQ(part["primitives"].size(), 1u);
  EXPECT_FALSE(part["primitives"][0].contains("mode"));
  const GltfScene back = must_parse_glb(bytes.value());
  ASSERT_EQ(back.origins.size(), 1u);
  EXPECT_EQ(back.origins[0].node, 1);
  expect_same_worlds({world_of(s, 0)}, {world_of(back, 0)}, "the one face");
}

TEST(GltfNodePerPart, PointerAnimationsAndGpuInstancingFollowTheParts) {
  // A morphing quad drawn three times by EXT_mesh_gpu_instancing, its weights animated
  // through KHR_animation_pointer.
  Builder b;
  const int p = b.positions({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  const int lift = b.positions({0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0});
  const int m = b.mesh(p, b.indices(std::vector<uint16_t>{0, 1, 2, 0, 2, 3}, kUShort));
  b.doc()["meshes"][static_cast<size_t>(m)]["primitives"][0]["targets"] = {{{"POSITION", lift}}};
  b.doc()["meshes"][static_cast<size_t>(m)]["weights"] = {0.0};
  const std::vector<float> shifts = {0, 0, 0, 2, 0, 0, 4, 0, 0};
  const int shift = data_accessor(b, shifts, kFloat, 3, "VEC3", false, 0);
  b.node(
      {{"name", "Flag"},
       {"mesh", m},
       {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", shift}}}}}}}});
  b.scene({0});
  const std::vector<float> times = {0.0f, 1.0f}, values = {0.0f, 1.0f};
  const int t = data_accessor(b, times, kFloat, 2, "SCALAR", false, 0);
  b.doc()["accessors"][static_cast<size_t>(t)]["min"] = {0.0};
  b.doc()["accessors"][static_cast<size_t>(t)]["max"] = {1.0};
  const int v = data_accessor(b, values, kFloat, 2, "SCALAR", false, 0);
  b.doc()["animations"] = json::array(
      {{{"samplers", json::array({{{"input", t}, {"output", v}}})},
        {"channels",
         json::array({{{"sampler", 0},
                       {"target",
                        {{"path", "pointer"},
                         {"extensions",
                          {{"KHR_animation_pointer", {{"pointer", "/nodes/0/weights"}}}}}}}}})}}});
  b.doc()["extensionsUsed"] = {"EXT_mesh_gpu_instancing", "KHR_animation_pointer"};
  const std::string input = b.glb();
  const GltfScene s = must_parse_glb(input);
  ASSERT_EQ(s.origins.size(), 2u);
  GltfWriteOptions o;
  o.node_per_part = true;
  auto bytes = format_gltf_labelled(s, {0, 1}, o, true);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message();
  const Doc out = doc_of_glb(bytes.value());
  const json& n = out.j["nodes"][0];
  EXPECT_FALSE(n.contains("extensions"));
  ASSERT_EQ(n["children"], json::array({1, 2}));
  std::set<std::string> pointers;
  for (const json& c : out.j["animations"][0]["channels"]) {
    pointers.insert(c["target"]["extensions"]["KHR_animation_pointer"]["pointer"]);
    EXPECT_EQ(c["sampler"], 0);
  }
  EXPECT_EQ(pointers, (std::set<std::string>{"/nodes/1/weights", "/nodes/2/weights"}));
  for (int child : {1, 2}) {
    const json& c = out.j["nodes"][static_cast<size_t>(child)];
    EXPECT_EQ(c["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["TRANSLATION"], shift);
    EXPECT_EQ(out.j["meshes"][c["mesh"].get<size_t>()]["weights"], json::array({0.0}));
  }
  const fs::path dir = scratch("pointer");
  write_bytes(dir / "pointer_input.glb", input);
  write_bytes(dir / "pointer_parts.glb", bytes.value());
  expect_valid({(dir / "pointer_input.glb").string(), (dir / "pointer_parts.glb").string()},
               "test_gltf_parts_pointer.log");
}

TEST(GltfNodePerPart, ExcludesPrimitivePerPart) {
  const GltfScene s = must_parse_glb(rigged_document());
  GltfWriteOptions o;
  o.node_per_part = true;
  o.primitive_per_part = true;
  auto bytes = format_gltf_labelled(s, kRiggedLabels, o, true);
  ASSERT_FALSE(bytes.ok());
  EXPECT_NE(bytes.error().message().find("exclude each other"), std::string::npos);
  // The library refuses it as a usage error, whatever the format, and writes nothing.
  const fs::path dir = scratch("exclusive");
  const cefm::Mesh mesh = detail::to_mesh(cefm::box(1, 1, 1), "box");
  WriteOptions both;
  both.node_per_part = true;
  both.primitive_per_part = true;
  const std::vector<int32_t> labels(static_cast<size_t>(mesh.num_triangles()), 0);
  for (const char* name : {"box.glb", "box.seg"}) {
    try {
      cefm::write((dir / name).string(), mesh, labels, both);
      ADD_FAILURE() << name << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kUsage) << name;
      EXPECT_NE(std::string(e.what()).find("node_per_part"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / name)) << name;
  }
  EXPECT_THROW(validate(both), Error);
  // The command line says so before it reads the mesh (which does not even exist here).
  for (const char* command : {"segment", "batch"}) {
    std::vector<std::string> args = {"cefm", command, (dir / "missing.off").string(),
                                     "--node-per-part", "--primitive-per-part"};
    if (std::string(command) == "segment") {
      args.insert(args.end(), {"-o", (dir / "out.glb").string()});
    } else {
      args.insert(args.end(), {"--out-dir", (dir / "out").string(), "--format", "glb", "--quiet"});
    }
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    EXPECT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), kExitUsage) << command;
  }
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(GltfNodePerPart, PlainMeshGivesOneRootWithAChildPerPart) {
  const TriMesh box = cefm::box(1, 2, 3);
  std::vector<int32_t> labels(static_cast<size_t>(box.num_faces()));
  for (size_t f = 0; f < labels.size(); ++f) labels[f] = static_cast<int32_t>(f % 3) * 2;
  const fs::path dir = scratch("plain");
  const fs::path out = dir / "box_parts.glb";
  GltfWriteOptions o;
  o.node_per_part = true;
  ASSERT_TRUE(
      write_glb_mesh(out.string(), box.positions(), box.triangles(), labels, o, "box").ok());
  const Doc d = load_doc(out);
  ASSERT_EQ(d.j["scenes"][0]["nodes"], json::array({0}));
  const json& root = d.j["nodes"][0];
  EXPECT_EQ(root["name"], "box");
  EXPECT_FALSE(root.contains("mesh"));
  ASSERT_EQ(root["children"].size(), 3u);
  const GltfScene back = must_read(out);
  ASSERT_EQ(back.origins.size(), labels.size());
  std::map<std::string, std::vector<World>> got;
  for (size_t t = 0; t < back.origins.size(); ++t) {
    got[d.j["nodes"][static_cast<size_t>(back.origins[t].node)]["name"]].push_back(
        world_of(back, t));
  }
  for (int32_t l : {0, 2, 4}) {
    std::vector<World> want;
    for (size_t t = 0; t < labels.size(); ++t) {
      if (labels[t] != l) continue;
      World w{};
      for (size_t c = 0; c < 3; ++c) {
        const Vec3 p =
            box.position(box.triangles()[t][static_cast<int>(c)]).cast<float>().cast<double>();
        for (size_t k = 0; k < 3; ++k) w[3 * c + k] = p[static_cast<int>(k)];
      }
      want.push_back(w);
    }
    expect_same_worlds(want, got["box.part" + std::to_string(l)], "part " + std::to_string(l));
  }
  // Through the library: a mesh read from OFF gets its file's stem.
  const fs::path off = dir / "cube.off";
  {
    std::ofstream f(off);
    f << "OFF\n" << box.positions().size() << " " << box.triangles().size() << " 0\n";
    for (const Vec3& p : box.positions()) f << p.x() << " " << p.y() << " " << p.z() << "\n";
    for (const Tri& t : box.triangles()) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  }
  const cefm::Mesh mesh = cefm::read_mesh(off.string());
  WriteOptions w;
  w.node_per_part = true;
  cefm::write((dir / "cube.glb").string(), mesh,
              std::vector<int32_t>(static_cast<size_t>(mesh.num_triangles()), 1), w);
  const Doc cube = load_doc(dir / "cube.glb");
  EXPECT_EQ(cube.j["nodes"][0]["name"], "cube");
  EXPECT_EQ(cube.j["nodes"][1]["name"], "cube.part1");
  expect_valid({out.string(), (dir / "cube.glb").string()}, "test_gltf_parts_plain.log");
}

// ---------------------------------------------------------------------------------------
// Real files, through the command line.

// `cefm segment INPUT -o OUT.glb -o OUT.seg --node-per-part` (quickly: initial stage, few
// rays; only the labels' existence matters here), then the full check of OUT.glb against
// INPUT and the labels of OUT.seg. Returns OUT.glb.
std::string segment_and_check(const fs::path& input, const fs::path& dir) {
  const std::string stem = input.stem().string();
  const fs::path glb = dir / (stem + "_parts.glb");
  const fs::path seg = dir / (stem + ".seg");
  std::vector<std::string> args = {"cefm",       "segment", input.string(), "-o",
                                   glb.string(), "-o",      seg.string(),   "--node-per-part",
                                   "--stage",    "initial", "--param",      "sdf.rays=6"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  EXPECT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), kExitOk) << stem;
  const GltfScene in_scene = must_read(input);
  const std::vector<int32_t> labels =
      read_labels(seg.string(), static_cast<int64_t>(in_scene.origins.size()));
  const Doc in = load_doc(input);
  const Doc out = load_doc(glb);
  const GltfScene out_scene = must_read(glb);
  Counted c;
  expect_node_per_part(in, in_scene, labels, out, out_scene, false, &c);
  std::cout << stem << ": " << instances_of(in_scene, labels).size() << " mesh instances, "
            << c.part_nodes << " part nodes, " << c.primitives << " part primitives, " << c.faces
            << " faces; attributes compared:";
  for (const std::string& a : c.attributes) std::cout << " " << a;
  std::cout << "; morph targets compared: " << c.targets << "\n";
  return glb.string();
}

TEST(GltfNodePerPartData, SampleModelsAsPartNodesValidateAndKeepTheirFaces) {
  CEFM_REQUIRE_DATA("gltf");
  const std::vector<fs::path> models = gltf_testing::sample_models();
  ASSERT_FALSE(models.empty()) << "no .glb files in " << test::data_path("gltf");
  const fs::path dir = scratch("samples");
  std::vector<std::string> written;
  for (const fs::path& model : models) {
    SCOPED_TRACE(model.filename().string());
    written.push_back(segment_and_check(model, dir));
  }
  expect_valid(written, "test_gltf_parts_samples.log");
}

// Morph targets animated by weights (AnimatedMorphCube) and a skin in data URIs
// (simple_skin), from Debian's assimp-testmodels.
TEST(GltfNodePerPartData, AssimpMorphAndSkinModels) {
  const fs::path dir = "/usr/share/assimp/models/glTF2";
  CEFM_REQUIRE_PATH(dir, "assimp-testmodels (Debian package)");
  const fs::path out = scratch("assimp");
  std::vector<std::string> written;
  for (const char* model : {"glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf",
                            "simple_skin/simple_skin.gltf"}) {
    SCOPED_TRACE(model);
    CEFM_REQUIRE_PATH(dir / model, "assimp-testmodels (Debian package)");
    written.push_back(segment_and_check(dir / model, out));
  }
  // cefm leaves the cube in one part; three parts of it, by hand, split its morph targets
  // and its weight animation three ways.
  const fs::path cube = dir / "glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf";
  const GltfScene in_scene = must_read(cube);
  std::vector<int32_t> labels(in_scene.origins.size());
  for (size_t t = 0; t < labels.size(); ++t) labels[t] = static_cast<int32_t>(t % 3);
  GltfWriteOptions o;
  o.node_per_part = true;
  const fs::path thirds = out / "AnimatedMorphCube_thirds.glb";
  const Status w = write_gltf_labelled(thirds.string(), in_scene, labels, o);
  ASSERT_TRUE(w.ok()) << w.error().message();
  Counted c;
  expect_node_per_part(load_doc(cube), in_scene, labels, load_doc(thirds), must_read(thirds), false,
                       &c);
  EXPECT_EQ(c.part_nodes, 3u);
  EXPECT_EQ(c.targets, 3u * 2u);
  EXPECT_EQ(load_doc(thirds).j["animations"][0]["channels"].size(), 3u);
  written.push_back(thirds.string());
  expect_valid(written, "test_gltf_parts_assimp.log");
}

}  // namespace
}  // namespace cefm::io
