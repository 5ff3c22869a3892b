// Labelled glTF writer: edits the input's JSON (read by gltf_read.cpp), so everything it does
// not understand passes through unchanged, and adds the labels as a feature-id attribute.
// Plain meshes from the other formats are first made into a one-node document.
#include "io/gltf.h"
#include "io/base64.h"

#include "io/gltf_document.h"
#include "io/palette.h"
#include "io/writers.h"

#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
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
using gltf_detail::kFeatureAttribute;
using gltf_detail::kFloat;
using gltf_detail::kUByte;
using gltf_detail::kUInt;
using gltf_detail::kUShort;
using gltf_detail::primitive_indices;
using gltf_detail::primitive_mode;
using gltf_detail::read_accessor;
using gltf_detail::where_accessor;
using gltf_detail::where_primitive;
using nlohmann::json;

constexpr int kArrayBuffer = TINYGLTF_TARGET_ARRAY_BUFFER;
constexpr int kElementArrayBuffer = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
constexpr const char* kFeatureExtension = "EXT_mesh_features";
constexpr const char* kGpuInstancing = "EXT_mesh_gpu_instancing";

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

// The glTF accessor type name ("SCALAR", "VEC3", ...) of a tinygltf type code.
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

// The output document being built: the input's JSON edited in place, the one binary buffer,
// and the part materials added so far.
struct Writer {
  const Document& src;
  const std::string& name;
  json out;
  Bin bin;
  std::map<int32_t, int> part_materials;  // label -> material index

