// cefm::Mesh: construction from readers and from caller-owned arrays, and its accessors.
#include <cefm/mesh.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>

#include "api/mesh_data.h"

namespace cefm {
namespace detail {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "positions must be packed doubles");
static_assert(sizeof(Tri) == 3 * sizeof(int32_t), "triangles must be packed int32");

Error error_from(const io::IoError& e) {
  return Error(e.kind == io::IoError::Kind::kIo ? Error::Kind::kIo : Error::Kind::kInvalidInput,
               e.message());
}

Mesh make_mesh(std::string name, io::LoadedMesh loaded, std::shared_ptr<const io::GltfScene> gltf) {
  auto data = std::make_shared<MeshData>();
  try {
    data->geometry = TriMesh(std::move(loaded.positions), std::move(loaded.triangles));
  } catch (const MeshError& e) {
    throw Error(Error::Kind::kInvalidInput, name + ": " + e.what());
  }
  data->name = std::move(name);
  data->face_origin = std::move(loaded.face_origin);
  data->input_faces = loaded.input_faces;
  data->warnings = std::move(loaded.warnings);
  data->gltf = std::move(gltf);
  return Mesh(std::move(data));
}

Mesh to_mesh(const TriMesh& geometry, std::string name) {
  auto data = std::make_shared<MeshData>();
  data->name = std::move(name);
  data->geometry = geometry;
  data->face_origin.resize(static_cast<size_t>(geometry.num_faces()));
  for (size_t t = 0; t < data->face_origin.size(); ++t)
    data->face_origin[t] = static_cast<int32_t>(t);
  data->input_faces = geometry.num_faces();
  return Mesh(std::move(data));
}

steps::InputMesh step_input(const Mesh& mesh) {
  const MeshData& data = mesh.data();
  return {data.name, &data.geometry, &data.face_origin, data.input_faces, &data.warnings};
}

}  // namespace detail

namespace {

const std::shared_ptr<const detail::MeshData>& empty_mesh() {
  static const std::shared_ptr<const detail::MeshData> empty =
      std::make_shared<const detail::MeshData>();
  return empty;
}

size_t element_size(DataType type) {
  switch (type) {
    case DataType::kInt8:
    case DataType::kUInt8:
      return 1;
    case DataType::kInt16:
    case DataType::kUInt16:
      return 2;
    case DataType::kFloat32:
    case DataType::kInt32:
    case DataType::kUInt32:
      return 4;
    case DataType::kFloat64:
    case DataType::kInt64:
    case DataType::kUInt64:
      return 8;
  }
  return 0;
}

bool is_float(DataType type) { return type == DataType::kFloat32 || type == DataType::kFloat64; }

// Element (i, j) of `a`, read as `T` (memcpy: views need not be aligned).
template <typename T>
T read_as(const ArrayView& a, int64_t i, int64_t j) {
  const char* p = static_cast<const char*>(a.data) + i * a.row_stride + j * a.col_stride;
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

double coordinate(const ArrayView& a, int64_t i, int64_t j) {
  return a.type == DataType::kFloat32 ? static_cast<double>(read_as<float>(a, i, j))
                                      : read_as<double>(a, i, j);
}

// An index as a signed 64-bit value; unsigned values past INT64_MAX saturate (then fail the
// range check).
int64_t index_value(const ArrayView& a, int64_t i, int64_t j) {
  switch (a.type) {
    case DataType::kInt8:
      return read_as<int8_t>(a, i, j);
    case DataType::kInt16:
      return read_as<int16_t>(a, i, j);
    case DataType::kInt32:
      return read_as<int32_t>(a, i, j);
    case DataType::kInt64:
      return read_as<int64_t>(a, i, j);
    case DataType::kUInt8:
      return read_as<uint8_t>(a, i, j);
    case DataType::kUInt16:
      return read_as<uint16_t>(a, i, j);
    case DataType::kUInt32:
      return read_as<uint32_t>(a, i, j);
    case DataType::kUInt64: {
      const uint64_t v = read_as<uint64_t>(a, i, j);
      return v > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())
                 ? std::numeric_limits<int64_t>::max()
                 : static_cast<int64_t>(v);
    }
    case DataType::kFloat32:
    case DataType::kFloat64:
      break;
  }
  return -1;
}

void check_view(const ArrayView& a, const std::string& name, const char* what, bool floating) {
  auto fail = [&](const std::string& why) {
    throw Error(Error::Kind::kInvalidInput, name + ": " + what + " " + why);
  };
  if (element_size(a.type) == 0) fail("have an unknown element type");
  if (is_float(a.type) != floating) {
    fail(floating ? "must be floating-point numbers" : "must be integers");
  }
  if (a.rows < 0 || a.cols != 3) {
    fail("must be an n x 3 array, not " + std::to_string(a.rows) + " x " + std::to_string(a.cols));
  }
  if (a.rows > 0 && a.data == nullptr) fail("have no data");
  if (a.rows > std::numeric_limits<int32_t>::max()) fail("are too many for cefm (over 2^31 - 1)");
}

}  // namespace

Mesh::Mesh() : data_(empty_mesh()) {}

Mesh::Mesh(std::shared_ptr<const detail::MeshData> data)
    : data_(data ? std::move(data) : empty_mesh()) {}

