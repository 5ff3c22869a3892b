// Atomic file writing and the segmentation writers (.seg, coloured PLY, OBJ + MTL).
#include "io/writers.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <map>
#include <stdexcept>

#include "io/palette.h"

namespace cefm::io {
namespace {

std::string errno_text(const char* step, int err) {
  return std::string(step) + ": " + std::strerror(err);
}

// Empty when positions/triangles/labels can be written; otherwise the reason.
std::string check_segmented(const std::vector<Vec3>& positions, const std::vector<Tri>& triangles,
                            const std::vector<int32_t>& labels) {
  if (labels.size() != triangles.size()) {
    return std::to_string(labels.size()) + " labels for " + std::to_string(triangles.size()) +
           " triangles";
  }
  const int64_t nv = static_cast<int64_t>(positions.size());
  for (size_t f = 0; f < triangles.size(); ++f) {
    for (int32_t v : triangles[f]) {
      if (v < 0 || v >= nv) {
        return "triangle " + std::to_string(f) + " has vertex index " + std::to_string(v) +
               " out of range (" + std::to_string(nv) + " vertices)";
      }
    }
  }
  return {};
}

bool host_is_little() {
  const uint16_t one = 1;
  unsigned char b = 0;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// Appends the little-endian bytes of a trivially copyable value.
template <typename T>
void put_le(std::string* out, T value) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (!host_is_little()) {
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  out->append(b, sizeof(T));
}

// Shortest text that reads back as the same double.
void put_double(std::string* out, double x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out->append(buf, static_cast<size_t>(r.ptr - buf));
}

void put_int(std::string* out, int64_t x) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out->append(buf, static_cast<size_t>(r.ptr - buf));
}

bool is_digits(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

// A target that is a device or a pipe: there is no file to replace, so the bytes go straight
// into it (renaming over it would put a regular file in the device's place).
Status write_in_place(const std::string& path, std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return io_failure(path, errno_text("cannot open for writing", errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return io_failure(path, errno_text("cannot write", err));
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) return io_failure(path, errno_text("cannot close", errno));
  return Ok{};
}

std::string base_name(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// `path` with its extension (if any) replaced by `ext` (which starts with '.').
std::string with_extension(const std::string& path, const std::string& ext) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash + 1)) {
    return path.substr(0, dot) + ext;
  }
  return path + ext;
}

}  // namespace

Status write_file_atomic(const std::string& path, std::string_view bytes) {
  static std::atomic<uint64_t> counter{0};
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
  const std::string name = base_name(path);
  if (name.empty()) return io_failure(path, "cannot write: the path names a folder");
  struct stat target;
  if (::stat(path.c_str(), &target) == 0 &&
      (S_ISCHR(target.st_mode) || S_ISBLK(target.st_mode) || S_ISFIFO(target.st_mode))) {
    return write_in_place(path, bytes);
  }
  // Created, then locked; a cleaner (remove_stale_temporary) that removed it in between
  // leaves it unlinked, and another name is tried.
  int fd = -1;
  std::string tmp;
  for (int attempt = 0; fd < 0; ++attempt) {
    tmp = dir + "." + name + ".tmp-" + std::to_string(::getpid()) + "-" +
          std::to_string(counter.fetch_add(1));
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) return io_failure(path, errno_text("cannot create a temporary file", errno));
    while (::flock(fd, LOCK_EX) != 0 && errno == EINTR) {
    }
    struct stat st;
    if (::fstat(fd, &st) == 0 && st.st_nlink == 0) {
      ::close(fd);
      fd = -1;
      if (attempt == 100) return io_failure(path, "the temporary file was removed 100 times");
    }
  }
  auto fail = [&](const char* step, int err) -> Status {
    ::unlink(tmp.c_str());
    ::close(fd);
    return io_failure(path, errno_text(step, err));
  };
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("cannot write", errno);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) return fail("cannot flush to disk", errno);
  // Renamed while still open, so the lock is held until the temporary name is gone.
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    return fail("cannot rename the temporary file into place", errno);
  }
  if (::close(fd) != 0) return io_failure(path, errno_text("cannot close", errno));
  // Make the rename itself durable; a folder that cannot be opened is not an error.
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return Ok{};
}

bool is_temporary_name(const std::string& file, std::string* output) {
  const size_t tmp = file.rfind(".tmp-");
  if (file.size() < 2 || file[0] != '.' || tmp == std::string::npos || tmp < 2) return false;
  const std::string rest = file.substr(tmp + 5);
  const size_t dash = rest.find('-');
  if (dash == std::string::npos || !is_digits(rest.substr(0, dash)) ||
      !is_digits(rest.substr(dash + 1))) {
    return false;
  }
  if (output != nullptr) *output = file.substr(1, tmp - 1);
  return true;
}

