// Readers and writers: known answers from in-memory files, malformed inputs with the message
// each must give, every truncation of valid files, round trips through the writers, the PSB
// meshes and the assimp test models (when installed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "io/mesh_io.h"
#include "io/palette.h"
#include "io/writers.h"
#include "test_data.h"

namespace cefm::io {
namespace {

namespace fs = std::filesystem;

// Parses a copy of `bytes` in a buffer of exactly that size, so ASan sees any overread.
template <typename Parser>
auto parse_exact(Parser parser, const std::string& bytes) {
  std::vector<char> buf(bytes.begin(), bytes.end());
  return parser(std::string_view(buf.data(), buf.size()), "mem");
}

Result<LoadedMesh> off(const std::string& s) { return parse_exact(parse_off, s); }
Result<LoadedMesh> obj(const std::string& s) { return parse_exact(parse_obj, s); }
Result<LoadedMesh> ply(const std::string& s) { return parse_exact(parse_ply, s); }

template <typename T>
::testing::AssertionResult is_invalid(const Result<T>& r, const std::string& fragment) {
  if (r.ok()) return ::testing::AssertionFailure() << "parsed, expected '" << fragment << "'";
  if (r.error().kind != IoError::Kind::kInvalid) {
    return ::testing::AssertionFailure() << "kind kIo: " << r.error().message();
  }
  if (r.error().reason.empty()) return ::testing::AssertionFailure() << "empty reason";
  if (r.error().message().find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure()
           << "message '" << r.error().message() << "' lacks '" << fragment << "'";
  }
  return ::testing::AssertionSuccess();
}

bool has_warning(const LoadedMesh& m, const std::string& fragment) {
  return std::any_of(m.warnings.begin(), m.warnings.end(),
                     [&](const std::string& w) { return w.find(fragment) != std::string::npos; });
}

// A fresh empty folder under the test temp dir.
std::string temp_dir() {
  std::string tmpl = ::testing::TempDir() + "cefm_io_XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const char* d = ::mkdtemp(buf.data());
  EXPECT_NE(d, nullptr);
  return d ? std::string(d) : std::string();
}

std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// --------------------------------------------------------------------------------------------
// OFF

const char* const kTetraOff =
    "OFF\n"
    "4 4 6\n"
    "0.000 0.000 0.000\n"
    "1.000 0.000 0.000\n"
    "0.000 1.000 0.000\n"
    "0.000 0.000 1.000\n"
    "3 0 2 1\n"
    "3 0 1 3\n"
    "3 0 3 2\n"
    "3 1 2 3\n";

TEST(Off, TetrahedronKnownAnswer) {
  auto r = off(kTetraOff);
  ASSERT_TRUE(r.ok()) << r.error().message();
  const LoadedMesh& m = r.value();
  ASSERT_EQ(m.positions.size(), 4u);
  ASSERT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.input_faces, 4);
  EXPECT_EQ(m.positions[1], Vec3(1, 0, 0));
  EXPECT_EQ(m.positions[3], Vec3(0, 0, 1));
  EXPECT_EQ(m.triangles[0], (Tri{0, 2, 1}));
  EXPECT_EQ(m.triangles[3], (Tri{1, 2, 3}));
  EXPECT_EQ(m.face_origin, (std::vector<int32_t>{0, 1, 2, 3}));
  EXPECT_TRUE(m.warnings.empty());
}

TEST(Off, QuadsAndPolygonsAreFanTriangulatedWithOrigin) {
  auto r =
      off("OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n"
          "4 0 1 2 3\n"
          "3 3 2 4\n");
  ASSERT_TRUE(r.ok()) << r.error().message();
  const LoadedMesh& m = r.value();
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (Tri{3, 2, 4}));
  EXPECT_EQ(m.face_origin, (std::vector<int32_t>{0, 0, 1}));
  EXPECT_EQ(m.input_faces, 2);
  EXPECT_TRUE(has_warning(m, "1 polygons fan-triangulated"));

  auto hex = off("OFF\n6 1 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 2 0\n-1 1 0\n6 0 1 2 3 4 5\n");
  ASSERT_TRUE(hex.ok()) << hex.error().message();
  ASSERT_EQ(hex.value().triangles.size(), 4u);
  EXPECT_EQ(hex.value().triangles[3], (Tri{0, 4, 5}));
  EXPECT_EQ(hex.value().face_origin, (std::vector<int32_t>(4, 0)));
}

TEST(Off, HeaderVariantsCommentsBlankLinesColoursCrlf) {
  // Counts on the keyword line, comments, blank lines, colours after the indices.
  auto a =
      off("# made by hand\n\nOFF 3 1 0   # counts here\n\n0 0 0\n# between\n1 0 0\n"
          "0 1 0\n\n3 0 1 2 255 0 0\n\n");
  ASSERT_TRUE(a.ok()) << a.error().message();
  EXPECT_EQ(a.value().triangles.size(), 1u);
  EXPECT_TRUE(has_warning(a.value(), "colours"));

  // COFF: vertex colours after the coordinates.
  auto c = off("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n");
  ASSERT_TRUE(c.ok()) << c.error().message();
  EXPECT_EQ(c.value().positions[1], Vec3(1, 0, 0));

  // NOFF and CNOFF: normals (and colours) after the coordinates; CRLF line ends.
  auto n = off("NOFF\r\n3 1 0\r\n0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n0 2.5 0 0 0 1\r\n3 0 1 2\r\n");
  ASSERT_TRUE(n.ok()) << n.error().message();
  EXPECT_EQ(n.value().positions[2], Vec3(0, 2.5, 0));
  auto cn = off("CNOFF\n3 1 0\n0 0 0 0 0 1 1 1 1\n1 0 0 0 0 1 1 1 1\n0 1 0 0 0 1 1 1 1\n3 2 1 0\n");
  ASSERT_TRUE(cn.ok()) << cn.error().message();
  EXPECT_EQ(cn.value().triangles[0], (Tri{2, 1, 0}));

  // Exponents, signs; the last line without a newline.
  auto e = off("OFF\n3 1 0\n-1e-3 +2 3.5E2\n1 0 0\n0 1 0\n3 0 1 2");
  ASSERT_TRUE(e.ok()) << e.error().message();
  EXPECT_DOUBLE_EQ(e.value().positions[0].x(), -1e-3);
  EXPECT_DOUBLE_EQ(e.value().positions[0].z(), 350.0);
}

