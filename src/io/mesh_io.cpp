// Readers for OFF, OBJ, PLY (ascii and binary), STL (binary and ascii) and PSB `.seg` files.
//
// Every reader walks a byte buffer with explicit bounds, checks each count against what the
// remaining bytes could hold before reserving memory, and reports the first problem with its
// position ("line N" for text, "byte N" for binary data). Polygons are fan-triangulated
// (v0, vi, vi+1); `face_origin` keeps the input face of every triangle.
#include "io/mesh_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>
#include <unordered_map>

namespace cefm::io {
namespace {

constexpr int64_t kMaxIndex = std::numeric_limits<int32_t>::max();

std::string line_at(int64_t line) { return "line " + std::to_string(line); }
std::string byte_at(size_t byte) { return "byte " + std::to_string(byte); }

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Walks a buffer line by line; `line` is the 1-based number of the line last returned.
class LineCursor {
 public:
  explicit LineCursor(std::string_view data) : data_(data) {}
  // The next line without its terminator; false at the end of the buffer.
  bool next(std::string_view* out) {
    if (pos_ >= data_.size()) return false;
    size_t end = data_.find('\n', pos_);
    if (end == std::string_view::npos) end = data_.size();
    *out = data_.substr(pos_, end - pos_);
    pos_ = end < data_.size() ? end + 1 : end;
    ++line_;
    return true;
  }
  int64_t line() const { return line_; }
  size_t remaining() const { return data_.size() - pos_; }

 private:
  std::string_view data_;
  size_t pos_ = 0;
  int64_t line_ = 0;
};

// Splits on blanks into `tokens` (cleared first); text after `comment` (if non-zero) is dropped.
void split(std::string_view line, char comment, std::vector<std::string_view>* tokens) {
  tokens->clear();
  if (comment != 0) {
    size_t c = line.find(comment);
    if (c != std::string_view::npos) line = line.substr(0, c);
  }
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens->push_back(line.substr(start, i - start));
  }
}

// A token for an error message: at most 40 characters, non-printable bytes as \xNN.
std::string quoted(std::string_view token) {
  constexpr size_t kShown = 40;
  static const char* const kHex = "0123456789abcdef";
  std::string s = "'";
  for (char c : token.substr(0, kShown)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      s += c;
    } else {
      s += "\\x";
      s += kHex[u >> 4];
      s += kHex[u & 15];
    }
  }
  if (token.size() > kShown) s += "...";
  return s + "'";
}

// Text formats refuse UTF-16 and binary data up front (a NUL byte in the first 4 KiB).
std::string not_text(std::string_view bytes) {
  if (bytes.size() >= 2 &&
      ((bytes[0] == '\xfe' && bytes[1] == '\xff') || (bytes[0] == '\xff' && bytes[1] == '\xfe'))) {
    return "UTF-16 text is not supported (save the file as ASCII or UTF-8)";
  }
  if (bytes.substr(0, 4096).find('\0') != std::string_view::npos) {
    return "binary data where text was expected (NUL byte in the first 4 KiB)";
  }
  return {};
}

// Whole-token number parsing. A leading '+' is accepted.
enum class NumberStatus { kOk, kNotANumber, kOutOfRange };

template <typename T>
NumberStatus parse_number(std::string_view token, T* out) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  if (token.empty()) return NumberStatus::kNotANumber;
  auto r = std::from_chars(token.data(), token.data() + token.size(), *out);
  if (r.ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (r.ec != std::errc() || r.ptr != token.data() + token.size()) return NumberStatus::kNotANumber;
  return NumberStatus::kOk;
}

NumberStatus parse_double(std::string_view token, double* out) { return parse_number(token, out); }
NumberStatus parse_int(std::string_view token, int64_t* out) { return parse_number(token, out); }

// Parses a coordinate; on failure returns the reason ("" when fine).
std::string coordinate(std::string_view token, double* out) {
  switch (parse_double(token, out)) {
    case NumberStatus::kNotANumber: return "expected a coordinate, found " + quoted(token);
    case NumberStatus::kOutOfRange:
      return "coordinate " + quoted(token) + " is out of the range of double";
    case NumberStatus::kOk: break;
  }
  if (!std::isfinite(*out)) return "non-finite coordinate " + quoted(token);
  return {};
}

std::string integer(std::string_view token, const char* what, int64_t* out) {
  switch (parse_int(token, out)) {
    case NumberStatus::kNotANumber:
      return std::string("expected an integer ") + what + ", found " + quoted(token);
    case NumberStatus::kOutOfRange:
      return std::string(what) + " " + quoted(token) + " is out of range";
    case NumberStatus::kOk: break;
  }
  return {};
}

// Appends the fan triangulation of `poly` (already validated indices).
void add_polygon(const std::vector<int32_t>& poly, int32_t origin, LoadedMesh* mesh) {
  for (size_t i = 1; i + 1 < poly.size(); ++i) {
    mesh->triangles.push_back(Tri{poly[0], poly[i], poly[i + 1]});
    mesh->face_origin.push_back(origin);
  }
}

// Checks shared by every reader once faces are in; adds the triangulation warning.
Result<LoadedMesh> finish(LoadedMesh mesh, int64_t polygons, const std::string& name) {
  if (mesh.triangles.empty()) {
    return invalid_input(name, "",
                         "the file has no faces (" + std::to_string(mesh.positions.size()) +
                             " vertices): nothing to segment");
  }
  if (static_cast<int64_t>(mesh.triangles.size()) > kMaxIndex) {
    return invalid_input(name, "", "more than 2^31-1 triangles after triangulation");
  }
  if (polygons > 0) {
    mesh.warnings.push_back(std::to_string(polygons) + " polygons fan-triangulated");
  }
  return mesh;
}

// ------------------------------------------------------------------------------------------
// OFF

bool is_off_keyword(std::string_view t) {
  if (t.size() < 3 || t.substr(t.size() - 3) != "OFF") return false;
  for (char c : t.substr(0, t.size() - 3)) {
    if (c != 'S' && c != 'T' && c != 'C' && c != 'N' && c != '4' && c != 'n') return false;
  }
  return true;
}

// Next line holding something other than blanks and comments.
bool next_content(LineCursor* cur, std::vector<std::string_view>* tokens) {
  std::string_view line;
  while (cur->next(&line)) {
    split(line, '#', tokens);
    if (!tokens->empty()) return true;
  }
  return false;
}

// What the OFF reader carries from one step to the next.
struct OffState {
  explicit OffState(std::string_view bytes) : cur(bytes) {}
  LineCursor cur;
  std::vector<std::string_view> tok;  // tokens of the current line
  LoadedMesh mesh;
  int64_t nv = 0;        // vertices, as the header counts them
  int64_t nf = 0;        // faces, as the header counts them
  int64_t polygons = 0;  // faces of more than 3 vertices
  int64_t coloured = 0;  // faces with values after their indices
  std::vector<int32_t> poly;
};

