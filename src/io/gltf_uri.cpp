// The URI rules of gltf_uri.h: data URIs checked in full, relative paths kept inside the
// asset's folder, and tinygltf's file access routed through the same test.
#include "io/gltf_uri.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>
#include <system_error>
#include <vector>

namespace cefm::io::gltf_detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The hint every refusal of a path or scheme ends with.
constexpr const char* kAllowHint =
    "; cefm reads only data: URIs and relative paths inside the asset's folder unless external "
    "URIs are allowed (--allow-external-uris, ReadOptions::allow_external_uris)";

// The URI as it appears in messages: at most 80 characters, control bytes escaped.
std::string shown(const std::string& uri) {
  std::string out;
  const size_t limit = 80;
  for (size_t i = 0; i < uri.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(uri[i]);
    if (c < 0x20 || c == 0x7f) {
      static const char* kHex = "0123456789ABCDEF";
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (uri.size() > limit) out += "...";
  return out;
}

// The URI's scheme in lower case (RFC 3986: a letter, then letters, digits, '+', '-' or '.',
// then ':'), or "" when it has none.
std::string scheme_of(const std::string& uri) {
  if (uri.empty() || !std::isalpha(static_cast<unsigned char>(uri[0]))) return "";
  size_t i = 1;
  while (i < uri.size()) {
    const auto c = static_cast<unsigned char>(uri[i]);
    if (!std::isalnum(c) && c != '+' && c != '-' && c != '.') break;
    ++i;
  }
  if (i >= uri.size() || uri[i] != ':') return "";
  std::string s = uri.substr(0, i);
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The path a relative URI names, decoded as tinygltf decodes it before opening the file
// ("%XX" is the byte XX, '+' a space); an error text for a malformed escape.
bool decode_path(const std::string& uri, std::string* path, std::string* why) {
  path->clear();
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%') {
      const int hi = i + 2 < uri.size() ? hex_value(uri[i + 1]) : -1;
      const int lo = i + 2 < uri.size() ? hex_value(uri[i + 2]) : -1;
      if (hi < 0 || lo < 0) {
        *why = "has a malformed percent-escape at character " + std::to_string(i);
        return false;
      }
      *path += static_cast<char>(hi * 16 + lo);
      i += 2;
    } else if (uri[i] == '+') {
      *path += ' ';
    } else {
      *path += uri[i];
    }
  }
  return true;
}

bool is_base64_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' ||
         c == '/';
}

// The media types tinygltf decodes from a data URI, per kind of object.
constexpr std::array<const char*, 2> kBufferTypes = {"application/octet-stream",
                                                     "application/gltf-buffer"};
constexpr std::array<const char*, 4> kImageTypes = {"image/png", "image/jpeg", "image/bmp",
                                                    "image/gif"};

template <size_t N>
bool listed(const std::array<const char*, N>& types, const std::string& type) {
  return std::any_of(types.begin(), types.end(), [&](const char* t) { return type == t; });
}

template <size_t N>
std::string joined(const std::array<const char*, N>& types) {
  std::string s;
  for (const char* t : types) s += (s.empty() ? "" : ", ") + std::string(t);
  return s;
}

