// libFuzzer target: io::parse_stl over arbitrary bytes (fuzz/fuzz_check.h says what is checked),
// plus what the STL reader promises itself: one face per facet, in order, and no two vertices
// at the same position (the reader welds them).
#include "fuzz/fuzz_check.h"

#include <cstddef>
#include <cstdint>
#include <set>
#include <string_view>
#include <tuple>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string name = "input.stl";
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const auto r = cefm::io::parse_stl(bytes, name);
  cefm::fuzz::check_mesh_result(r, name);
  if (!r) return 0;
  const cefm::io::LoadedMesh& m = r.value();
  cefm::fuzz::require(m.input_faces == static_cast<int64_t>(m.triangles.size()),
                      "an STL face is not one triangle");
  for (size_t t = 0; t < m.face_origin.size(); ++t) {
    cefm::fuzz::require(m.face_origin[t] == static_cast<int32_t>(t), "facets out of order");
  }
  std::set<std::tuple<double, double, double>> seen;
  for (const cefm::Vec3& p : m.positions) {
    cefm::fuzz::require(seen.emplace(p.x() + 0.0, p.y() + 0.0, p.z() + 0.0).second,
                        "two vertices at one position");
  }
  return 0;
}
