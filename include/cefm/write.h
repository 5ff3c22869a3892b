// Writing segmentations to files, and reading labels back.
//
// Every file is written atomically: the bytes go to a temporary file in the same folder,
// are flushed to disk and renamed over the target, so no reader ever sees a partial file and
// a failure leaves any earlier file untouched. Geometry is the mesh's as given (before any
// repair), with one label per triangle.
#pragma once

#include <cefm/error.h>
#include <cefm/mesh.h>
#include <cefm/segment.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cefm {

// Choices of the glTF outputs (.glb, .gltf).
struct WriteOptions {
  // Adds a COLOR_0 attribute with each part's colour, for viewers that ignore the labels'
  // _FEATURE_ID_0 attribute.
  bool color_parts = false;
  // One primitive and one coloured material per part instead of the input's primitives.
  bool primitive_per_part = false;
  // Each part of each mesh instance as a node of its own, so that an editor or engine can
  // select, hide or move parts: a node's mesh is replaced by one child node per part, named
  // "<node>.part<N>" (the node's name, else its mesh's name, else "node<index>"; N the part's
  // label as in .seg), with no transform of its own (it sits where its parent puts it), the
  // node's skin and morph weights, and a mesh of the same name. That mesh keeps, of every
  // input primitive holding faces of the part, the material, every vertex attribute (normals,
  // UVs, colours, joints and weights, custom ones) and the morph targets, for those faces'
  // vertices only, plus the label as a constant _FEATURE_ID_0 (EXT_mesh_features), so cefm
  // and other readers still see the labels. The node keeps its name, transform and children;
  // animations of its morph weights drive the part nodes instead. A mesh instanced by several
  // nodes gets its own part meshes per instance (labels are per instance). Other inputs (OFF,
  // OBJ, PLY) give one root node named after the file with a child per part. Cannot be
  // combined with primitive_per_part (kUsage); color_parts adds COLOR_0 as usual.
  bool node_per_part = false;
};

// Throws cefm::Error (kUsage) when the options cannot be combined: primitive_per_part with
// node_per_part. write() checks it; callers that write after a long computation can check
// first.
void validate(const WriteOptions& options);

// Writes `segmentation` of `mesh` in the format the extension names (any case):
//   .seg   one label per input face, one a line (the PSB format);
//   .ply   binary PLY with double positions, per-face colour and an int `segment` property;
//   .obj   one group and material per part, with `<stem>.mtl` beside it;
//   .json  the record of to_json(segmentation);
//   .glb / .gltf  the input's glTF scene with the labels as an EXT_mesh_features feature ID
//          on every primitive (or, for other inputs, the mesh as one node named after the
//          file); WriteOptions chooses colours, a primitive or a node per part.
// Throws cefm::Error: kUsage for another extension or options that exclude each other
// (validate()), kIo when the file cannot be written,
// kInvalidInput when the segmentation is not of this mesh (label counts differ).
void write(const std::string& path, const Mesh& mesh, const Segmentation& segmentation,
           const WriteOptions& options = {});

// The same with labels alone, one per triangle of `mesh` (any non-negative integers);
// `.seg` then gets one label per input face. `.json` needs a Segmentation: kUsage here.
void write(const std::string& path, const Mesh& mesh, const std::vector<int32_t>& triangle_labels,
           const WriteOptions& options = {});

// The colour every writer gives `label` (PLY, OBJ/MTL, glTF, the viewer): 8-bit sRGB. Labels
// 0..19 take a fixed palette of distinct hues, higher labels walk the hue circle; a negative
// label (no part) is mid grey.
std::array<uint8_t, 3> part_color(int32_t label);

// One label a line, newline-terminated (what read_labels reads).
void write_labels(const std::string& path, const std::vector<int32_t>& labels);

// Reads a `.seg` file: one integer a line. With expected_count >= 0, a file holding another
// number of labels is kInvalidInput (the message gives both counts). kIo when unreadable.
std::vector<int32_t> read_labels(const std::string& path, int64_t expected_count = -1);

// The SDF per triangle as text: a comment line, then `t raw normalized` a line (what
// `cefm segment --sdf-out` writes). Throws kIo on failure, kInvalidInput on unequal sizes.
void write_sdf(const std::string& path, const std::vector<double>& raw,
               const std::vector<double>& normalized);

}  // namespace cefm
