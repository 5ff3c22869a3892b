// glTF 2.0 in and out: `.gltf` (external or embedded buffers) and `.glb`.
//
// Reading walks the default scene's node tree, applies each node's transform (matrix or TRS; a
// transform with negative determinant flips the winding) and collects every triangle
// primitive (mode 4, strips 5, fans 6; other modes are skipped with a warning), indexed or
// not, with sparse accessors and normalised or quantised positions (KHR_mesh_quantization).
// Every accessor, bufferView and buffer range is checked before it is read. Images are not
// decoded; their bytes are kept to be written back. Vertices are not welded here (glTF splits
// them at UV and normal seams; the pipeline welds). Files that require a mesh compression
// extension (Draco, meshopt) are refused with kInvalid naming the extension, and so are
// buffer and image URIs that lead outside the asset's folder (io/gltf_uri.h), node
// hierarchies that are not trees (cycles, self-children, missing or shared children) and
// JSON nested deeper than kMaxJsonDepth. Node hierarchies of any depth are walked without
// recursion.
//
// Writing keeps the input's scene, nodes, materials, textures and animations and adds the
// labels as a `_FEATURE_ID_0` vertex attribute on every triangle primitive, described by the
// EXT_mesh_features extension (listed in extensionsUsed, not extensionsRequired). Vertices
// whose faces fall in different parts are split so that each face's corners carry its label.
// GltfWriteOptions::node_per_part instead gives every part of every mesh instance its own
// child node and mesh (see there).
#pragma once

#include "io/mesh_io.h"
#include "io/result.h"
#include "core/tri_mesh.h"

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace cefm::io {

// The deepest JSON nesting a glTF document may have (tinygltf converts `extras` and
// `extensions` recursively; real documents nest a dozen levels).
inline constexpr int kMaxJsonDepth = 256;

// Where one loaded triangle came from: the node that instanced it, the mesh and primitive
// indices in the document, and the triangle's index within that primitive (after strips and
// fans are expanded to triangle lists in the spec's order, degenerate ones included).
struct GltfFaceOrigin {
  int32_t node = -1;
  int32_t mesh = -1;
  int32_t primitive = -1;
  int32_t triangle = -1;
};

struct GltfScene {
  // World-space positions (one copy per node instance, not welded), triangles in traversal
  // order (depth first, children in document order); face_origin[t] = t, input_faces = #tri.
  LoadedMesh mesh;
  std::vector<GltfFaceOrigin> origins;  // per triangle
  // Per triangle, the `_FEATURE_ID_0` value at its first corner (-1 for triangles of
  // primitives without that attribute); empty when no primitive has it.
  std::vector<int32_t> feature_ids;
  // The parsed document (JSON, buffers and image bytes), kept for writing back.
  std::shared_ptr<const void> model;
};

struct GltfReadOptions {
  // Lets buffers and images name files outside the asset's folder: absolute paths and
  // `file:` URIs, `..` leading out, symbolic links leading out. Off: such URIs, and every
  // scheme but `data:`, are refused (kInvalid naming the URI) and no file outside the folder
  // is opened. Data URIs are checked either way; nothing is ever fetched from a network.
  bool allow_external_uris = false;
};

// By extension (.gltf or .glb, case-insensitive); external files resolve relative to the
// file's own folder.
Result<GltfScene> read_gltf(const std::string& path, const GltfReadOptions& options = {});
// A binary glTF in memory. External URIs are resolved relative to `base_dir` ("": the current
// folder), which is also the folder they must stay in.
Result<GltfScene> parse_glb(std::string_view bytes, const std::string& name,
                            const std::string& base_dir = "",
                            const GltfReadOptions& options = {});
// A JSON glTF in memory, with URIs resolved as for parse_glb.
Result<GltfScene> parse_gltf_json(std::string_view text, const std::string& name,
                                  const std::string& base_dir = "",
                                  const GltfReadOptions& options = {});

struct GltfWriteOptions {
  // Adds COLOR_0 (the part's colour from io/palette.h, linear RGB float) to every labelled
  // primitive, for viewers that ignore custom attributes.
  bool color_parts = false;
  // Writes one primitive per part, each with its own material of the part's colour, instead
  // of keeping the input's primitives and materials.
  bool primitive_per_part = false;
  // Writes each part of each mesh instance as a node of its own: node N's mesh is replaced
  // by child nodes named "<name>.part<L>" (N's name, else its mesh's name, else "node<N>";
  // L the part's label), each with no transform of its own, N's skin and weights, and a mesh
  // of that name. The part's mesh has, per input primitive holding faces of the part, that
  // primitive (material, every attribute, morph targets) restricted to those faces and the
  // vertices they use, with the label as a constant _FEATURE_ID_0; the mesh's weights and
  // extras (target names) are kept. A mesh instanced by several nodes is split per instance.
  // Animation channels of N's morph weights drive each child instead. N keeps its name,
  // transform and children, and a mesh only of the primitives that had no triangles (other
  // modes). Meshes no node instances any more are dropped. Excludes primitive_per_part
  // (kInvalid when both are set).
  bool node_per_part = false;
};

// The source document with labels added; `triangle_labels` has one non-negative label per
// triangle of `source.mesh`. The path's extension chooses `.glb` (binary) or `.gltf` (JSON with
// the buffer embedded as a data URI); either way everything lands in one file, images
// included. Written atomically (io/writers.h).
Status write_gltf_labelled(const std::string& path, const GltfScene& source,
                           const std::vector<int32_t>& triangle_labels,
                           const GltfWriteOptions& options = {});
// The same into memory: GLB bytes when `binary`, else glTF JSON text.
Result<std::string> format_gltf_labelled(const GltfScene& source,
                                         const std::vector<int32_t>& triangle_labels,
                                         const GltfWriteOptions& options, bool binary);

// A plain triangle mesh (e.g. read from OFF, OBJ, PLY or STL) as a one-node glTF with labels, in
// the same form as write_gltf_labelled. Positions are stored as float. The node and its mesh
// are named `name` unless it is empty; with node_per_part that node is the one root and the
// parts are its children, "<name>.part<L>" (or "node0.part<L>").
Status write_glb_mesh(const std::string& path, const std::vector<Vec3>& positions,
                      const std::vector<Tri>& triangles, const std::vector<int32_t>& labels,
                      const GltfWriteOptions& options = {}, const std::string& name = "");
// The one-node document write_glb_mesh starts from, as GLB bytes (positions as float,
// UNSIGNED_INT indices, no labels; node and mesh named `name` unless it is empty).
Result<std::string> format_glb_plain(const std::vector<Vec3>& positions,
                                     const std::vector<Tri>& triangles,
                                     const std::string& name = "");

}  // namespace cefm::io
