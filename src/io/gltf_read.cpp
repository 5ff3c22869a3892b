// glTF 2.0 reader: tinygltf parses the document, and every accessor, bufferView and buffer
// range is checked here before it is read. The scene's node tree gives the world-space
// triangles; the document is kept so the writer (gltf_write.cpp) can add labels to it.
#include "io/gltf.h"

#include "io/gltf_document.h"
#include "io/gltf_uri.h"

#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace cefm::io {
namespace {

using gltf_detail::component_value;
using gltf_detail::Corners;
using gltf_detail::Dense;
using gltf_detail::Document;
using gltf_detail::ends_with_ci;
using gltf_detail::expand_triangles;
using gltf_detail::kByte;
using gltf_detail::kFeatureAttribute;
using gltf_detail::kFloat;
using gltf_detail::kShort;
using gltf_detail::kUByte;
using gltf_detail::kUInt;
using gltf_detail::kUShort;
using gltf_detail::primitive_indices;
using gltf_detail::primitive_mode;
using gltf_detail::read_accessor;
using gltf_detail::where_accessor;
using gltf_detail::where_primitive;
using nlohmann::json;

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

// Bytes per component of a glTF componentType; 0 for an unknown one.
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

// Components per element of a glTF accessor type; 0 for an unknown one.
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

// The accessor's element layout (type, component type, count, bytes per element), refused
// when unknown or when the count is more than the file's data can justify. `bytes` is left
// empty.
Result<Dense> accessor_layout(const Document& d, const tinygltf::Accessor& a,
                              const std::string& name, const std::string& where) {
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
  return out;
}

// Copies the accessor's elements out of its bufferView (honouring byteStride) into
// `out->bytes`; an accessor without bufferView keeps its zeros.
Status copy_view_elements(const Document& d, const tinygltf::Accessor& a,
                          const std::string& name, const std::string& where, Dense* out) {
  const tinygltf::Model& m = d.model;
  if (a.bufferView < 0) return Ok{};
  if (static_cast<size_t>(a.bufferView) >= m.bufferViews.size()) {
    return invalid_input(name, where,
                         "bufferView " + std::to_string(a.bufferView) + " does not exist");
  }
  const tinygltf::BufferView& bv = m.bufferViews[static_cast<size_t>(a.bufferView)];
  const size_t stride = bv.byteStride == 0 ? out->elem : bv.byteStride;
  if (stride < out->elem) {
    return invalid_input(name, where,
                         "byteStride " + std::to_string(stride) + " is smaller than an element (" +
                             std::to_string(out->elem) + " bytes)");
  }
  if (out->count == 0) return Ok{};
  if (out->count > bv.byteLength) {
    return invalid_input(name, where,
                         "count " + std::to_string(out->count) + " does not fit in bufferView " +
                             std::to_string(a.bufferView));
  }
  const uint64_t span = uint64_t{stride} * (out->count - 1) + out->elem;
  auto base = view_range(d, a.bufferView, a.byteOffset, span, name, where);
  if (!base) return base.error();
  const uint8_t* p = base.value();
  for (size_t i = 0; i < out->count; ++i) {
    std::memcpy(out->bytes.data() + i * out->elem, p + i * stride, out->elem);
  }
  return Ok{};
}

// Sparse index i of an index array stored with `isize` bytes per index.
uint32_t sparse_index(const uint8_t* indices, int isize, uint64_t i) {
  uint32_t target = 0;
  if (isize == 1) {
    target = indices[i];
  } else if (isize == 2) {
    uint16_t v;
    std::memcpy(&v, indices + 2 * i, 2);
    target = v;
  } else {
    std::memcpy(&target, indices + 4 * i, 4);
  }
  return target;
}

// Writes a sparse accessor's substitute values over the elements its indices name, after
// checking its count, index type and both data ranges.
Status apply_sparse(const Document& d, const tinygltf::Accessor& a, const std::string& name,
                    const std::string& where, Dense* out) {
  if (!a.sparse.isSparse) return Ok{};
  const int sc = a.sparse.count;
  if (sc < 1 || static_cast<size_t>(sc) > out->count) {
    return invalid_input(name, where, "sparse count " + std::to_string(sc) + " is not in [1, " +
                                          std::to_string(out->count) + "]");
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
                       static_cast<uint64_t>(a.sparse.values.byteOffset), n * out->elem, name,
                       where + " sparse values");
  if (!vp) return vp.error();
  for (uint64_t i = 0; i < n; ++i) {
    const uint32_t target = sparse_index(ip.value(), isize, i);
    if (target >= out->count) {
      return invalid_input(name, where, "sparse index " + std::to_string(target) +
                                            " out of range (count " +
                                            std::to_string(out->count) + ")");
    }
    std::memcpy(out->bytes.data() + size_t{target} * out->elem, vp.value() + i * out->elem,
                out->elem);
  }
  return Ok{};
}

}  // namespace

