#include "io/png.h"

#include "io/writers.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <climits>
#include <stdexcept>

namespace cefm::io {

namespace {

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::string*>(context);
  out->append(static_cast<const char*>(data), static_cast<size_t>(size));
}

}  // namespace

std::string encode_png(int width, int height, const std::vector<uint8_t>& rgba) {
  if (width < 1 || height < 1 || width > INT_MAX / 4 / height) {
    throw std::invalid_argument("encode_png: bad image size");
  }
  if (rgba.size() != static_cast<size_t>(width) * static_cast<size_t>(height) * 4) {
    throw std::invalid_argument("encode_png: pixel buffer does not match the image size");
  }
  // stb_image_write's globals stay at their defaults (zlib level 8, per-row filter choice):
  // both deterministic, and never written here, so concurrent encodes do not race.
  std::string out;
  if (stbi_write_png_to_func(&append_bytes, &out, width, height, 4, rgba.data(), width * 4) ==
      0) {
    throw std::runtime_error("encode_png: the PNG encoder failed");
  }
  return out;
}

Status write_png(const std::string& path, int width, int height,
                 const std::vector<uint8_t>& rgba) {
  std::string bytes;
  try {
    bytes = encode_png(width, height, rgba);
  } catch (const std::exception& e) {
    return invalid_input(path, "", e.what());
  }
  return write_file_atomic(path, bytes);
}

Result<RgbaPixels> decode_png(std::string_view bytes, const std::string& name) {
  if (bytes.empty() || bytes.size() > static_cast<size_t>(INT_MAX)) {
    return invalid_input(name, "", "not a PNG file (empty or too large)");
  }
  int w = 0, h = 0, comp = 0;
  stbi_uc* data = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()),
                                        static_cast<int>(bytes.size()), &w, &h, &comp, 4);
  if (data == nullptr) {
    const char* why = stbi_failure_reason();
    return invalid_input(name, "", std::string("cannot decode image: ") + (why ? why : "unknown"));
  }
  RgbaPixels img;
  img.width = w;
  img.height = h;
  img.rgba.assign(data, data + static_cast<size_t>(w) * static_cast<size_t>(h) * 4);
  stbi_image_free(data);
  return img;
}

}  // namespace cefm::io
