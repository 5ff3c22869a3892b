// STL in: binary and ASCII files that this test writes itself read back as the same surface
// as the OFF of the same mesh (same triangles, same positions, welded by exact position in
// order of first appearance); `cefm segment` gives an STL the labels of its OFF; binary files
// whose header starts with "solid" are told from ASCII ones; every malformed case gives its
// message with the byte or line; every truncation is refused; and the STL files of
// assimp-testmodels are read with the triangle counts the files themselves state.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "io/mesh_io.h"
#include "testing/files.h"
#include "testing/shapes.h"
#include "test_data.h"

namespace cefm::io {
namespace {

namespace fs = std::filesystem;
using test_files::read_text;
using test_files::scratch_dir;

// ------------------------------------------------------------------------------------------
// Writers of the test's own, byte by byte (little-endian whatever the host)

void put_u32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

void put_float(std::string* out, float f) {
  uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof f);
  put_u32(out, bits);
}

// A binary STL of `m`'s triangles: the header text (padded with NULs to 80 bytes), the count,
// then per triangle a deliberately wrong normal (0, 0, 7: it must be ignored), the corners as
// float32 and an attribute of 0xBEEF.
std::string binary_stl(const TriMesh& m, const std::string& header = "cefm test") {
  std::string out = header.substr(0, 80);
  out.resize(80, '\0');
  put_u32(&out, static_cast<uint32_t>(m.num_faces()));
  for (const Tri& t : m.triangles()) {
    put_float(&out, 0.f);
    put_float(&out, 0.f);
    put_float(&out, 7.f);
    for (int32_t v : t) {
      for (int k = 0; k < 3; ++k) put_float(&out, static_cast<float>(m.position(v)[k]));
    }
    out.push_back(static_cast<char>(0xef));
    out.push_back(static_cast<char>(0xbe));
  }
  return out;
}

std::string exact(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// An ASCII STL of `m`'s triangles, 17 significant digits (every double exact), the normal
// again wrong on purpose.
std::string ascii_stl(const TriMesh& m, const std::string& solid = "cefm test shape") {
  std::string out = "solid " + solid + "\n";
  for (const Tri& t : m.triangles()) {
    out += "  facet normal 0 0 -1\n    outer loop\n";
    for (int32_t v : t) {
      const Vec3& p = m.position(v);
      out += "      vertex " + exact(p.x()) + " " + exact(p.y()) + " " + exact(p.z()) + "\n";
    }
    out += "    endloop\n  endfacet\n";
  }
  return out + "endsolid " + solid + "\n";
}

std::string off_text(const TriMesh& m) {
  std::string out = "OFF\n" + std::to_string(m.num_vertices()) + " " +
                    std::to_string(m.num_faces()) + " 0\n";
  for (const Vec3& p : m.positions()) {
    out += exact(p.x()) + " " + exact(p.y()) + " " + exact(p.z()) + "\n";
  }
  for (const Tri& t : m.triangles()) {
    out += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
           std::to_string(t[2]) + "\n";
  }
  return out;
}

// `x` rounded to float32. Through a volatile: GCC 12's SLP vectorizer drops the rounding
// of (double)(float) in a loop over the three coordinates of a point at -O2 and -O3.
double to_float32(double x) {
  volatile float f = static_cast<float>(x);
  return static_cast<double>(f);
}

// `m` with every coordinate rounded to float32, as a binary STL holds it.
TriMesh as_float32(const TriMesh& m) {
  std::vector<Vec3> p = m.positions();
  for (Vec3& v : p) {
    for (int k = 0; k < 3; ++k) v[k] = to_float32(v[k]);
  }
  for (const Vec3& v : p) {
    for (int k = 0; k < 3; ++k) {
      if (static_cast<double>(static_cast<float>(v[k])) != v[k]) {
        ADD_FAILURE() << "not rounded to float32: " << exact(v[k]);
      }
    }
  }
  return TriMesh(std::move(p), m.triangles());
}

// Parses a copy of `bytes` in a buffer of exactly that size, so ASan sees any overread.
Result<LoadedMesh> stl(const std::string& bytes) {
  std::vector<char> buf(bytes.begin(), bytes.end());
  return parse_stl(std::string_view(buf.data(), buf.size()), "mem.stl");
}

::testing::AssertionResult is_invalid(const Result<LoadedMesh>& r, const std::string& fragment) {
  if (r.ok()) return ::testing::AssertionFailure() << "parsed, expected '" << fragment << "'";
  if (r.error().kind != IoError::Kind::kInvalid) {
    return ::testing::AssertionFailure() << "kind kIo: " << r.error().message();
  }
  if (r.error().message().find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure()
           << "message '" << r.error().message() << "' lacks '" << fragment << "'";
  }
  return ::testing::AssertionSuccess();
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out << bytes;
  ASSERT_TRUE(out.good()) << p;
}

// The shapes: a sphere of known counts, and the collar (three parts) for the labels.
constexpr int kSphereLevels = 3;  // 20 * 4^3 = 1280 triangles, 10 * 4^3 + 2 = 642 vertices
constexpr size_t kSphereTriangles = 1280, kSphereVertices = 642;

// Checks that `stl_mesh` is `ref` (read from OFF) as a surface: the same triangles in the same
// order with the same corner positions, no more vertices than the OFF has, and vertices
// numbered by first appearance.
void expect_same_surface(const LoadedMesh& stl_mesh, const LoadedMesh& ref) {
  ASSERT_EQ(stl_mesh.triangles.size(), ref.triangles.size());
  EXPECT_EQ(stl_mesh.positions.size(), ref.positions.size());
  EXPECT_EQ(stl_mesh.input_faces, static_cast<int64_t>(ref.triangles.size()));
  ASSERT_EQ(stl_mesh.face_origin.size(), stl_mesh.triangles.size());
  int32_t next = 0;  // the vertex the next new position must get
  for (size_t t = 0; t < ref.triangles.size(); ++t) {
    EXPECT_EQ(stl_mesh.face_origin[t], static_cast<int32_t>(t));
    for (size_t j = 0; j < 3; ++j) {
      const int32_t v = stl_mesh.triangles[t][j];
      ASSERT_LE(v, next) << "triangle " << t << ": vertices are not in order of first appearance";
      if (v == next) ++next;
      ASSERT_EQ(stl_mesh.positions[static_cast<size_t>(v)],
                ref.positions[static_cast<size_t>(ref.triangles[t][j])])
          << "triangle " << t << " corner " << j;
    }
  }
  EXPECT_EQ(static_cast<size_t>(next), stl_mesh.positions.size());
}

// ------------------------------------------------------------------------------------------
// Known answers

TEST(StlRead, BinaryAndAsciiSphereReadAsItsOff) {
  const TriMesh sphere = as_float32(icosphere(kSphereLevels));
  ASSERT_EQ(static_cast<size_t>(sphere.num_faces()), kSphereTriangles);
  ASSERT_EQ(static_cast<size_t>(sphere.num_vertices()), kSphereVertices);
  auto ref = parse_off(off_text(sphere), "sphere.off");
  ASSERT_TRUE(ref.ok()) << ref.error().message();
  ASSERT_EQ(ref.value().positions.size(), kSphereVertices);

  const std::string bin = binary_stl(sphere);
  ASSERT_EQ(bin.size(), 84 + 50 * kSphereTriangles);
  auto b = stl(bin);
  ASSERT_TRUE(b.ok()) << b.error().message();
  EXPECT_TRUE(b.value().warnings.empty());
  expect_same_surface(b.value(), ref.value());

  auto a = stl(ascii_stl(sphere));
  ASSERT_TRUE(a.ok()) << a.error().message();
  EXPECT_TRUE(a.value().warnings.empty());
  expect_same_surface(a.value(), ref.value());

  // Doubles that are not float32 survive ASCII exactly.
  const TriMesh fine = icosphere(1, 1.0 / 3.0, Vec3(0.1, -1e-7, 1e5));
  auto fine_ref = parse_off(off_text(fine), "fine.off");
  auto fine_stl = stl(ascii_stl(fine));
  ASSERT_TRUE(fine_ref.ok() && fine_stl.ok());
  expect_same_surface(fine_stl.value(), fine_ref.value());
}

TEST(StlRead, TetrahedronKnownAnswer) {
  const std::string text =
      "solid tetra\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\n"
      "endfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\n"
      "endfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\n"
      "endfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\n"
      "endfacet\n"
      "endsolid tetra\n";
  auto r = stl(text);
  ASSERT_TRUE(r.ok()) << r.error().message();
  const LoadedMesh& m = r.value();
  EXPECT_EQ(m.positions,
            (std::vector<Vec3>{Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)}));
  EXPECT_EQ(m.triangles, (std::vector<Tri>{{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {2, 1, 3}}));
  EXPECT_EQ(m.face_origin, (std::vector<int32_t>{0, 1, 2, 3}));
  EXPECT_EQ(m.input_faces, 4);
}

// Equal values are one vertex however they are written (1, 1.0, 1e0, +1; -0 and 0); values
// that differ in the last bit are two.
TEST(StlRead, WeldsExactlyEqualPositions) {
  auto r = stl(
      "solid w\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
      "endfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex -0 0.0 -0.0\nvertex 1.0 0 0\nvertex 1e0 +1 0\n"
      "endloop\nendfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 1.0000000000000002 0 0\nvertex 0 1 0\n"
      "vertex 0 0 1\nendloop\nendfacet\n"
      "endsolid w\n");
  ASSERT_TRUE(r.ok()) << r.error().message();
  const LoadedMesh& m = r.value();
  EXPECT_EQ(m.triangles, (std::vector<Tri>{{0, 1, 2}, {0, 1, 3}, {4, 2, 5}}));
  ASSERT_EQ(m.positions.size(), 6u);
  EXPECT_EQ(m.positions[4].x(), std::nextafter(1.0, 2.0));
  EXPECT_FALSE(std::signbit(m.positions[0].x())) << "the first appearance, +0, is kept";

  // Binary: -0.0f and 0.0f are one vertex; 0.1f is read as its exact double.
  TriMesh tri({Vec3(-0.0, 0, 0), Vec3(0.1f, 0, 0), Vec3(0, 0.1f, 0), Vec3(0, 0, 0)},
              {{0, 1, 2}, {3, 2, 1}});
  auto b = stl(binary_stl(tri));
  ASSERT_TRUE(b.ok()) << b.error().message();
  EXPECT_EQ(b.value().triangles, (std::vector<Tri>{{0, 1, 2}, {0, 2, 1}}));
  ASSERT_EQ(b.value().positions.size(), 3u);
  EXPECT_EQ(b.value().positions[1].x(), static_cast<double>(0.1f));
}

// The size decides first: a binary file whose header starts with "solid" (as many
// exporters write it) is binary; text that starts with "solid" otherwise is ASCII.
TEST(StlRead, BinaryWithSolidHeaderIsBinary) {
  const TriMesh tetra = tetrahedron();
  const std::string bin = binary_stl(tetra, "solid tetra, from a CAD program");
  ASSERT_EQ(bin.substr(0, 5), "solid");
  auto r = stl(bin);
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().triangles.size(), 4u);
  EXPECT_EQ(r.value().positions.size(), 4u);
  // Even a header that is all text, with no NUL: the size says binary.
  std::string text_header(80, ' ');
  text_header.replace(0, 12, "solid  tetra");
  auto t = stl(binary_stl(tetra, text_header));
  ASSERT_TRUE(t.ok()) << t.error().message();
  EXPECT_EQ(t.value().triangles.size(), 4u);
}

TEST(StlRead, SeveralSolidsCaseCrlfAndTabs) {
  auto r = stl(
      "  solid first part\r\n"
      "\tfacet normal 0 0 1\r\n\t\touter loop\r\n"
      "\t\t\tvertex 0 0 0\r\n\t\t\tvertex 1 0 0\r\n\t\t\tvertex 0 1 0\r\n"
      "\t\tendloop\r\n\tendfacet\r\nendsolid first part\r\n"
      "solid\r\nendsolid\r\n"
      "SOLID SECOND\nFACET NORMAL 0 0 1 OUTER LOOP VERTEX 5 5 5 VERTEX 6 5 5 VERTEX 5 6 5\n"
      "ENDLOOP ENDFACET\nENDSOLID SECOND\n\n");
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().triangles, (std::vector<Tri>{{0, 1, 2}, {3, 4, 5}}));
  EXPECT_EQ(r.value().positions[4], Vec3(6, 5, 5));
  // A solid's name may hold keywords and anything else up to the end of its line.
  auto n = stl(
      "solid facet vertex endsolid 3.5 !\nfacet normal 1 2 3 outer loop vertex 0 0 0 vertex 1 0 "
      "0 vertex 0 1 0 endloop endfacet endsolid anything goes\n");
  ASSERT_TRUE(n.ok()) << n.error().message();
  EXPECT_EQ(n.value().triangles.size(), 1u);
  // Normals that are not finite (some exporters write them for slivers) are ignored too.
  auto nan_normal = stl(
      "solid s\nfacet normal nan -nan inf\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
      "vertex 0 1 0\nendloop\nendfacet\nendsolid s\n");
  ASSERT_TRUE(nan_normal.ok()) << nan_normal.error().message();
}

