// One input file through cefm: read, repair, segment, and carry labels back to the input's
// faces; then write the outputs a user asked for, each chosen by its file's extension.
#pragma once

#include "io/gltf.h"
#include "io/mesh_io.h"
#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "method/segment_mesh.h"

#include <memory>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace cefm {

// A failure that belongs to one input, with the exit code the CLI reports it with.
class JobError : public std::runtime_error {
 public:
  JobError(int exit_code, const std::string& message)
      : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

struct JobResult {
  std::string input;
  io::LoadedMesh loaded;               // triangles in input order (positions, triangles, origin)
  std::vector<int32_t> triangle_labels;  // per loaded triangle
  std::vector<int32_t> face_labels;      // per input face (polygon), the majority of its triangles
  Stage stage = Stage::kFull;
  Segmentation segmentation;           // on the repaired mesh
  std::vector<int32_t> sdf_origin;     // per repaired face: the input triangle it came from
  std::vector<std::string> warnings;   // reader's, repairs', segmentation's
  std::shared_ptr<io::GltfScene> gltf; // the input's glTF document (.gltf/.glb inputs only)
  double seconds = 0.0;                // wall time of the whole job
};

// Reads a mesh file, throwing JobError (exit 3 invalid input, exit 4 I/O). For .gltf/.glb the
// scene's triangles in world space (io/gltf.h); segment_file also keeps the document.
io::LoadedMesh load_mesh_file(const std::string& path);

// The steps of segment_file, for the flow graph: read and repair (throws JobError like
// segment_file), then, given the repaired mesh's segmentation, carry labels to the input.
struct PreparedInput {
  JobResult job;     // input, loaded mesh, warnings so far
  TriMesh input;        // the input as read
  Repaired repaired; // the mesh segmentation runs on, and its face map back to `input`
  std::chrono::steady_clock::time_point start;
};
PreparedInput prepare_input(const std::string& path, const Params& params, Stage stage);
void complete_job(PreparedInput& prepared, Segmentation segmentation);

// Reads, repairs, segments. Throws JobError for bad input; other exceptions are internal.
JobResult segment_file(const std::string& path, const Params& params, Stage stage);

// Output formats chosen by extension: .seg (labels per input face), .ply (binary, coloured,
// with a `segment` property), .obj (+ .mtl, one group per part), .json (summary), .glb/.gltf
// (the input's glTF scene with labels when the input was glTF, else the mesh as one node;
// `gltf_options` chooses part colours or one primitive per part). Every file is written to a
// temporary name and renamed. Throws JobError (exit 2 unknown extension, exit 4 on write
// failure).
void write_output(const JobResult& job, const Params& params, const std::string& path,
                  const io::GltfWriteOptions& gltf_options = {});

// The JSON summary record of a job (faces, parts, parameters, seconds per stage, per part).
std::string job_json(const JobResult& job, const Params& params, int indent = 2);

}  // namespace cefm