namespace gltf_detail {

std::string where_accessor(int index) { return "accessor " + std::to_string(index); }

std::string where_primitive(int mesh, int prim) {
  return "mesh " + std::to_string(mesh) + " primitive " + std::to_string(prim);
}

// Reads in turn the accessor's layout, its bufferView's elements and its sparse substitutes.
Result<Dense> read_accessor(const Document& d, int index, const std::string& name) {
  const std::string where = where_accessor(index);
  if (index < 0 || static_cast<size_t>(index) >= d.model.accessors.size()) {
    return invalid_input(name, where, "the accessor does not exist");
  }
  const tinygltf::Accessor& a = d.model.accessors[static_cast<size_t>(index)];
  auto layout = accessor_layout(d, a, name, where);
  if (!layout) return layout.error();
  Dense out = std::move(layout).value();
  out.bytes.assign(out.count * out.elem, 0);
  if (auto s = copy_view_elements(d, a, name, where, &out); !s) return s.error();
  if (auto s = apply_sparse(d, a, name, where, &out); !s) return s.error();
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

int primitive_mode(const tinygltf::Primitive& p) { return p.mode < 0 ? 4 : p.mode; }

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace gltf_detail

namespace {

// Whether a primitive mode is one of the triangle modes (list, strip, fan).
bool is_triangle_mode(int mode) {
  return mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
         mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

// The node's transform relative to its parent, from its matrix or its TRS properties.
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

// The nodes the scene starts from: the default scene's, else scene 0's, else (with a warning)
// every node that is nobody's child.
Result<std::vector<int>> scene_roots(const tinygltf::Model& m, const std::string& name,
                                     std::vector<std::string>* warnings) {
  if (!m.scenes.empty()) {
    size_t s = 0;
    if (m.defaultScene >= 0 && static_cast<size_t>(m.defaultScene) < m.scenes.size()) {
      s = static_cast<size_t>(m.defaultScene);
    } else if (m.defaultScene >= 0) {
      return invalid_input(name, "scene", "default scene " + std::to_string(m.defaultScene) +
                                              " does not exist");
    }
    return m.scenes[s].nodes;
  }
  std::vector<char> is_child(m.nodes.size(), 0);
  for (const tinygltf::Node& n : m.nodes) {
    for (int c : n.children) {
      if (c >= 0 && static_cast<size_t>(c) < m.nodes.size()) is_child[static_cast<size_t>(c)] = 1;
    }
  }
  std::vector<int> roots;
  for (size_t i = 0; i < m.nodes.size(); ++i) {
    if (!is_child[i]) roots.push_back(static_cast<int>(i));
  }
  if (!roots.empty()) warnings->push_back("the file has no scene: every root node is used");
  return roots;
}

// What the node traversal gathers: the scene so far, whether a primitive with feature ids has
// been seen (from then on every triangle gets one), and the warnings given once already.
struct SceneBuild {
  GltfScene scene;
  bool any_feature_ids = false;
  std::set<std::string> reported;
};

// Adds warning `w` to the scene unless the same warning was given before.
void warn_once(SceneBuild* b, const std::string& w) {
  if (b->reported.insert(w).second) b->scene.mesh.warnings.push_back(w);
}

// How one node places its mesh: the node's index and its world transform as a linear part
// and a shift; `flip` when the transform mirrors, so the winding is reversed.
struct Placement {
  int32_t node = -1;
  Eigen::Matrix3d linear;
  Eigen::Vector3d shift;
  bool flip = false;
};

// The primitive's POSITION accessor `accessor`, refused when its data exists only in
// Draco-compressed form or it is not VEC3 of float or 8/16-bit integers.
Result<Dense> primitive_positions(const Document& doc, const tinygltf::Primitive& prim,
                                  int accessor, const std::string& where,
                                  const std::string& name) {
  const tinygltf::Model& m = doc.model;
  if (prim.extensions.count("KHR_draco_mesh_compression") > 0 && accessor >= 0 &&
      static_cast<size_t>(accessor) < m.accessors.size() &&
      m.accessors[static_cast<size_t>(accessor)].bufferView < 0 &&
      !m.accessors[static_cast<size_t>(accessor)].sparse.isSparse) {
    return invalid_input(name, where,
                         "the positions are stored only with the extension "
                         "KHR_draco_mesh_compression, which cefm cannot decode");
  }
  auto pos = read_accessor(doc, accessor, name);
  if (!pos) return pos.error();
  if (pos.value().type != TINYGLTF_TYPE_VEC3 || pos.value().component_type == kUInt) {
    return invalid_input(name, where_accessor(accessor),
                         "POSITION must be VEC3 of FLOAT or (quantised) 8/16-bit integers");
  }
  return pos;
}

// Appends the vertices of positions accessor `accessor` (read as `pa`) in world space;
// refuses a vertex whose placed position is not finite.
Status append_positions(const Dense& pa, const Placement& at, int accessor,
                        const std::string& name, std::vector<Vec3>* positions) {
  for (size_t v = 0; v < pa.count; ++v) {
    const Eigen::Vector3d p(component_value(pa, v, 0, true), component_value(pa, v, 1, true),
                            component_value(pa, v, 2, true));
    const Eigen::Vector3d w = at.linear * p + at.shift;
    if (!w.allFinite()) {
      return invalid_input(name, where_accessor(accessor),
                           "vertex " + std::to_string(v) + " is not finite");
    }
    positions->push_back(w);
  }
  return Ok{};
}

// Fills `feature` (one entry per vertex) from the primitive's `_FEATURE_ID_0` attribute and
// says whether it had a usable one; an unusable one is ignored with a warning.
bool read_feature_ids(const Document& doc, const tinygltf::Primitive& prim,
                      const std::string& where, const std::string& name, SceneBuild* b,
                      std::vector<int32_t>* feature) {
  auto fit = prim.attributes.find(kFeatureAttribute);
  if (fit == prim.attributes.end()) return false;
  auto fa = read_accessor(doc, fit->second, name);
  if (!fa || fa.value().components != 1 || fa.value().count < feature->size()) {
    warn_once(b, where + ": unusable _FEATURE_ID_0 attribute ignored");
    return false;
  }
  for (size_t v = 0; v < feature->size(); ++v) {
    const double id = component_value(fa.value(), v, 0, false);
    (*feature)[v] = static_cast<int32_t>(std::lround(id));
  }
  return true;
}

// Appends the primitive's triangles (vertex indices offset by `base`, winding reversed when
// the placement mirrors) with their origins and, once any exist, their first corner's
// feature id.
void append_triangles(const std::vector<Corners>& tris, size_t base, const Placement& at,
                      int32_t mesh, int32_t prim, const std::vector<int32_t>& feature,
                      SceneBuild* b) {
  GltfScene& scene = b->scene;
  for (size_t t = 0; t < tris.size(); ++t) {
    Tri tri = {static_cast<int32_t>(base + tris[t][0]), static_cast<int32_t>(base + tris[t][1]),
               static_cast<int32_t>(base + tris[t][2])};
    if (at.flip) std::swap(tri[1], tri[2]);
    scene.mesh.triangles.push_back(tri);
    scene.origins.push_back({at.node, mesh, prim, static_cast<int32_t>(t)});
    if (b->any_feature_ids) scene.feature_ids.push_back(feature[tris[t][0]]);
  }
}

// Adds primitive `pi` of mesh `mi` as placed by one node: positions, triangles and feature
// ids. Primitives that are not triangles or have no POSITION are skipped with a warning.
Status add_primitive(const Document& doc, int mi, int pi, const Placement& at,
                     const std::string& name, SceneBuild* b) {
  const tinygltf::Primitive& prim =
      doc.model.meshes[static_cast<size_t>(mi)].primitives[static_cast<size_t>(pi)];
  const std::string where = where_primitive(mi, pi);
  const int mode = primitive_mode(prim);
  if (!is_triangle_mode(mode)) {
    warn_once(b, where + ": mode " + std::to_string(mode) + " is not triangles; skipped");
    return Ok{};
  }
  auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) {
    warn_once(b, where + ": no POSITION attribute; skipped");
    return Ok{};
  }
  auto pos = primitive_positions(doc, prim, pos_it->second, where, name);
  if (!pos) return pos.error();
  const Dense& pa = pos.value();
  auto idx = primitive_indices(doc, prim, pa.count, mi, pi, name);
  if (!idx) return idx.error();
  const std::vector<Corners> tris = expand_triangles(idx.value(), mode);
  if (mode == TINYGLTF_MODE_TRIANGLES && idx.value().size() % 3 != 0) {
    warn_once(b, where + ": index count is not a multiple of 3; the rest is ignored");
  }
  if (tris.empty()) return Ok{};
  GltfScene& scene = b->scene;
  const size_t base = scene.mesh.positions.size();
  if (base + pa.count > static_cast<size_t>(std::numeric_limits<int32_t>::max()) ||
      scene.mesh.triangles.size() + tris.size() >
          static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    return invalid_input(name, where, "the scene has more than 2^31 vertices or triangles");
  }
  auto placed = append_positions(pa, at, pos_it->second, name, &scene.mesh.positions);
  if (!placed) return placed.error();
  std::vector<int32_t> feature(pa.count, -1);
  const bool has_feature = read_feature_ids(doc, prim, where, name, b, &feature);
  if (has_feature && !b->any_feature_ids) {
    scene.feature_ids.assign(scene.mesh.triangles.size(), -1);
    b->any_feature_ids = true;
  }
  append_triangles(tris, base, at, mi, pi, feature, b);
  return Ok{};
}

// Adds every primitive of node `index`'s mesh (if it has one) placed by the node's world
// transform.
Status add_node_mesh(const Document& doc, int index, const Eigen::Matrix4d& world,
                     const std::string& name, SceneBuild* b) {
  const tinygltf::Model& m = doc.model;
  const tinygltf::Node& node = m.nodes[static_cast<size_t>(index)];
  if (node.mesh < 0) return Ok{};
  if (static_cast<size_t>(node.mesh) >= m.meshes.size()) {
    return invalid_input(name, "node " + std::to_string(index),
                         "mesh " + std::to_string(node.mesh) + " does not exist");
  }
  Placement at;
  at.node = index;
  at.linear = world.topLeftCorner<3, 3>();
  at.shift = world.topRightCorner<3, 1>();
  at.flip = at.linear.determinant() < 0;
  const tinygltf::Mesh& mesh = m.meshes[static_cast<size_t>(node.mesh)];
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    auto added = add_primitive(doc, node.mesh, static_cast<int>(pi), at, name, b);
    if (!added) return added.error();
  }
  return Ok{};
}

// Walks the node tree depth first from `roots` (children in document order), refusing
// missing nodes and nodes reached twice, and adds each node's mesh in world space.
Status walk_nodes(const Document& doc, const std::vector<int>& roots, const std::string& name,
                  SceneBuild* b) {
  const tinygltf::Model& m = doc.model;
  std::vector<char> visited(m.nodes.size(), 0);
  struct Item {
    int node;
    Eigen::Matrix4d parent;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
    stack.push_back({*it, Eigen::Matrix4d::Identity()});
  }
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
    if (auto s = add_node_mesh(doc, item.node, world, name, b); !s) return s.error();
  }
  return Ok{};
}

// Refuses a child index that names no node and a node that is its own child.
Status check_children(const tinygltf::Model& m, const std::string& name) {
  for (size_t p = 0; p < m.nodes.size(); ++p) {
    for (int c : m.nodes[p].children) {
      const std::string where = "node " + std::to_string(p);
      if (c < 0 || static_cast<size_t>(c) >= m.nodes.size()) {
        return invalid_input(name, where, "child " + std::to_string(c) + " does not exist");
      }
      if (static_cast<size_t>(c) == p) {
        return invalid_input(name, where, "the node is its own child (the node hierarchy is "
                                          "not a tree)");
      }
    }
  }
  return Ok{};
}

// Refuses what the walk from the scene cannot see: a node with two parents, and cycles of
// children that no scene reaches. Runs in time linear in nodes and children, without
// recursion; the children are known to exist.
Status check_forest(const tinygltf::Model& m, const std::string& name) {
  const size_t n = m.nodes.size();
  std::vector<int32_t> parent(n, -1);
  for (size_t p = 0; p < n; ++p) {
    for (int c : m.nodes[p].children) {
      if (parent[static_cast<size_t>(c)] >= 0) {
        return invalid_input(name, "node " + std::to_string(c),
                             "the node is a child of both node " +
                                 std::to_string(parent[static_cast<size_t>(c)]) + " and node " +
                                 std::to_string(p) + " (the node hierarchy is not a tree)");
      }
      parent[static_cast<size_t>(c)] = static_cast<int32_t>(p);
    }
  }
  // Every node of a forest is reached from a node without a parent.
  std::vector<char> reached(n, 0);
  std::vector<int32_t> stack;
  for (size_t r = 0; r < n; ++r) {
    if (parent[r] >= 0) continue;
    stack.push_back(static_cast<int32_t>(r));
    while (!stack.empty()) {
      const auto u = static_cast<size_t>(stack.back());
      stack.pop_back();
      reached[u] = 1;
      for (int c : m.nodes[u].children) stack.push_back(c);
    }
  }
  for (size_t u = 0; u < n; ++u) {
    if (reached[u]) continue;
    // Up the parent links from an unreached node until one repeats: that one is on a cycle;
    // name the cycle's smallest node.
    std::vector<char> on_path(n, 0);
    size_t v = u;
    while (!on_path[v]) {
      on_path[v] = 1;
      v = static_cast<size_t>(parent[v]);
    }
    size_t smallest = v;
    for (size_t w = static_cast<size_t>(parent[v]); w != v; w = static_cast<size_t>(parent[w])) {
      smallest = std::min(smallest, w);
    }
    return invalid_input(name, "node " + std::to_string(smallest),
                         "the node is in a cycle of children (the node hierarchy is not a tree)");
  }
  return Ok{};
}

// The scene's triangles in world space in traversal order, each its own input face, with the
// document kept for writing back.
Result<GltfScene> build_scene(std::shared_ptr<Document> doc, const std::string& name) {
  SceneBuild b;
  if (auto s = check_children(doc->model, name); !s) return s.error();
  auto roots = scene_roots(doc->model, name, &b.scene.mesh.warnings);
  if (!roots) return roots.error();
  if (auto s = walk_nodes(*doc, roots.value(), name, &b); !s) return s.error();
  if (auto s = check_forest(doc->model, name); !s) return s.error();
  GltfScene& scene = b.scene;
  const size_t nt = scene.mesh.triangles.size();
  scene.mesh.face_origin.resize(nt);
  for (size_t t = 0; t < nt; ++t) scene.mesh.face_origin[t] = static_cast<int32_t>(t);
  scene.mesh.input_faces = static_cast<int64_t>(nt);
  scene.model = std::move(doc);
  return std::move(scene);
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

// A tinygltf loader that keeps image bytes undecoded and opens files only through `guard`.
tinygltf::TinyGLTF make_loader(gltf_detail::FileGuard* guard) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image_bytes, nullptr);
  loader.SetFsCallbacks(gltf_detail::guarded_callbacks(guard));
  return loader;
}

