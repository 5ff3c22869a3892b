// cefm::Mesh: a triangle mesh as a file gave it or as a caller's arrays hold it.
//
// A Mesh is read-only and cheap to copy (copies share one validated set of arrays). It holds
// vertex positions (#V x 3, double) and triangles (#T x 3, 0-based vertex indices), and
// remembers how the input counted its faces: OFF, OBJ and PLY polygons are fan-triangulated
// and `triangle_faces()[t]` names the input face triangle t came from, so labels can be
// written one per input face, as the PSB `.seg` format wants. A mesh read from glTF also
// keeps its document, so a labelled `.glb` keeps the input's scene, materials and animations.
//
// Construction validates: non-finite coordinates, indices out of range or negative, and
// arrays of the wrong shape throw cefm::Error (Kind::kInvalidInput) naming the problem.
// Everything else (open surfaces, non-manifold edges, degenerate or duplicate faces) is
// accepted and repaired for segmentation, each repair reported as a warning.
#pragma once

#include <cefm/error.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cefm {

namespace detail {
struct MeshData;
}

// The element type of an array a caller owns.
enum class DataType {
  kFloat32,
  kFloat64,
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUInt8,
  kUInt16,
  kUInt32,
  kUInt64
};

// A read-only 2-D array in the caller's memory: element (i, j) is the `type` value at
// `data + i * row_stride + j * col_stride` bytes. This covers C order (numpy's default),
// Fortran order (Eigen's default) and views with any strides, positive or negative.
struct ArrayView {
  const void* data = nullptr;
  DataType type = DataType::kFloat64;
  int64_t rows = 0, cols = 0;
  int64_t row_stride = 0, col_stride = 0;  // in bytes
};

// The DataType of a C++ arithmetic type (float, double, and the fixed-width integers).
template <typename T>
constexpr DataType data_type_of() {
  static_assert(sizeof(T) == 0, "cefm: no DataType for this element type");
  return DataType::kFloat64;
}
template <>
constexpr DataType data_type_of<float>() {
  return DataType::kFloat32;
}
template <>
constexpr DataType data_type_of<double>() {
  return DataType::kFloat64;
}
template <>
constexpr DataType data_type_of<int8_t>() {
  return DataType::kInt8;
}
template <>
constexpr DataType data_type_of<int16_t>() {
  return DataType::kInt16;
}
template <>
constexpr DataType data_type_of<int32_t>() {
  return DataType::kInt32;
}
template <>
constexpr DataType data_type_of<int64_t>() {
  return DataType::kInt64;
}
template <>
constexpr DataType data_type_of<uint8_t>() {
  return DataType::kUInt8;
}
template <>
constexpr DataType data_type_of<uint16_t>() {
  return DataType::kUInt16;
}
template <>
constexpr DataType data_type_of<uint32_t>() {
  return DataType::kUInt32;
}
template <>
constexpr DataType data_type_of<uint64_t>() {
  return DataType::kUInt64;
}

// Views of a contiguous rows x cols array, row-major (C) or column-major (Fortran, Eigen).
template <typename T>
ArrayView row_major(const T* data, int64_t rows, int64_t cols) {
  return {data,
          data_type_of<T>(),
          rows,
          cols,
          static_cast<int64_t>(sizeof(T)) * cols,
          static_cast<int64_t>(sizeof(T))};
}
template <typename T>
ArrayView col_major(const T* data, int64_t rows, int64_t cols) {
  return {data,
          data_type_of<T>(),
          rows,
          cols,
          static_cast<int64_t>(sizeof(T)),
          static_cast<int64_t>(sizeof(T)) * rows};
}

class Mesh {
 public:
  // No vertices and no faces.
  Mesh();
  // Copies positions and triangles; `name` is used in messages and in the JSON record.
  Mesh(const std::vector<std::array<double, 3>>& positions,
       const std::vector<std::array<int32_t, 3>>& triangles, const std::string& name = "mesh");
  // Copies a #V x 3 array of coordinates (any floating-point type; float32 values are taken
  // exactly) and a #T x 3 array of vertex indices (any integer type; every index must lie in
  // [0, #V)). Throws cefm::Error (kInvalidInput) for other shapes or types, a null pointer
  // with rows > 0, non-finite coordinates, or an index out of range, naming the first bad one.
  static Mesh from_arrays(const ArrayView& positions, const ArrayView& triangles,
                          const std::string& name = "mesh");

  const std::string& name() const;  // the file's path, or the name given
  int64_t num_vertices() const;
  int64_t num_triangles() const;
  // Faces as the input counts them: polygons for OFF, OBJ and PLY, else the triangles.
  int64_t num_faces() const;

