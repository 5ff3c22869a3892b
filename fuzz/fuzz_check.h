// What every cefm reader promises, checked on each fuzz input: a successful parse holds only
// finite coordinates, indices into its own positions, one face origin per triangle naming an
// input face, and no warning without text; a refusal names the file and gives a reason.
// A broken promise aborts, which libFuzzer reports as a crash with the input that caused it.
#pragma once

#include "io/mesh_io.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace cefm::fuzz {

inline void require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
    std::abort();
  }
}

inline void check_error(const io::IoError& e, const std::string& name) {
  require(e.kind == io::IoError::Kind::kInvalid, "an in-memory parse reports an I/O error");
  require(e.file == name, "the error does not name the file");
  require(!e.reason.empty(), "the error has no reason");
}

// OFF, OBJ and PLY refuse a file without faces; a glTF scene may be empty (`allow_empty`), and
// the pipeline refuses it.
inline void check_mesh(const io::LoadedMesh& m, bool allow_empty = false) {
  require(allow_empty || !m.triangles.empty(), "a successful parse has no triangles");
  require(m.face_origin.size() == m.triangles.size(), "face_origin is not one per triangle");
  require(m.input_faces >= 0 && (allow_empty || m.input_faces > 0), "input_faces is wrong");
  for (const Vec3& p : m.positions) {
    require(std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()),
            "a position is not finite");
  }
  const auto nv = static_cast<int64_t>(m.positions.size());
  for (const Tri& t : m.triangles) {
    for (int32_t v : t) require(v >= 0 && v < nv, "a triangle index is out of range");
  }
  for (int32_t f : m.face_origin) {
    require(f >= 0 && f < m.input_faces, "a face origin is out of range");
  }
  for (const std::string& w : m.warnings) require(!w.empty(), "an empty warning");
}

template <typename R>
void check_mesh_result(const R& r, const std::string& name) {
  if (r) {
    check_mesh(r.value());
  } else {
    check_error(r.error(), name);
  }
}

}  // namespace cefm::fuzz