TEST(Off, ErrorsNameTheLine) {
  auto r = off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  ASSERT_TRUE(is_invalid(r, "out of range"));
  EXPECT_EQ(r.error().where, "line 6");
  EXPECT_EQ(r.error().file, "mem");
  auto n = off("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  ASSERT_TRUE(is_invalid(n, "non-finite"));
  EXPECT_EQ(n.error().where, "line 4");
}

// --------------------------------------------------------------------------------------------
// OBJ

TEST(Obj, FaceFormsNegativeIndicesAndIgnoredStatements) {
  auto r =
      obj("# comment\n"
          "mtllib x.mtl\n"
          "o thing\n"
          "v 0 0 0 1\n"  // w ignored
          "v 1 0 0\n"
          "v 1 1 0 0.5 0.5 0.5\n"  // vertex colour ignored
          "v 0 1 0\n"
          "vt 0 0\nvt 1 0\nvt 1 1\n"
          "vn 0 0 1\n"
          "vp 0.5\n"
          "g grp\nusemtl red\ns 1\n"
          "f 1 2 3\n"
          "f 1/1 3/3 4/2\n"
          "f 1//1 2//1 4//1\n"
          "f 2/2/1 3/3/1 4/1/1\n"
          "f -4 -3 -1\n"
          "f -4/-3/-1 -2/-1/-1 -1/-2/-1\n"
          "f 1 2 3 4\n"
          "l 1 2\n"
          "p 3\n");
  ASSERT_TRUE(r.ok()) << r.error().message();
  const LoadedMesh& m = r.value();
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.positions[2], Vec3(1, 1, 0));
  ASSERT_EQ(m.triangles.size(), 8u);
  EXPECT_EQ(m.input_faces, 7);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (Tri{0, 1, 3}));
  EXPECT_EQ(m.triangles[3], (Tri{1, 2, 3}));
  EXPECT_EQ(m.triangles[4], (Tri{0, 1, 3}));  // -4 -3 -1 with 4 vertices
  EXPECT_EQ(m.triangles[5], (Tri{0, 2, 3}));
  EXPECT_EQ(m.triangles[6], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[7], (Tri{0, 2, 3}));
  EXPECT_EQ(m.face_origin, (std::vector<int32_t>{0, 1, 2, 3, 4, 5, 6, 6}));
  EXPECT_TRUE(has_warning(m, "1 polygons fan-triangulated"));
  EXPECT_TRUE(has_warning(m, "2 line, point"));
}

TEST(Obj, NegativeIndicesAreRelativeToVerticesSoFar) {
  // Two triangles, each written right after its own three vertices.
  auto r = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n");
  ASSERT_TRUE(r.ok()) << r.error().message();
  ASSERT_EQ(r.value().triangles.size(), 2u);
  EXPECT_EQ(r.value().triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(r.value().triangles[1], (Tri{3, 4, 5}));
}

// --------------------------------------------------------------------------------------------
// PLY

// Binary PLY bytes in either byte order.
class PlyBytes {
 public:
  explicit PlyBytes(bool big) : big_(big) {}
  template <typename T>
  PlyBytes& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    const uint16_t one = 1;
    unsigned char first = 0;
    std::memcpy(&first, &one, 1);
    const bool host_little = first == 1;
    if (big_ == host_little) std::reverse(b, b + sizeof(T));
    bytes_.append(b, sizeof(T));
    return *this;
  }
  const std::string& str() const { return bytes_; }

 private:
  bool big_;
  std::string bytes_;
};

