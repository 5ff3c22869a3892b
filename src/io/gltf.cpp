// glTF 2.0 reader (through tinygltf, with every data range checked here before it is read)
// and the labelled glTF writer (which edits the input's JSON, so everything it does not
// understand passes through unchanged).
#include "io/gltf.h"

#include "io/palette.h"
#include "io/writers.h"

#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>
#include <utility>

namespace cefm::io {
namespace {

using nlohmann::json;

constexpr int kByte = TINYGLTF_COMPONENT_TYPE_BYTE;
constexpr int kUByte = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
constexpr int kShort = TINYGLTF_COMPONENT_TYPE_SHORT;
constexpr int kUShort = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
constexpr int kUInt = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;
constexpr int kArrayBuffer = TINYGLTF_TARGET_ARRAY_BUFFER;
constexpr int kElementArrayBuffer = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
constexpr const char* kFeatureAttribute = "_FEATURE_ID_0";
constexpr const char* kFeatureExtension = "EXT_mesh_features";

// The parsed document: tinygltf's model (buffers loaded, image bytes kept undecoded) for
// reading data, and the original JSON for writing back.
struct Document {
  tinygltf::Model model;
  json doc;
  size_t total_buffer_bytes = 0;
};

// Image loader that decodes nothing: bytes of images given by URI are kept as they are, so the
// writer can embed them; images in bufferViews stay there.
bool keep_image_bytes(tinygltf::Image* image, const int /*index*/, std::string* /*err*/,
                      std::string* /*warn*/, int /*width*/, int /*height*/,
                      const unsigned char* bytes, int size, void* /*user*/) {
  if (image->bufferView < 0 && bytes != nullptr && size > 0) {
    image->image.assign(bytes, bytes + size);
  }
  image->width = -1;
  image->height = -1;
  image->component = -1;
  return true;
}

int component_size(int type) {
  switch (type) {
    case kByte:
    case kUByte:
      return 1;
    case kShort:
    case kUShort:
      return 2;
    case kUInt:
    case kFloat:
      return 4;
    default:
      return 0;
  }
}

int component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
    case TINYGLTF_TYPE_MAT2:
      return 4;
    case TINYGLTF_TYPE_MAT3:
      return 9;
    case TINYGLTF_TYPE_MAT4:
      return 16;
    default:
      return 0;
  }
}

// offset + length <= size, without overflow.
bool fits(uint64_t offset, uint64_t length, uint64_t size) {
  return offset <= size && length <= size - offset;
}

// An accessor's elements copied out densely (sparse substitution applied), `elem` bytes each.
struct Dense {
  int component_type = 0;
  int type = 0;
  int components = 0;
  bool normalized = false;
  size_t count = 0;
  size_t elem = 0;
  std::vector<uint8_t> bytes;
};

std::string where_accessor(int index) { return "accessor " + std::to_string(index); }

// Checks a bufferView and the range [offset, offset + length) inside it; returns the pointer
// to its first byte, or the reason it is unusable.
Result<const uint8_t*> view_range(const Document& d, int view, uint64_t offset, uint64_t length,
                                  const std::string& name, const std::string& where) {
  const tinygltf::Model& m = d.model;
  if (view < 0 || static_cast<size_t>(view) >= m.bufferViews.size()) {
    return invalid_input(name, where, "bufferView " + std::to_string(view) + " does not exist");
  }
  const tinygltf::BufferView& bv = m.bufferViews[static_cast<size_t>(view)];
  if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= m.buffers.size()) {
    return invalid_input(name, where,
                         "bufferView " + std::to_string(view) + " names a missing buffer " +
                             std::to_string(bv.buffer));
  }
  const tinygltf::Buffer& buf = m.buffers[static_cast<size_t>(bv.buffer)];
  if (!fits(bv.byteOffset, bv.byteLength, buf.data.size())) {
    return invalid_input(name, where,
                         "bufferView " + std::to_string(view) + " (bytes " +
                             std::to_string(bv.byteOffset) + " + " +
                             std::to_string(bv.byteLength) + ") runs past the end of buffer " +
                             std::to_string(bv.buffer) + " (" + std::to_string(buf.data.size()) +
                             " bytes loaded)");
  }
  if (!fits(offset, length, bv.byteLength)) {
    return invalid_input(name, where,
                         "data (bytes " + std::to_string(offset) + " + " +
                             std::to_string(length) + ") runs past the end of bufferView " +
                             std::to_string(view) + " (" + std::to_string(bv.byteLength) +
                             " bytes)");
  }
  return buf.data.data() + bv.byteOffset + offset;
}