  // A new bufferView + accessor over `count` elements of `elem` bytes. Vertex attributes get a
  // 4-byte aligned stride, as the spec requires. The view holds whole strides, the last
  // element's padding too: the spec asks only for its bytes, but three.js's GLTFLoader reads
  // count * stride bytes of a strided view and refuses a shorter one.
  int add_accessor(const uint8_t* data, size_t count, size_t elem, int component_type, int type,
                   bool normalized, bool vertex_attribute, const json& min = json(),
                   const json& max = json()) {
    const size_t stride = vertex_attribute ? (elem + 3) / 4 * 4 : elem;
    std::string packed(count * stride, '\0');
    for (size_t i = 0; i < count; ++i) std::memcpy(&packed[i * stride], data + i * elem, elem);
    const size_t length = count * stride;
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

  // The feature-id accessor for per-vertex labels, in the smallest type that holds them.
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

  // The part colour of `label` in linear RGB.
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

  // A COLOR_0 accessor holding each vertex's part colour.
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

  // The material of part `label`'s colour, added on first use.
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

  // The triangles of primitive `pi` of mesh `mi` as the reader expanded them, refused unless
  // there are `count` of them (one per label given).
  Result<std::vector<Corners>> primitive_triangles(int mi, int pi, size_t count) {
    const tinygltf::Primitive& tp =
        src.model.meshes[static_cast<size_t>(mi)].primitives[static_cast<size_t>(pi)];
    const int pos = tp.attributes.at("POSITION");
    const size_t vertices = src.model.accessors[static_cast<size_t>(pos)].count;
    auto idx = primitive_indices(src, tp, vertices, mi, pi, name);
    if (!idx) return idx.error();
    std::vector<Corners> tris = expand_triangles(idx.value(), primitive_mode(tp));
    if (tris.size() != count) {
      return invalid_input(name, where_primitive(mi, pi),
                           "the labels do not match the primitive's triangles");
    }
    return tris;
  }

  // Primitive `pi` of mesh `mi` of the source, as tinygltf parsed it and as its JSON.
  const tinygltf::Primitive& source_primitive(int mi, int pi) const {
    return src.model.meshes[static_cast<size_t>(mi)].primitives[static_cast<size_t>(pi)];
  }
  const json& source_primitive_json(int mi, int pi) const {
    return src.doc.at("meshes").at(static_cast<size_t>(mi)).at("primitives").at(
        static_cast<size_t>(pi));
  }

  // Primitive `pi` of mesh `mi` with only the triangles labelled `label` (of `tris`, labelled
  // by `labels`), as one part's primitive: compacted vertices, the label as a constant
  // feature id.
  Result<json> part_primitive(int mi, int pi, const std::vector<Corners>& tris,
                              const int32_t* labels, int32_t label,
                              const GltfWriteOptions& options) {
    const tinygltf::Primitive& tp = source_primitive(mi, pi);
    const json& prim = source_primitive_json(mi, pi);
    return reindexed(prim, tp, tris, labels, label, options);
  }

  // The primitive(s) that replace primitive `pi` of mesh `mi` given its triangles' labels.
  Result<std::vector<json>> label_primitive(int mi, int pi, const int32_t* labels, size_t count,
                                            const GltfWriteOptions& options) {
    const tinygltf::Primitive& tp = source_primitive(mi, pi);
    const json& prim = source_primitive_json(mi, pi);
    const int pos = tp.attributes.at("POSITION");
    const size_t vertices = src.model.accessors[static_cast<size_t>(pos)].count;
    auto expanded = primitive_triangles(mi, pi, count);
    if (!expanded) return expanded.error();
    const std::vector<Corners>& tris = expanded.value();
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

// The MIME type of PNG, JPEG, WebP or KTX2 image bytes; empty for anything else.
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

// A GLB file: header, the JSON chunk (space-padded) and the binary chunk (zero-padded).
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

// Refuses labels that are not one non-negative label per triangle of a scene that kept its
// document.
Status check_labels(const GltfScene& source, const std::vector<int32_t>& triangle_labels,
                    const std::string& name) {
  if (!source.model) return invalid_input(name, "", "the scene has no glTF document");
  if (triangle_labels.size() != source.origins.size()) {
    return invalid_input(name, "", std::to_string(triangle_labels.size()) + " labels for " +
                                       std::to_string(source.origins.size()) + " triangles");
  }
  for (int32_t l : triangle_labels) {
    if (l < 0) return invalid_input(name, "", "labels must be non-negative");
  }
  return Ok{};
}

// Copies every input buffer into the output buffer in turn (16-byte aligned) and points the
// input's bufferViews at their data's new place.
void rebase_buffers(const tinygltf::Model& m, Writer* w) {
  json& out = w->out;
  std::vector<size_t> base(m.buffers.size(), 0);
  for (size_t b = 0; b < m.buffers.size(); ++b) {
    base[b] = w->bin.append(m.buffers[b].data.data(), m.buffers[b].data.size(), 16);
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
}

// Moves the bytes of images given by URI into the output buffer, each behind a new bufferView
// with its MIME type; an image whose bytes or type are unknown keeps its URI.
void embed_images(const tinygltf::Model& m, Writer* w) {
  json& out = w->out;
  if (!out.contains("images") || !out["images"].is_array()) return;
  for (size_t i = 0; i < out["images"].size() && i < m.images.size(); ++i) {
    json& j = out["images"][i];
    if (!j.is_object() || !j.contains("uri")) continue;
    const tinygltf::Image& im = m.images[i];
    if (im.image.empty()) continue;  // not loadable: the URI stays as it was
    std::string mime = im.mimeType.empty() ? sniff_mime(im.image) : im.mimeType;
    if (mime.empty()) continue;
    const size_t offset = w->bin.append(im.image.data(), im.image.size());
    out["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", im.image.size()}});
    j.erase("uri");
    j["bufferView"] = out["bufferViews"].size() - 1;
    j["mimeType"] = mime;
  }
}

// Consecutive triangles [begin, end) of the scene that one node instanced from one primitive.
struct Run {
  int32_t node, mesh, primitive;
  size_t begin, end;
};

// The scene's triangles grouped into runs per (node, primitive), in traversal order.
std::vector<Run> triangle_runs(const std::vector<GltfFaceOrigin>& origins) {
  std::vector<Run> runs;
  for (size_t t = 0; t < origins.size(); ++t) {
    const GltfFaceOrigin& o = origins[t];
    if (runs.empty() || runs.back().node != o.node || runs.back().primitive != o.primitive ||
        runs.back().mesh != o.mesh) {
      runs.push_back({o.node, o.mesh, o.primitive, t, t + 1});
    } else {
      runs.back().end = t + 1;
    }
  }
  return runs;
}

// Writes the labelled primitives of the mesh that runs [r, r_end) (all of one node) come
// from. A mesh instanced by several nodes gets a copy per further node, so each instance
// carries its own labels; `claimed` marks the meshes already used.
Status label_instance(const std::vector<Run>& runs, size_t r, size_t r_end,
                      const std::vector<int32_t>& triangle_labels,
                      const GltfWriteOptions& options, std::vector<char>* claimed, Writer* w) {
  const tinygltf::Model& m = w->src.model;
  json& out = w->out;
  const int32_t node = runs[r].node;
  const int32_t mi = runs[r].mesh;
  if (mi < 0 || static_cast<size_t>(mi) >= m.meshes.size() || node < 0 ||
      static_cast<size_t>(node) >= m.nodes.size()) {
    return invalid_input(w->name, "", "the face origins do not match the document");
  }
  size_t target = static_cast<size_t>(mi);
  if ((*claimed)[target]) {
    out["meshes"].push_back(w->src.doc.at("meshes").at(target));
    target = out["meshes"].size() - 1;
    out["nodes"][static_cast<size_t>(node)]["mesh"] = target;
  }
  (*claimed)[static_cast<size_t>(mi)] = 1;
  const json& prims_in = w->src.doc.at("meshes").at(static_cast<size_t>(mi)).at("primitives");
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
    auto replaced = w->label_primitive(mi, static_cast<int>(pi), &triangle_labels[run->begin],
                                       run->end - run->begin, options);
    if (!replaced) return replaced.error();
    for (json& p : replaced.value()) prims_out.push_back(std::move(p));
  }
  out["meshes"][target]["primitives"] = prims_out;
  return Ok{};
}

// Labels every mesh instance of the scene, one node's runs at a time.
Status label_meshes(const std::vector<Run>& runs, const std::vector<int32_t>& triangle_labels,
                    const GltfWriteOptions& options, Writer* w) {
  std::vector<char> claimed(w->src.model.meshes.size(), 0);
  for (size_t r = 0; r < runs.size();) {
    size_t r_end = r;
    while (r_end < runs.size() && runs[r_end].node == runs[r].node) ++r_end;
    auto labelled = label_instance(runs, r, r_end, triangle_labels, options, &claimed, w);
    if (!labelled) return labelled.error();
    r = r_end;
  }
  return Ok{};
}

// ---------------------------------------------------------------------------------------
// node_per_part: each mesh instance's parts as child nodes of their own.

// The string member `key` of `j`, or "" when it is missing, empty or not a string.
std::string string_member(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_string()) return {};
  return j[key].get<std::string>();
}