// A square (two triangles as one quad plus one triangle) with double coordinates, extra
// vertex properties, an element before and one after the faces (with list properties), and
// faces with uchar counts and int indices plus a trailing scalar.
std::string binary_square(bool big) {
  std::string header = std::string("ply\nformat ") +
                       (big ? "binary_big_endian" : "binary_little_endian") +
                       " 1.0\n"
                       "comment made in a test\n"
                       "element material 2\n"
                       "property list uchar float name_codes\n"
                       "property uint8 id\n"
                       "element vertex 5\n"
                       "property float32 nx\n"
                       "property double x\n"
                       "property double y\n"
                       "property uchar red\n"
                       "property double z\n"
                       "property list int ushort neighbours\n"
                       "element face 2\n"
                       "property uchar flags\n"
                       "property list uchar int vertex_indices\n"
                       "property int segment\n"
                       "element edge 1\n"
                       "property int vertex1\n"
                       "property list uint16 uint32 more\n"
                       "end_header\n";
  PlyBytes b(big);
  // material 0: 3 floats, id; material 1: empty list, id.
  b.put<uint8_t>(3).put<float>(1.f).put<float>(2.f).put<float>(3.f).put<uint8_t>(7);
  b.put<uint8_t>(0).put<uint8_t>(8);
  const double xyz[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 2.25, -1e-300}};
  for (int v = 0; v < 5; ++v) {
    b.put<float>(0.f).put<double>(xyz[v][0]).put<double>(xyz[v][1]).put<uint8_t>(200);
    b.put<double>(xyz[v][2]);
    b.put<int32_t>(2).put<uint16_t>(1).put<uint16_t>(2);
  }
  b.put<uint8_t>(1).put<uint8_t>(4).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2);
  b.put<int32_t>(3).put<int32_t>(11);
  b.put<uint8_t>(0).put<uint8_t>(3).put<int32_t>(3).put<int32_t>(2).put<int32_t>(4);
  b.put<int32_t>(12);
  b.put<int32_t>(0).put<uint16_t>(2).put<uint32_t>(1).put<uint32_t>(2);
  return header + b.str();
}

void expect_square(const LoadedMesh& m) {
  ASSERT_EQ(m.positions.size(), 5u);
  EXPECT_EQ(m.positions[2], Vec3(1, 1, 0));
  EXPECT_EQ(m.positions[4], Vec3(0.5, 2.25, -1e-300));
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (Tri{3, 2, 4}));
  EXPECT_EQ(m.face_origin, (std::vector<int32_t>{0, 0, 1}));
  EXPECT_EQ(m.input_faces, 2);
  EXPECT_TRUE(has_warning(m, "1 polygons fan-triangulated"));
  EXPECT_TRUE(has_warning(m, "'material' (2)"));
  EXPECT_TRUE(has_warning(m, "'edge' (1)"));
}

TEST(Ply, BinaryLittleEndianDoublesListsAndSkippedElements) {
  auto r = ply(binary_square(false));
  ASSERT_TRUE(r.ok()) << r.error().message();
  expect_square(r.value());
}

TEST(Ply, BinaryBigEndianDoublesListsAndSkippedElements) {
  auto r = ply(binary_square(true));
  ASSERT_TRUE(r.ok()) << r.error().message();
  expect_square(r.value());
}

TEST(Ply, BinaryIntegerCoordinatesAndVertexIndexName) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty short x\n"
      "property int16 y\nproperty uint z\nelement face 1\n"
      "property list uint8 uint16 vertex_index\nend_header\n";
  PlyBytes b(false);
  b.put<int16_t>(-3).put<int16_t>(0).put<uint32_t>(0);
  b.put<int16_t>(1).put<int16_t>(0).put<uint32_t>(4000000000u);
  b.put<int16_t>(0).put<int16_t>(1).put<uint32_t>(0);
  b.put<uint8_t>(3).put<uint16_t>(0).put<uint16_t>(1).put<uint16_t>(2);
  auto r = ply(header + b.str());
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().positions[0], Vec3(-3, 0, 0));
  EXPECT_EQ(r.value().positions[1], Vec3(1, 0, 4000000000.0));
  EXPECT_EQ(r.value().triangles[0], (Tri{0, 1, 2}));
}

const char* const kAsciiPly =
    "ply\n"
    "format ascii 1.0\n"
    "comment ascii test\n"
    "element vertex 4\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "property uchar red\n"
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "element edge 2\n"
    "property int vertex1\n"
    "property list uchar int rest\n"
    "end_header\n"
    "0 0 0 255\n"
    "1 0 0 255\n"
    "1 1 0 255\n"
    "0 1 0.5 255\n"
    "3 0 1 2\n"
    "4 0 1 2 3\n"
    "0 2 1 2\n"
    "1 0\n";

TEST(Ply, AsciiWithExtraPropertiesAndElements) {
  auto r = ply(kAsciiPly);
  ASSERT_TRUE(r.ok()) << r.error().message();
  const LoadedMesh& m = r.value();
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.positions[3], Vec3(0, 1, 0.5));
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[2], (Tri{0, 2, 3}));
  EXPECT_EQ(m.face_origin, (std::vector<int32_t>{0, 1, 1}));
  EXPECT_TRUE(has_warning(m, "'edge' (2)"));
}

// --------------------------------------------------------------------------------------------
// Malformed inputs: each must be refused with kInvalid and a message naming the problem.

struct Bad {
  const char* what;
  char format;  // 'o' OFF, 'j' OBJ, 'p' PLY
  std::string bytes;
  const char* fragment;
};

std::string le_header(const std::string& elements) {
  return "ply\nformat binary_little_endian 1.0\n" + elements + "end_header\n";
}

const std::string kTriPlyElements =
    "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\n";

std::string tri_body(float bad_coord, uint8_t count, int32_t index) {
  PlyBytes b(false);
  b.put<float>(0.f).put<float>(0.f).put<float>(0.f);
  b.put<float>(1.f).put<float>(bad_coord).put<float>(0.f);
  b.put<float>(0.f).put<float>(1.f).put<float>(0.f);
  b.put<uint8_t>(count);
  for (int k = 0; k < count; ++k) b.put<int32_t>(k == 1 ? index : k);
  return b.str();
}