Result<Dense> read_accessor(const Document& d, int index, const std::string& name) {
  const tinygltf::Model& m = d.model;
  const std::string where = where_accessor(index);
  if (index < 0 || static_cast<size_t>(index) >= m.accessors.size()) {
    return invalid_input(name, where, "the accessor does not exist");
  }
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
  Dense out;
  out.component_type = a.componentType;
  out.type = a.type;
  out.normalized = a.normalized;
  out.count = a.count;
  out.components = component_count(a.type);
  const int csize = component_size(a.componentType);
  if (out.components == 0) return invalid_input(name, where, "unknown accessor type");
  if (csize == 0) {
    return invalid_input(name, where,
                         "unsupported componentType " + std::to_string(a.componentType));
  }
  if (csize < 4 && (a.type == TINYGLTF_TYPE_MAT2 || a.type == TINYGLTF_TYPE_MAT3 ||
                    a.type == TINYGLTF_TYPE_MAT4)) {
    return invalid_input(name, where, "matrices of 1- or 2-byte components are not supported");
  }
  out.elem = static_cast<size_t>(out.components) * static_cast<size_t>(csize);
  // Never allocate more than the file's data justifies (an accessor without bufferView is all
  // zeros and could claim any count).
  const uint64_t limit = std::max<uint64_t>(uint64_t{1} << 24, 16 * uint64_t{d.total_buffer_bytes});
  if (out.count > limit / out.elem) {
    return invalid_input(name, where,
                         "count " + std::to_string(out.count) + " is larger than the file's data");
  }
  out.bytes.assign(out.count * out.elem, 0);
  if (a.bufferView >= 0) {
    if (static_cast<size_t>(a.bufferView) >= m.bufferViews.size()) {
      return invalid_input(name, where,
                           "bufferView " + std::to_string(a.bufferView) + " does not exist");
    }
    const tinygltf::BufferView& bv = m.bufferViews[static_cast<size_t>(a.bufferView)];
    const size_t stride = bv.byteStride == 0 ? out.elem : bv.byteStride;
    if (stride < out.elem) {
      return invalid_input(name, where,
                           "byteStride " + std::to_string(stride) +
                               " is smaller than an element (" + std::to_string(out.elem) +
                               " bytes)");
    }
    if (out.count > 0) {
      if (out.count > bv.byteLength) {
        return invalid_input(name, where, "count " + std::to_string(out.count) +
                                              " does not fit in bufferView " +
                                              std::to_string(a.bufferView));
      }
      const uint64_t span = uint64_t{stride} * (out.count - 1) + out.elem;
      auto base = view_range(d, a.bufferView, a.byteOffset, span, name, where);
      if (!base) return base.error();
      const uint8_t* p = base.value();
      for (size_t i = 0; i < out.count; ++i) {
        std::memcpy(out.bytes.data() + i * out.elem, p + i * stride, out.elem);
      }
    }
  }
  if (a.sparse.isSparse) {
    const int sc = a.sparse.count;
    if (sc < 1 || static_cast<size_t>(sc) > out.count) {
      return invalid_input(name, where, "sparse count " + std::to_string(sc) + " is not in [1, " +
                                            std::to_string(out.count) + "]");
    }
    const int isize = component_size(a.sparse.indices.componentType);
    if (isize == 0 || a.sparse.indices.componentType == kByte ||
        a.sparse.indices.componentType == kShort || a.sparse.indices.componentType == kFloat) {
      return invalid_input(name, where, "sparse indices have an invalid componentType");
    }
    if (a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0) {
      return invalid_input(name, where, "negative sparse byteOffset");
    }
    const uint64_t n = static_cast<uint64_t>(sc);
    auto ip = view_range(d, a.sparse.indices.bufferView,
                         static_cast<uint64_t>(a.sparse.indices.byteOffset), n * isize, name,
                         where + " sparse indices");
    if (!ip) return ip.error();
    auto vp = view_range(d, a.sparse.values.bufferView,
                         static_cast<uint64_t>(a.sparse.values.byteOffset), n * out.elem, name,
                         where + " sparse values");
    if (!vp) return vp.error();
    for (uint64_t i = 0; i < n; ++i) {
      uint32_t target = 0;
      if (isize == 1) {
        target = ip.value()[i];
      } else if (isize == 2) {
        uint16_t v;
        std::memcpy(&v, ip.value() + 2 * i, 2);
        target = v;
      } else {
        std::memcpy(&target, ip.value() + 4 * i, 4);
      }
      if (target >= out.count) {
        return invalid_input(name, where, "sparse index " + std::to_string(target) +
                                              " out of range (count " +
                                              std::to_string(out.count) + ")");
      }
      std::memcpy(out.bytes.data() + size_t{target} * out.elem, vp.value() + i * out.elem,
                  out.elem);
    }
  }
  return out;
}

// Component c of element i as a number; normalised integers map to [0, 1] or [-1, 1].
double component_value(const Dense& d, size_t i, int c, bool apply_normalization) {
  const uint8_t* p = d.bytes.data() + i * d.elem;
  const bool norm = apply_normalization && d.normalized;
  switch (d.component_type) {
    case kByte: {
      int8_t v;
      std::memcpy(&v, p + c, 1);
      return norm ? std::max(v / 127.0, -1.0) : v;
    }
    case kUByte: {
      uint8_t v;
      std::memcpy(&v, p + c, 1);
      return norm ? v / 255.0 : v;
    }
    case kShort: {
      int16_t v;
      std::memcpy(&v, p + 2 * c, 2);
      return norm ? std::max(v / 32767.0, -1.0) : v;
    }
    case kUShort: {
      uint16_t v;
      std::memcpy(&v, p + 2 * c, 2);
      return norm ? v / 65535.0 : v;
    }
    case kUInt: {
      uint32_t v;
      std::memcpy(&v, p + 4 * c, 4);
      return norm ? v / 4294967295.0 : v;
    }
    default: {
      float v;
      std::memcpy(&v, p + 4 * c, 4);
      return v;
    }
  }
}

std::string where_primitive(int mesh, int prim) {
  return "mesh " + std::to_string(mesh) + " primitive " + std::to_string(prim);
}