// A data URI: "data:<type>;base64,<payload>" with a type that suits a buffer or an image and
// a payload of well-formed base64 that decodes to the buffer's byteLength.
Status check_data_uri(const std::string& uri, const std::string& what, bool is_buffer,
                      std::optional<uint64_t> byte_length, const std::string& name) {
  auto refuse = [&](const std::string& why) {
    return invalid_input(name, what, "the data URI '" + shown(uri) + "' " + why);
  };
  if (uri.compare(0, 5, "data:") != 0) return refuse("must begin with 'data:' in lower case");
  const size_t comma = uri.find(',');
  if (comma == std::string::npos) return refuse("has no ',' before its data");
  const std::string header = uri.substr(5, comma - 5);
  const std::string suffix = ";base64";
  if (header.size() < suffix.size() ||
      header.compare(header.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return refuse("is not base64 ('data:<type>;base64,'), the only form cefm reads");
  }
  const std::string type = header.substr(0, header.size() - suffix.size());
  if (is_buffer && !listed(kBufferTypes, type)) {
    return refuse("has the media type '" + shown(type) + "'; a buffer's must be one of " +
                  joined(kBufferTypes));
  }
  if (!is_buffer && !listed(kImageTypes, type)) {
    return refuse("has the media type '" + shown(type) + "'; an image's must be one of " +
                  joined(kImageTypes));
  }
  const std::string_view payload = std::string_view(uri).substr(comma + 1);
  size_t n = payload.size();
  size_t padding = 0;
  while (padding < 2 && n > 0 && payload[n - 1] == '=') {
    --n;
    ++padding;
  }
  for (size_t i = 0; i < n; ++i) {
    if (!is_base64_char(payload[i])) {
      const std::string c = shown(std::string(1, payload[i]));
      return refuse("has '" + c + "' at character " + std::to_string(comma + 1 + i) +
                    ", which is not base64");
    }
  }
  if (n % 4 == 1 || (padding > 0 && payload.size() % 4 != 0)) {
    return refuse("has base64 data of " + std::to_string(payload.size()) +
                  " characters, a length no byte string encodes to");
  }
  const uint64_t decoded = n / 4 * 3 + (n % 4 == 0 ? 0 : n % 4 - 1);
  if (decoded == 0) return refuse("holds no data");
  if (is_buffer && byte_length && decoded != *byte_length) {
    return refuse("holds " + std::to_string(decoded) + " bytes, but the buffer's byteLength is " +
                  std::to_string(*byte_length));
  }
  return Ok{};
}

// A canonical folder: absolute, symbolic links resolved, no trailing separator.
fs::path canonical_folder(const std::string& dir) {
  std::error_code ec;
  fs::path p = fs::absolute(dir.empty() ? fs::path(".") : fs::path(dir), ec);
  if (ec) return {};
  fs::path c = fs::weakly_canonical(p, ec);
  if (ec) return {};
  c = c.lexically_normal();
  if (!c.has_filename() && c.has_parent_path() && c != c.root_path()) c = c.parent_path();
  return c;
}

// Rejects an absolute path and any '..' that climbs above the folder, before looking at
// the file system.
std::string lexical_escape(const std::string& path) {
  if (!path.empty() && path[0] == '/') return "is an absolute path";
  int depth = 0;
  size_t start = 0;
  while (start <= path.size()) {
    size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    const std::string_view part = std::string_view(path).substr(start, end - start);
    if (part == "..") {
      if (depth == 0) return "leads out of the asset's folder with '..'";
      --depth;
    } else if (!part.empty() && part != ".") {
      ++depth;
    }
    start = end + 1;
  }
  return "";
}

// A file outside the folder does not exist as far as the asset is concerned (tinygltf also
// looks in the current folder, which then yields "not found").
bool guarded_exists(const std::string& path, void* user) {
  const auto* guard = static_cast<const FileGuard*>(user);
  if (!guard->allow_external && !inside_folder(guard->root, path)) return false;
  std::error_code ec;
  return fs::exists(path, ec);
}

// tinygltf joins every URI to the folder (and, failing that, to "."): with external URIs
// allowed, an absolute path or a `file:` URI behind that prefix is taken as it is.
std::string guarded_expand(const std::string& path, void* user) {
  const auto* guard = static_cast<const FileGuard*>(user);
  if (!guard->allow_external) return path;
  std::string folder = guard->base_arg;
  if (folder.empty() || folder.back() != '/') folder += '/';
  for (const std::string& prefix : {folder, std::string("./")}) {
    if (path.compare(0, prefix.size(), prefix) != 0) continue;
    std::string rest = path.substr(prefix.size());
    if (scheme_of(rest) == "file") {
      rest = rest.substr(5);
      if (rest.compare(0, 2, "//") == 0) {
        const size_t slash = rest.find('/', 2);  // after the (usually empty) host
        rest = slash == std::string::npos ? std::string() : rest.substr(slash);
      }
    }
    if (!rest.empty() && rest[0] == '/') return rest;
  }
  return path;
}

bool guarded_read(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                  void* user) {
  auto* guard = static_cast<FileGuard*>(user);
  if (!guard->allow_external && !inside_folder(guard->root, path)) {
    if (guard->refused.empty()) guard->refused = path;
    if (err != nullptr) *err = "the file lies outside the asset's folder";
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, path, nullptr);
}

bool refuse_write(std::string* err, const std::string& /*path*/,
                  const std::vector<unsigned char>& /*contents*/, void* /*user*/) {
  if (err != nullptr) *err = "cefm's glTF reader writes no files";
  return false;
}

}  // namespace