std::vector<Bad> bad_inputs() {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::string binary_off = "OFF\n3 1 0\n";
  {
    PlyBytes b(false);
    for (int i = 0; i < 9; ++i) b.put<float>(static_cast<float>(i));
    binary_off += b.str() + "3 0 1 2\n";
  }
  return {
      {"empty OFF", 'o', "", "empty file"},
      {"blank OFF", 'o', "\n  \n# only a comment\n", "empty file"},
      {"garbage OFF", 'o', "hello world\n1 2 3\n", "not an OFF file"},
      {"OFF without counts", 'o', "OFF\n", "file ends before the vertex and face counts"},
      {"OFF with one count", 'o', "OFF\n3\n", "found one number"},
      {"OFF count not an integer", 'o', "OFF\n3.5 1 0\n", "expected an integer vertex count"},
      {"OFF 10^12 vertices", 'o', "OFF\n1000000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       "header claims 1000000000000 vertices"},
      {"OFF 10^12 faces", 'o', "OFF\n3 1000000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       "header claims 3 vertices and 1000000000000 faces"},
      {"OFF count beyond int64", 'o', "OFF\n99999999999999999999 1 0\n", "out of range"},
      {"OFF negative vertex count", 'o', "OFF\n-3 1 0\n0 0 0\n", "negative vertex count"},
      {"OFF negative face count", 'o', "OFF\n3 -1 0\n0 0 0\n1 0 0\n0 1 0\n", "negative face count"},
      {"OFF counts lie (more faces)", 'o',
       "OFF\n3 2 0\n0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n"
       "0.000000 1.000000 0.000000\n3 0 1 2\n",
       "file ends after 1 of 2 faces"},
      {"OFF counts lie (more vertices)", 'o',
       "OFF\n4 1 0\n0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n"
       "0.000000 1.000000 0.000000\n",
       "file ends after 3 of 4 vertices"},
      {"OFF NaN coordinate", 'o', "OFF\n3 1 0\n0 0 0\n1 NaN 0\n0 1 0\n3 0 1 2\n",
       "non-finite coordinate"},
      {"OFF inf coordinate", 'o', "OFF\n3 1 0\n0 0 0\n1 0 -inf\n0 1 0\n3 0 1 2\n",
       "non-finite coordinate"},
      {"OFF coordinate overflows double", 'o', "OFF\n3 1 0\n0 0 0\n1e999 0 0\n0 1 0\n3 0 1 2\n",
       "out of the range of double"},
      {"OFF coordinate is a word", 'o', "OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n",
       "expected a coordinate"},
      {"OFF vertex with 2 coordinates", 'o', "OFF\n3 1 0\n0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       "has 2 coordinates"},
      {"OFF index out of range", 'o', "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       "vertex index 3 out of range (3 vertices)"},
      {"OFF negative index", 'o', "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
       "vertex index -1 out of range"},
      {"OFF face with 2 vertices", 'o', "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
       "face 0 has 2 vertices"},
      {"OFF face with 0 vertices", 'o', "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0\n",
       "face 0 has 0 vertices"},
      {"OFF face short of indices", 'o', "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n",
       "lists 3 of 4 vertex indices"},
      {"OFF no faces", 'o', "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"},
      {"OFF BINARY", 'o', "OFF BINARY\n", "binary OFF is not supported"},
      {"OFF text header, binary body", 'o', binary_off, "binary data"},
      {"OFF UTF-16", 'o', std::string("\xff\xfeO\0F\0F\0", 8), "UTF-16"},
      {"OBJ empty", 'j', "", "no faces"},
      {"OBJ garbage", 'j', "\x01\x02garbage\x7f\n", "no faces"},
      {"OBJ face with 2 vertices", 'j', "v 0 0 0\nv 1 0 0\nf 1 2\n", "face has 2 vertices"},
      {"OBJ index 0", 'j', "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "vertex index 0"},
      {"OBJ index out of range", 'j', "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
       "line 4: vertex index 4 out of range (3 vertices)"},
      {"OBJ relative index before the first", 'j', "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n",
       "reaches before the first vertex"},
      {"OBJ vertex with 2 coordinates", 'j', "v 0 0\n", "line 1: vertex has 2 coordinates"},
      {"OBJ NaN coordinate", 'j', "v 0 0 0\nv 0 nan 0\n", "line 2: non-finite coordinate"},
      {"OBJ index is a word", 'j', "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 two 3\n",
       "expected an integer vertex index"},
      {"PLY empty", 'p', "", "empty file"},
      {"PLY garbage", 'p', "\x89PNG\r\n\x1a\n", "not a PLY file"},
      {"PLY no end_header", 'p', "ply\nformat ascii 1.0\nelement vertex 3\n", "end_header"},
      {"PLY unknown format", 'p', "ply\nformat binary_middle_endian 1.0\nend_header\n",
       "unknown PLY format"},
      {"PLY unknown type", 'p',
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
       "unknown property type"},
      {"PLY negative count", 'p', "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n",
       "negative count -3"},
      {"PLY 10^12 vertices", 'p',
       le_header(
           "element vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 1\nproperty list uchar int vertex_indices\n") +
           tri_body(0.f, 3, 1),
       "header claims 1000000000000 vertex"},
      {"PLY no x", 'p',
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\n"
       "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
       "lacks x, y or z"},
      {"PLY no faces element", 'p',
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n0 0 0\n",
       "no 'face' element"},
      {"PLY float indices", 'p',
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
       "property float y\nproperty float z\nelement face 1\n"
       "property list uchar float vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       "integer type"},
      {"PLY binary NaN", 'p', le_header(kTriPlyElements) + tri_body(nan, 3, 1),
       "vertex 1: non-finite coordinate y"},
      {"PLY binary inf", 'p', le_header(kTriPlyElements) + tri_body(inf, 3, 1),
       "non-finite coordinate"},
      {"PLY binary index out of range", 'p', le_header(kTriPlyElements) + tri_body(0.f, 3, 9),
       "vertex index 9 out of range (3 vertices)"},
      {"PLY binary negative index", 'p', le_header(kTriPlyElements) + tri_body(0.f, 3, -2),
       "vertex index -2 out of range"},
      {"PLY binary face with 2 vertices", 'p', le_header(kTriPlyElements) + tri_body(0.f, 2, 1),
       "face 0 has 2 vertices"},
      {"PLY binary list longer than the file", 'p',
       le_header(kTriPlyElements) + tri_body(0.f, 3, 1).substr(0, 36) + std::string("\xff", 1),
       "more than the remaining"},
      {"PLY binary header, text body", 'p',
       le_header(kTriPlyElements) + "0.0 0.0 0.0\n1.0 0.0 0.0\n0.0 1.0 0.0\n3 0 1 2\n", "face 0"},
      {"PLY ascii header, binary body", 'p',
       "ply\nformat ascii 1.0\n" + kTriPlyElements + "end_header\n" + tri_body(0.f, 3, 1),
       "expected a number"},
      {"PLY ascii index out of range", 'p',
       "ply\nformat ascii 1.0\n" + kTriPlyElements + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       "line 13: vertex index 3 out of range"},
      {"PLY ascii truncated", 'p',
       "ply\nformat ascii 1.0\n" + kTriPlyElements + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
       "face 0 vertex index: the file ends here"},
  };
}

TEST(Malformed, EachInputIsRefusedWithItsReason) {
  const auto cases = bad_inputs();
  EXPECT_GE(cases.size(), 20u);
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.what);
    Result<LoadedMesh> r = c.format == 'o'   ? off(c.bytes)
                           : c.format == 'j' ? obj(c.bytes)
                                             : ply(c.bytes);
    EXPECT_TRUE(is_invalid(r, c.fragment));
  }
}

TEST(Malformed, BinaryPositionsAreByteOffsetsAsciiAreLines) {
  auto b = ply(le_header(kTriPlyElements) + tri_body(0.f, 3, 9));
  ASSERT_FALSE(b.ok());
  const size_t header = le_header(kTriPlyElements).size();
  // The offending index is the second of face 0: after 36 bytes of vertices, 1 count, 4 index.
  EXPECT_EQ(b.error().where, "byte " + std::to_string(header + 36 + 1 + 4));
  auto a = ply("ply\nformat ascii 1.0\n" + kTriPlyElements + "end_header\n0 0 0\n1 inf 0\n");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().where.rfind("line ", 0), 0u) << a.error().where;
}

TEST(Malformed, HugeCountsInATinyFileFailBeforeAllocating) {
  // 10^9 vertices would need 24 GB; the check against the 100-byte file must come first.
  std::string o = "OFF\n1000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  o.resize(100, '\n');
  EXPECT_TRUE(is_invalid(off(o), "header claims 1000000000 vertices"));
  std::string p = le_header(
      "element vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\n");
  p.resize(p.size() + 100, '\0');  // 100 bytes of data
  EXPECT_TRUE(is_invalid(ply(p), "header claims 1000000000 vertex"));
  std::string f = le_header(kTriPlyElements.substr(0, kTriPlyElements.find("element face")) +
                            "element face 1000000000\nproperty list uchar int vertex_indices\n");
  f += tri_body(0.f, 3, 1);
  EXPECT_TRUE(is_invalid(ply(f), "1000000000 face"));
}

// Every strict prefix of a valid file (beyond its final newline) is refused, and no parser
// reads past the end of its buffer (ASan checks the exact-size copies).
TEST(Malformed, EveryTruncationIsRefused) {
  const std::string o = kTetraOff;
  for (size_t n = 0; n + 1 < o.size(); ++n) {
    SCOPED_TRACE("OFF prefix " + std::to_string(n));
    auto r = off(o.substr(0, n));
    EXPECT_FALSE(r.ok());
    if (!r.ok()) {
      EXPECT_FALSE(r.error().reason.empty());
    }
  }
  const std::string a = kAsciiPly;
  for (size_t n = 0; n + 1 < a.size(); ++n) {
    SCOPED_TRACE("ascii PLY prefix " + std::to_string(n));
    EXPECT_FALSE(ply(a.substr(0, n)).ok());
  }
  for (bool big : {false, true}) {
    const std::string b = binary_square(big);
    ASSERT_TRUE(ply(b).ok());
    for (size_t n = 0; n < b.size(); ++n) {
      SCOPED_TRACE("binary PLY prefix " + std::to_string(n));
      auto r = ply(b.substr(0, n));
      EXPECT_FALSE(r.ok());
      if (!r.ok()) {
        EXPECT_EQ(r.error().kind, IoError::Kind::kInvalid);
      }
    }
  }
}

// --------------------------------------------------------------------------------------------
// .seg

TEST(Seg, ParsesLabelsAndToleratesTrailingBlankLines) {
  auto r = parse_seg("0\n1\n1\n 2 \r\n\n\n", "s");
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value(), (std::vector<int32_t>{0, 1, 1, 2}));
  EXPECT_TRUE(parse_seg("3\n4", "s", 2).ok());
  EXPECT_TRUE(parse_seg("", "s", 0).ok());
}

TEST(Seg, RefusesMalformedLabels) {
  EXPECT_TRUE(is_invalid(parse_seg("0\n1\n", "s", 3), "2 labels for a mesh of 3 faces"));
  EXPECT_TRUE(is_invalid(parse_seg("0\n-1\n", "s"), "line 2: negative label -1"));
  EXPECT_TRUE(is_invalid(parse_seg("0\n1 2\n", "s"), "line 2: expected one integer label"));
  EXPECT_TRUE(is_invalid(parse_seg("0\nx\n", "s"), "line 2: expected an integer label"));
  EXPECT_TRUE(is_invalid(parse_seg("0\n1.5\n", "s"), "line 2"));
  EXPECT_TRUE(is_invalid(parse_seg("0\n\n1\n", "s"), "line 2: blank line between labels"));
  EXPECT_TRUE(is_invalid(parse_seg("99999999999\n", "s"), "too large"));
}

TEST(Seg, WriteThenReadRoundTrips) {
  const std::string dir = temp_dir();
  const std::vector<int32_t> labels = {0, 3, 3, 1, 2, 0, 17, 123456};
  const std::string path = dir + "/m.seg";
  ASSERT_TRUE(write_seg(path, labels).ok());
  EXPECT_EQ(slurp(path), "0\n3\n3\n1\n2\n0\n17\n123456\n");
  auto back = read_seg(path, static_cast<int64_t>(labels.size()));
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(back.value(), labels);
  EXPECT_EQ(format_seg({}), "");
  fs::remove_all(dir);
}

// --------------------------------------------------------------------------------------------
// Files and writers

TEST(Files, MissingFileIsAnIoErrorNamingTheFile) {
  const std::string path = "/nonexistent-cefm-folder/mesh.off";
  auto r = read_mesh(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, IoError::Kind::kIo);
  EXPECT_EQ(r.error().file, path);
  EXPECT_NE(r.error().message().find("cannot open: No such file or directory"), std::string::npos)
      << r.error().message();
  auto s = read_seg("/nonexistent-cefm-folder/x.seg");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, IoError::Kind::kIo);
  auto d = read_file("/");
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().kind, IoError::Kind::kIo);
}