// The primitive's vertex indices: its indices accessor, or 0..vertices-1 when it has none.
Result<std::vector<uint32_t>> primitive_indices(const Document& d, const tinygltf::Primitive& p,
                                                size_t vertices, int mesh, int prim,
                                                const std::string& name) {
  std::vector<uint32_t> idx;
  if (p.indices < 0) {
    if (vertices > std::numeric_limits<uint32_t>::max()) {
      return invalid_input(name, where_primitive(mesh, prim), "too many vertices");
    }
    idx.resize(vertices);
    for (size_t i = 0; i < vertices; ++i) idx[i] = static_cast<uint32_t>(i);
    return idx;
  }
  auto a = read_accessor(d, p.indices, name);
  if (!a) return a.error();
  const Dense& ia = a.value();
  if (ia.components != 1 ||
      (ia.component_type != kUByte && ia.component_type != kUShort && ia.component_type != kUInt)) {
    return invalid_input(name, where_primitive(mesh, prim),
                         "indices accessor " + std::to_string(p.indices) +
                             " is not SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
  }
  idx.resize(ia.count);
  for (size_t i = 0; i < ia.count; ++i) {
    const double v = component_value(ia, i, 0, false);
    if (v >= static_cast<double>(vertices)) {
      return invalid_input(name, where_primitive(mesh, prim),
                           "index " + std::to_string(static_cast<uint64_t>(v)) + " at position " +
                               std::to_string(i) + " out of range (" + std::to_string(vertices) +
                               " vertices)");
    }
    idx[i] = static_cast<uint32_t>(v);
  }
  return idx;
}

using Corners = std::array<uint32_t, 3>;

// Triangles of a list, strip or fan, in the order and orientation the glTF spec gives.
std::vector<Corners> expand_triangles(const std::vector<uint32_t>& v, int mode) {
  std::vector<Corners> out;
  const size_t n = v.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    out.reserve(n / 3);
    for (size_t i = 0; i + 2 < n; i += 3) out.push_back({v[i], v[i + 1], v[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 0; i + 2 < n; ++i) {
      if (i % 2 == 0) {
        out.push_back({v[i], v[i + 1], v[i + 2]});
      } else {
        out.push_back({v[i], v[i + 2], v[i + 1]});
      }
    }
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (size_t i = 0; i + 2 < n; ++i) out.push_back({v[i + 1], v[i + 2], v[0]});
  }
  return out;
}

bool is_triangle_mode(int mode) {
  return mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
         mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

int primitive_mode(const tinygltf::Primitive& p) { return p.mode < 0 ? 4 : p.mode; }

Result<Eigen::Matrix4d> local_transform(const tinygltf::Node& n, int index,
                                        const std::string& name) {
  const std::string where = "node " + std::to_string(index);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (!n.matrix.empty()) {
    if (n.matrix.size() != 16) return invalid_input(name, where, "matrix needs 16 numbers");
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) m(r, c) = n.matrix[static_cast<size_t>(c * 4 + r)];
    }
  } else {
    if ((!n.translation.empty() && n.translation.size() != 3) ||
        (!n.rotation.empty() && n.rotation.size() != 4) ||
        (!n.scale.empty() && n.scale.size() != 3)) {
      return invalid_input(name, where, "translation, rotation or scale has the wrong length");
    }
    Eigen::Affine3d t = Eigen::Affine3d::Identity();
    if (!n.translation.empty()) {
      t.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
    }
    if (!n.rotation.empty()) {
      Eigen::Quaterniond q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
      if (q.norm() > 0) t.rotate(q.normalized());
    }
    if (!n.scale.empty()) t.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
    m = t.matrix();
  }
  if (!m.allFinite()) return invalid_input(name, where, "the transform is not finite");
  return m;
}

const std::array<const char*, 3> kUndecodable = {
    "KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"};

// kInvalid naming the first required extension cefm cannot decode; checked on the JSON before
// tinygltf parses the rest (which could fail on the compressed data's missing bufferViews).
Status check_required_extensions(const json& doc, const std::string& name) {
  if (!doc.contains("extensionsRequired") || !doc["extensionsRequired"].is_array()) return Ok{};
  for (const json& ext : doc["extensionsRequired"]) {
    if (!ext.is_string()) continue;
    for (const char* bad : kUndecodable) {
      if (ext.get<std::string>() == bad) {
        return invalid_input(name, "extensionsRequired",
                             "the file requires the extension " + ext.get<std::string>() +
                                 ", which cefm cannot decode");
      }
    }
  }
  return Ok{};
}

Result<GltfScene> build_scene(std::shared_ptr<Document> doc, const std::string& name) {
  const tinygltf::Model& m = doc->model;
  GltfScene scene;
  std::vector<std::string>& warnings = scene.mesh.warnings;
  // Roots: the default scene, else scene 0, else every node that is nobody's child.
  std::vector<int> roots;
  if (!m.scenes.empty()) {
    size_t s = 0;
    if (m.defaultScene >= 0 && static_cast<size_t>(m.defaultScene) < m.scenes.size()) {
      s = static_cast<size_t>(m.defaultScene);
    } else if (m.defaultScene >= 0) {
      return invalid_input(name, "scene", "default scene " + std::to_string(m.defaultScene) +
                                              " does not exist");
    }
    roots = m.scenes[s].nodes;
  } else {
    std::vector<char> is_child(m.nodes.size(), 0);
    for (const tinygltf::Node& n : m.nodes) {
      for (int c : n.children) {
        if (c >= 0 && static_cast<size_t>(c) < m.nodes.size()) is_child[static_cast<size_t>(c)] = 1;
      }
    }
    for (size_t i = 0; i < m.nodes.size(); ++i) {
      if (!is_child[i]) roots.push_back(static_cast<int>(i));
    }
    if (!roots.empty()) warnings.push_back("the file has no scene: every root node is used");
  }

  std::vector<char> visited(m.nodes.size(), 0);
  struct Item {
    int node;
    Eigen::Matrix4d parent;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
    stack.push_back({*it, Eigen::Matrix4d::Identity()});
  }
  bool any_feature_ids = false;
  std::set<std::string> reported;
  auto warn_once = [&](const std::string& w) {
    if (reported.insert(w).second) warnings.push_back(w);
  };
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    if (item.node < 0 || static_cast<size_t>(item.node) >= m.nodes.size()) {
      return invalid_input(name, "node " + std::to_string(item.node), "the node does not exist");
    }
    if (visited[static_cast<size_t>(item.node)]) {
      return invalid_input(name, "node " + std::to_string(item.node),
                           "the node is reached twice (the node hierarchy is not a tree)");
    }
    visited[static_cast<size_t>(item.node)] = 1;
    const tinygltf::Node& node = m.nodes[static_cast<size_t>(item.node)];
    auto local = local_transform(node, item.node, name);
    if (!local) return local.error();
    const Eigen::Matrix4d world = item.parent * local.value();
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) {
      stack.push_back({*it, world});
    }
    if (node.mesh < 0) continue;
    if (static_cast<size_t>(node.mesh) >= m.meshes.size()) {
      return invalid_input(name, "node " + std::to_string(item.node),
                           "mesh " + std::to_string(node.mesh) + " does not exist");
    }
    const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
    const Eigen::Vector3d shift = world.topRightCorner<3, 1>();
    const bool flip = linear.determinant() < 0;
    const tinygltf::Mesh& mesh = m.meshes[static_cast<size_t>(node.mesh)];
    for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const tinygltf::Primitive& prim = mesh.primitives[pi];
      const int pidx = static_cast<int>(pi);
      const std::string where = where_primitive(node.mesh, pidx);
      const int mode = primitive_mode(prim);
      if (!is_triangle_mode(mode)) {
        warn_once(where + ": mode " + std::to_string(mode) + " is not triangles; skipped");
        continue;
      }
      auto pos_it = prim.attributes.find("POSITION");
      if (pos_it == prim.attributes.end()) {
        warn_once(where + ": no POSITION attribute; skipped");
        continue;
      }
      if (prim.extensions.count("KHR_draco_mesh_compression") > 0 &&
          pos_it->second >= 0 && static_cast<size_t>(pos_it->second) < m.accessors.size() &&
          m.accessors[static_cast<size_t>(pos_it->second)].bufferView < 0 &&
          !m.accessors[static_cast<size_t>(pos_it->second)].sparse.isSparse) {
        return invalid_input(name, where,
                             "the positions are stored only with the extension "
                             "KHR_draco_mesh_compression, which cefm cannot decode");
      }
      auto pos = read_accessor(*doc, pos_it->second, name);
      if (!pos) return pos.error();
      const Dense& pa = pos.value();
      if (pa.type != TINYGLTF_TYPE_VEC3 || pa.component_type == kUInt) {
        return invalid_input(name, where_accessor(pos_it->second),
                             "POSITION must be VEC3 of FLOAT or (quantised) 8/16-bit integers");
      }
      auto idx = primitive_indices(*doc, prim, pa.count, node.mesh, pidx, name);
      if (!idx) return idx.error();
      const std::vector<Corners> tris = expand_triangles(idx.value(), mode);
      if (mode == TINYGLTF_MODE_TRIANGLES && idx.value().size() % 3 != 0) {
        warn_once(where + ": index count is not a multiple of 3; the rest is ignored");
      }
      if (tris.empty()) continue;
      const size_t base = scene.mesh.positions.size();
      if (base + pa.count > static_cast<size_t>(std::numeric_limits<int32_t>::max()) ||
          scene.mesh.triangles.size() + tris.size() >
              static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
        return invalid_input(name, where, "the scene has more than 2^31 vertices or triangles");
      }
      for (size_t v = 0; v < pa.count; ++v) {
        const Eigen::Vector3d p(component_value(pa, v, 0, true), component_value(pa, v, 1, true),
                                component_value(pa, v, 2, true));
        const Eigen::Vector3d w = linear * p + shift;
        if (!w.allFinite()) {
          return invalid_input(name, where_accessor(pos_it->second),
                               "vertex " + std::to_string(v) + " is not finite");
        }
        scene.mesh.positions.push_back(w);
      }
      std::vector<int32_t> feature(pa.count, -1);
      bool has_feature = false;
      auto fit = prim.attributes.find(kFeatureAttribute);
      if (fit != prim.attributes.end()) {
        auto fa = read_accessor(*doc, fit->second, name);
        if (fa && fa.value().components == 1 && fa.value().count >= pa.count) {
          has_feature = true;
          for (size_t v = 0; v < pa.count; ++v) {
            const double id = component_value(fa.value(), v, 0, false);
            feature[v] = static_cast<int32_t>(std::lround(id));
          }
        } else {
          warn_once(where + ": unusable _FEATURE_ID_0 attribute ignored");
        }
      }
      if (has_feature && !any_feature_ids) {
        scene.feature_ids.assign(scene.mesh.triangles.size(), -1);
        any_feature_ids = true;
      }
      for (size_t t = 0; t < tris.size(); ++t) {
        Tri tri = {static_cast<int32_t>(base + tris[t][0]), static_cast<int32_t>(base + tris[t][1]),
                   static_cast<int32_t>(base + tris[t][2])};
        if (flip) std::swap(tri[1], tri[2]);
        scene.mesh.triangles.push_back(tri);
        scene.origins.push_back({item.node, node.mesh, pidx, static_cast<int32_t>(t)});
        if (any_feature_ids) scene.feature_ids.push_back(feature[tris[t][0]]);
      }
    }
  }
  const size_t nt = scene.mesh.triangles.size();
  scene.mesh.face_origin.resize(nt);
  for (size_t t = 0; t < nt; ++t) scene.mesh.face_origin[t] = static_cast<int32_t>(t);
  scene.mesh.input_faces = static_cast<int64_t>(nt);
  scene.model = std::move(doc);
  return scene;
}