  std::array<double, 3> position(int64_t v) const;
  std::array<int32_t, 3> triangle(int64_t t) const;
  // The arrays themselves, row-major: #V x 3 doubles and #T x 3 int32, valid while any copy
  // of this mesh lives.
  const double* position_data() const;
  const int32_t* triangle_data() const;
  // Per triangle, the input face (0..num_faces()-1) it came from.
  const std::vector<int32_t>& triangle_faces() const;
  // What the reader skipped or changed (e.g. "skipped 3 line primitives"); empty for arrays.
  const std::vector<std::string>& warnings() const;
  // True when read from .gltf or .glb: writing .glb or .gltf then keeps the input's scene.
  bool has_gltf_scene() const;

  // For cefm's own code: the data behind the mesh.
  explicit Mesh(std::shared_ptr<const detail::MeshData> data);
  const detail::MeshData& data() const { return *data_; }

 private:
  std::shared_ptr<const detail::MeshData> data_;
};

// How read_mesh treats what a file refers to.
struct ReadOptions {
  // glTF buffers and images normally resolve only to relative paths inside the asset's own
  // folder (after percent-decoding and following symbolic links) or to data URIs; absolute
  // paths, `..` leading out, links leading out, `file:` and every other scheme are refused
  // with kInvalidInput naming the URI, and no file outside the folder is opened. True lifts
  // the folder rule for trusted assets (absolute paths and `file:` URIs then name local
  // files); nothing is ever fetched from a network. Data URIs are checked either way.
  bool allow_external_uris = false;
};

// Reads OFF (also COFF, NOFF), OBJ, PLY (ASCII and binary), STL (binary and ASCII), glTF
// (.gltf with its buffers) and GLB, chosen by the extension (any case). glTF scenes are read
// with their node transforms, every triangle primitive in world space. STL is binary when
// the file is 84 + 50 * (the header's triangle count) bytes long, else ASCII when it starts
// with `solid` (one or more solid blocks); its facets are the triangles, in file order,
// with identical positions (exactly equal values) welded into one vertex in order of first
// appearance; facet normals are ignored (cefm orients the surface itself).
// Throws cefm::Error: kIo when the file does not exist or cannot be read, kInvalidInput when
// it is malformed or unsupported, or has no known extension (the message names the file, the
// position in it and the problem). An OFF, OBJ, PLY or STL file with no faces is refused
// (kInvalidInput); a glTF scene without triangles is read (0 triangles) and segment()
// refuses it.
Mesh read_mesh(const std::string& path);
Mesh read_mesh(const std::string& path, const ReadOptions& options);

// What a mesh is made of, as `cefm info` reports it. Counts refer to the mesh as given.
struct MeshInfo {
  int64_t vertices = 0;
  int64_t triangles = 0;
  int64_t faces = 0;                  // as the input counts them (num_faces())
  int64_t edges = 0;                  // unique undirected edges
  int64_t components = 0;             // connected over shared edges
  int64_t boundary_edges = 0;         // used by one triangle
  int64_t non_manifold_edges = 0;     // used by more than two
  int64_t non_manifold_vertices = 0;  // triangles around it form more than one fan
  int64_t degenerate_faces = 0;       // repeated index or zero area
  int64_t duplicate_faces = 0;        // same vertex set as an earlier triangle
  int64_t unreferenced_vertices = 0;
  int64_t euler_characteristic = 0;  // V - E + F over referenced vertices
  int64_t genus = -1;                // -1 when open or non-manifold
  bool closed = false;
  bool manifold = false;
  std::array<double, 3> bbox_min{{0, 0, 0}}, bbox_max{{0, 0, 0}};
  double bbox_diagonal = 0.0;
  double surface_area = 0.0;
};
MeshInfo inspect(const Mesh& mesh);

// MeshInfo's fields by name, as the Python package's inspect() gives them: f(name, value)
// once per field, in order (bbox_min and bbox_max as std::array<double, 3>).
template <typename F>
void for_each_field(const MeshInfo& i, F&& f) {
  f("vertices", i.vertices);
  f("triangles", i.triangles);
  f("faces", i.faces);
  f("edges", i.edges);
  f("components", i.components);
  f("boundary_edges", i.boundary_edges);
  f("non_manifold_edges", i.non_manifold_edges);
  f("non_manifold_vertices", i.non_manifold_vertices);
  f("degenerate_faces", i.degenerate_faces);
  f("duplicate_faces", i.duplicate_faces);
  f("unreferenced_vertices", i.unreferenced_vertices);
  f("euler_characteristic", i.euler_characteristic);
  f("genus", i.genus);
  f("closed", i.closed);
  f("manifold", i.manifold);
  f("bbox_min", i.bbox_min);
  f("bbox_max", i.bbox_max);
  f("bbox_diagonal", i.bbox_diagonal);
  f("surface_area", i.surface_area);
}

}  // namespace cefm