// A path whose extension names no format: missing, it is a missing file (kIo) like any
// other; present, the message names what it lacks and the formats cefm reads.
TEST(Files, UnknownExtensionNamesTheRealProblem) {
  for (const char* name : {"/nonexistent-cefm-folder/mesh", "/nonexistent-cefm-folder/mesh.xyz",
                           "/nonexistent-cefm-folder/mesh.", "/nonexistent-cefm-folder/m.stl"}) {
    SCOPED_TRACE(name);
    auto r = read_mesh(name);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().kind, IoError::Kind::kIo);
    EXPECT_EQ(r.error().message(),
              std::string(name) + ": cannot open: No such file or directory");
  }
  const std::string dir = temp_dir();
  const std::string formats = ": cefm reads .off, .obj, .ply, .stl, .gltf and .glb";
  for (const char* name : {"mesh", "mesh.", "mesh.xyz", "mesh.OFF.Bak", "off"}) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    ASSERT_TRUE(write_file_atomic(path, kTetraOff).ok());
    const std::string ext = fs::path(path).extension().string();
    const std::string expected =
        ext.size() <= 1 ? path + ": no file extension to choose the format by" + formats
                        : path + ": unknown mesh format '" + ext + "'" + formats;
    auto r = read_mesh(path);
    EXPECT_TRUE(is_invalid(r, expected));
    if (!r.ok()) {
      EXPECT_EQ(r.error().message(), expected);
    }
  }
  fs::remove_all(dir);
}