// Common tail of both loaders: checks tinygltf's verdict and computes buffer totals.
Result<GltfScene> finish_load(std::shared_ptr<Document> doc, bool ok, const std::string& err,
                              const std::string& warn, const std::string& name) {
  if (!ok) {
    std::string reason = err.empty() ? "the file is not valid glTF" : err;
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == ' ')) reason.pop_back();
    return invalid_input(name, "", reason);
  }
  for (const tinygltf::Buffer& b : doc->model.buffers) doc->total_buffer_bytes += b.data.size();
  auto scene = build_scene(doc, name);
  if (scene && !warn.empty()) {
    size_t start = 0;
    while (start < warn.size()) {
      size_t end = warn.find('\n', start);
      if (end == std::string::npos) end = warn.size();
      if (end > start) scene.value().mesh.warnings.push_back(warn.substr(start, end - start));
      start = end + 1;
    }
  }
  return scene;
}

tinygltf::TinyGLTF make_loader() {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image_bytes, nullptr);
  return loader;
}

uint32_t read_u32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// ---------------------------------------------------------------------------------------
// Writing.

// The binary buffer of the written file, appended to in 4-byte aligned pieces.
class Bin {
 public:
  size_t append(const void* data, size_t size, size_t align = 4) {
    while (bytes_.size() % align != 0) bytes_.push_back('\0');
    const size_t offset = bytes_.size();
    bytes_.append(static_cast<const char*>(data), size);
    return offset;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
      return "VEC2";
    case TINYGLTF_TYPE_VEC3:
      return "VEC3";
    case TINYGLTF_TYPE_VEC4:
      return "VEC4";
    case TINYGLTF_TYPE_MAT2:
      return "MAT2";
    case TINYGLTF_TYPE_MAT3:
      return "MAT3";
    default:
      return "MAT4";
  }
}

struct Writer {
  const Document& src;
  const std::string& name;
  json out;
  Bin bin;
  std::map<int32_t, int> part_materials;  // label -> material index

  // A new bufferView + accessor over `count` elements of `elem` bytes. Vertex attributes get a
  // 4-byte aligned stride, as the spec requires.
  int add_accessor(const uint8_t* data, size_t count, size_t elem, int component_type, int type,
                   bool normalized, bool vertex_attribute, const json& min = json(),
                   const json& max = json()) {
    const size_t stride = vertex_attribute ? (elem + 3) / 4 * 4 : elem;
    std::string packed(count * stride, '\0');
    for (size_t i = 0; i < count; ++i) std::memcpy(&packed[i * stride], data + i * elem, elem);
    const size_t length = count == 0 ? 0 : (count - 1) * stride + elem;
    const size_t offset = bin.append(packed.data(), std::max<size_t>(length, 1));
    json view = {
        {"buffer", 0}, {"byteOffset", offset}, {"byteLength", std::max<size_t>(length, 1)}};
    if (vertex_attribute) {
      view["target"] = kArrayBuffer;
      if (stride != elem) view["byteStride"] = stride;
    } else {
      view["target"] = kElementArrayBuffer;
    }
    out["bufferViews"].push_back(view);
    json acc = {{"bufferView", out["bufferViews"].size() - 1},
                {"componentType", component_type},
                {"count", count},
                {"type", type_name(type)}};
    if (normalized) acc["normalized"] = true;
    if (!min.is_null()) acc["min"] = min;
    if (!max.is_null()) acc["max"] = max;
    out["accessors"].push_back(acc);
    return static_cast<int>(out["accessors"].size() - 1);
  }

