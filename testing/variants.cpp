// Changed versions of a mesh that keep its shape (testing/variants.h).
#include "testing/variants.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <unordered_map>
#include <utility>

namespace cefm {
namespace {

std::vector<int32_t> identity(int32_t n) {
  std::vector<int32_t> out(static_cast<size_t>(n));
  std::iota(out.begin(), out.end(), 0);
  return out;
}

}  // namespace

Variant with_noise(const TriMesh& mesh, double fraction, uint64_t seed) {
  const double sigma = fraction * mesh.check().bbox.diagonal();
  std::mt19937_64 random(seed);
  std::normal_distribution<double> gauss(0.0, sigma);
  std::vector<Vec3> p = mesh.positions();
  for (Vec3& x : p) {
    for (int k = 0; k < 3; ++k) x[k] += gauss(random);
  }
  return {TriMesh(std::move(p), mesh.triangles()), identity(mesh.num_faces())};
}

Variant subdivided(const TriMesh& mesh) {
  std::vector<Vec3> positions = mesh.positions();
  std::vector<Tri> triangles;
  triangles.reserve(4 * static_cast<size_t>(mesh.num_faces()));
  std::unordered_map<uint64_t, int32_t> midpoints;
  midpoints.reserve(3 * static_cast<size_t>(mesh.num_faces()) / 2 + 16);
  auto midpoint = [&](int32_t a, int32_t b) {
    const uint64_t key =
        (static_cast<uint64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
    auto [it, inserted] = midpoints.try_emplace(key, static_cast<int32_t>(positions.size()));
    if (inserted) positions.push_back(0.5 * (mesh.position(a) + mesh.position(b)));
    return it->second;
  };
  std::vector<int32_t> origin;
  origin.reserve(4 * static_cast<size_t>(mesh.num_faces()));
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Tri& t = mesh.triangle(f);
    const int32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    triangles.push_back({t[0], ab, ca});
    triangles.push_back({ab, t[1], bc});
    triangles.push_back({ca, bc, t[2]});
    triangles.push_back({ab, bc, ca});
    origin.insert(origin.end(), 4, f);
  }
  return {TriMesh(std::move(positions), std::move(triangles)), std::move(origin)};
}

Variant reversed(const TriMesh& mesh) {
  std::vector<Tri> t = mesh.triangles();
  for (Tri& x : t) std::swap(x[0], x[2]);
  return {TriMesh(mesh.positions(), std::move(t)), identity(mesh.num_faces())};
}

Variant copies(const TriMesh& mesh, int n) {
  const BoundingBox& box = mesh.check().bbox;
  const double step = 1.5 * (box.max.x() - box.min.x());
  std::vector<Vec3> p;
  std::vector<Tri> t;
  std::vector<int32_t> origin;
  for (int k = 0; k < n; ++k) {
    const int32_t offset = static_cast<int32_t>(p.size());
    for (const Vec3& x : mesh.positions()) p.push_back(x + Vec3(k * step, 0.0, 0.0));
    for (const Tri& x : mesh.triangles())
      t.push_back({x[0] + offset, x[1] + offset, x[2] + offset});
    for (int32_t f = 0; f < mesh.num_faces(); ++f) origin.push_back(f);
  }
  return {TriMesh(std::move(p), std::move(t)), std::move(origin)};
}

Variant moved(const TriMesh& mesh) {
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 far = 1e4 * mesh.check().bbox.diagonal() * Vec3(1, -2, 2).normalized();
  std::vector<Vec3> p = mesh.positions();
  for (Vec3& x : p) x = 1000.0 * (turn * x) + far;
  return {TriMesh(std::move(p), mesh.triangles()), identity(mesh.num_faces())};
}

Variant shuffled(const TriMesh& mesh, uint64_t seed) {
  std::mt19937_64 random(seed);
  std::vector<int32_t> vertex_order = identity(mesh.num_vertices());
  std::vector<int32_t> face_order = identity(mesh.num_faces());
  std::shuffle(vertex_order.begin(), vertex_order.end(), random);
  std::shuffle(face_order.begin(), face_order.end(), random);
  std::vector<int32_t> new_index(vertex_order.size());
  std::vector<Vec3> p(vertex_order.size());
  for (size_t i = 0; i < vertex_order.size(); ++i) {
    new_index[static_cast<size_t>(vertex_order[i])] = static_cast<int32_t>(i);
    p[i] = mesh.position(vertex_order[i]);
  }
  std::vector<Tri> t(face_order.size());
  for (size_t i = 0; i < face_order.size(); ++i) {
    const Tri& x = mesh.triangle(face_order[i]);
    for (size_t k = 0; k < 3; ++k) t[i][k] = new_index[static_cast<size_t>(x[k])];
  }
  return {TriMesh(std::move(p), std::move(t)), std::move(face_order)};
}

std::vector<int32_t> labels_on_original(const Variant& v, const std::vector<int32_t>& labels,
                                        int32_t original_faces, bool first_only) {
  std::vector<std::map<int32_t, int32_t>> votes(static_cast<size_t>(original_faces));
  const size_t n =
      first_only ? std::min(v.origin.size(), static_cast<size_t>(original_faces)) : v.origin.size();
  for (size_t f = 0; f < n; ++f) ++votes[static_cast<size_t>(v.origin[f])][labels[f]];
  std::vector<int32_t> out(static_cast<size_t>(original_faces), 0);
  for (size_t f = 0; f < votes.size(); ++f) {
    int32_t best = 0, count = 0;
    for (const auto& [label, c] : votes[f]) {
      if (c > count) {
        best = label;
        count = c;
      }
    }
    out[f] = best;
  }
  return out;
}

}  // namespace cefm