TEST(Files, ReadMeshChoosesTheFormatByExtension) {
  const std::string dir = temp_dir();
  ASSERT_TRUE(write_file_atomic(dir + "/t.OFF", kTetraOff).ok());
  ASSERT_TRUE(write_file_atomic(dir + "/t.Ply", kAsciiPly).ok());
  ASSERT_TRUE(write_file_atomic(dir + "/t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").ok());
  auto a = read_mesh(dir + "/t.OFF");
  auto b = read_mesh(dir + "/t.Ply");
  auto c = read_mesh(dir + "/t.obj");
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a.value().triangles.size(), 4u);
  EXPECT_EQ(b.value().triangles.size(), 3u);
  EXPECT_EQ(c.value().triangles.size(), 1u);
  fs::remove_all(dir);
}

TEST(Files, AtomicWriteReplacesAndLeavesNoTemporaryFile) {
  const std::string dir = temp_dir();
  const std::string path = dir + "/out.txt";
  ASSERT_TRUE(write_file_atomic(path, "first version, longer").ok());
  ASSERT_TRUE(write_file_atomic(path, "second").ok());
  EXPECT_EQ(slurp(path), "second");
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"out.txt"}));
  // Writing into a missing folder fails with kIo and creates nothing.
  auto bad = write_file_atomic(dir + "/missing/out.txt", "x");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().kind, IoError::Kind::kIo);
  EXPECT_FALSE(bad.error().reason.empty());
  // Renaming over a folder fails; the temporary file is removed.
  fs::create_directory(dir + "/adir");
  auto over_dir = write_file_atomic(dir + "/adir", "x");
  ASSERT_FALSE(over_dir.ok());
  EXPECT_EQ(over_dir.error().kind, IoError::Kind::kIo);
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"adir", "out.txt"}));
  fs::remove_all(dir);
}