TEST(StlRead, BytesAfterTheCountedTrianglesAreIgnoredWithAWarning) {
  auto r = stl(binary_stl(tetrahedron()) + std::string(7, '\0'));
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().triangles.size(), 4u);
  ASSERT_EQ(r.value().warnings.size(), 1u);
  EXPECT_EQ(r.value().warnings[0], "7 bytes after the 4 triangles the header counts, ignored");
}

// ------------------------------------------------------------------------------------------
// Malformed files

// A binary tetrahedron (284 bytes) with the float at `offset` replaced by `value`.
std::string binary_tetra_with(size_t offset, float value) {
  std::string b = binary_stl(tetrahedron());
  std::string f;
  put_float(&f, value);
  b.replace(offset, 4, f);
  return b;
}

TEST(StlMalformed, BinaryFilesNameTheByteAndTheProblem) {
  const std::string tetra = binary_stl(tetrahedron());
  ASSERT_EQ(tetra.size(), 284u);
  EXPECT_TRUE(is_invalid(stl(""), "mem.stl: empty file (no STL header)"));
  EXPECT_TRUE(is_invalid(stl(tetra.substr(0, 250)),
                         "mem.stl: byte 80: the header counts 4 triangles, which take 284 bytes "
                         "(84 + 50 per triangle), but the file has 250 bytes (file truncated or "
                         "count wrong)"));
  EXPECT_TRUE(is_invalid(stl(binary_stl(tetrahedron(), "solid x").substr(0, 283)),
                         "the header counts 4 triangles, which take 284 bytes"));
  // A count no file could hold: refused from the size, before anything is allocated.
  std::string huge = tetra.substr(0, 134);
  huge.replace(80, 4, std::string(4, '\xff'));
  EXPECT_TRUE(is_invalid(stl(huge), "the header counts 4294967295 triangles, which take "
                                    "214748364834 bytes (84 + 50 per triangle), but the file "
                                    "has 134 bytes"));
  std::string big = tetra;
  big.replace(80, 4, std::string("\x00\x00\x00\x80", 4));  // 2^31
  EXPECT_TRUE(is_invalid(stl(big), "the header counts 2147483648 triangles"));
  // Triangle 1, vertex 2, y: 84 + 50 + 12 (normal) + 24 + 4.
  EXPECT_TRUE(is_invalid(stl(binary_tetra_with(174, std::nanf(""))),
                         "mem.stl: byte 174: triangle 1 vertex 2: non-finite coordinate y = nan"));
  EXPECT_TRUE(is_invalid(stl(binary_tetra_with(96, -std::numeric_limits<float>::infinity())),
                         "byte 96: triangle 0 vertex 0: non-finite coordinate x = -inf"));
  // The normal is ignored, NaN or not.
  EXPECT_TRUE(stl(binary_tetra_with(84, std::nanf(""))).ok());
  std::string zero = tetra.substr(0, 84);
  zero.replace(80, 4, std::string(4, '\0'));
  EXPECT_TRUE(is_invalid(stl(zero), "the file has no faces (0 vertices)"));
  EXPECT_TRUE(is_invalid(stl("hello\n"), "neither ASCII STL (text that starts with 'solid') nor "
                                         "binary STL (6 bytes, less than the 84 of a binary "
                                         "STL header)"));
  EXPECT_TRUE(is_invalid(stl(std::string("solid\0x", 7)), "neither ASCII STL"));
}