// What part nodes of node `node` (instancing mesh `mesh`) are named after: the node's name,
// else the mesh's, else "node<index>".
std::string part_base_name(const json& doc, int32_t node, int32_t mesh) {
  std::string base = string_member(doc.at("nodes").at(static_cast<size_t>(node)), "name");
  if (base.empty()) base = string_member(doc.at("meshes").at(static_cast<size_t>(mesh)), "name");
  if (base.empty()) base = "node" + std::to_string(node);
  return base;
}

// Whether any primitive of mesh `m` (JSON) has morph targets.
bool has_targets(const json& m) {
  if (!m.contains("primitives") || !m["primitives"].is_array()) return false;
  for (const json& p : m["primitives"]) {
    if (p.contains("targets") && p["targets"].is_array() && !p["targets"].empty()) return true;
  }
  return false;
}

// What splitting did to one node: its part children, and whether it kept a mesh with morph
// targets (then animations of its own weights stay valid).
struct Split {
  std::vector<int> children;
  bool kept_morph_mesh = false;
};

// Replaces the instance of mesh `mi` by node `node` (its runs [r, r_end)) with one child node
// and mesh per part. A part's mesh is the input mesh (weights, extras such as targetNames,
// extensions) with, per primitive holding faces of the part, that primitive restricted to
// them (part_primitive); the child has no transform of its own and takes the node's skin,
// weights and GPU instancing. The node keeps the rest: its name, transform and children, and
// a mesh only for primitives that had no triangles to label (other modes; none usually).
Status split_instance(const std::vector<Run>& runs, size_t r, size_t r_end,
                      const std::vector<int32_t>& triangle_labels, const GltfWriteOptions& options,
                      Writer* w, Split* split) {
  const tinygltf::Model& m = w->src.model;
  json& out = w->out;
  const int32_t node = runs[r].node;
  const int32_t mi = runs[r].mesh;
  if (mi < 0 || static_cast<size_t>(mi) >= m.meshes.size() || node < 0 ||
      static_cast<size_t>(node) >= m.nodes.size()) {
    return invalid_input(w->name, "", "the face origins do not match the document");
  }
  const json& mesh_in = w->src.doc.at("meshes").at(static_cast<size_t>(mi));
  const size_t prim_count = mesh_in.at("primitives").size();
  // Per primitive (in order), its run and triangles; the labels the instance has.
  std::vector<const Run*> run_of(prim_count, nullptr);
  std::vector<std::vector<Corners>> tris(prim_count);
  std::set<int32_t> distinct;
  for (size_t k = r; k < r_end; ++k) {
    const Run& run = runs[k];
    if (run.mesh != mi || run.primitive < 0 || static_cast<size_t>(run.primitive) >= prim_count ||
        run_of[static_cast<size_t>(run.primitive)] != nullptr) {
      return invalid_input(w->name, "", "the face origins do not match the document");
    }
    auto t = w->primitive_triangles(mi, run.primitive, run.end - run.begin);
    if (!t) return t.error();
    run_of[static_cast<size_t>(run.primitive)] = &run;
    tris[static_cast<size_t>(run.primitive)] = std::move(t).value();
    distinct.insert(triangle_labels.begin() + static_cast<std::ptrdiff_t>(run.begin),
                    triangle_labels.begin() + static_cast<std::ptrdiff_t>(run.end));
  }
  const json& node_in = w->src.doc.at("nodes").at(static_cast<size_t>(node));
  const std::string base = part_base_name(w->src.doc, node, mi);
  for (int32_t label : distinct) {
    json part = mesh_in;
    part["name"] = base + ".part" + std::to_string(label);
    part["primitives"] = json::array();
    for (size_t pi = 0; pi < prim_count; ++pi) {
      const Run* run = run_of[pi];
      if (run == nullptr) continue;
      const int32_t* labels = &triangle_labels[run->begin];
      if (std::find(labels, labels + (run->end - run->begin), label) ==
          labels + (run->end - run->begin)) {
        continue;
      }
      auto p = w->part_primitive(mi, static_cast<int>(pi), tris[pi], labels, label, options);
      if (!p) return p.error();
      part["primitives"].push_back(std::move(p).value());
    }
    out["meshes"].push_back(std::move(part));
    json child = {{"name", base + ".part" + std::to_string(label)},
                  {"mesh", out["meshes"].size() - 1}};
    for (const char* key : {"skin", "weights"}) {
      if (node_in.contains(key)) child[key] = node_in[key];
    }
    // Instancing places the node's mesh many times: so it does each part's.
    if (node_in.contains("extensions") && node_in["extensions"].is_object() &&
        node_in["extensions"].contains(kGpuInstancing)) {
      child["extensions"][kGpuInstancing] = node_in["extensions"][kGpuInstancing];
    }
    out["nodes"].push_back(std::move(child));
    split->children.push_back(static_cast<int>(out["nodes"].size() - 1));
  }
  json& n = out["nodes"][static_cast<size_t>(node)];
  if (!n.contains("children") || !n["children"].is_array()) n["children"] = json::array();
  for (int c : split->children) n["children"].push_back(c);
  json rest = json::array();
  for (size_t pi = 0; pi < prim_count; ++pi) {
    if (run_of[pi] == nullptr) rest.push_back(mesh_in["primitives"][pi]);
  }
  if (rest.empty()) {
    n.erase("mesh");
    n.erase("skin");
    n.erase("weights");
    if (n.contains("extensions") && n["extensions"].is_object()) {
      n["extensions"].erase(kGpuInstancing);
      if (n["extensions"].empty()) n.erase("extensions");
    }
  } else {
    json kept = mesh_in;
    kept["primitives"] = rest;
    split->kept_morph_mesh = has_targets(kept);
    out["meshes"].push_back(std::move(kept));
    n["mesh"] = out["meshes"].size() - 1;
  }
  return Ok{};
}