  // Accessor `index`'s elements at `source` positions, as a new accessor; POSITION gets
  // min/max (the raw stored values, as the spec defines them).
  Result<int> gather(int index, const std::vector<uint32_t>& source, bool with_bounds) {
    auto d = read_accessor(src, index, name);
    if (!d) return d.error();
    const Dense& a = d.value();
    std::vector<uint8_t> data(source.size() * a.elem);
    for (size_t i = 0; i < source.size(); ++i) {
      if (source[i] >= a.count) {
        return invalid_input(name, where_accessor(index),
                             "has " + std::to_string(a.count) +
                                 " elements, fewer than the primitive's POSITION");
      }
      std::memcpy(&data[i * a.elem], &a.bytes[source[i] * a.elem], a.elem);
    }
    json min, max;
    if (with_bounds && !source.empty()) {
      Dense g = a;
      g.bytes = data;
      g.count = source.size();
      const size_t nc = static_cast<size_t>(a.components);
      std::vector<double> lo(nc, std::numeric_limits<double>::max());
      std::vector<double> hi(nc, -std::numeric_limits<double>::max());
      for (size_t i = 0; i < g.count; ++i) {
        for (int c = 0; c < a.components; ++c) {
          const double v = component_value(g, i, c, false);
          lo[static_cast<size_t>(c)] = std::min(lo[static_cast<size_t>(c)], v);
          hi[static_cast<size_t>(c)] = std::max(hi[static_cast<size_t>(c)], v);
        }
      }
      min = json::array();
      max = json::array();
      for (int c = 0; c < a.components; ++c) {
        if (a.component_type == kFloat) {
          min.push_back(lo[static_cast<size_t>(c)]);
          max.push_back(hi[static_cast<size_t>(c)]);
        } else {
          min.push_back(static_cast<int64_t>(lo[static_cast<size_t>(c)]));
          max.push_back(static_cast<int64_t>(hi[static_cast<size_t>(c)]));
        }
      }
    }
    return add_accessor(data.data(), source.size(), a.elem, a.component_type, a.type,
                        a.normalized, true, min, max);
  }

  int add_feature_ids(const std::vector<int32_t>& ids, int32_t max_label) {
    if (max_label <= 255) {
      std::vector<uint8_t> v(ids.begin(), ids.end());
      return add_accessor(v.data(), v.size(), 1, kUByte, TINYGLTF_TYPE_SCALAR, false, true);
    }
    if (max_label <= 65535) {
      std::vector<uint16_t> v(ids.begin(), ids.end());
      return add_accessor(reinterpret_cast<const uint8_t*>(v.data()), v.size(), 2, kUShort,
                          TINYGLTF_TYPE_SCALAR, false, true);
    }
    std::vector<float> v(ids.begin(), ids.end());
    return add_accessor(reinterpret_cast<const uint8_t*>(v.data()), v.size(), 4, kFloat,
                        TINYGLTF_TYPE_SCALAR, false, true);
  }