Mesh::Mesh(const std::vector<std::array<double, 3>>& positions,
           const std::vector<std::array<int32_t, 3>>& triangles, const std::string& name)
    : Mesh(from_arrays(row_major(positions.empty() ? nullptr : positions[0].data(),
                                 static_cast<int64_t>(positions.size()), 3),
                       row_major(triangles.empty() ? nullptr : triangles[0].data(),
                                 static_cast<int64_t>(triangles.size()), 3),
                       name)) {}

Mesh Mesh::from_arrays(const ArrayView& positions, const ArrayView& triangles,
                       const std::string& name) {
  check_view(positions, name, "positions", true);
  check_view(triangles, name, "triangles", false);
  io::LoadedMesh loaded;
  loaded.positions.resize(static_cast<size_t>(positions.rows));
  for (int64_t v = 0; v < positions.rows; ++v) {
    for (int64_t c = 0; c < 3; ++c) {
      loaded.positions[static_cast<size_t>(v)][c] = coordinate(positions, v, c);
    }
  }
  loaded.triangles.resize(static_cast<size_t>(triangles.rows));
  for (int64_t t = 0; t < triangles.rows; ++t) {
    for (int64_t c = 0; c < 3; ++c) {
      const int64_t i = index_value(triangles, t, c);
      if (i < 0 || i >= positions.rows) {
        throw Error(Error::Kind::kInvalidInput,
                    name + ": triangle " + std::to_string(t) + " has vertex index " +
                        std::to_string(i) + " outside [0, " + std::to_string(positions.rows) + ")");
      }
      loaded.triangles[static_cast<size_t>(t)][static_cast<size_t>(c)] = static_cast<int32_t>(i);
    }
  }
  loaded.face_origin.resize(loaded.triangles.size());
  for (size_t t = 0; t < loaded.face_origin.size(); ++t) {
    loaded.face_origin[t] = static_cast<int32_t>(t);
  }
  loaded.input_faces = triangles.rows;
  return detail::make_mesh(name, std::move(loaded));
}

const std::string& Mesh::name() const { return data_->name; }
int64_t Mesh::num_vertices() const { return data_->geometry.num_vertices(); }
int64_t Mesh::num_triangles() const { return data_->geometry.num_faces(); }
int64_t Mesh::num_faces() const { return data_->input_faces; }

std::array<double, 3> Mesh::position(int64_t v) const {
  const Vec3& p = data_->geometry.position(static_cast<int32_t>(v));
  return {p.x(), p.y(), p.z()};
}

std::array<int32_t, 3> Mesh::triangle(int64_t t) const {
  return data_->geometry.triangle(static_cast<int32_t>(t));
}

const double* Mesh::position_data() const {
  return data_->geometry.positions().empty() ? nullptr : data_->geometry.positions()[0].data();
}

const int32_t* Mesh::triangle_data() const {
  return data_->geometry.triangles().empty() ? nullptr : data_->geometry.triangles()[0].data();
}

const std::vector<int32_t>& Mesh::triangle_faces() const { return data_->face_origin; }
const std::vector<std::string>& Mesh::warnings() const { return data_->warnings; }
bool Mesh::has_gltf_scene() const { return data_->gltf != nullptr; }

Mesh read_mesh(const std::string& path) { return read_mesh(path, ReadOptions{}); }

Mesh read_mesh(const std::string& path, const ReadOptions& options) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".gltf" || ext == ".glb") {
    io::GltfReadOptions gltf;
    gltf.allow_external_uris = options.allow_external_uris;
    io::Result<io::GltfScene> scene = io::read_gltf(path, gltf);
    if (!scene) throw detail::error_from(scene.error());
    auto document = std::make_shared<io::GltfScene>(std::move(scene).value());
    io::LoadedMesh loaded = std::move(document->mesh);
    document->mesh = io::LoadedMesh{};
    return detail::make_mesh(path, std::move(loaded), std::move(document));
  }
  io::Result<io::LoadedMesh> loaded = io::read_mesh(path);
  if (!loaded) throw detail::error_from(loaded.error());
  return detail::make_mesh(path, std::move(loaded).value());
}

MeshInfo inspect(const Mesh& mesh) {
  const MeshCheck& c = detail::geometry(mesh).check();
  MeshInfo info;
  info.vertices = c.vertices;
  info.triangles = c.faces;
  info.faces = mesh.num_faces();
  info.edges = c.edges;
  info.components = c.components;
  info.boundary_edges = c.boundary_edges;
  info.non_manifold_edges = c.non_manifold_edges;
  info.non_manifold_vertices = c.non_manifold_vertices;
  info.degenerate_faces = c.degenerate_faces;
  info.duplicate_faces = c.duplicate_faces;
  info.unreferenced_vertices = c.unreferenced_vertices;
  info.euler_characteristic = c.euler_characteristic;
  info.genus = c.genus;
  info.closed = c.closed;
  info.manifold = c.manifold;
  for (int k = 0; k < 3; ++k) {
    info.bbox_min[static_cast<size_t>(k)] = c.bbox.min[k];
    info.bbox_max[static_cast<size_t>(k)] = c.bbox.max[k];
  }
  info.bbox_diagonal = c.bbox.diagonal();
  info.surface_area = c.surface_area;
  return info;
}

}  // namespace cefm
