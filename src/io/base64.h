// Standard base64 with padding (RFC 4648), for data URIs and the pages of `cefm view`.
#pragma once

#include <string>
#include <string_view>

namespace cefm::io {

std::string to_base64(std::string_view bytes);

}  // namespace cefm::io