struct Labelled {
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  std::vector<int32_t> labels;
};

// A two-part strip of unit squares with coordinates that need all 17 digits.
Labelled labelled_strip() {
  Labelled s;
  for (int i = 0; i <= 4; ++i) {
    s.positions.emplace_back(i / 3.0, 0.1 * i, -1e-17 * i);
    s.positions.emplace_back(i / 3.0, 1.0 + 1.0 / 7.0, 1e300 / (i + 1));
  }
  for (int i = 0; i < 4; ++i) {
    const int32_t a = 2 * i, b = 2 * i + 1, c = 2 * i + 2, d = 2 * i + 3;
    s.triangles.push_back({a, c, b});
    s.triangles.push_back({b, c, d});
    s.labels.push_back(i < 2 ? 5 : 0);
    s.labels.push_back(i < 2 ? 5 : 21);
  }
  return s;
}

TEST(Writers, SegmentedPlyRoundTripsGeometryAndCarriesLabels) {
  const Labelled s = labelled_strip();
  const std::string dir = temp_dir();
  const std::string path = dir + "/seg.ply";
  ASSERT_TRUE(write_ply_segmented(path, s.positions, s.triangles, s.labels).ok());
  auto r = read_mesh(path);
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().positions, s.positions);  // bit-exact doubles
  EXPECT_EQ(r.value().triangles, s.triangles);
  EXPECT_TRUE(r.value().warnings.empty());
  // The face records: count, 3 indices, rgb, segment (little endian).
  const std::string bytes = slurp(path);
  const std::string end = "end_header\n";
  const size_t body = bytes.find(end) + end.size();
  ASSERT_NE(bytes.find("property int segment\n"), std::string::npos);
  ASSERT_EQ(bytes.size(), body + s.positions.size() * 24 + s.triangles.size() * 20);
  for (size_t f = 0; f < s.triangles.size(); ++f) {
    const size_t at = body + s.positions.size() * 24 + f * 20;
    const auto rgb = part_color(s.labels[f]);
    EXPECT_EQ(static_cast<uint8_t>(bytes[at]), 3);
    EXPECT_EQ(static_cast<uint8_t>(bytes[at + 13]), rgb[0]);
    EXPECT_EQ(static_cast<uint8_t>(bytes[at + 14]), rgb[1]);
    EXPECT_EQ(static_cast<uint8_t>(bytes[at + 15]), rgb[2]);
    const auto* u = reinterpret_cast<const unsigned char*>(bytes.data() + at + 16);
    const int32_t label = static_cast<int32_t>(u[0] | (u[1] << 8) | (u[2] << 16) |
                                               (static_cast<uint32_t>(u[3]) << 24));
    EXPECT_EQ(label, s.labels[f]);
  }
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"seg.ply"}));
  fs::remove_all(dir);
}

TEST(Writers, SegmentedObjHasOneGroupAndMaterialPerPart) {
  const Labelled s = labelled_strip();
  const std::string dir = temp_dir();
  const std::string path = dir + "/seg.obj";
  ASSERT_TRUE(write_obj_segmented(path, s.positions, s.triangles, s.labels).ok());
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"seg.mtl", "seg.obj"}));
  const std::string text = slurp(path);
  EXPECT_NE(text.find("mtllib seg.mtl\n"), std::string::npos);
  for (int k : {0, 5, 21}) {
    const std::string part = "part_" + std::to_string(k);
    EXPECT_NE(text.find("g " + part + "\nusemtl " + part + "\n"), std::string::npos) << part;
  }
  EXPECT_LT(text.find("g part_0\n"), text.find("g part_5\n"));
  EXPECT_LT(text.find("g part_5\n"), text.find("g part_21\n"));
  const std::string mtl = slurp(dir + "/seg.mtl");
  EXPECT_NE(mtl.find("newmtl part_21\nKd "), std::string::npos);
  EXPECT_EQ(mtl.find("newmtl part_1\n"), std::string::npos);

  auto r = read_mesh(path);
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r.value().positions, s.positions);  // shortest round-trip text
  // Faces are grouped by part; as a set they are the input's.
  std::multiset<Tri> in(s.triangles.begin(), s.triangles.end());
  std::multiset<Tri> out(r.value().triangles.begin(), r.value().triangles.end());
  EXPECT_EQ(in, out);
  fs::remove_all(dir);
}

TEST(Writers, MismatchedLabelsAreRefused) {
  const Labelled s = labelled_strip();
  const std::string dir = temp_dir();
  std::vector<int32_t> short_labels(s.labels.begin(), s.labels.end() - 1);
  EXPECT_TRUE(
      is_invalid(write_ply_segmented(dir + "/a.ply", s.positions, s.triangles, short_labels),
                 "7 labels for 8 triangles"));
  std::vector<Tri> bad = s.triangles;
  bad[3][1] = 99;
  EXPECT_TRUE(is_invalid(write_obj_segmented(dir + "/a.obj", s.positions, bad, s.labels),
                         "vertex index 99 out of range"));
  EXPECT_THROW(format_ply_segmented(s.positions, bad, s.labels), std::invalid_argument);
  EXPECT_TRUE(list_dir(dir).empty());
  fs::remove_all(dir);
}

