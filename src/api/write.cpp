// cefm::write and friends: one output file per call, chosen by extension (io/ does the bytes).
#include <cefm/write.h>
#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "api/mesh_data.h"
#include "io/gltf.h"
#include "io/mesh_io.h"
#include "io/palette.h"
#include "io/writers.h"
#include "method/steps.h"

namespace cefm {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void check(const io::Status& s) {
  if (!s) throw detail::error_from(s.error());
}

// Writes every format but .json; `face_labels` is what .seg gets.
void write_labelled(const std::string& path, const std::string& ext, const Mesh& mesh,
                    const std::vector<int32_t>& triangle_labels,
                    const std::vector<int32_t>& face_labels, const WriteOptions& options) {
  const detail::MeshData& data = mesh.data();
  const TriMesh& m = data.geometry;
  if (triangle_labels.size() != static_cast<size_t>(m.num_faces())) {
    throw Error(Error::Kind::kInvalidInput, path + ": " + std::to_string(triangle_labels.size()) +
                                                " labels for the " + std::to_string(m.num_faces()) +
                                                " triangles of " + data.name);
  }
  io::GltfWriteOptions gltf;
  gltf.color_parts = options.color_parts;
  gltf.primitive_per_part = options.primitive_per_part;
  gltf.node_per_part = options.node_per_part;
  if (ext == ".seg") {
    check(io::write_seg(path, face_labels));
  } else if (ext == ".ply") {
    check(io::write_ply_segmented(path, m.positions(), m.triangles(), triangle_labels));
  } else if (ext == ".obj") {
    check(io::write_obj_segmented(path, m.positions(), m.triangles(), triangle_labels));
  } else if (ext == ".gltf" || ext == ".glb") {
    if (data.gltf) {
      check(io::write_gltf_labelled(path, *data.gltf, triangle_labels, gltf));
    } else {
      const std::string root = std::filesystem::path(data.name).stem().string();
      check(io::write_glb_mesh(path, m.positions(), m.triangles(), triangle_labels, gltf, root));
    }
  } else {
    throw Error(Error::Kind::kUsage, path + ": unknown output format '" + ext +
                                         "' (use .seg, .ply, .obj, .json, .glb or .gltf)");
  }
}

}  // namespace

void validate(const WriteOptions& options) {
  if (options.primitive_per_part && options.node_per_part) {
    throw Error(Error::Kind::kUsage,
                "primitive_per_part and node_per_part (--primitive-per-part, --node-per-part) "
                "exclude each other: pick one (color_parts colours either)");
  }
}

void write(const std::string& path, const Mesh& mesh, const Segmentation& segmentation,
           const WriteOptions& options) {
  validate(options);
  const std::string ext = lower_extension(path);
  if (ext == ".json") {
    check(io::write_file_atomic(path, to_json(segmentation) + "\n"));
    return;
  }
  if (segmentation.labels.size() != static_cast<size_t>(mesh.num_faces())) {
    throw Error(Error::Kind::kInvalidInput,
                path + ": the segmentation has " + std::to_string(segmentation.labels.size()) +
                    " labels for the " + std::to_string(mesh.num_faces()) + " faces of " +
                    mesh.name());
  }
  write_labelled(path, ext, mesh, segmentation.triangle_labels, segmentation.labels, options);
}

void write(const std::string& path, const Mesh& mesh, const std::vector<int32_t>& triangle_labels,
           const WriteOptions& options) {
  validate(options);
  const std::string ext = lower_extension(path);
  if (ext == ".json") {
    throw Error(Error::Kind::kUsage, path + ": a .json record needs a Segmentation");
  }
  for (int32_t l : triangle_labels) {
    if (l < 0)
      throw Error(Error::Kind::kInvalidInput, path + ": negative label " + std::to_string(l));
  }
  const std::vector<int32_t> faces =
      triangle_labels.size() == static_cast<size_t>(mesh.num_triangles())
          ? steps::face_labels(mesh.triangle_faces(), mesh.num_faces(), triangle_labels)
          : std::vector<int32_t>{};
  write_labelled(path, ext, mesh, triangle_labels, faces, options);
}

std::array<uint8_t, 3> part_color(int32_t label) { return io::part_color(label); }

void write_labels(const std::string& path, const std::vector<int32_t>& labels) {
  check(io::write_seg(path, labels));
}

std::vector<int32_t> read_labels(const std::string& path, int64_t expected_count) {
  io::Result<std::vector<int32_t>> r = io::read_seg(path, expected_count);
  if (!r) throw detail::error_from(r.error());
  return std::move(r).value();
}

void write_sdf(const std::string& path, const std::vector<double>& raw,
               const std::vector<double>& normalized) {
  if (raw.size() != normalized.size()) {
    throw Error(Error::Kind::kInvalidInput, path + ": raw and normalised SDF differ in length");
  }
  std::string text = "# face raw_sdf normalized_sdf (per input triangle)\n";
  for (size_t t = 0; t < raw.size(); ++t) {
    text += fmt::format("{} {:.9g} {:.9g}\n", t, raw[t], normalized[t]);
  }
  check(io::write_file_atomic(path, text));
}

}  // namespace cefm