bool remove_stale_temporary(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return false;
  bool removed = false;
  struct stat open_file, named;
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && ::fstat(fd, &open_file) == 0 &&
      ::lstat(path.c_str(), &named) == 0 && open_file.st_dev == named.st_dev &&
      open_file.st_ino == named.st_ino) {
    removed = ::unlink(path.c_str()) == 0;
  }
  ::close(fd);
  return removed;
}

std::string format_seg(const std::vector<int32_t>& labels) {
  std::string out;
  out.reserve(labels.size() * 3);
  for (int32_t l : labels) {
    put_int(&out, l);
    out += '\n';
  }
  return out;
}

Status write_seg(const std::string& path, const std::vector<int32_t>& labels) {
  return write_file_atomic(path, format_seg(labels));
}

std::string format_ply_segmented(const std::vector<Vec3>& positions,
                                 const std::vector<Tri>& triangles,
                                 const std::vector<int32_t>& labels) {
  if (auto e = check_segmented(positions, triangles, labels); !e.empty()) {
    throw std::invalid_argument("format_ply_segmented: " + e);
  }
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment cefm segmentation: per-face part colour "
      "and segment label\nelement vertex " +
      std::to_string(positions.size()) +
      "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
      std::to_string(triangles.size()) +
      "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nproperty int segment\nend_header\n";
  out.reserve(out.size() + positions.size() * 24 + triangles.size() * 20);
  for (const Vec3& p : positions) {
    put_le(&out, p.x());
    put_le(&out, p.y());
    put_le(&out, p.z());
  }
  for (size_t f = 0; f < triangles.size(); ++f) {
    put_le(&out, uint8_t{3});
    for (int32_t v : triangles[f]) put_le(&out, v);
    const auto c = part_color(labels[f]);
    for (uint8_t ch : c) put_le(&out, ch);
    put_le(&out, labels[f]);
  }
  return out;
}

Status write_ply_segmented(const std::string& path, const std::vector<Vec3>& positions,
                           const std::vector<Tri>& triangles, const std::vector<int32_t>& labels) {
  if (auto e = check_segmented(positions, triangles, labels); !e.empty()) {
    return invalid_input(path, "", e);
  }
  return write_file_atomic(path, format_ply_segmented(positions, triangles, labels));
}

Status write_obj_segmented(const std::string& path, const std::vector<Vec3>& positions,
                           const std::vector<Tri>& triangles, const std::vector<int32_t>& labels) {
  if (auto e = check_segmented(positions, triangles, labels); !e.empty()) {
    return invalid_input(path, "", e);
  }
  const std::string mtl_path = with_extension(path, ".mtl");
  // Faces of each label in input order; labels ascending.
  std::map<int32_t, std::vector<size_t>> parts;
  for (size_t f = 0; f < labels.size(); ++f) parts[labels[f]].push_back(f);

  std::string mtl = "# cefm segmentation: one material per part\n";
  for (const auto& [label, faces] : parts) {
    const auto c = part_color(label);
    mtl += "newmtl part_" + std::to_string(label) + "\nKd";
    for (uint8_t ch : c) {
      mtl += ' ';
      put_double(&mtl, static_cast<double>(ch) / 255.0);
    }
    mtl += "\nKa 0 0 0\nKs 0 0 0\nillum 1\n";
  }

  std::string obj =
      "# cefm segmentation: one group and material per part\nmtllib " + base_name(mtl_path) + "\n";
  obj.reserve(obj.size() + positions.size() * 40 + triangles.size() * 24);
  for (const Vec3& p : positions) {
    obj += "v ";
    put_double(&obj, p.x());
    obj += ' ';
    put_double(&obj, p.y());
    obj += ' ';
    put_double(&obj, p.z());
    obj += '\n';
  }
  for (const auto& [label, faces] : parts) {
    const std::string part = "part_" + std::to_string(label);
    obj += "g " + part + "\nusemtl " + part + "\n";
    for (size_t f : faces) {
      obj += 'f';
      for (int32_t v : triangles[f]) {
        obj += ' ';
        put_int(&obj, int64_t{v} + 1);
      }
      obj += '\n';
    }
  }
  if (auto s = write_file_atomic(mtl_path, mtl); !s) return s;
  return write_file_atomic(path, obj);
}

}  // namespace cefm::io