TEST(Palette, DeterministicAndDistinct) {
  std::set<std::array<uint8_t, 3>> seen;
  for (int32_t k = 0; k < 100; ++k) {
    EXPECT_EQ(part_color(k), part_color(k));
    EXPECT_TRUE(seen.insert(part_color(k)).second) << "label " << k << " repeats a colour";
  }
  // The hand-picked colours differ clearly (sum of channel differences).
  for (int32_t a = 0; a < 20; ++a) {
    for (int32_t b = a + 1; b < 20; ++b) {
      const auto x = part_color(a), y = part_color(b);
      int d = 0;
      for (int c = 0; c < 3; ++c) d += std::abs(int(x[c]) - int(y[c]));
      EXPECT_GE(d, 60) << a << " vs " << b;
    }
  }
  EXPECT_EQ(part_color(-1), (std::array<uint8_t, 3>{128, 128, 128}));
}

// --------------------------------------------------------------------------------------------
// Real data

TEST(RealData, AllPsbMeshesMatchTheirSegmentations) {
  const std::string dir = std::string(CEFM_DATA_DIR) + "/psb";
  CEFM_REQUIRE_DATA("psb/off");
  int loaded = 0;
  for (const auto& e : fs::directory_iterator(dir + "/off")) {
    if (e.path().extension() != ".off") continue;
    const std::string id = e.path().stem().string();
    SCOPED_TRACE(id);
    auto m = read_mesh(e.path().string());
    ASSERT_TRUE(m.ok()) << m.error().message();
    EXPECT_EQ(m.value().input_faces, static_cast<int64_t>(m.value().triangles.size()));
    auto seg = read_seg(dir + "/seg/" + id + "/" + id + "_0.seg", m.value().input_faces);
    ASSERT_TRUE(seg.ok()) << seg.error().message();
    EXPECT_EQ(seg.value().size(), m.value().triangles.size());
    if (id == "1") {
      EXPECT_EQ(m.value().triangles.size(), 9408u);
    }
    ++loaded;
  }
  EXPECT_EQ(loaded, 76);
}

// Every OFF, OBJ and PLY file of assimp-testmodels is read, except those listed here, which
// are refused as invalid with the reason given (the counts follow from the files present).
TEST(RealData, AssimpTestModelsLoadOrAreRefusedCleanly) {
  const fs::path dir = "/usr/share/assimp/models";
  CEFM_REQUIRE_PATH(dir, "assimp-testmodels (Debian package)");
  const std::map<std::string, std::string> refused_as = {
      {"OBJ/box_UTF16BE.obj", "UTF-16 text is not supported"},
      {"OBJ/number_formats.obj", "line 11: expected a coordinate, found '3.1+e2'"},
      {"OBJ/point_cloud.obj", "the file has no faces (3 vertices)"},
      {"OBJ/testline.obj", "the file has no faces (8 vertices)"},
      {"OBJ/testpoints.obj", "the file has no faces (8 vertices)"},
      {"OFF/invalid.off", "line 6: face 0 has 0 vertices"},
      {"PLY/issue623.ply", "no 'face' element"},
      {"PLY/points.ply", "no 'face' element"},
      {"PLY/pond.0.ply", "no 'face' element"},
      {"invalid/OutOfMemory.off", "header claims 353535235358 vertices"},
      {"invalid/empty.obj", "the file has no faces (0 vertices)"},
      {"invalid/empty.off", "empty file (no OFF header)"},
      {"invalid/empty.ply", "empty file (no PLY header)"},
      {"invalid/malformed.obj", "line 28: vertex index 0 (OBJ counts from 1)"},
      {"invalid/malformed2.obj", "line 23: face has 0 vertices"},
  };
  int files = 0, loaded = 0;
  std::set<std::string> refused;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (ext != ".off" && ext != ".obj" && ext != ".ply") continue;
    ++files;
    const std::string name = e.path().lexically_relative(dir).string();
    SCOPED_TRACE(name);
    auto r = read_mesh(e.path().string());
    const auto expected = refused_as.find(name);
    if (!r.ok()) {
      refused.insert(name);
      EXPECT_EQ(r.error().kind, IoError::Kind::kInvalid);
      if (expected == refused_as.end()) {
        ADD_FAILURE() << "refused: " << r.error().message();
      } else {
        EXPECT_NE(r.error().message().find(expected->second), std::string::npos)
            << r.error().message();
      }
      continue;
    }
    EXPECT_EQ(expected, refused_as.end()) << "read, though it should be refused";
    ++loaded;
    const LoadedMesh& m = r.value();
    EXPECT_GT(m.triangles.size(), 0u);
    const auto nv = static_cast<int32_t>(m.positions.size());
    for (const Vec3& p : m.positions) EXPECT_TRUE(p.allFinite());
    for (const Tri& t : m.triangles) {
      for (int32_t v : t) EXPECT_TRUE(v >= 0 && v < nv);
    }
    ASSERT_EQ(m.face_origin.size(), m.triangles.size());
    for (int32_t o : m.face_origin) EXPECT_TRUE(o >= 0 && o < m.input_faces);
  }
  std::cout << "assimp models: " << loaded << " loaded, " << refused.size() << " refused\n";
  RecordProperty("loaded", loaded);
  RecordProperty("refused", static_cast<int>(refused.size()));
  std::set<std::string> listed;  // those of the package's files that are here
  for (const auto& [name, reason] : refused_as) {
    if (fs::exists(dir / name)) listed.insert(name);
  }
  EXPECT_EQ(refused, listed);
  EXPECT_EQ(loaded, files - static_cast<int>(listed.size()));
}

}  // namespace
}  // namespace cefm::io