// Reads the header's first line: "[ST][C][N][4]OFF" optionally followed by the counts, "OFF"
// glued to the counts, or the counts alone. Moves on to the counts' line when they are not
// on this one, and returns the index of the first count among the tokens.
Result<size_t> off_keyword(const std::string& name, OffState* st) {
  std::vector<std::string_view>& tok = st->tok;
  size_t first = 0;
  if (is_off_keyword(tok[0])) {
    if (tok[0].find('n') != std::string_view::npos) {
      return invalid_input(name, line_at(st->cur.line()), "n-dimensional OFF is not supported");
    }
    if (tok[0].find('4') != std::string_view::npos) {
      return invalid_input(name, line_at(st->cur.line()), "4D OFF is not supported");
    }
    first = 1;
  } else if (tok[0].size() > 3 && tok[0].substr(0, 3) == "OFF" &&  // "OFF12 34 0"
             std::isdigit(static_cast<unsigned char>(tok[0][3]))) {
    tok[0].remove_prefix(3);
    st->mesh.warnings.push_back("counts glued to the OFF keyword");
  } else {
    int64_t probe = 0;
    if (parse_int(tok[0], &probe) != NumberStatus::kOk) {
      return invalid_input(name, line_at(st->cur.line()),
                           "not an OFF file: expected 'OFF', found " + quoted(tok[0]));
    }
    st->mesh.warnings.push_back("no OFF keyword before the counts");
  }
  if (first < tok.size() && tok[first] == "BINARY") {
    return invalid_input(name, line_at(st->cur.line()), "binary OFF is not supported");
  }
  if (first == tok.size()) {
    if (!next_content(&st->cur, &tok)) {
      return invalid_input(name, line_at(st->cur.line()),
                           "file ends before the vertex and face counts");
    }
    first = 0;
  }
  return first;
}

// Reads the vertex and face counts from token `first` on, refuses counts the remaining bytes
// cannot hold, and reserves memory for as many records as those bytes could.
Status off_counts(size_t first, const std::string& name, OffState* st) {
  const std::vector<std::string_view>& tok = st->tok;
  const std::string where = line_at(st->cur.line());
  if (tok.size() - first < 2) {
    return invalid_input(name, where, "expected vertex, face and edge counts, found one number");
  }
  int64_t& nv = st->nv;
  int64_t& nf = st->nf;
  if (auto e = integer(tok[first], "vertex count", &nv); !e.empty()) {
    return invalid_input(name, where, e);
  }
  if (auto e = integer(tok[first + 1], "face count", &nf); !e.empty()) {
    return invalid_input(name, where, e);
  }
  if (nv < 0) return invalid_input(name, where, "negative vertex count " + std::to_string(nv));
  if (nf < 0) return invalid_input(name, where, "negative face count " + std::to_string(nf));
  // Every record takes at least one character and a line end, so counts beyond half the
  // remaining bytes cannot be true: refused before anything is allocated. Reservations
  // assume the smallest valid records, "0 0 0\n" (6 bytes) and "3 0 1 2\n" (8 bytes).
  const int64_t rem = static_cast<int64_t>(st->cur.remaining());
  if (nv > rem || nf > rem || 2 * (nv + nf) > rem + 1) {
    return invalid_input(name, where,
                         "header claims " + std::to_string(nv) + " vertices and " +
                             std::to_string(nf) + " faces, but only " + std::to_string(rem) +
                             " bytes follow (file truncated or counts wrong)");
  }
  if (nv > kMaxIndex) return invalid_input(name, where, "more than 2^31-1 vertices");
  if (nf > kMaxIndex) return invalid_input(name, where, "more than 2^31-1 faces");
  LoadedMesh& mesh = st->mesh;
  mesh.positions.reserve(static_cast<size_t>(std::min(nv, (rem + 1) / 6)));
  mesh.triangles.reserve(static_cast<size_t>(std::min(nf, (rem + 1) / 8)));
  mesh.face_origin.reserve(mesh.triangles.capacity());
  mesh.input_faces = nf;
  return Ok{};
}

// Reads the vertex lines: three finite coordinates each (further values are ignored).
Status off_vertices(const std::string& name, OffState* st) {
  const std::vector<std::string_view>& tok = st->tok;
  for (int64_t v = 0; v < st->nv; ++v) {
    if (!next_content(&st->cur, &st->tok)) {
      return invalid_input(
          name, line_at(st->cur.line()),
          "file ends after " + std::to_string(v) + " of " + std::to_string(st->nv) + " vertices");
    }
    if (tok.size() < 3) {
      return invalid_input(name, line_at(st->cur.line()),
                           "vertex " + std::to_string(v) + " has " + std::to_string(tok.size()) +
                               " coordinates, expected 3");
    }
    Vec3 p;
    for (int k = 0; k < 3; ++k) {
      if (auto e = coordinate(tok[static_cast<size_t>(k)], &p[k]); !e.empty()) {
        return invalid_input(name, line_at(st->cur.line()),
                             "vertex " + std::to_string(v) + ": " + e);
      }
    }
    st->mesh.positions.push_back(p);
  }
  return Ok{};
}

// Reads face f's line (a vertex count, that many vertex indices, optionally colour values)
// and adds its fan triangulation.
Status off_face(int64_t f, const std::string& name, OffState* st) {
  const std::vector<std::string_view>& tok = st->tok;
  const std::string where = line_at(st->cur.line());
  const std::string fname = "face " + std::to_string(f);
  int64_t n = 0;
  if (auto e = integer(tok[0], "vertex count", &n); !e.empty()) {
    return invalid_input(name, where, fname + ": " + e);
  }
  if (n < 3) {
    return invalid_input(name, where,
                         fname + " has " + std::to_string(n) + " vertices (at least 3 needed)");
  }
  if (static_cast<int64_t>(tok.size()) - 1 < n) {
    return invalid_input(name, where,
                         fname + " lists " + std::to_string(tok.size() - 1) + " of " +
                             std::to_string(n) + " vertex indices");
  }
  if (static_cast<int64_t>(tok.size()) - 1 > n) ++st->coloured;
  st->poly.clear();
  for (int64_t k = 0; k < n; ++k) {
    int64_t idx = 0;
    if (auto e = integer(tok[static_cast<size_t>(k + 1)], "vertex index", &idx); !e.empty()) {
      return invalid_input(name, where, fname + ": " + e);
    }
    if (idx < 0 || idx >= st->nv) {
      return invalid_input(name, where,
                           fname + ": vertex index " + std::to_string(idx) + " out of range (" +
                               std::to_string(st->nv) + " vertices)");
    }
    st->poly.push_back(static_cast<int32_t>(idx));
  }
  if (n > 3) ++st->polygons;
  add_polygon(st->poly, static_cast<int32_t>(f), &st->mesh);
  return Ok{};
}

// Reads the face lines; warns once about faces that carry colour values.
Status off_faces(const std::string& name, OffState* st) {
  for (int64_t f = 0; f < st->nf; ++f) {
    if (!next_content(&st->cur, &st->tok)) {
      return invalid_input(
          name, line_at(st->cur.line()),
          "file ends after " + std::to_string(f) + " of " + std::to_string(st->nf) + " faces");
    }
    if (auto s = off_face(f, name, st); !s) return s.error();
  }
  if (st->coloured > 0) {
    st->mesh.warnings.push_back(std::to_string(st->coloured) +
                                " faces carry values after their indices (colours), ignored");
  }
  return Ok{};
}

}  // namespace

// Header, counts, vertices, faces; content after the last face is ignored with a warning.
Result<LoadedMesh> parse_off(std::string_view bytes, const std::string& name) {
  OffState st(bytes);
  if (auto e = not_text(bytes); !e.empty()) return invalid_input(name, "", e);
  if (!next_content(&st.cur, &st.tok)) {
    return invalid_input(name, "", "empty file (no OFF header)");
  }
  auto first = off_keyword(name, &st);
  if (!first) return first.error();
  if (auto s = off_counts(first.value(), name, &st); !s) return s.error();
  if (auto s = off_vertices(name, &st); !s) return s.error();
  if (auto s = off_faces(name, &st); !s) return s.error();
  if (next_content(&st.cur, &st.tok)) {
    st.mesh.warnings.push_back("content after the last face ignored (from " +
                               line_at(st.cur.line()) + ")");
  }
  return finish(std::move(st.mesh), st.polygons, name);
}