  static std::array<float, 3> linear_color(int32_t label) {
    const std::array<uint8_t, 3> c = part_color(label);
    std::array<float, 3> out{};
    for (int i = 0; i < 3; ++i) {
      const double s = c[static_cast<size_t>(i)] / 255.0;
      out[static_cast<size_t>(i)] = static_cast<float>(
          s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4));
    }
    return out;
  }

  int add_colors(const std::vector<int32_t>& ids) {
    std::vector<float> v;
    v.reserve(ids.size() * 3);
    for (int32_t id : ids) {
      const auto c = linear_color(id);
      v.insert(v.end(), c.begin(), c.end());
    }
    return add_accessor(reinterpret_cast<const uint8_t*>(v.data()), ids.size(), 12, kFloat,
                        TINYGLTF_TYPE_VEC3, false, true);
  }

  int part_material(int32_t label) {
    auto it = part_materials.find(label);
    if (it != part_materials.end()) return it->second;
    const auto c = linear_color(label);
    json mat = {{"name", "part_" + std::to_string(label)},
                {"pbrMetallicRoughness",
                 {{"baseColorFactor", {c[0], c[1], c[2], 1.0}},
                  {"metallicFactor", 0.0},
                  {"roughnessFactor", 0.8}}}};
    out["materials"].push_back(mat);
    const int index = static_cast<int>(out["materials"].size() - 1);
    part_materials[label] = index;
    return index;
  }

  // Puts the feature-id description first in the primitive's EXT_mesh_features, keeping other
  // feature id sets that do not use attribute 0.
  static void set_feature_extension(json& prim, int64_t feature_count) {
    json entry = {{"featureCount", feature_count}, {"attribute", 0}};
    json ids = json::array({entry});
    if (prim.contains("extensions") && prim["extensions"].is_object() &&
        prim["extensions"].contains(kFeatureExtension)) {
      const json& old = prim["extensions"][kFeatureExtension];
      if (old.is_object() && old.contains("featureIds") && old["featureIds"].is_array()) {
        for (const json& f : old["featureIds"]) {
          if (!(f.is_object() && f.contains("attribute") && f["attribute"] == 0)) ids.push_back(f);
        }
      }
    }
    if (!prim.contains("extensions") || !prim["extensions"].is_object()) {
      prim["extensions"] = json::object();
    }
    json ext = prim["extensions"].value(kFeatureExtension, json::object());
    if (!ext.is_object()) ext = json::object();
    ext["featureIds"] = ids;
    prim["extensions"][kFeatureExtension] = ext;
  }

  // A copy of `prim` whose vertices are the (vertex, label) pairs of the selected triangles,
  // re-indexed as a triangle list. `select` < 0 takes every triangle.
  Result<json> reindexed(const json& prim, const tinygltf::Primitive& tp,
                         const std::vector<Corners>& tris, const int32_t* labels, int32_t select,
                         const GltfWriteOptions& options) {
    std::unordered_map<uint64_t, uint32_t> vertex_of;
    std::vector<uint32_t> source;
    std::vector<int32_t> ids;
    std::vector<uint32_t> indices;
    std::set<int32_t> distinct;
    for (size_t t = 0; t < tris.size(); ++t) {
      const int32_t l = labels[t];
      if (select >= 0 && l != select) continue;
      distinct.insert(l);
      for (uint32_t v : tris[t]) {
        const uint64_t key = (uint64_t{v} << 32) | static_cast<uint32_t>(l);
        auto [it, added] = vertex_of.emplace(key, static_cast<uint32_t>(source.size()));
        if (added) {
          source.push_back(v);
          ids.push_back(l);
        }
        indices.push_back(it->second);
      }
    }
    json p = prim;
    json attributes = json::object();
    for (const auto& [attr, acc] : tp.attributes) {
      if (attr == kFeatureAttribute || (options.color_parts && attr == "COLOR_0")) continue;
      auto g = gather(acc, source, attr == "POSITION");
      if (!g) return g.error();
      attributes[attr] = g.value();
    }
    if (!tp.targets.empty()) {
      json targets = json::array();
      for (const auto& target : tp.targets) {
        json t = json::object();
        for (const auto& [attr, acc] : target) {
          auto g = gather(acc, source, attr == "POSITION");
          if (!g) return g.error();
          t[attr] = g.value();
        }
        targets.push_back(t);
      }
      p["targets"] = targets;
    }
    const int32_t max_label = distinct.empty() ? 0 : *distinct.rbegin();
    attributes[kFeatureAttribute] = add_feature_ids(ids, max_label);
    if (options.color_parts) attributes["COLOR_0"] = add_colors(ids);
    p["attributes"] = attributes;
    if (source.size() <= 65535) {
      std::vector<uint16_t> v(indices.begin(), indices.end());
      p["indices"] = add_accessor(reinterpret_cast<const uint8_t*>(v.data()), v.size(), 2, kUShort,
                                  TINYGLTF_TYPE_SCALAR, false, false);
    } else {
      p["indices"] = add_accessor(reinterpret_cast<const uint8_t*>(indices.data()),
                                  indices.size(), 4, kUInt, TINYGLTF_TYPE_SCALAR, false, false);
    }
    p.erase("mode");
    set_feature_extension(p, static_cast<int64_t>(distinct.size()));
    return p;
  }

  // The primitive(s) that replace primitive `pi` of mesh `mi` given its triangles' labels.
  Result<std::vector<json>> label_primitive(int mi, int pi, const int32_t* labels, size_t count,
                                            const GltfWriteOptions& options) {
    const tinygltf::Primitive& tp =
        src.model.meshes[static_cast<size_t>(mi)].primitives[static_cast<size_t>(pi)];
    const json& prim = src.doc.at("meshes")
                           .at(static_cast<size_t>(mi))
                           .at("primitives")
                           .at(static_cast<size_t>(pi));
    const int pos = tp.attributes.at("POSITION");
    const size_t vertices = src.model.accessors[static_cast<size_t>(pos)].count;
    auto idx = primitive_indices(src, tp, vertices, mi, pi, name);
    if (!idx) return idx.error();
    const std::vector<Corners> tris = expand_triangles(idx.value(), primitive_mode(tp));
    if (tris.size() != count) {
      return invalid_input(name, where_primitive(mi, pi),
                           "the labels do not match the primitive's triangles");
    }
    std::set<int32_t> distinct(labels, labels + count);
    std::vector<json> result;
    if (distinct.size() == 1) {
      // One part: keep the primitive as it is and add a constant feature id.
      const int32_t l = *distinct.begin();
      json p = prim;
      std::vector<int32_t> ids(vertices, l);
      p["attributes"][kFeatureAttribute] = add_feature_ids(ids, l);
      if (options.color_parts) p["attributes"]["COLOR_0"] = add_colors(ids);
      if (options.primitive_per_part) p["material"] = part_material(l);
      set_feature_extension(p, 1);
      result.push_back(std::move(p));
    } else if (options.primitive_per_part) {
      for (int32_t l : distinct) {
        auto p = reindexed(prim, tp, tris, labels, l, options);
        if (!p) return p.error();
        p.value()["material"] = part_material(l);
        result.push_back(std::move(p).value());
      }
    } else {
      auto p = reindexed(prim, tp, tris, labels, -1, options);
      if (!p) return p.error();
      result.push_back(std::move(p).value());
    }
    return result;
  }
};

std::string base64(const std::string& bytes) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint32_t{static_cast<uint8_t>(bytes[i])} << 16) |
                       (uint32_t{static_cast<uint8_t>(bytes[i + 1])} << 8) |
                       uint32_t{static_cast<uint8_t>(bytes[i + 2])};
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += kTable[v & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint32_t{static_cast<uint8_t>(bytes[i])} << 16;
    if (i + 1 < bytes.size()) v |= uint32_t{static_cast<uint8_t>(bytes[i + 1])} << 8;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kTable[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string sniff_mime(const std::vector<unsigned char>& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') {
    return "image/png";
  }
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 &&
      std::memcmp(b.data() + 8, "WEBP", 4) == 0) {
    return "image/webp";
  }
  if (b.size() >= 12 && b[0] == 0xAB && b[1] == 'K' && b[2] == 'T' && b[3] == 'X') {
    return "image/ktx2";
  }
  return {};
}

std::string glb_bytes(const json& j, const std::string& bin) {
  std::string text = j.dump();
  while (text.size() % 4 != 0) text += ' ';
  std::string data = bin;
  while (data.size() % 4 != 0) data += '\0';
  const uint32_t total = static_cast<uint32_t>(12 + 8 + text.size() +
                                               (data.empty() ? 0 : 8 + data.size()));
  std::string out;
  out.reserve(total);
  auto put = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out += "glTF";
  put(2);
  put(total);
  put(static_cast<uint32_t>(text.size()));
  put(0x4E4F534Au);
  out += text;
  if (!data.empty()) {
    put(static_cast<uint32_t>(data.size()));
    put(0x004E4942u);
    out += data;
  }
  return out;
}

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace

