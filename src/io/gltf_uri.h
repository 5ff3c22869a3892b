// Which files a glTF document may make cefm read, and the checks on its data URIs.
//
// A buffer or image URI is either a data URI (`data:<type>;base64,<payload>`: the type must
// suit the object, the payload be well-formed base64 and, for a buffer, decode to exactly its
// byteLength) or a relative path that stays inside the asset's folder once percent-decoded
// and resolved through symbolic links. Absolute paths, `..` leading out, and URIs with any
// other scheme (`file:`, `http:`, ...) are refused unless the reader allows external URIs.
// The check runs twice: on the JSON before tinygltf parses it (so the error names the URI),
// and inside the file callbacks tinygltf reads through, so no byte from outside the folder is
// ever read whatever path tinygltf derives.
#pragma once

#include <tiny_gltf.h>

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "io/result.h"

namespace cefm::io::gltf_detail {

// Checks every `buffers[i].uri` and `images[i].uri` of `doc`; `base_dir` is the asset's
// folder ("" for the current one), `name` the file named in errors.
Status check_uris(const nlohmann::json& doc, const std::string& base_dir, bool allow_external,
                  const std::string& name);

// Checks one URI of `what` ("buffer 3", "image 0"); `byte_length` is the buffer's declared
// length (std::nullopt for images, or when the document gives none).
Status check_uri(const std::string& uri, const std::string& what, bool is_buffer,
                 std::optional<uint64_t> byte_length, const std::string& base_dir,
                 bool allow_external, const std::string& name);

// What the file callbacks enforce: reads only below `root` (canonical) unless `allow_external`.
struct FileGuard {
  std::filesystem::path root;
  std::string base_arg;  // the folder as handed to tinygltf, which joins URIs to it
  bool allow_external = false;
  std::string refused;  // the first path refused, for the error message
};

// The guard for an asset whose folder is `base_dir` ("" for the current one).
FileGuard make_guard(const std::string& base_dir, bool allow_external);

// Whether `path` (absolute or relative to the current folder), resolved through symbolic
// links, lies inside the canonical folder `root`.
bool inside_folder(const std::filesystem::path& root, const std::filesystem::path& path);

// tinygltf file callbacks that read only what `guard` allows and never expand `~` or
// variables; when external URIs are allowed, an absolute path or `file:` URI names that file.
// `guard` must outlive the load.
tinygltf::FsCallbacks guarded_callbacks(FileGuard* guard);

}  // namespace cefm::io::gltf_detail