// The node whose morph weights channel `c` drives, by target path "weights" or by a
// KHR_animation_pointer "/nodes/<N>/weights..." (then `rest` is what follows the index); -1
// for any other channel.
int64_t weights_node(const json& c, std::string* rest) {
  if (!c.is_object() || !c.contains("target") || !c["target"].is_object()) return -1;
  const json& t = c["target"];
  const std::string path = string_member(t, "path");
  if (path == "weights") {
    return t.contains("node") && t["node"].is_number_integer() ? t["node"].get<int64_t>() : -1;
  }
  if (path != "pointer" || !t.contains("extensions") || !t["extensions"].is_object()) return -1;
  const std::string pointer =
      string_member(t["extensions"].value("KHR_animation_pointer", json::object()), "pointer");
  const std::string head = "/nodes/";
  if (pointer.rfind(head, 0) != 0) return -1;
  size_t end = head.size();
  while (end < pointer.size() && pointer[end] >= '0' && pointer[end] <= '9') ++end;
  if (end == head.size() || end - head.size() > 9) return -1;
  *rest = pointer.substr(end);
  if (*rest != "/weights" && rest->rfind("/weights/", 0) != 0) return -1;
  return std::stoll(pointer.substr(head.size(), end - head.size()));
}

// Animation channels that drive a split node's morph weights drive each of its part
// children instead (copies sharing the sampler); the node's own channel stays only while it
// keeps a mesh with morph targets.
void retarget_weight_channels(const std::map<int32_t, Split>& splits, json* out) {
  json& o = *out;
  if (!o.contains("animations") || !o["animations"].is_array()) return;
  for (json& animation : o["animations"]) {
    if (!animation.is_object() || !animation.contains("channels") ||
        !animation["channels"].is_array()) {
      continue;
    }
    json channels = json::array();
    for (const json& c : animation["channels"]) {
      std::string rest;
      const int64_t node = weights_node(c, &rest);
      auto it = node >= 0 && node <= std::numeric_limits<int32_t>::max()
                    ? splits.find(static_cast<int32_t>(node))
                    : splits.end();
      if (it == splits.end()) {
        channels.push_back(c);
        continue;
      }
      if (it->second.kept_morph_mesh) channels.push_back(c);
      for (int child : it->second.children) {
        json copy = c;
        if (copy["target"].contains("node")) copy["target"]["node"] = child;
        if (copy["target"]["path"] == "pointer") {
          copy["target"]["extensions"]["KHR_animation_pointer"]["pointer"] =
              "/nodes/" + std::to_string(child) + rest;
        }
        channels.push_back(std::move(copy));
      }
    }
    animation["channels"] = std::move(channels);
  }
}