// ------------------------------------------------------------------------------------------
// OBJ

namespace {

// What the OBJ reader carries from one line to the next.
struct ObjState {
  explicit ObjState(std::string_view bytes) : cur(bytes) {}
  LineCursor cur;
  std::vector<std::string_view> tok;  // tokens of the current line
  LoadedMesh mesh;
  std::vector<int32_t> poly;
  int64_t polygons = 0;          // faces of more than 3 vertices
  int64_t max_index = -1;        // largest absolute index used, checked once all vertices are in
  int64_t max_index_line = 0;    // the line it is used on
  int64_t skipped_elements = 0;  // l, p, curv, surf
  int64_t unknown = 0;           // lines with statements not listed here
};

// Reads a `v` line: three finite coordinates (a fourth, w, is ignored).
Status obj_vertex(const std::string& name, ObjState* st) {
  const std::vector<std::string_view>& tok = st->tok;
  if (tok.size() < 4) {
    return invalid_input(
        name, line_at(st->cur.line()),
        "vertex has " + std::to_string(tok.size() - 1) + " coordinates, expected 3");
  }
  Vec3 p;
  for (int k = 0; k < 3; ++k) {
    if (auto e = coordinate(tok[static_cast<size_t>(k + 1)], &p[k]); !e.empty()) {
      return invalid_input(name, line_at(st->cur.line()), e);
    }
  }
  if (static_cast<int64_t>(st->mesh.positions.size()) >= kMaxIndex) {
    return invalid_input(name, line_at(st->cur.line()), "more than 2^31-1 vertices");
  }
  st->mesh.positions.push_back(p);
  return Ok{};
}

// The 0-based vertex a face's vertex reference names ("7", "7/1", "-2//3": texture and normal
// parts are ignored; negative counts back from the last vertex so far). Absolute indices are
// checked against the vertex count once the whole file is read.
Result<int32_t> obj_vertex_index(std::string_view token, const std::string& name,
                                 ObjState* st) {
  const int64_t nv = static_cast<int64_t>(st->mesh.positions.size());
  std::string_view ref = token.substr(0, token.find('/'));
  int64_t idx = 0;
  if (auto e = integer(ref, "vertex index", &idx); !e.empty()) {
    return invalid_input(name, line_at(st->cur.line()), e);
  }
  if (idx == 0) {
    return invalid_input(name, line_at(st->cur.line()), "vertex index 0 (OBJ counts from 1)");
  }
  if (idx < 0) {
    if (-idx > nv) {
      return invalid_input(name, line_at(st->cur.line()),
                           "relative vertex index " + std::to_string(idx) + " reaches before " +
                               "the first vertex (" + std::to_string(nv) + " vertices so far)");
    }
    return static_cast<int32_t>(nv + idx);
  }
  idx -= 1;
  if (idx >= kMaxIndex) {
    return invalid_input(name, line_at(st->cur.line()),
                         "vertex index " + std::to_string(idx + 1) + " out of range");
  }
  if (idx > st->max_index) {
    st->max_index = idx;
    st->max_index_line = st->cur.line();
  }
  return static_cast<int32_t>(idx);
}

// Reads an `f` or `fo` line of at least three vertex references and adds its fan
// triangulation.
Status obj_face(const std::string& name, ObjState* st) {
  const std::vector<std::string_view>& tok = st->tok;
  if (tok.size() < 4) {
    return invalid_input(
        name, line_at(st->cur.line()),
        "face has " + std::to_string(tok.size() - 1) + " vertices (at least 3 needed)");
  }
  st->poly.clear();
  for (size_t k = 1; k < tok.size(); ++k) {
    auto idx = obj_vertex_index(tok[k], name, st);
    if (!idx) return idx.error();
    st->poly.push_back(idx.value());
  }
  LoadedMesh& mesh = st->mesh;
  if (mesh.input_faces >= kMaxIndex) {
    return invalid_input(name, line_at(st->cur.line()), "more than 2^31-1 faces");
  }
  if (st->poly.size() > 3) ++st->polygons;
  add_polygon(st->poly, static_cast<int32_t>(mesh.input_faces), &mesh);
  ++mesh.input_faces;
  return Ok{};
}

// Whether a statement is a line, point or free-form element, which cefm skips.
bool is_obj_skipped_element(std::string_view kw) {
  return kw == "l" || kw == "p" || kw == "curv" || kw == "curv2" || kw == "surf";
}

// Whether a statement sets attributes or grouping that do not change the geometry.
bool is_obj_attribute(std::string_view kw) {
  return kw == "vt" || kw == "vn" || kw == "vp" || kw == "g" || kw == "o" || kw == "s" ||
         kw == "usemtl" || kw == "mtllib" || kw == "usemap" || kw == "maplib" || kw == "mg" ||
         kw == "lod" || kw == "bevel" || kw == "c_interp" || kw == "d_interp" ||
         kw == "shadow_obj" || kw == "trace_obj" || kw == "cstype" || kw == "deg" ||
         kw == "bmat" || kw == "step" || kw == "parm" || kw == "trim" || kw == "hole" ||
         kw == "scrv" || kw == "sp" || kw == "end" || kw == "con" || kw == "ctech" ||
         kw == "stech";
}

}  // namespace

// Statement by statement; then the largest absolute index must name a vertex, and what was
// skipped is reported.
Result<LoadedMesh> parse_obj(std::string_view bytes, const std::string& name) {
  ObjState st(bytes);
  if (auto e = not_text(bytes); !e.empty()) return invalid_input(name, "", e);
  std::string_view line;
  while (st.cur.next(&line)) {
    split(line, '#', &st.tok);
    if (st.tok.empty()) continue;
    const std::string_view kw = st.tok[0];
    if (kw == "v") {
      if (auto s = obj_vertex(name, &st); !s) return s.error();
    } else if (kw == "f" || kw == "fo") {
      if (auto s = obj_face(name, &st); !s) return s.error();
    } else if (is_obj_skipped_element(kw)) {
      ++st.skipped_elements;
    } else if (!is_obj_attribute(kw)) {
      ++st.unknown;
    }
  }
  LoadedMesh& mesh = st.mesh;
  if (st.max_index >= static_cast<int64_t>(mesh.positions.size())) {
    return invalid_input(name, line_at(st.max_index_line),
                         "vertex index " + std::to_string(st.max_index + 1) + " out of range (" +
                             std::to_string(mesh.positions.size()) + " vertices)");
  }
  if (st.skipped_elements > 0) {
    mesh.warnings.push_back(std::to_string(st.skipped_elements) +
                            " line, point or free-form elements skipped");
  }
  if (st.unknown > 0) {
    mesh.warnings.push_back(std::to_string(st.unknown) + " lines with unknown statements skipped");
  }
  return finish(std::move(mesh), st.polygons, name);
}

// ------------------------------------------------------------------------------------------
// PLY

