// What the glTF reader (gltf_read.cpp) and the labelled glTF writer (gltf_write.cpp) share:
// the parsed document kept behind GltfScene::model, and the checked reading of accessors and
// primitive indices that the writer also uses to copy vertex data out of the input.
#pragma once

#include "io/gltf.h"
#include "io/result.h"

#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cefm::io::gltf_detail {

inline constexpr int kByte = TINYGLTF_COMPONENT_TYPE_BYTE;
inline constexpr int kUByte = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
inline constexpr int kShort = TINYGLTF_COMPONENT_TYPE_SHORT;
inline constexpr int kUShort = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
inline constexpr int kUInt = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
inline constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;
// The vertex attribute that carries one label (feature id) per vertex.
inline constexpr const char* kFeatureAttribute = "_FEATURE_ID_0";

// The parsed document: tinygltf's model (buffers loaded, image bytes kept undecoded) for
// reading data, and the original JSON for writing back.
struct Document {
  tinygltf::Model model;
  nlohmann::json doc;
  size_t total_buffer_bytes = 0;
};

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

// The three vertex indices of one triangle of a primitive.
using Corners = std::array<uint32_t, 3>;

// "accessor N", the position named in errors about accessor N.
std::string where_accessor(int index);
// "mesh M primitive P", the position named in errors about that primitive.
std::string where_primitive(int mesh, int prim);

// Accessor `index` of `d`, with every bufferView and buffer range checked before it is read;
// `name` is the file named in errors.
Result<Dense> read_accessor(const Document& d, int index, const std::string& name);

// Component c of element i as a number; normalised integers map to [0, 1] or [-1, 1].
double component_value(const Dense& d, size_t i, int c, bool apply_normalization);

// The primitive's vertex indices: its indices accessor, or 0..vertices-1 when it has none.
Result<std::vector<uint32_t>> primitive_indices(const Document& d, const tinygltf::Primitive& p,
                                                size_t vertices, int mesh, int prim,
                                                const std::string& name);

// Triangles of a list, strip or fan, in the order and orientation the glTF spec gives.
std::vector<Corners> expand_triangles(const std::vector<uint32_t>& v, int mode);

// The primitive's mode, with the default (4, triangles) when the file gives none.
int primitive_mode(const tinygltf::Primitive& p);

// Whether `s` ends with the lower-case `suffix`, ignoring the case of `s`.
bool ends_with_ci(const std::string& s, const std::string& suffix);

}  // namespace cefm::io::gltf_detail