Result<GltfScene> parse_glb(std::string_view bytes, const std::string& name,
                            const std::string& base_dir) {
  if (bytes.size() < 20) return invalid_input(name, "byte 0", "too short for a GLB header");
  if (std::memcmp(bytes.data(), "glTF", 4) != 0) {
    return invalid_input(name, "byte 0", "not a GLB file (magic is not 'glTF')");
  }
  const uint32_t version = read_u32(bytes.data() + 4);
  const uint32_t length = read_u32(bytes.data() + 8);
  if (version != 2) {
    return invalid_input(name, "byte 4", "GLB version " + std::to_string(version) +
                                             " is not supported (only 2)");
  }
  if (length > bytes.size()) {
    return invalid_input(name, "byte 8", "the header says " + std::to_string(length) +
                                             " bytes but the file has " +
                                             std::to_string(bytes.size()) + " (truncated?)");
  }
  const uint32_t json_length = read_u32(bytes.data() + 12);
  if (read_u32(bytes.data() + 16) != 0x4E4F534Au) {
    return invalid_input(name, "byte 16", "the first chunk is not JSON");
  }
  if (!fits(20, json_length, length)) {
    return invalid_input(name, "byte 12", "the JSON chunk runs past the end of the file");
  }
  auto doc = std::make_shared<Document>();
  doc->doc = json::parse(bytes.substr(20, json_length), nullptr, false);
  if (doc->doc.is_discarded() || !doc->doc.is_object()) {
    return invalid_input(name, "JSON chunk", "the JSON is not well-formed");
  }
  if (auto s = check_required_extensions(doc->doc, name); !s) return s.error();
  tinygltf::TinyGLTF loader = make_loader();
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromMemory(
      &doc->model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()), length,
      base_dir.empty() ? std::string(".") : base_dir);
  return finish_load(doc, ok, err, warn, name);
}

Result<GltfScene> parse_gltf_json(std::string_view text, const std::string& name,
                                  const std::string& base_dir) {
  auto doc = std::make_shared<Document>();
  doc->doc = json::parse(text, nullptr, false);
  if (doc->doc.is_discarded() || !doc->doc.is_object()) {
    return invalid_input(name, "", "the JSON is not well-formed");
  }
  if (auto s = check_required_extensions(doc->doc, name); !s) return s.error();
  if (text.size() > std::numeric_limits<unsigned int>::max()) {
    return invalid_input(name, "", "the file is larger than 4 GB");
  }
  tinygltf::TinyGLTF loader = make_loader();
  std::string err, warn;
  const bool ok = loader.LoadASCIIFromString(&doc->model, &err, &warn, text.data(),
                                             static_cast<unsigned int>(text.size()),
                                             base_dir.empty() ? std::string(".") : base_dir);
  return finish_load(doc, ok, err, warn, name);
}

Result<GltfScene> read_gltf(const std::string& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  if (ends_with_ci(path, ".glb")) return parse_glb(bytes.value(), path, dir);
  if (ends_with_ci(path, ".gltf")) return parse_gltf_json(bytes.value(), path, dir);
  return invalid_input(path, "", "not a .gltf or .glb file");
}