namespace {

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

// PLY type names, with the sized aliases some writers use.
bool ply_type(std::string_view s, PlyType* t) {
  struct Name {
    const char* classic;
    const char* sized;
    PlyType type;
  };
  static constexpr Name kNames[] = {
      {"char", "int8", PlyType::kInt8},        {"uchar", "uint8", PlyType::kUInt8},
      {"short", "int16", PlyType::kInt16},     {"ushort", "uint16", PlyType::kUInt16},
      {"int", "int32", PlyType::kInt32},       {"uint", "uint32", PlyType::kUInt32},
      {"float", "float32", PlyType::kFloat32}, {"double", "float64", PlyType::kFloat64},
  };
  for (const Name& n : kNames) {
    if (s == n.classic || s == n.sized) {
      *t = n.type;
      return true;
    }
  }
  return false;
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUInt8: return 1;
    case PlyType::kInt16:
    case PlyType::kUInt16: return 2;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}

bool ply_integral(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // item type for lists
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  int64_t header_line = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kLittle, kBig };

bool host_is_little() {
  const uint16_t one = 1;
  unsigned char b = 0;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// Reads binary PLY scalars with bounds checks; `pos` is the offset in the whole file.
template <typename T>
double load(const unsigned char* bytes) {
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return static_cast<double>(v);
}

class BinaryReader {
 public:
  BinaryReader(std::string_view data, size_t pos, bool swap)
      : data_(data), pos_(pos), swap_(swap) {}
  size_t pos() const { return pos_; }
  size_t remaining() const { return data_.size() - pos_; }
  bool skip(size_t n) {
    if (n > remaining()) return false;
    pos_ += n;
    return true;
  }
  // false when the buffer ends first.
  bool read(PlyType t, double* out) {
    const size_t n = ply_size(t);
    if (n > remaining()) return false;
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    if (swap_) std::reverse(b, b + n);
    pos_ += n;
    switch (t) {
      case PlyType::kInt8: *out = load<int8_t>(b); break;
      case PlyType::kUInt8: *out = load<uint8_t>(b); break;
      case PlyType::kInt16: *out = load<int16_t>(b); break;
      case PlyType::kUInt16: *out = load<uint16_t>(b); break;
      case PlyType::kInt32: *out = load<int32_t>(b); break;
      case PlyType::kUInt32: *out = load<uint32_t>(b); break;
      case PlyType::kFloat32: *out = load<float>(b); break;
      case PlyType::kFloat64: *out = load<double>(b); break;
    }
    return true;
  }

 private:
  std::string_view data_;
  size_t pos_;
  bool swap_;
};

// Whitespace-separated tokens of an ascii PLY body or an ASCII STL file, with the line of
// the last token.
class TokenReader {
 public:
  TokenReader(std::string_view data, size_t pos, int64_t line)
      : data_(data), pos_(pos), line_(line), token_line_(line) {}
  bool next(std::string_view* tok) {
    while (pos_ < data_.size() && (is_space(data_[pos_]) || data_[pos_] == '\n')) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= data_.size()) return false;
    const size_t start = pos_;
    while (pos_ < data_.size() && !is_space(data_[pos_]) && data_[pos_] != '\n') ++pos_;
    *tok = data_.substr(start, pos_ - start);
    token_line_ = line_;
    return true;
  }
  int64_t line() const { return line_; }
  size_t remaining() const { return data_.size() - pos_; }
  // Skips the rest of the current line (an STL solid's name may hold anything).
  void skip_line() {
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
  }
  // "line N" of the last token read.
  std::string where() const { return line_at(token_line_); }

 private:
  std::string_view data_;
  size_t pos_;
  int64_t line_;
  int64_t token_line_;
};

// Reads the values of a PLY body, binary or ascii. A failed read returns false and keeps the
// reason; `error(what)` then names the value that failed. Nothing is formatted on success.
class PlyBody {
 public:
  PlyBody(std::string_view data, size_t pos, int64_t line, PlyFormat format)
      : format_(format),
        bin_(data, pos,
             format != PlyFormat::kAscii && (format == PlyFormat::kLittle) != host_is_little()),
        txt_(data, pos, line) {}

  bool ascii() const { return format_ == PlyFormat::kAscii; }
  size_t remaining() const { return ascii() ? txt_.remaining() : bin_.remaining(); }

  // Where the value read last started ("byte N" or "line N").
  std::string last_where() const { return ascii() ? line_at(last_line_) : byte_at(last_pos_); }

  // The failure of the last read, as an error about `what`.
  IoError error(const std::string& file, const std::string& what) const {
    return invalid_input(file, last_where(), what + ": " + reason_);
  }

  bool value(PlyType t, double* out) {
    if (!ascii()) {
      last_pos_ = bin_.pos();
      if (!bin_.read(t, out)) return fail("the file ends here");
      return true;
    }
    std::string_view tok;
    if (!txt_.next(&tok)) {
      last_line_ = txt_.line();
      return fail("the file ends here");
    }
    last_line_ = txt_.line();
    if (ply_integral(t)) {
      int64_t v = 0;
      if (auto e = integer(tok, "value", &v); !e.empty()) return fail(e);
      *out = static_cast<double>(v);
      return true;
    }
    if (parse_double(tok, out) != NumberStatus::kOk) {
      return fail("expected a number, found " + quoted(tok));
    }
    return true;
  }

  // Skips `n` items of type t (a list's payload) after checking the bytes can hold them.
  bool skip(PlyType t, int64_t n) {
    if (!ascii()) {
      last_pos_ = bin_.pos();
      if (static_cast<uint64_t>(n) > bin_.remaining() / ply_size(t) ||
          !bin_.skip(static_cast<size_t>(n) * ply_size(t))) {
        return fail("the file ends inside the list");
      }
      return true;
    }
    double ignored = 0;
    for (int64_t i = 0; i < n; ++i) {
      if (!value(t, &ignored)) return false;
    }
    return true;
  }

  // Reads a list count; refuses negative ones and ones the remaining bytes cannot hold.
  bool list_count(const PlyProperty& p, int64_t* count) {
    double n = 0;
    if (!value(p.count_type, &n)) return false;
    if (n < 0) return fail("negative count " + std::to_string(static_cast<int64_t>(n)));
    const double per_item = ascii() ? 1.0 : static_cast<double>(ply_size(p.type));
    if (n * per_item > static_cast<double>(remaining()) + (ascii() ? 1.0 : 0.0)) {
      return fail("count " + std::to_string(static_cast<int64_t>(n)) +
                  " is more than the remaining " + std::to_string(remaining()) + " bytes can hold");
    }
    *count = static_cast<int64_t>(n);
    return true;
  }

 private:
  bool fail(std::string reason) {
    reason_ = std::move(reason);
    return false;
  }

  PlyFormat format_;
  BinaryReader bin_;
  TokenReader txt_;
  size_t last_pos_ = 0;
  int64_t last_line_ = 0;
  std::string reason_;
};

// The parsed PLY header: the body's format, the elements in file order, and where the body
// starts.
struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  int64_t unknown_lines = 0;  // header lines not understood
  size_t body = 0;            // offset of the body's first byte
  int64_t body_line = 0;      // line the body starts on
};

// Reads a `format <format> <version>` line.
Status ply_format_line(const std::vector<std::string_view>& tok, const std::string& where,
                       const std::string& name, PlyFormat* format) {
  if (tok.size() < 2) return invalid_input(name, where, "format line without a format");
  if (tok[1] == "ascii") {
    *format = PlyFormat::kAscii;
  } else if (tok[1] == "binary_little_endian") {
    *format = PlyFormat::kLittle;
  } else if (tok[1] == "binary_big_endian") {
    *format = PlyFormat::kBig;
  } else {
    return invalid_input(name, where, "unknown PLY format " + quoted(tok[1]));
  }
  return Ok{};
}