// Drops the meshes that nodes used to instance and no node does now (the split ones), and
// renumbers the nodes' references; meshes the input left unused stay.
void drop_replaced_meshes(const Document& src, json* out) {
  json& o = *out;
  if (!o.contains("meshes") || !o["meshes"].is_array() || !o.contains("nodes")) return;
  const size_t count = o["meshes"].size();
  std::vector<char> used_before(count, 0), used_now(count, 0);
  for (const tinygltf::Node& n : src.model.nodes) {
    if (n.mesh >= 0 && static_cast<size_t>(n.mesh) < count) {
      used_before[static_cast<size_t>(n.mesh)] = 1;
    }
  }
  for (const json& n : o["nodes"]) {
    if (n.contains("mesh") && n["mesh"].is_number_integer()) {
      const auto mi = n["mesh"].get<int64_t>();
      if (mi >= 0 && static_cast<size_t>(mi) < count) used_now[static_cast<size_t>(mi)] = 1;
    }
  }
  std::vector<int64_t> new_index(count, -1);
  json kept = json::array();
  for (size_t i = 0; i < count; ++i) {
    if (used_before[i] && !used_now[i]) continue;
    new_index[i] = static_cast<int64_t>(kept.size());
    kept.push_back(std::move(o["meshes"][i]));
  }
  o["meshes"] = std::move(kept);
  for (json& n : o["nodes"]) {
    if (n.contains("mesh") && n["mesh"].is_number_integer()) {
      const auto mi = n["mesh"].get<int64_t>();
      if (mi >= 0 && static_cast<size_t>(mi) < count) {
        n["mesh"] = new_index[static_cast<size_t>(mi)];
      }
    }
  }
}

// Splits every mesh instance of the scene into part nodes, one node's runs at a time.
Status split_meshes(const std::vector<Run>& runs, const std::vector<int32_t>& triangle_labels,
                    const GltfWriteOptions& options, Writer* w) {
  std::map<int32_t, Split> splits;
  for (size_t r = 0; r < runs.size();) {
    size_t r_end = r;
    while (r_end < runs.size() && runs[r_end].node == runs[r].node) ++r_end;
    Split split;
    auto done = split_instance(runs, r, r_end, triangle_labels, options, w, &split);
    if (!done) return done.error();
    splits[runs[r].node] = std::move(split);
    r = r_end;
  }
  retarget_weight_channels(splits, &w->out);
  drop_replaced_meshes(w->src, &w->out);
  return Ok{};
}

