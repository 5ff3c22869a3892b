// libFuzzer target: io::parse_ply over arbitrary bytes (fuzz/fuzz_check.h says what is checked).
#include "fuzz/fuzz_check.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string name = "input.ply";
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  cefm::fuzz::check_mesh_result(cefm::io::parse_ply(bytes, name), name);
  return 0;
}