// Reads an `element <name> <count>` line (header line `line`) and starts that element.
Status ply_element_line(const std::vector<std::string_view>& tok, int64_t line,
                        const std::string& where, const std::string& name,
                        std::vector<PlyElement>* elements) {
  if (tok.size() != 3) return invalid_input(name, where, "expected 'element <name> <count>'");
  PlyElement el;
  el.name = std::string(tok[1]);
  el.header_line = line;
  if (auto e = integer(tok[2], "element count", &el.count); !e.empty()) {
    return invalid_input(name, where, e);
  }
  if (el.count < 0) {
    return invalid_input(
        name, where,
        "negative count " + std::to_string(el.count) + " for element '" + el.name + "'");
  }
  elements->push_back(std::move(el));
  return Ok{};
}

// Reads a `property <type> <name>` or `property list <count type> <item type> <name>` line
// (whole text `line`) into the last element.
Status ply_property_line(const std::vector<std::string_view>& tok, std::string_view line,
                         const std::string& where, const std::string& name,
                         std::vector<PlyElement>* elements) {
  if (elements->empty()) return invalid_input(name, where, "property before any element");
  PlyProperty p;
  if (tok.size() >= 2 && tok[1] == "list") {
    if (tok.size() != 5) {
      return invalid_input(name, where,
                           "expected 'property list <count type> <item type> <name>'");
    }
    p.is_list = true;
    if (!ply_type(tok[2], &p.count_type) || !ply_type(tok[3], &p.type)) {
      return invalid_input(name, where, "unknown property type in " + quoted(line));
    }
    if (!ply_integral(p.count_type)) {
      return invalid_input(name, where, "list count type must be an integer type");
    }
    p.name = std::string(tok[4]);
  } else {
    if (tok.size() != 3) return invalid_input(name, where, "expected 'property <type> <name>'");
    if (!ply_type(tok[1], &p.type)) {
      return invalid_input(name, where, "unknown property type " + quoted(tok[1]));
    }
    p.name = std::string(tok[2]);
  }
  elements->back().properties.push_back(std::move(p));
  return Ok{};
}

// Reads the header, from the 'ply' line to 'end_header'; comments and obj_info are skipped,
// other unknown lines counted.
Result<PlyHeader> parse_ply_header(std::string_view bytes, const std::string& name) {
  LineCursor cur(bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  if (!cur.next(&line)) return invalid_input(name, "", "empty file (no PLY header)");
  split(line, 0, &tok);
  if (tok.size() != 1 || tok[0] != "ply") {
    return invalid_input(name, line_at(1), "not a PLY file: the first line must be 'ply'");
  }
  PlyHeader h;
  bool have_format = false;
  bool ended = false;
  while (cur.next(&line)) {
    split(line, 0, &tok);
    const std::string where = line_at(cur.line());
    if (tok.empty()) continue;
    if (tok[0] == "end_header") {
      ended = true;
      break;
    }
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (auto s = ply_format_line(tok, where, name, &h.format); !s) return s.error();
      have_format = true;
    } else if (tok[0] == "element") {
      if (auto s = ply_element_line(tok, cur.line(), where, name, &h.elements); !s) {
        return s.error();
      }
    } else if (tok[0] == "property") {
      if (auto s = ply_property_line(tok, line, where, name, &h.elements); !s) return s.error();
    } else {
      ++h.unknown_lines;
    }
  }
  if (!ended) return invalid_input(name, line_at(cur.line()), "header has no 'end_header' line");
  if (!have_format) return invalid_input(name, "", "header has no 'format' line");
  // The header's last newline ends it; the body starts right after.
  h.body = bytes.size() - cur.remaining();
  h.body_line = cur.line() + 1;
  return h;
}

// Where the mesh is in a PLY file: the indices of the vertex and face elements, and of the
// x, y, z properties and the vertex index list among their properties (-1 when absent).
struct PlyLayout {
  int vertex_el = -1;
  int face_el = -1;
  int px = -1, py = -1, pz = -1, pf = -1;
};

// Finds the first 'vertex' and 'face' elements and their coordinate and index properties.
PlyLayout find_ply_layout(const std::vector<PlyElement>& elements) {
  PlyLayout at;
  for (size_t e = 0; e < elements.size(); ++e) {
    const PlyElement& el = elements[e];
    if (el.name == "vertex" && at.vertex_el < 0) {
      at.vertex_el = static_cast<int>(e);
      for (size_t k = 0; k < el.properties.size(); ++k) {
        const PlyProperty& p = el.properties[k];
        if (p.is_list) continue;
        if (p.name == "x") at.px = static_cast<int>(k);
        if (p.name == "y") at.py = static_cast<int>(k);
        if (p.name == "z") at.pz = static_cast<int>(k);
      }
    } else if (el.name == "face" && at.face_el < 0) {
      at.face_el = static_cast<int>(e);
      for (size_t k = 0; k < el.properties.size(); ++k) {
        const PlyProperty& p = el.properties[k];
        if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index") && at.pf < 0) {
          at.pf = static_cast<int>(k);
        }
      }
    }
  }
  return at;
}

// Refuses a file without vertex coordinates or face index lists, or with non-integer indices.
Status check_ply_layout(const PlyLayout& at, const std::vector<PlyElement>& elements,
                        const std::string& name) {
  if (at.vertex_el < 0) return invalid_input(name, "", "no 'vertex' element");
  if (at.px < 0 || at.py < 0 || at.pz < 0) {
    return invalid_input(name, line_at(elements[size_t(at.vertex_el)].header_line),
                         "the vertex element lacks x, y or z");
  }
  if (at.face_el < 0) return invalid_input(name, "", "no 'face' element: nothing to segment");
  const PlyElement& faces = elements[size_t(at.face_el)];
  if (at.pf < 0) {
    return invalid_input(name, line_at(faces.header_line),
                         "the face element has no 'vertex_indices' list");
  }
  if (!ply_integral(faces.properties[size_t(at.pf)].type)) {
    return invalid_input(name, line_at(faces.header_line),
                         "face vertex indices must have an integer type");
  }
  return Ok{};
}

// Refuses a header whose elements, in their smallest encoding, need more than the
// `body_bytes` after it, before anything is reserved.
Status check_ply_body_size(const PlyHeader& h, size_t body_bytes, const std::string& name) {
  double need = 0;
  for (const PlyElement& el : h.elements) {
    double per = 0;
    for (const PlyProperty& p : el.properties) {
      // Ascii: a digit and a separator; binary: the scalar or the list count.
      per += h.format == PlyFormat::kAscii
                 ? 2.0
                 : static_cast<double>(ply_size(p.is_list ? p.count_type : p.type));
    }
    need += per * static_cast<double>(el.count);
  }
  const double avail = static_cast<double>(body_bytes) + (h.format == PlyFormat::kAscii ? 1 : 0);
  if (need <= avail) return Ok{};
  std::string counts;
  for (const PlyElement& el : h.elements) {
    counts += (counts.empty() ? "" : ", ") + std::to_string(el.count) + " " + el.name;
  }
  return invalid_input(name, line_at(h.body_line - 1),
                       "header claims " + counts + ", but only " + std::to_string(body_bytes) +
                           " bytes follow the header (file truncated or counts wrong)");
}

// What the PLY body reader needs and fills in: where the mesh is, the vertex count, the mesh
// so far, and what is checked or reported once the whole body is read.
struct PlyMeshBuild {
  PlyLayout at;
  int64_t nv = 0;
  LoadedMesh mesh;
  int64_t polygons = 0;              // faces of more than 3 vertices
  int64_t max_index = -1;            // largest vertex index used
  std::string max_index_where;       // where it was read
  std::vector<int32_t> poly;
  std::vector<std::string> skipped;  // other elements, with their counts
};

