// Reading meshes and per-face labels from files, and writing labels back.
//
// Readers check everything before it reaches a kernel: counts that do not fit the file,
// indices out of range, non-finite coordinates, truncation. They never allocate more than
// the file's size justifies. Polygons are fan-triangulated; `face_origin[t]` names the input
// face (polygon) triangle t came from, so labels go back to the input's face order.
#pragma once

#include "io/result.h"
#include "core/tri_mesh.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cefm::io {

struct LoadedMesh {
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  std::vector<int32_t> face_origin;  // per triangle: index of the input face it came from
  int64_t input_faces = 0;           // faces (polygons) as the file counts them
  std::vector<std::string> warnings; // what was skipped or repaired while reading
};

// The mesh formats cefm reads, for messages: these and glTF (io/gltf.h).
inline constexpr const char* kMeshFormats = ".off, .obj, .ply, .stl, .gltf and .glb";

// Chooses the format by extension (.off .obj .ply .stl, case-insensitive). A missing file is
// kIo whatever its name; an existing one without a known extension is kInvalid, naming the
// formats. glTF has its own reader (io/gltf.h), which keeps the scene for writing back.
Result<LoadedMesh> read_mesh(const std::string& path);

// Parsers over bytes in memory; `name` is used in error messages.
Result<LoadedMesh> parse_off(std::string_view bytes, const std::string& name);
Result<LoadedMesh> parse_obj(std::string_view bytes, const std::string& name);
Result<LoadedMesh> parse_ply(std::string_view bytes, const std::string& name);
// STL, binary or ASCII: binary when the size is 84 + 50 * the header's count, else ASCII
// when it starts with 'solid'. Identical positions become one vertex (first appearance
// first); triangle t is facet t. Facet normals and binary attribute bytes are ignored.
Result<LoadedMesh> parse_stl(std::string_view bytes, const std::string& name);

// `.seg`: one integer label per face, one a line (the PSB format). When expected_faces >= 0
// a different count is an error.
Result<std::vector<int32_t>> parse_seg(std::string_view bytes, const std::string& name,
                                       int64_t expected_faces = -1);
Result<std::vector<int32_t>> read_seg(const std::string& path, int64_t expected_faces = -1);

// Reads a whole file (kIo on failure).
Result<std::string> read_file(const std::string& path);

}  // namespace cefm::io
