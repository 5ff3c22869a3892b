// libFuzzer target: the GLB writer, write then read. The input bytes describe a labelled
// triangle mesh: byte 0 holds the write options (bit 0 color_parts, bit 1 primitive_per_part,
// bit 2 node_per_part unless bit 1 is set),
// byte 1 the vertex count minus one, then that many float32 x, y, z triples (non-finite ones
// become 0: the readers refuse them by design), then triangles as three bytes of vertex index
// (modulo the vertex count) and one of label, to the end. The mesh is written as a plain GLB
// (format_glb_plain), read back, which must give the same float positions and triangles; then
// labelled (format_gltf_labelled), read back, which must give every triangle with its
// corners' positions and its label, in the input order or, one primitive or node per part,
// in another order but the same multiset.
#include "fuzz/fuzz_gltf_common.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

namespace {

using cefm::fuzz::require;

float finite_float(const uint8_t* p) {
  float f = 0.0f;
  std::memcpy(&f, p, sizeof f);
  return std::isfinite(f) ? f : 0.0f;
}

// A triangle as what a reader can see of it: its label and its corners' coordinates.
using Seen = std::tuple<int32_t, std::array<double, 9>>;

Seen seen(const cefm::io::LoadedMesh& m, size_t t, int32_t label) {
  std::array<double, 9> c{};
  for (size_t k = 0; k < 3; ++k) {
    const cefm::Vec3& p = m.positions[static_cast<size_t>(m.triangles[t][k])];
    for (size_t a = 0; a < 3; ++a) c[3 * k + a] = p[static_cast<int>(a)];
  }
  return {label, c};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const unsigned bits = data[0];
  const size_t nv = static_cast<size_t>(data[1]) + 1;
  if (size < 2 + 12 * nv) return 0;
  std::vector<cefm::Vec3> positions(nv);
  const uint8_t* p = data + 2;
  for (size_t v = 0; v < nv; ++v, p += 12) {
    positions[v] = cefm::Vec3(finite_float(p), finite_float(p + 4), finite_float(p + 8));
  }
  std::vector<cefm::Tri> triangles;
  std::vector<int32_t> labels;
  for (; p + 4 <= data + size; p += 4) {
    triangles.push_back({static_cast<int32_t>(p[0] % nv), static_cast<int32_t>(p[1] % nv),
                         static_cast<int32_t>(p[2] % nv)});
    labels.push_back(p[3] % 16);
  }
  if (triangles.empty()) return 0;

  const auto plain = cefm::io::format_glb_plain(positions, triangles);
  require(plain.ok(), "a finite mesh could not be written as GLB");
  const auto scene = cefm::io::parse_glb(plain.value(), "plain.glb", cefm::fuzz::kNoFolder);
  require(scene.ok(), "the plain GLB does not read back");
  const cefm::io::LoadedMesh& m = scene.value().mesh;
  require(m.positions == positions, "the plain GLB has other positions");
  require(m.triangles == triangles, "the plain GLB has other triangles");

  cefm::io::GltfWriteOptions options;
  options.color_parts = (bits & 1u) != 0;
  options.primitive_per_part = (bits & 2u) != 0;
  options.node_per_part = (bits & 6u) == 4u;
  const auto labelled =
      cefm::io::format_gltf_labelled(scene.value(), labels, options, /*binary=*/true);
  require(labelled.ok(), "a labelled GLB could not be written");
  const auto again = cefm::io::parse_glb(labelled.value(), "labelled.glb", cefm::fuzz::kNoFolder);
  require(again.ok(), "the labelled GLB does not read back");
  const cefm::io::GltfScene& back = again.value();
  const size_t n = triangles.size();
  require(back.mesh.triangles.size() == n, "the labelled GLB has another triangle count");
  require(back.feature_ids.size() == n, "the labelled GLB lost its labels");
  std::vector<Seen> want, got;
  for (size_t t = 0; t < n; ++t) {
    want.push_back(seen(m, t, labels[t]));
    got.push_back(seen(back.mesh, t, back.feature_ids[t]));
  }
  if (options.primitive_per_part || options.node_per_part) {
    std::sort(want.begin(), want.end());
    std::sort(got.begin(), got.end());
  }
  require(want == got, "the labelled GLB has other triangles or labels");
  return 0;
}