// kInvalid when the JSON nests deeper than kMaxJsonDepth (walked with a stack of its own, so
// the check itself cannot overflow).
Status check_json_depth(const json& doc, const std::string& name) {
  std::vector<std::pair<const json*, int>> stack = {{&doc, 1}};
  while (!stack.empty()) {
    const auto [j, depth] = stack.back();
    stack.pop_back();
    if (!j->is_structured()) continue;
    if (depth > kMaxJsonDepth) {
      return invalid_input(name, "", "the JSON nests deeper than " +
                                         std::to_string(kMaxJsonDepth) + " levels");
    }
    for (const json& child : *j) stack.push_back({&child, depth + 1});
  }
  return Ok{};
}

// The checks made on the JSON before tinygltf reads it: nesting depth, required extensions,
// buffer and image URIs.
Status check_document(const json& doc, const std::string& name, const std::string& base_dir,
                      const GltfReadOptions& options) {
  if (auto s = check_json_depth(doc, name); !s) return s;
  if (auto s = check_required_extensions(doc, name); !s) return s;
  return gltf_detail::check_uris(doc, base_dir, options.allow_external_uris, name);
}

// tinygltf's verdict, or the guard's when it kept a file from being read.
Result<GltfScene> finish_guarded(std::shared_ptr<Document> doc, bool ok, const std::string& err,
                                 const std::string& warn, const gltf_detail::FileGuard& guard,
                                 const std::string& name) {
  if (!guard.refused.empty()) {
    return invalid_input(name, "",
                         "refused to read '" + guard.refused +
                             "', which lies outside the asset's folder (--allow-external-uris, "
                             "ReadOptions::allow_external_uris)");
  }
  return finish_load(std::move(doc), ok, err, warn, name);
}