TEST(StlMalformed, AsciiFilesNameTheLineAndTheProblem) {
  const std::string head = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n";
  const std::string tail = "endloop\nendfacet\nendsolid s\n";
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases = {
      {head + "vertex 1 0 0\n" + tail, "line 6: facet 0: the loop has 2 vertices (a facet has 3)"},
      {head + "vertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n" + tail,
       "line 7: facet 0: the loop has more than 3 vertices (a facet has 3)"},
      {head + "vertex 1 0\nvertex 0 1 0\n" + tail,
       "line 6: facet 0: vertex 1: expected a coordinate, found 'vertex'"},
      {head + "vertex 1 nan 0\nvertex 0 1 0\n" + tail,
       "line 5: facet 0: vertex 1: non-finite coordinate 'nan'"},
      {head + "vertex 1 0 -inf\nvertex 0 1 0\n" + tail,
       "line 5: facet 0: vertex 1: non-finite coordinate '-inf'"},
      {head + "vertex 1e999 0 0\nvertex 0 1 0\n" + tail,
       "line 5: facet 0: vertex 1: coordinate '1e999' is out of the range of double"},
      {head + "vertex 1 0 0\nnormal 0 1 0\n" + tail,
       "line 6: facet 0: expected 'vertex' or 'endloop', found 'normal'"},
      {"solid s\nfacet normal 0 0 1\ninner loop\n", "line 3: facet 0: expected 'outer', found "
                                                    "'inner'"},
      {"solid s\nfacet 0 0 1\n", "line 2: facet 0: expected 'normal', found '0'"},
      {"solid s\nfacet normal 0 0\nouter loop\n", "line 3: facet 0: the normal needs 3 numbers"},
      {head + "vertex 1 0 0\nvertex 0 1 0\nendloop\nendsolid s\n",
       "line 8: facet 0: expected 'endfacet', found 'endsolid'"},
      {"solid s\nvertex 0 0 0\n", "line 2: expected 'facet' or 'endsolid', found 'vertex'"},
      {head + "vertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n",
       "line 8: the file ends inside the solid begun on line 1 (no 'endsolid')"},
      {head + "vertex 1 0", "line 5: facet 0: vertex 1 has 2 coordinates, expected 3"},
      {head, "line 4: facet 0: the file ends inside the loop"},
      {"solid s\nfacet normal 0 0 1\nouter",
       "line 3: facet 0: the file ends where 'loop' was expected"},
      {"solid s\nendsolid s\nfacet\n", "line 3: expected 'solid' or the end of the file, "
                                       "found 'facet'"},
      {"solid s\nendsolid s\n", "the file has no faces (0 vertices)"},
      {"solid s\n\xff\xfe\n", "line 2: expected 'facet' or 'endsolid', found '\\xff\\xfe'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_TRUE(is_invalid(stl(c.text), "mem.stl: " + c.message));
  }
}

// Every strict prefix of a valid file is refused, except those of an ASCII file that end in
// its last line, the name after 'endsolid', which is read as far as it goes; no prefix makes
// the reader read past its buffer (ASan checks the exact-size copies).
TEST(StlMalformed, EveryTruncationIsRefused) {
  const std::string bin = binary_stl(tetrahedron(), "solid but binary");
  ASSERT_TRUE(stl(bin).ok());
  for (size_t n = 0; n < bin.size(); ++n) {
    SCOPED_TRACE("binary prefix " + std::to_string(n));
    EXPECT_FALSE(stl(bin.substr(0, n)).ok());
  }
  const std::string text = ascii_stl(tetrahedron(), "tetra");
  const size_t last = text.rfind("endsolid") + std::strlen("endsolid");
  ASSERT_TRUE(stl(text).ok());
  for (size_t n = 0; n < text.size(); ++n) {
    SCOPED_TRACE("ascii prefix " + std::to_string(n));
    auto r = stl(text.substr(0, n));
    EXPECT_EQ(r.ok(), n >= last);
    if (r.ok()) {
      EXPECT_EQ(r.value().triangles.size(), 4u);
    }
  }
}

// ------------------------------------------------------------------------------------------
// Files and the command line

TEST(StlFiles, ReadMeshTakesStlInAnyCase) {
  const fs::path dir = scratch_dir("test_stl", "any_case");
  const TriMesh tetra = tetrahedron();
  write_bytes(dir / "a.stl", binary_stl(tetra));
  write_bytes(dir / "b.STL", ascii_stl(tetra));
  write_bytes(dir / "c.Stl", binary_stl(tetra));
  for (const char* name : {"a.stl", "b.STL", "c.Stl"}) {
    SCOPED_TRACE(name);
    auto r = read_mesh((dir / name).string());
    ASSERT_TRUE(r.ok()) << r.error().message();
    EXPECT_EQ(r.value().triangles.size(), 4u);
  }
  auto missing = read_mesh((dir / "none.stl").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().kind, IoError::Kind::kIo);
  write_bytes(dir / "bad.stl", "solid x\nfacet normal 0 0 0\n");
  EXPECT_TRUE(is_invalid(read_mesh((dir / "bad.stl").string()), (dir / "bad.stl").string() +
                                                                    ": line 2: facet 0: the file "
                                                                    "ends where 'outer' was "
                                                                    "expected"));
}

// Runs the cefm executable with `args` (quoted by the caller) and returns its exit code.
int run_cefm(const std::string& args) {
  const std::string cmd =
      "'" + (fs::path(CEFM_BINARY_DIR) / "cefm").string() + "' " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The collar (three parts that meet at concave creases), float32-exact so that the binary
// STL holds the OFF's numbers: `cefm segment` gives each STL the OFF's labels, triangle for
// triangle (STL keeps the face order).
TEST(StlFiles, SegmentGivesTheLabelsOfTheOff) {
  ASSERT_TRUE(fs::exists(fs::path(CEFM_BINARY_DIR) / "cefm")) << "cefm is not built";
  const TriMesh collar = as_float32(lathe(collar_profile(), 32, 0.1));
  const fs::path dir = scratch_dir("test_stl", "segment");
  test_files::write_off(dir / "collar.off", collar);
  write_bytes(dir / "collar.stl", binary_stl(collar, "solid collar"));
  write_bytes(dir / "collar_ascii.STL", ascii_stl(collar));
  std::map<std::string, std::string> seg;
  for (const char* name : {"collar.off", "collar.stl", "collar_ascii.STL"}) {
    const fs::path out = dir / (std::string(name) + ".seg");
    ASSERT_EQ(run_cefm("segment '" + (dir / name).string() + "' -o '" + out.string() + "'"), 0)
        << name;
    seg[name] = read_text(out);
  }
  const std::string& off_labels = seg["collar.off"];
  std::istringstream lines(off_labels);
  std::set<int> parts;
  int count = 0;
  for (int label = 0; lines >> label; ++count) parts.insert(label);
  EXPECT_EQ(count, collar.num_faces());
  EXPECT_GE(parts.size(), 3u) << "the collar's parts are not found: a weak comparison";
  EXPECT_EQ(seg["collar.stl"], off_labels);
  EXPECT_EQ(seg["collar_ascii.STL"], off_labels);
}

// `cefm batch` over a folder takes its .stl files (any case) beside the other formats.
TEST(StlFiles, BatchOverAFolderTakesStl) {
  ASSERT_TRUE(fs::exists(fs::path(CEFM_BINARY_DIR) / "cefm")) << "cefm is not built";
  const fs::path dir = scratch_dir("test_stl", "batch");
  fs::create_directories(dir / "in" / "sub");
  write_bytes(dir / "in" / "a.stl", binary_stl(tetrahedron()));
  write_bytes(dir / "in" / "sub" / "b.STL", ascii_stl(tetrahedron()));
  test_files::write_off(dir / "in" / "c.off", tetrahedron());
  write_bytes(dir / "in" / "notes.txt", "not a mesh\n");
  ASSERT_EQ(run_cefm("batch --quiet '" + (dir / "in").string() + "' --out-dir '" +
                     (dir / "out").string() + "'"),
            0);
  std::set<std::string> outputs;
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    outputs.insert(e.path().filename().string());
  }
  EXPECT_EQ(outputs, (std::set<std::string>{"a.seg", "b.seg", "c.seg"}));
  EXPECT_EQ(read_text(dir / "out" / "a.seg"), read_text(dir / "out" / "c.seg"));
  EXPECT_EQ(read_text(dir / "out" / "b.seg"), read_text(dir / "out" / "c.seg"));
}

// ------------------------------------------------------------------------------------------
// Real files

// Triangles a binary STL's header counts (bytes 80-83, little-endian).
uint32_t header_count(const std::string& bytes) {
  uint32_t n = 0;
  for (int i = 3; i >= 0; --i) n = n << 8 | static_cast<unsigned char>(bytes[80 + size_t(i)]);
  return n;
}

// The words "facet" of a text, as whitespace separates them.
size_t facet_words(const std::string& text) {
  std::istringstream in(text);
  size_t n = 0;
  for (std::string w; in >> w;) n += w == "facet";
  return n;
}

// Every STL file of assimp-testmodels reads, with the triangle count the file states: a
// binary file's header count, an ASCII file's number of 'facet' keywords. The package's
// binary files are named here; its small ASCII files have the counts read off them by eye.
TEST(StlRealData, AssimpTestModels) {
  const fs::path dir = "/usr/share/assimp/models/STL";
  CEFM_REQUIRE_PATH(dir, "assimp-testmodels (Debian package)");
  const std::set<std::string> binary = {"3DSMaxExport.STL", "Spider_binary.stl", "Wuson.stl"};
  const std::map<std::string, size_t> by_eye = {
      {"triangle.stl", 1}, {"triangle_with_two_solids.stl", 2},
      {"triangle_with_empty_solid.stl", 1}};
  std::map<std::string, size_t> triangles;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    std::string ext = e.path().extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".stl") continue;
    SCOPED_TRACE(name);
    const std::string bytes = read_text(e.path());
    size_t expected = 0;
    if (binary.count(name)) {
      ASSERT_GE(bytes.size(), 84u);
      expected = header_count(bytes);
      EXPECT_EQ(bytes.size(), 84 + 50 * expected);
    } else {
      expected = facet_words(bytes);
    }
    if (by_eye.count(name)) {
      EXPECT_EQ(expected, by_eye.at(name));
    }
    auto r = read_mesh(e.path().string());
    ASSERT_TRUE(r.ok()) << r.error().message();
    const LoadedMesh& m = r.value();
    EXPECT_EQ(m.triangles.size(), expected);
    EXPECT_EQ(m.input_faces, static_cast<int64_t>(expected));
    const auto nv = static_cast<int32_t>(m.positions.size());
    EXPECT_LE(m.positions.size(), 3 * expected);
    for (const Vec3& p : m.positions) EXPECT_TRUE(p.allFinite());
    for (const Tri& t : m.triangles) {
      for (int32_t v : t) EXPECT_TRUE(v >= 0 && v < nv);
    }
    std::set<std::tuple<double, double, double>> distinct;
    for (const Vec3& p : m.positions) distinct.insert({p.x() + 0.0, p.y() + 0.0, p.z() + 0.0});
    EXPECT_EQ(distinct.size(), m.positions.size()) << "positions left unwelded";
    triangles[name] = m.triangles.size();
  }
  EXPECT_EQ(triangles.size(), 8u) << "the package's STL files changed";
  // The two spiders are one model, written twice.
  EXPECT_EQ(triangles["Spider_ascii.stl"], triangles["Spider_binary.stl"]);
  EXPECT_EQ(triangles["triangle_with_two_solids.stl"], 2u);
}

}  // namespace
}  // namespace cefm::io