// Lists EXT_mesh_features in the document's extensionsUsed, once.
void declare_feature_extension(json* out) {
  json& o = *out;
  if (!o.contains("extensionsUsed") || !o["extensionsUsed"].is_array()) {
    o["extensionsUsed"] = json::array();
  }
  if (std::find(o["extensionsUsed"].begin(), o["extensionsUsed"].end(),
                json(kFeatureExtension)) == o["extensionsUsed"].end()) {
    o["extensionsUsed"].push_back(kFeatureExtension);
  }
}

// The finished file: empty bufferViews and accessors dropped, the one buffer described (as a
// base64 data URI in JSON glTF), then GLB bytes or indented JSON text.
std::string finish_output(bool binary, Writer* w) {
  json& out = w->out;
  if (out["bufferViews"].empty()) out.erase("bufferViews");
  if (out["accessors"].empty()) out.erase("accessors");
  const std::string& bin = w->bin.bytes();
  if (bin.empty()) {
    out.erase("buffers");
  } else {
    json buffer = {{"byteLength", bin.size()}};
    if (!binary) buffer["uri"] = "data:application/octet-stream;base64," + to_base64(bin);
    out["buffers"] = json::array({buffer});
  }
  if (binary) return glb_bytes(out, bin);
  return out.dump(1) + "\n";
}

// The source document with labels added: one buffer holding the input buffers, then the
// images given by URI, then the new accessors; the labelled meshes; the extension declared.
Result<std::string> format_labelled(const GltfScene& source,
                                    const std::vector<int32_t>& triangle_labels,
                                    const GltfWriteOptions& options, bool binary) {
  const std::string name = "glTF output";
  if (auto s = check_labels(source, triangle_labels, name); !s) return s.error();
  if (options.node_per_part && options.primitive_per_part) {
    return invalid_input(name, "", "primitive_per_part and node_per_part exclude each other");
  }
  const Document& src = *static_cast<const Document*>(source.model.get());
  Writer w{src, name, src.doc, {}, {}};
  rebase_buffers(src.model, &w);
  if (!w.out.contains("accessors") || !w.out["accessors"].is_array()) {
    w.out["accessors"] = json::array();
  }
  embed_images(src.model, &w);
  const std::vector<Run> runs = triangle_runs(source.origins);
  auto labelled = options.node_per_part ? split_meshes(runs, triangle_labels, options, &w)
                                        : label_meshes(runs, triangle_labels, options, &w);
  if (!labelled) return labelled.error();
  declare_feature_extension(&w.out);
  return finish_output(binary, &w);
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
                                     const std::vector<Tri>& triangles, const std::string& name) {
  const std::string where = "glTF output";
  std::vector<float> pos;
  pos.reserve(positions.size() * 3);
  std::array<float, 3> lo{}, hi{};
  for (size_t v = 0; v < positions.size(); ++v) {
    for (int c = 0; c < 3; ++c) {
      const float x = static_cast<float>(positions[v][c]);
      if (!std::isfinite(x)) {
        return invalid_input(where, "vertex " + std::to_string(v), "position is not finite");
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
        return invalid_input(where, "triangle " + std::to_string(f), "vertex index out of range");
      }
      idx.push_back(static_cast<uint32_t>(v));
    }
  }
  if (idx.empty() || pos.empty()) return invalid_input(where, "", "the mesh has no faces");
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
  if (!name.empty()) {
    j["nodes"][0]["name"] = name;
    j["meshes"][0]["name"] = name;
  }
  return glb_bytes(j, bin.bytes());
}

Status write_glb_mesh(const std::string& path, const std::vector<Vec3>& positions,
                      const std::vector<Tri>& triangles, const std::vector<int32_t>& labels,
                      const GltfWriteOptions& options, const std::string& name) {
  if (labels.size() != triangles.size()) {
    return invalid_input(path, "", std::to_string(labels.size()) + " labels for " +
                                       std::to_string(triangles.size()) + " triangles");
  }
  auto plain = format_glb_plain(positions, triangles, name);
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
