// Files and mesh copies the test suites make for the command line and the readers: a scratch
// folder per test, a mesh as OFF, labels as .seg, and a mesh with every face on its own
// vertices. For tests only; not part of the library.
#pragma once

#include "core/tri_mesh.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace cefm::test_files {

// An empty folder TMP/cefm_<suite>_<name>_<pid>, created afresh.
std::filesystem::path scratch_dir(const std::string& suite, const std::string& name);

// The mesh as an OFF file, positions with 17 significant digits (read back exactly).
void write_off(const std::filesystem::path& path, const TriMesh& mesh);

// One label a line, as .seg files hold them.
void write_labels(const std::filesystem::path& path, const std::vector<int32_t>& labels);

// The file's bytes ("" when it cannot be read).
std::string read_text(const std::filesystem::path& path);

// The bytes as a glTF buffer's data URI.
std::string data_uri(const std::string& bytes);

// One triangle (0,0,0) (1,0,0) (0,1,0) as glTF buffer bytes: three float positions, then
// three ushort indices, padded to 44 bytes.
std::string triangle_buffer();

// glTF JSON text as GLB bytes with no BIN chunk (every buffer has a URI).
std::string glb_of_json(const std::string& text);

// Every face on its own three vertices, as flat-shaded glTF and UV seams leave a mesh.
TriMesh unwelded(const TriMesh& mesh);

}  // namespace cefm::test_files
