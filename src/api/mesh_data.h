// What a cefm::Mesh holds, for the library's own code: the validated triangles, how the input
// counted its faces, the reader's warnings and, for glTF input, the document to write back.
#pragma once

#include <cefm/mesh.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/tri_mesh.h"
#include "io/gltf.h"
#include "io/mesh_io.h"
#include "method/steps.h"

namespace cefm::detail {

struct MeshData {
  std::string name;                           // the file's path, or the caller's name
  TriMesh geometry;                           // triangles as read (not repaired), validated
  std::vector<int32_t> face_origin;           // per triangle: the input face it came from
  int64_t input_faces = 0;                    // faces as the input counts them
  std::vector<std::string> warnings;          // the reader's
  std::shared_ptr<const io::GltfScene> gltf;  // glTF input only; its `mesh` is left empty
};

// A mesh from what a reader returned: validates (cefm::Error kInvalidInput naming `name`).
Mesh make_mesh(std::string name, io::LoadedMesh loaded,
               std::shared_ptr<const io::GltfScene> gltf = nullptr);

// A public mesh of a TriMesh's triangles (one input face per triangle), for tests and
// benchmarks that build their shapes in code.
Mesh to_mesh(const TriMesh& geometry, std::string name = "mesh");

// The steps' view of a public mesh (valid while `mesh` lives).
steps::InputMesh step_input(const Mesh& mesh);

// The TriMesh behind a public mesh.
inline const TriMesh& geometry(const Mesh& mesh) { return mesh.data().geometry; }

// An io::IoError as a cefm::Error of the same kind (kIo or kInvalidInput) and message.
Error error_from(const io::IoError& e);

}  // namespace cefm::detail