bool inside_folder(const fs::path& root, const fs::path& path) {
  if (root.empty()) return false;
  std::error_code ec;
  fs::path p = fs::absolute(path, ec);
  if (ec) return false;
  p = fs::weakly_canonical(p, ec);
  if (ec) return false;
  p = p.lexically_normal();
  auto q = p.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++q) {
    if (r->empty()) continue;
    if (q == p.end() || *r != *q) return false;
  }
  return true;
}

FileGuard make_guard(const std::string& base_dir, bool allow_external) {
  FileGuard g;
  g.root = canonical_folder(base_dir);
  g.base_arg = base_dir.empty() ? std::string(".") : base_dir;
  g.allow_external = allow_external;
  return g;
}

tinygltf::FsCallbacks guarded_callbacks(FileGuard* guard) {
  tinygltf::FsCallbacks fs{};
  fs.FileExists = &guarded_exists;
  fs.ExpandFilePath = &guarded_expand;
  fs.ReadWholeFile = &guarded_read;
  fs.WriteWholeFile = &refuse_write;
  fs.user_data = guard;
  return fs;
}

Status check_uri(const std::string& uri, const std::string& what, bool is_buffer,
                 std::optional<uint64_t> byte_length, const std::string& base_dir,
                 bool allow_external, const std::string& name) {
  const std::string scheme = scheme_of(uri);
  if (scheme == "data") return check_data_uri(uri, what, is_buffer, byte_length, name);
  if (allow_external) return Ok{};
  auto refuse = [&](const std::string& why) {
    return invalid_input(name, what, "the URI '" + shown(uri) + "' " + why + kAllowHint);
  };
  if (!scheme.empty()) return refuse("has the scheme '" + scheme + ":'");
  std::string path, why;
  if (!decode_path(uri, &path, &why)) return refuse(why);
  if (path.find('\0') != std::string::npos) return refuse("holds a NUL byte once decoded");
  why = lexical_escape(path);
  if (!why.empty()) return refuse(why);
  const fs::path root = canonical_folder(base_dir);
  if (path.empty() || root.empty()) return Ok{};  // tinygltf reports the missing file
  if (!inside_folder(root, root / path)) {
    return refuse("resolves outside the asset's folder through a symbolic link");
  }
  return Ok{};
}

Status check_uris(const json& doc, const std::string& base_dir, bool allow_external,
                  const std::string& name) {
  for (const char* key : {"buffers", "images"}) {
    const bool is_buffer = key[0] == 'b';
    const auto list = doc.find(key);
    if (list == doc.end() || !list->is_array()) continue;
    for (size_t i = 0; i < list->size(); ++i) {
      const json& o = (*list)[i];
      if (!o.is_object()) continue;
      const auto uri = o.find("uri");
      if (uri == o.end() || !uri->is_string()) continue;
      std::optional<uint64_t> byte_length;
      const auto length = o.find("byteLength");
      if (length != o.end() && length->is_number_unsigned()) {
        byte_length = length->get<uint64_t>();
      }
      const std::string what = std::string(is_buffer ? "buffer " : "image ") + std::to_string(i);
      auto s = check_uri(uri->get<std::string>(), what, is_buffer, byte_length, base_dir,
                         allow_external, name);
      if (!s) return s;
    }
  }
  return Ok{};
}

}  // namespace cefm::io::gltf_detail
