// PNG files of RGBA8 images, through stb_image_write (encoding) and stb_image (decoding).
//
// Encoding is deterministic: the same pixels give the same bytes (fixed compression level,
// no time stamps or text chunks). Files are written atomically (io/writers.h).
#pragma once

#include "io/result.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cefm::io {

struct RgbaPixels {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, row-major, top row first
};

// PNG bytes of an RGBA8 image. Throws std::invalid_argument when the size is not positive or
// rgba.size() != width * height * 4, std::runtime_error when the encoder fails.
std::string encode_png(int width, int height, const std::vector<uint8_t>& rgba);

// Encodes and writes atomically; kIo when the file cannot be written, kInvalid for a bad size.
Status write_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgba);

// Decodes PNG bytes into RGBA8 (any PNG stb_image reads; kInvalid on failure, naming `name`).
Result<RgbaPixels> decode_png(std::string_view bytes, const std::string& name);

}  // namespace cefm::io