// "<element> <i> property '<name>'" (or "list '<name>'"): a value named in errors.
std::string ply_value_name(const PlyElement& el, int64_t i, const PlyProperty& p) {
  return el.name + " " + std::to_string(i) + (p.is_list ? " list '" : " property '") + p.name +
         "'";
}

// Which coordinate (0, 1, 2 for x, y, z) property k of the vertex element holds; -1 for none.
int ply_coordinate(const PlyLayout& at, int k) {
  if (k != at.px && k != at.py && k != at.pz) return -1;
  return k == at.px ? 0 : k == at.py ? 1 : 2;
}

// Reads scalar property `p` of item i; keeps it as vertex i's coordinate `coord` (0..2, -1
// when the value is not a coordinate), which must be finite.
Status read_ply_scalar(const PlyElement& el, int64_t i, const PlyProperty& p, int coord,
                       const std::string& name, PlyBody* in, PlyMeshBuild* b) {
  double c = 0;
  if (!in->value(p.type, &c)) return in->error(name, ply_value_name(el, i, p));
  if (coord < 0) return Ok{};
  if (!std::isfinite(c)) {
    return invalid_input(name, in->last_where(),
                         "vertex " + std::to_string(i) + ": non-finite coordinate " + p.name +
                             " = " + std::to_string(c));
  }
  b->mesh.positions[static_cast<size_t>(i)][coord] = c;
  return Ok{};
}

// Reads face i's `n` vertex indices (item type t) and adds its fan triangulation; indices
// are checked against the vertex count once the whole body is read.
Status read_ply_face(int64_t i, int64_t n, PlyType t, const std::string& name, PlyBody* in,
                     PlyMeshBuild* b) {
  if (n < 3) {
    return invalid_input(name, in->last_where(),
                         "face " + std::to_string(i) + " has " + std::to_string(n) +
                             " vertices (at least 3 needed)");
  }
  b->poly.clear();
  for (int64_t j = 0; j < n; ++j) {
    double idx = 0;
    if (!in->value(t, &idx)) return in->error(name, "face " + std::to_string(i) + " vertex index");
    if (idx < 0 || idx >= static_cast<double>(kMaxIndex)) {
      return invalid_input(name, in->last_where(),
                           "face " + std::to_string(i) + ": vertex index " +
                               std::to_string(static_cast<int64_t>(idx)) + " out of range (" +
                               std::to_string(b->nv) + " vertices)");
    }
    if (idx > static_cast<double>(b->max_index)) {
      b->max_index = static_cast<int64_t>(idx);
      b->max_index_where = in->last_where();
    }
    b->poly.push_back(static_cast<int32_t>(idx));
  }
  if (b->poly.size() > 3) ++b->polygons;
  add_polygon(b->poly, static_cast<int32_t>(i), &b->mesh);
  return Ok{};
}

// Reads list property `p` of item i: the face index list (`is_indices`) becomes triangles,
// any other list is skipped.
Status read_ply_list(const PlyElement& el, int64_t i, const PlyProperty& p, bool is_indices,
                     const std::string& name, PlyBody* in, PlyMeshBuild* b) {
  int64_t n = 0;
  if (!in->list_count(p, &n)) return in->error(name, ply_value_name(el, i, p));
  if (is_indices) return read_ply_face(i, n, p.type, name, in, b);
  if (!in->skip(p.type, n)) return in->error(name, ply_value_name(el, i, p));
  return Ok{};
}

// Reads every item of element `el`, property by property, keeping vertex coordinates
// (`is_vertex`) and face index lists (`is_face`).
Status read_ply_element(const PlyElement& el, bool is_vertex, bool is_face,
                        const std::string& name, PlyBody* in, PlyMeshBuild* b) {
  for (int64_t i = 0; i < el.count; ++i) {
    for (size_t k = 0; k < el.properties.size(); ++k) {
      const PlyProperty& p = el.properties[k];
      const int ki = static_cast<int>(k);
      if (!p.is_list) {
        const int coord = is_vertex ? ply_coordinate(b->at, ki) : -1;
        if (auto s = read_ply_scalar(el, i, p, coord, name, in, b); !s) return s.error();
      } else {
        const bool is_indices = is_face && ki == b->at.pf;
        if (auto s = read_ply_list(el, i, p, is_indices, name, in, b); !s) return s.error();
      }
    }
  }
  return Ok{};
}

// Reads the body, element by element in file order; elements other than the vertices and
// faces are read past and noted as skipped.
Status read_ply_body(std::string_view bytes, const PlyHeader& h, const std::string& name,
                     PlyMeshBuild* b) {
  PlyBody in(bytes, h.body, h.body_line, h.format);
  for (size_t e = 0; e < h.elements.size(); ++e) {
    const PlyElement& el = h.elements[e];
    const bool is_vertex = static_cast<int>(e) == b->at.vertex_el;
    const bool is_face = static_cast<int>(e) == b->at.face_el;
    if (!is_vertex && !is_face && el.count > 0) {
      b->skipped.push_back("'" + el.name + "' (" + std::to_string(el.count) + ")");
    }
    if (el.properties.empty()) continue;
    if (auto s = read_ply_element(el, is_vertex, is_face, name, &in, b); !s) return s.error();
  }
  return Ok{};
}

}  // namespace

// Header, the mesh's place in it, size checks, body; then the largest index must name a
// vertex, and skipped elements are reported.
Result<LoadedMesh> parse_ply(std::string_view bytes, const std::string& name) {
  auto header = parse_ply_header(bytes, name);
  if (!header) return header.error();
  const PlyHeader& h = header.value();
  PlyMeshBuild b;
  b.at = find_ply_layout(h.elements);
  if (auto s = check_ply_layout(b.at, h.elements, name); !s) return s.error();
  b.nv = h.elements[size_t(b.at.vertex_el)].count;
  const int64_t nf = h.elements[size_t(b.at.face_el)].count;
  if (auto s = check_ply_body_size(h, bytes.size() - h.body, name); !s) return s.error();
  if (b.nv > kMaxIndex) return invalid_input(name, "", "more than 2^31-1 vertices");
  if (nf > kMaxIndex) return invalid_input(name, "", "more than 2^31-1 faces");

  LoadedMesh& mesh = b.mesh;
  if (h.unknown_lines > 0) {
    mesh.warnings.push_back(std::to_string(h.unknown_lines) +
                            " header lines not understood, ignored");
  }
  mesh.positions.resize(static_cast<size_t>(b.nv), Vec3::Zero());
  mesh.triangles.reserve(static_cast<size_t>(nf));
  mesh.face_origin.reserve(static_cast<size_t>(nf));
  mesh.input_faces = nf;
  if (auto s = read_ply_body(bytes, h, name, &b); !s) return s.error();
  if (b.max_index >= b.nv) {
    return invalid_input(name, b.max_index_where,
                         "vertex index " + std::to_string(b.max_index) + " out of range (" +
                             std::to_string(b.nv) + " vertices)");
  }
  if (!b.skipped.empty()) {
    std::string s = "elements skipped:";
    for (const auto& k : b.skipped) s += " " + k;
    mesh.warnings.push_back(s);
  }
  return finish(std::move(mesh), b.polygons, name);
}

// ------------------------------------------------------------------------------------------
// STL

