// libFuzzer target: io::parse_seg over arbitrary bytes. A file that parses gives the same
// labels when its own label count is expected, and is refused when one more is expected.
#include "fuzz/fuzz_check.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using cefm::fuzz::require;
  const std::string name = "input.seg";
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const auto any = cefm::io::parse_seg(bytes, name);
  if (!any) {
    cefm::fuzz::check_error(any.error(), name);
    return 0;
  }
  for (int32_t l : any.value()) require(l >= 0, "a negative label was accepted");
  const auto n = static_cast<int64_t>(any.value().size());
  const auto exact = cefm::io::parse_seg(bytes, name, n);
  require(exact.ok() && exact.value() == any.value(), "the expected count changed the labels");
  const auto more = cefm::io::parse_seg(bytes, name, n + 1);
  require(!more.ok(), "a label count mismatch was accepted");
  cefm::fuzz::check_error(more.error(), name);
  return 0;
}