// The little-endian 32-bit number at `p`.
uint32_t read_u32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

}  // namespace

Result<GltfScene> parse_glb(std::string_view bytes, const std::string& name,
                            const std::string& base_dir, const GltfReadOptions& options) {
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
  if (auto s = check_document(doc->doc, name, base_dir, options); !s) return s.error();
  gltf_detail::FileGuard guard = gltf_detail::make_guard(base_dir, options.allow_external_uris);
  tinygltf::TinyGLTF loader = make_loader(&guard);
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromMemory(
      &doc->model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()), length,
      guard.base_arg);
  return finish_guarded(doc, ok, err, warn, guard, name);
}

Result<GltfScene> parse_gltf_json(std::string_view text, const std::string& name,
                                  const std::string& base_dir,
                                  const GltfReadOptions& options) {
  auto doc = std::make_shared<Document>();
  doc->doc = json::parse(text, nullptr, false);
  if (doc->doc.is_discarded() || !doc->doc.is_object()) {
    return invalid_input(name, "", "the JSON is not well-formed");
  }
  if (auto s = check_document(doc->doc, name, base_dir, options); !s) return s.error();
  if (text.size() > std::numeric_limits<unsigned int>::max()) {
    return invalid_input(name, "", "the file is larger than 4 GB");
  }
  gltf_detail::FileGuard guard = gltf_detail::make_guard(base_dir, options.allow_external_uris);
  tinygltf::TinyGLTF loader = make_loader(&guard);
  std::string err, warn;
  const bool ok = loader.LoadASCIIFromString(&doc->model, &err, &warn, text.data(),
                                             static_cast<unsigned int>(text.size()),
                                             guard.base_arg);
  return finish_guarded(doc, ok, err, warn, guard, name);
}

Result<GltfScene> read_gltf(const std::string& path, const GltfReadOptions& options) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  if (ends_with_ci(path, ".glb")) return parse_glb(bytes.value(), path, dir, options);
  if (ends_with_ci(path, ".gltf")) return parse_gltf_json(bytes.value(), path, dir, options);
  return invalid_input(path, "", "not a .gltf or .glb file");
}

}  // namespace cefm::io
