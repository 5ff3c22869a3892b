// libFuzzer target: io::parse_gltf_json over arbitrary bytes (see fuzz/fuzz_gltf_common.h).
#include "fuzz/fuzz_gltf_common.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string name = "input.gltf";
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const unsigned bits = size > 0 ? data[size - 1] : 0u;
  cefm::fuzz::check_scene_result(
      cefm::io::parse_gltf_json(bytes, name, cefm::fuzz::kNoFolder), name, bits);
  return 0;
}