namespace {

constexpr size_t kStlHeader = 84;  // 80 bytes of free text, then a uint32 triangle count
constexpr size_t kStlRecord = 50;  // normal and 3 vertices (12 float32), a uint16 attribute

// One vertex per distinct position, in order of first appearance: STL repeats a vertex in
// every triangle that uses it. Positions are equal when their values are (so -0 is +0).
class StlWelder {
 public:
  // The vertex at `p` (finite), added to `mesh` at its first appearance; -1 when that would
  // make more than 2^31-1 vertices.
  int32_t vertex(const Vec3& p, LoadedMesh* mesh) {
    Key key;
    for (int k = 0; k < 3; ++k) {
      const double v = p[k] == 0.0 ? 0.0 : p[k];  // -0 is +0: one bit pattern per value
      std::memcpy(&key.bits[static_cast<size_t>(k)], &v, sizeof v);
    }
    const auto next = static_cast<int64_t>(mesh->positions.size());
    const auto [it, added] = index_.emplace(key, static_cast<int32_t>(next));
    if (!added) return it->second;
    if (next >= kMaxIndex) {
      index_.erase(it);
      return -1;
    }
    mesh->positions.push_back(p);
    return it->second;
  }
  // Room for `n` vertices (a closed surface of T triangles has about T / 2).
  void reserve(size_t n) {
    index_.reserve(n);
  }

 private:
  struct Key {
    std::array<uint64_t, 3> bits{};
    bool operator==(const Key& o) const { return bits == o.bits; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = 0x9e3779b97f4a7c15ull;
      for (uint64_t b : k.bits) {
        h ^= b + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      }
      return static_cast<size_t>(h);
    }
  };
  std::unordered_map<Key, int32_t, KeyHash> index_;
};

// Adds the triangle of corners `corner`, welded, as the next face; fails only past 2^31-1
// vertices.
bool add_stl_triangle(const std::array<Vec3, 3>& corner, StlWelder* weld, LoadedMesh* mesh) {
  Tri tri{};
  for (size_t j = 0; j < 3; ++j) {
    tri[j] = weld->vertex(corner[j], mesh);
    if (tri[j] < 0) return false;
  }
  mesh->face_origin.push_back(static_cast<int32_t>(mesh->triangles.size()));
  mesh->triangles.push_back(tri);
  return true;
}

uint32_t load_le32(const char* p) {
  unsigned char b[4];
  std::memcpy(b, p, 4);
  return uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
}

float load_le_float(const char* p) {
  const uint32_t bits = load_le32(p);
  float f = 0;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// Binary STL of `count` triangles, the file at least 84 + 50 * count bytes long (checked by
// the caller); bytes after the last triangle are ignored, with a warning.
Result<LoadedMesh> parse_stl_binary(std::string_view bytes, uint32_t count,
                                    const std::string& name) {
  if (count > static_cast<uint64_t>(kMaxIndex)) {
    return invalid_input(name, byte_at(80),
                         "the header counts " + std::to_string(count) +
                             " triangles, more than 2^31-1");
  }
  LoadedMesh mesh;
  mesh.triangles.reserve(count);
  mesh.face_origin.reserve(count);
  mesh.input_faces = count;
  StlWelder weld;
  weld.reserve(count / 2 + 3);
  mesh.positions.reserve(count / 2 + 3);
  static const char* const kAxis[] = {"x", "y", "z"};
  std::array<Vec3, 3> corner;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t record = kStlHeader + kStlRecord * size_t{i};
    for (size_t j = 0; j < 3; ++j) {
      for (size_t k = 0; k < 3; ++k) {
        const size_t at = record + 12 + 12 * j + 4 * k;  // past the facet normal
        const float c = load_le_float(bytes.data() + at);
        if (!std::isfinite(c)) {
          return invalid_input(name, byte_at(at),
                               "triangle " + std::to_string(i) + " vertex " + std::to_string(j) +
                                   ": non-finite coordinate " + kAxis[k] + " = " +
                                   std::to_string(c));
        }
        corner[j][static_cast<Eigen::Index>(k)] = static_cast<double>(c);
      }
    }
    if (!add_stl_triangle(corner, &weld, &mesh)) {
      return invalid_input(name, byte_at(record), "more than 2^31-1 vertices");
    }
  }
  const size_t used = kStlHeader + kStlRecord * size_t{count};
  if (bytes.size() > used) {
    mesh.warnings.push_back(std::to_string(bytes.size() - used) + " bytes after the " +
                            std::to_string(count) + " triangles the header counts, ignored");
  }
  return finish(std::move(mesh), 0, name);
}

// STL keywords in any case ("SOLID", "Facet"): some CAD programs write them so.
bool is_keyword(std::string_view tok, std::string_view keyword) {
  if (tok.size() != keyword.size()) return false;
  for (size_t i = 0; i < tok.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(tok[i])) != keyword[i]) return false;
  }
  return true;
}

// Whether the file is ASCII STL: 'solid' is its first word and it looks like text. Binary
// files often start with "solid" too, but their header or count holds a NUL byte.
bool looks_like_ascii_stl(std::string_view bytes) {
  size_t i = 0;
  while (i < bytes.size() && (is_space(bytes[i]) || bytes[i] == '\n')) ++i;
  const std::string_view first = bytes.substr(i, 5);
  if (!is_keyword(first, "solid")) return false;
  if (i + 5 < bytes.size() && !is_space(bytes[i + 5]) && bytes[i + 5] != '\n') return false;
  return not_text(bytes).empty();
}

// What the ASCII reader carries from one facet to the next.
struct StlAsciiState {
  explicit StlAsciiState(std::string_view bytes) : in(bytes, 0, 1) {}
  TokenReader in;
  std::string_view tok;
  LoadedMesh mesh;
  StlWelder weld;
  int64_t facets = 0;
};

// Reads the next token, which must be `keyword`; `context` starts the message.
Status expect_stl(const char* keyword, const std::string& context, const std::string& name,
                  StlAsciiState* st) {
  if (!st->in.next(&st->tok)) {
    return invalid_input(name, st->in.where(),
                         context + "the file ends where '" + keyword + "' was expected");
  }
  if (!is_keyword(st->tok, keyword)) {
    return invalid_input(name, st->in.where(),
                         context + "expected '" + keyword + "', found " + quoted(st->tok));
  }
  return Ok{};
}