namespace {

Result<std::string> format_labelled(const GltfScene& source,
                                    const std::vector<int32_t>& triangle_labels,
                                    const GltfWriteOptions& options, bool binary) {
  const std::string name = "glTF output";
  if (!source.model) return invalid_input(name, "", "the scene has no glTF document");
  if (triangle_labels.size() != source.origins.size()) {
    return invalid_input(name, "", std::to_string(triangle_labels.size()) + " labels for " +
                                       std::to_string(source.origins.size()) + " triangles");
  }
  for (int32_t l : triangle_labels) {
    if (l < 0) return invalid_input(name, "", "labels must be non-negative");
  }
  const Document& src = *static_cast<const Document*>(source.model.get());
  Writer w{src, name, src.doc, {}, {}};
  json& out = w.out;
  const tinygltf::Model& m = src.model;

  // One buffer: every input buffer in turn (bufferViews rebased), then images given by URI,
  // then the new accessors.
  std::vector<size_t> base(m.buffers.size(), 0);
  for (size_t b = 0; b < m.buffers.size(); ++b) {
    base[b] = w.bin.append(m.buffers[b].data.data(), m.buffers[b].data.size(), 16);
  }
  if (out.contains("bufferViews") && out["bufferViews"].is_array()) {
    for (size_t i = 0; i < out["bufferViews"].size() && i < m.bufferViews.size(); ++i) {
      const tinygltf::BufferView& bv = m.bufferViews[i];
      json& j = out["bufferViews"][i];
      if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= base.size()) continue;
      j["buffer"] = 0;
      j["byteOffset"] = bv.byteOffset + base[static_cast<size_t>(bv.buffer)];
    }
  } else {
    out["bufferViews"] = json::array();
  }
  if (!out.contains("accessors") || !out["accessors"].is_array()) out["accessors"] = json::array();
  std::vector<std::string> warnings;
  if (out.contains("images") && out["images"].is_array()) {
    for (size_t i = 0; i < out["images"].size() && i < m.images.size(); ++i) {
      json& j = out["images"][i];
      if (!j.is_object() || !j.contains("uri")) continue;
      const tinygltf::Image& im = m.images[i];
      if (im.image.empty()) continue;  // not loadable: the URI stays as it was
      std::string mime = im.mimeType.empty() ? sniff_mime(im.image) : im.mimeType;
      if (mime.empty()) continue;
      const size_t offset = w.bin.append(im.image.data(), im.image.size());
      out["bufferViews"].push_back(
          {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", im.image.size()}});
      j.erase("uri");
      j["bufferView"] = out["bufferViews"].size() - 1;
      j["mimeType"] = mime;
    }
  }

  // Triangle runs per (node, primitive), in traversal order.
  struct Run {
    int32_t node, mesh, primitive;
    size_t begin, end;
  };
  std::vector<Run> runs;
  for (size_t t = 0; t < source.origins.size(); ++t) {
    const GltfFaceOrigin& o = source.origins[t];
    if (runs.empty() || runs.back().node != o.node || runs.back().primitive != o.primitive ||
        runs.back().mesh != o.mesh) {
      runs.push_back({o.node, o.mesh, o.primitive, t, t + 1});
    } else {
      runs.back().end = t + 1;
    }
  }
  std::vector<char> claimed(m.meshes.size(), 0);
  for (size_t r = 0; r < runs.size();) {
    const int32_t node = runs[r].node;
    const int32_t mi = runs[r].mesh;
    size_t r_end = r;
    while (r_end < runs.size() && runs[r_end].node == node) ++r_end;
    if (mi < 0 || static_cast<size_t>(mi) >= m.meshes.size() || node < 0 ||
        static_cast<size_t>(node) >= m.nodes.size()) {
      return invalid_input(name, "", "the face origins do not match the document");
    }
    // A mesh instanced by several nodes gets a copy per further node, so each instance
    // carries its own labels.
    size_t target = static_cast<size_t>(mi);
    if (claimed[target]) {
      out["meshes"].push_back(src.doc.at("meshes").at(target));
      target = out["meshes"].size() - 1;
      out["nodes"][static_cast<size_t>(node)]["mesh"] = target;
    }
    claimed[static_cast<size_t>(mi)] = 1;
    const json& prims_in = src.doc.at("meshes").at(static_cast<size_t>(mi)).at("primitives");
    json prims_out = json::array();
    for (size_t pi = 0; pi < prims_in.size(); ++pi) {
      const Run* run = nullptr;
      for (size_t k = r; k < r_end; ++k) {
        if (runs[k].primitive == static_cast<int32_t>(pi)) run = &runs[k];
      }
      if (run == nullptr) {
        prims_out.push_back(prims_in[pi]);
        continue;
      }
      auto replaced = w.label_primitive(mi, static_cast<int>(pi), &triangle_labels[run->begin],
                                        run->end - run->begin, options);
      if (!replaced) return replaced.error();
      for (json& p : replaced.value()) prims_out.push_back(std::move(p));
    }
    out["meshes"][target]["primitives"] = prims_out;
    r = r_end;
  }

  if (!out.contains("extensionsUsed") || !out["extensionsUsed"].is_array()) {
    out["extensionsUsed"] = json::array();
  }
  if (std::find(out["extensionsUsed"].begin(), out["extensionsUsed"].end(),
                json(kFeatureExtension)) == out["extensionsUsed"].end()) {
    out["extensionsUsed"].push_back(kFeatureExtension);
  }
  if (out["bufferViews"].empty()) out.erase("bufferViews");
  if (out["accessors"].empty()) out.erase("accessors");
  const std::string& bin = w.bin.bytes();
  if (bin.empty()) {
    out.erase("buffers");
  } else {
    json buffer = {{"byteLength", bin.size()}};
    if (!binary) buffer["uri"] = "data:application/octet-stream;base64," + base64(bin);
    out["buffers"] = json::array({buffer});
  }
  if (binary) return glb_bytes(out, bin);
  return out.dump(1) + "\n";
}

}  // namespace

Result<std::string> format_gltf_labelled(const GltfScene& source,
                                         const std::vector<int32_t>& triangle_labels,
                                         const GltfWriteOptions& options, bool binary) {
  try {
    return format_labelled(source, triangle_labels, options, binary);
  } catch (const nlohmann::json::exception& e) {
    return invalid_input("glTF output", "", std::string("the document's JSON does not match its "
                                                        "model: ") + e.what());
  }
}

Status write_gltf_labelled(const std::string& path, const GltfScene& source,
                           const std::vector<int32_t>& triangle_labels,
                           const GltfWriteOptions& options) {
  auto bytes = format_gltf_labelled(source, triangle_labels, options, !ends_with_ci(path, ".gltf"));
  if (!bytes) {
    IoError e = bytes.error();
    e.file = path;
    return e;
  }
  return write_file_atomic(path, bytes.value());
}

Result<std::string> format_glb_plain(const std::vector<Vec3>& positions,
                                     const std::vector<Tri>& triangles) {
  const std::string name = "glTF output";
  std::vector<float> pos;
  pos.reserve(positions.size() * 3);
  std::array<float, 3> lo{}, hi{};
  for (size_t v = 0; v < positions.size(); ++v) {
    for (int c = 0; c < 3; ++c) {
      const float x = static_cast<float>(positions[v][c]);
      if (!std::isfinite(x)) {
        return invalid_input(name, "vertex " + std::to_string(v), "position is not finite");
      }
      pos.push_back(x);
      lo[static_cast<size_t>(c)] = v == 0 ? x : std::min(lo[static_cast<size_t>(c)], x);
      hi[static_cast<size_t>(c)] = v == 0 ? x : std::max(hi[static_cast<size_t>(c)], x);
    }
  }
  std::vector<uint32_t> idx;
  idx.reserve(triangles.size() * 3);
  for (size_t f = 0; f < triangles.size(); ++f) {
    for (int32_t v : triangles[f]) {
      if (v < 0 || static_cast<size_t>(v) >= positions.size()) {
        return invalid_input(name, "triangle " + std::to_string(f), "vertex index out of range");
      }
      idx.push_back(static_cast<uint32_t>(v));
    }
  }
  if (idx.empty() || pos.empty()) return invalid_input(name, "", "the mesh has no faces");
  Bin bin;
  const size_t pos_offset = bin.append(pos.data(), pos.size() * sizeof(float));
  const size_t idx_offset = bin.append(idx.data(), idx.size() * sizeof(uint32_t));
  json j = {
      {"asset", {{"version", "2.0"}, {"generator", "cefm"}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", {0}}}})},
      {"nodes", json::array({{{"mesh", 0}}})},
      {"meshes", json::array({{{"primitives",
                                json::array({{{"attributes", {{"POSITION", 0}}},
                                              {"indices", 1}}})}}})},
      {"accessors",
       json::array({{{"bufferView", 0},
                     {"componentType", kFloat},
                     {"count", positions.size()},
                     {"type", "VEC3"},
                     {"min", {lo[0], lo[1], lo[2]}},
                     {"max", {hi[0], hi[1], hi[2]}}},
                    {{"bufferView", 1},
                     {"componentType", kUInt},
                     {"count", idx.size()},
                     {"type", "SCALAR"}}})},
      {"bufferViews", json::array({{{"buffer", 0},
                                    {"byteOffset", pos_offset},
                                    {"byteLength", pos.size() * sizeof(float)},
                                    {"target", kArrayBuffer}},
                                   {{"buffer", 0},
                                    {"byteOffset", idx_offset},
                                    {"byteLength", idx.size() * sizeof(uint32_t)},
                                    {"target", kElementArrayBuffer}}})},
      {"buffers", json::array({{{"byteLength", bin.bytes().size()}}})}};
  return glb_bytes(j, bin.bytes());
}

Status write_glb_mesh(const std::string& path, const std::vector<Vec3>& positions,
                      const std::vector<Tri>& triangles, const std::vector<int32_t>& labels,
                      const GltfWriteOptions& options) {
  if (labels.size() != triangles.size()) {
    return invalid_input(path, "", std::to_string(labels.size()) + " labels for " +
                                       std::to_string(triangles.size()) + " triangles");
  }
  auto plain = format_glb_plain(positions, triangles);
  if (!plain) {
    IoError e = plain.error();
    e.file = path;
    return e;
  }
  auto scene = parse_glb(plain.value(), path);
  if (!scene) return scene.error();
  return write_gltf_labelled(path, scene.value(), labels, options);
}

}  // namespace cefm::io
