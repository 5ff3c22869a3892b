// Shared by the glTF and GLB fuzz targets: checks a parsed scene like any mesh
// (fuzz/fuzz_check.h), then writes it back with labels and reads the GLB again, which must
// give the same number of triangles. External URIs resolve inside a folder that does not
// exist, so no input reaches the file system.
#pragma once

#include "fuzz/fuzz_check.h"
#include "io/gltf.h"

#include <string>
#include <vector>

namespace cefm::fuzz {

inline constexpr const char* kNoFolder = "/nonexistent-cefm-fuzz-base";

inline void check_scene_result(const io::Result<io::GltfScene>& r, const std::string& name,
                               unsigned options_bits) {
  if (!r) {
    check_error(r.error(), name);
    return;
  }
  const io::GltfScene& scene = r.value();
  check_mesh(scene.mesh, /*allow_empty=*/true);
  const size_t n = scene.mesh.triangles.size();
  require(scene.mesh.input_faces == static_cast<int64_t>(n), "input_faces is not #triangles");
  require(scene.origins.size() == n, "origins is not one per triangle");
  require(scene.feature_ids.empty() || scene.feature_ids.size() == n,
          "feature_ids is neither empty nor one per triangle");
  require(scene.model != nullptr, "the scene keeps no document");
  if (n == 0 || n > 100000) return;  // nothing to label; or keep each run short
  std::vector<int32_t> labels(n);
  for (size_t t = 0; t < n; ++t) labels[t] = static_cast<int32_t>(t % 3);
  io::GltfWriteOptions options;
  options.color_parts = (options_bits & 1u) != 0;
  options.primitive_per_part = (options_bits & 2u) != 0;
  options.node_per_part = (options_bits & 6u) == 4u;  // the two exclude each other
  const auto written = io::format_gltf_labelled(scene, labels, options, /*binary=*/true);
  if (!written) {
    require(!written.error().reason.empty(), "a write error has no reason");
    return;
  }
  const auto again = io::parse_glb(written.value(), "written.glb", kNoFolder);
  require(again.ok(), "the written GLB does not read back");
  require(again.value().mesh.triangles.size() == n, "the written GLB has another triangle count");
}

}  // namespace cefm::fuzz