// Reads one facet after its 'facet' keyword: "normal nx ny nz" (numbers, ignored: cefm
// orients the surface itself), "outer loop", three "vertex x y z", "endloop", "endfacet".
Status stl_facet(const std::string& name, StlAsciiState* st) {
  const std::string context = "facet " + std::to_string(st->facets) + ": ";
  if (auto s = expect_stl("normal", context, name, st); !s) return s.error();
  for (int k = 0; k < 3; ++k) {
    double ignored = 0;
    if (!st->in.next(&st->tok) || parse_double(st->tok, &ignored) != NumberStatus::kOk) {
      return invalid_input(name, st->in.where(), context + "the normal needs 3 numbers");
    }
  }
  if (auto s = expect_stl("outer", context, name, st); !s) return s.error();
  if (auto s = expect_stl("loop", context, name, st); !s) return s.error();
  std::array<Vec3, 3> corner;
  for (int j = 0;; ++j) {
    if (!st->in.next(&st->tok)) {
      return invalid_input(name, st->in.where(), context + "the file ends inside the loop");
    }
    if (is_keyword(st->tok, "endloop")) {
      if (j == 3) break;
      return invalid_input(name, st->in.where(),
                           context + "the loop has " + std::to_string(j) +
                               " vertices (a facet has 3)");
    }
    if (!is_keyword(st->tok, "vertex")) {
      return invalid_input(name, st->in.where(),
                           context + "expected 'vertex' or 'endloop', found " + quoted(st->tok));
    }
    if (j == 3) {
      return invalid_input(name, st->in.where(),
                           context + "the loop has more than 3 vertices (a facet has 3)");
    }
    for (int k = 0; k < 3; ++k) {
      if (!st->in.next(&st->tok)) {
        return invalid_input(name, st->in.where(),
                             context + "vertex " + std::to_string(j) + " has " +
                                 std::to_string(k) + " coordinates, expected 3");
      }
      if (auto e = coordinate(st->tok, &corner[static_cast<size_t>(j)][k]); !e.empty()) {
        return invalid_input(name, st->in.where(), context + "vertex " + std::to_string(j) +
                                                       ": " + e);
      }
    }
  }
  if (auto s = expect_stl("endfacet", context, name, st); !s) return s.error();
  if (st->facets >= kMaxIndex) {
    return invalid_input(name, st->in.where(), "more than 2^31-1 facets");
  }
  if (!add_stl_triangle(corner, &st->weld, &st->mesh)) {
    return invalid_input(name, st->in.where(), "more than 2^31-1 vertices");
  }
  ++st->facets;
  return Ok{};
}

// One or more "solid [name]" ... "endsolid [name]" blocks of facets.
Result<LoadedMesh> parse_stl_ascii(std::string_view bytes, const std::string& name) {
  StlAsciiState st(bytes);
  bool first = true;
  while (st.in.next(&st.tok)) {
    if (!is_keyword(st.tok, "solid")) {
      return invalid_input(name, st.in.where(),
                           std::string(first ? "expected 'solid'" : "expected 'solid' or the "
                                                                    "end of the file") +
                               ", found " + quoted(st.tok));
    }
    first = false;
    const std::string solid_at = st.in.where();
    st.in.skip_line();
    for (;;) {
      if (!st.in.next(&st.tok)) {
        return invalid_input(name, st.in.where(),
                             "the file ends inside the solid begun on " + solid_at +
                                 " (no 'endsolid')");
      }
      if (is_keyword(st.tok, "endsolid")) {
        st.in.skip_line();
        break;
      }
      if (!is_keyword(st.tok, "facet")) {
        return invalid_input(name, st.in.where(),
                             "expected 'facet' or 'endsolid', found " + quoted(st.tok));
      }
      if (auto s = stl_facet(name, &st); !s) return s.error();
    }
  }
  st.mesh.input_faces = st.facets;
  return finish(std::move(st.mesh), 0, name);
}

}  // namespace

// Binary when the size is what the header's count says (84 + 50 * count bytes), else ASCII
// when the file starts with 'solid' and is text, else a binary file that does not fit its
// count: too short for it is refused, longer is read with a warning.
Result<LoadedMesh> parse_stl(std::string_view bytes, const std::string& name) {
  if (bytes.empty()) return invalid_input(name, "", "empty file (no STL header)");
  uint32_t count = 0;
  uint64_t need = 0;
  if (bytes.size() >= kStlHeader) {
    count = load_le32(bytes.data() + 80);
    need = kStlHeader + uint64_t{kStlRecord} * count;
    if (need == bytes.size()) return parse_stl_binary(bytes, count, name);
  }
  if (looks_like_ascii_stl(bytes)) return parse_stl_ascii(bytes, name);
  if (bytes.size() < kStlHeader) {
    return invalid_input(name, "",
                         "neither ASCII STL (text that starts with 'solid') nor binary STL (" +
                             std::to_string(bytes.size()) +
                             " bytes, less than the 84 of a binary STL header)");
  }
  if (need > bytes.size()) {
    return invalid_input(name, byte_at(80),
                         "the header counts " + std::to_string(count) + " triangles, which take " +
                             std::to_string(need) + " bytes (84 + 50 per triangle), but the "
                             "file has " + std::to_string(bytes.size()) +
                             " bytes (file truncated or count wrong)");
  }
  return parse_stl_binary(bytes, count, name);
}

// ------------------------------------------------------------------------------------------
// .seg

Result<std::vector<int32_t>> parse_seg(std::string_view bytes, const std::string& name,
                                       int64_t expected_faces) {
  LineCursor cur(bytes);
  std::vector<std::string_view> tok;
  std::vector<int32_t> labels;
  // One label takes at least two bytes ("0\n"); reserve what the file can justify.
  size_t justified = bytes.size() / 2 + 1;
  if (expected_faces >= 0) justified = std::min(justified, static_cast<size_t>(expected_faces));
  labels.reserve(justified);
  int64_t blank_since = 0;  // first line of a run of blank lines, 0 when none
  std::string_view line;
  while (cur.next(&line)) {
    split(line, 0, &tok);
    if (tok.empty()) {
      if (blank_since == 0) blank_since = cur.line();
      continue;
    }
    if (blank_since != 0) {
      return invalid_input(name, line_at(blank_since), "blank line between labels");
    }
    if (tok.size() != 1) {
      return invalid_input(
          name, line_at(cur.line()),
          "expected one integer label per line, found " + std::to_string(tok.size()) + " values");
    }
    int64_t v = 0;
    if (auto e = integer(tok[0], "label", &v); !e.empty()) {
      return invalid_input(name, line_at(cur.line()), e);
    }
    if (v < 0) {
      return invalid_input(name, line_at(cur.line()), "negative label " + std::to_string(v));
    }
    if (v > kMaxIndex) {
      return invalid_input(name, line_at(cur.line()), "label " + std::to_string(v) + " too large");
    }
    labels.push_back(static_cast<int32_t>(v));
  }
  if (expected_faces >= 0 && static_cast<int64_t>(labels.size()) != expected_faces) {
    return invalid_input(name, "",
                         std::to_string(labels.size()) + " labels for a mesh of " +
                             std::to_string(expected_faces) + " faces");
  }
  return labels;
}

Result<std::vector<int32_t>> read_seg(const std::string& path, int64_t expected_faces) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  return parse_seg(bytes.value(), path, expected_faces);
}

// ------------------------------------------------------------------------------------------
// Files

Result<std::string> read_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_failure(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return io_failure(path, std::string("cannot stat: ") + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    return io_failure(path, "cannot read: is a directory");
  }
  std::string out;
  if (S_ISREG(st.st_mode) && st.st_size > 0) out.reserve(static_cast<size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return io_failure(path, std::string("cannot read: ") + std::strerror(err));
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

Result<LoadedMesh> read_mesh(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  std::string written, ext;  // the extension as written, and in lower case
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    written = ext = path.substr(dot + 1);
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (ext != "off" && ext != "obj" && ext != "ply" && ext != "stl") {
    // A missing file is that, whatever its name; an existing one is named for its format.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
      return io_failure(path, std::string("cannot open: ") + std::strerror(errno));
    }
    return invalid_input(path, "",
                         (ext.empty() ? std::string("no file extension to choose the format by")
                                      : "unknown mesh format '." + written + "'") +
                             ": cefm reads " + std::string(kMeshFormats));
  }
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  if (ext == "off") return parse_off(bytes.value(), path);
  if (ext == "obj") return parse_obj(bytes.value(), path);
  if (ext == "stl") return parse_stl(bytes.value(), path);
  return parse_ply(bytes.value(), path);
}

}  // namespace cefm::io
