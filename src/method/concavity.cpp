// The surface at the scale of parts (method/concavity.h).
#include "method/concavity.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <stdexcept>

#include "core/parallel.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFlatAngle = 1e-9;  // as build_topology's
// A disk holds at most this many faces, nearest to the walk first: on a mesh so fine that a
// disk would hold more, the reading is taken over a smaller disk rather than at a cost that
// grows with the square of the resolution.
constexpr size_t kMaxDiskFaces = 160;

// Per face, its disk (the face first) and each member's weight: area times the Gaussian of
// its centroid's distance, sigma half the radius.
struct Disks {
  Csr faces;
  std::vector<double> weights;  // parallel to faces.items
};

Disks build_disks(const Topology& topo, double radius, const std::function<void()>& interrupt) {
  const size_t nf = static_cast<size_t>(topo.num_faces());
  std::vector<std::vector<int32_t>> rows(nf);
  const double r2 = radius * radius;
  // Chunks of at least 1/16 of the faces, so each chunk's marks cost little beside the walks.
  const size_t grain = std::max<size_t>(1024, nf / 16);
  parallel_for(nf, grain, [&](size_t begin, size_t end) {
    std::vector<int32_t> mark(nf, -1);
    for (size_t fi = begin; fi < end; ++fi) {
      if (interrupt && (fi - begin) % 4096 == 0) interrupt();
      const int32_t f = static_cast<int32_t>(fi);
      std::vector<int32_t>& row = rows[fi];
      row.reserve(48);
      row.push_back(f);
      mark[fi] = f;
      const Vec3& c = topo.face_centroids[fi];
      for (size_t head = 0; head < row.size() && row.size() < kMaxDiskFaces; ++head) {
        for (int s = 0; s < 3 && row.size() < kMaxDiskFaces; ++s) {
          const int32_t g = manifold_neighbor(topo, row[head], s);
          if (g < 0 || mark[static_cast<size_t>(g)] == f) continue;
          mark[static_cast<size_t>(g)] = f;
          if ((topo.face_centroids[static_cast<size_t>(g)] - c).squaredNorm() <= r2) {
            row.push_back(g);
          }
        }
      }
    }
  });
  Disks out;
  out.faces.offsets.assign(nf + 1, 0);
  for (size_t f = 0; f < nf; ++f) {
    out.faces.offsets[f + 1] = out.faces.offsets[f] + static_cast<int32_t>(rows[f].size());
  }
  out.faces.items.reserve(static_cast<size_t>(out.faces.offsets.back()));
  for (std::vector<int32_t>& row : rows) {
    out.faces.items.insert(out.faces.items.end(), row.begin(), row.end());
    std::vector<int32_t>().swap(row);
  }
  out.weights.resize(out.faces.items.size());
  const double inv = 1.0 / (2.0 * 0.25 * r2);
  parallel_for(nf, grain, [&](size_t begin, size_t end) {
    for (size_t f = begin; f < end; ++f) {
      const Vec3& c = topo.face_centroids[f];
      for (int32_t k = out.faces.offsets[f]; k < out.faces.offsets[f + 1]; ++k) {
        const size_t g = static_cast<size_t>(out.faces.items[static_cast<size_t>(k)]);
        out.weights[static_cast<size_t>(k)] =
            topo.face_areas[g] * std::exp(-(topo.face_centroids[g] - c).squaredNorm() * inv);
      }
    }
  });
  return out;
}

bool has_normal(const Vec3& n) { return n.squaredNorm() > 0.5; }

// One pass of the bilateral filter over the disks.
std::vector<Vec3> filter_pass(const Disks& disks, const std::vector<Vec3>& normals, double sigma_r,
                              const std::function<void()>& interrupt) {
  const size_t nf = normals.size();
  std::vector<Vec3> out(nf, Vec3::Zero());
  const double inv_r = 1.0 / (2.0 * sigma_r * sigma_r);
  parallel_for(nf, 4096, [&](size_t begin, size_t end) {
    if (interrupt) interrupt();
    for (size_t f = begin; f < end; ++f) {
      const Vec3& own = normals[f];
      if (!has_normal(own)) continue;
      Vec3 sum = Vec3::Zero();
      for (int32_t k = disks.faces.offsets[f]; k < disks.faces.offsets[f + 1]; ++k) {
        const Vec3& n = normals[static_cast<size_t>(disks.faces.items[static_cast<size_t>(k)])];
        if (!has_normal(n)) continue;
        // A weight needs no more than float's precision, and float's exp is the cheaper.
        const float range = std::exp(static_cast<float>(-(n - own).squaredNorm() * inv_r));
        sum += disks.weights[static_cast<size_t>(k)] * static_cast<double>(range) * n;
      }
      const double len = sum.norm();
      out[f] = len > 0.0 ? Vec3(sum / len) : own;
    }
  });
  return out;
}

// The median over manifold edges of |own signed angle - `at_scale` signed angle| (degrees).
double roughness_deg(const Topology& topo, const EdgeAngles& at_scale) {
  std::vector<double> gaps;
  gaps.reserve(static_cast<size_t>(topo.num_edges()));
  auto signed_angle = [](EdgeKind kind, double angle) {
    return kind == EdgeKind::kConcave ? angle : kind == EdgeKind::kConvex ? -angle : 0.0;
  };
  for (size_t e = 0; e < static_cast<size_t>(topo.num_edges()); ++e) {
    if (topo.edge_face_count[e] != 2) continue;
    gaps.push_back(std::fabs(signed_angle(topo.edge_kinds[e], topo.edge_angles[e]) -
                             signed_angle(at_scale.kinds[e], at_scale.angles[e])));
  }
  if (gaps.empty()) return 0.0;
  const auto mid = gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2);
  std::nth_element(gaps.begin(), mid, gaps.end());
  return *mid * 180.0 / kPi;
}

// The median number of faces in a disk.
int32_t median_disk_faces(const Disks& disks) {
  const size_t nf = disks.faces.offsets.size() - 1;
  if (nf == 0) return 0;
  std::vector<int32_t> sizes(nf);
  for (size_t f = 0; f < nf; ++f) sizes[f] = disks.faces.offsets[f + 1] - disks.faces.offsets[f];
  const auto mid = sizes.begin() + static_cast<std::ptrdiff_t>(nf / 2);
  std::nth_element(sizes.begin(), mid, sizes.end());
  return *mid;
}

// The angle and kind of every manifold edge between `normals`.
EdgeAngles angles_between(const Topology& topo, const std::vector<Vec3>& normals) {
  EdgeAngles out;
  const size_t ne = static_cast<size_t>(topo.num_edges());
  out.angles.assign(ne, 0.0);
  out.kinds = topo.edge_kinds;
  for (size_t e = 0; e < ne; ++e) {
    if (topo.edge_face_count[e] != 2) continue;
    const size_t f = static_cast<size_t>(topo.edge_faces[e][0]);
    const size_t g = static_cast<size_t>(topo.edge_faces[e][1]);
    const Vec3& a = normals[f];
    const Vec3& b = normals[g];
    if (!has_normal(a) || !has_normal(b)) {
      out.kinds[e] = EdgeKind::kFlat;
      continue;
    }
    const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
    const double turn = (b - a).dot(topo.face_centroids[g] - topo.face_centroids[f]);
    out.angles[e] = angle;
    out.kinds[e] = angle < kFlatAngle || turn == 0.0 ? EdgeKind::kFlat
                   : turn < 0.0                      ? EdgeKind::kConcave
                                                     : EdgeKind::kConvex;
  }
  return out;
}

// The largest concave angle of face f's own edges: its concavity at radius 0, and where its
// disk is too small to fit a curvature.
double own_concavity(const Topology& topo, size_t f) {
  double out = 0.0;
  for (int32_t e : topo.face_edges[f]) {
    const size_t ue = static_cast<size_t>(e);
    if (topo.edge_kinds[ue] == EdgeKind::kConcave) out = std::max(out, topo.edge_angles[ue]);
  }
  return out;
}

// A disk of fewer faces than this (the mesh is coarse beside the radius) reads the face's own
// edges instead: a face and its edge neighbours are four.
constexpr int32_t kMinDiskFaces = 7;

// The crease angle of face f's disk's most concave principal curvature (header).
double disk_concavity(const Topology& topo, const Disks& disks, size_t f, double radius) {
  const int32_t begin = disks.faces.offsets[f], end = disks.faces.offsets[f + 1];
  if (end - begin < kMinDiskFaces) return own_concavity(topo, f);
  double total = 0.0;
  Vec3 mean_n = Vec3::Zero(), mean_c = Vec3::Zero();
  for (int32_t k = begin; k < end; ++k) {
    const size_t h = static_cast<size_t>(disks.faces.items[static_cast<size_t>(k)]);
    const double w = disks.weights[static_cast<size_t>(k)];
    total += w;
    mean_n += w * topo.face_normals[h];
    mean_c += w * topo.face_centroids[h];
  }
  if (!(total > 0.0) || !(mean_n.squaredNorm() > 0.0)) return 0.0;
  const Vec3 normal = mean_n.normalized();
  mean_n /= total;
  mean_c /= total;
  const Vec3 t1 = normal.unitOrthogonal();
  const Vec3 t2 = normal.cross(t1);
  Eigen::Matrix2d xx = Eigen::Matrix2d::Zero(), mx = Eigen::Matrix2d::Zero();
  for (int32_t k = begin; k < end; ++k) {
    const size_t h = static_cast<size_t>(disks.faces.items[static_cast<size_t>(k)]);
    const double w = disks.weights[static_cast<size_t>(k)];
    const Vec3 dc = topo.face_centroids[h] - mean_c;
    const Vec3 dn = topo.face_normals[h] - mean_n;
    const Eigen::Vector2d x(dc.dot(t1), dc.dot(t2));
    const Eigen::Vector2d m(dn.dot(t1), dn.dot(t2));
    xx += w * x * x.transpose();
    mx += w * m * x.transpose();
  }
  const double trace = xx.trace();
  if (!(xx.determinant() > 1e-12 * trace * trace)) return 0.0;
  const Eigen::Matrix2d slope = mx * xx.inverse();
  const Eigen::Matrix2d sym = 0.5 * (slope + slope.transpose());
  const double k_min = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(sym).eigenvalues()(0);
  // A crease of angle a through the disk: the normals step by -a/2 .. a/2 over positions
  // spread evenly across it, a least-squares slope of 3 a / (4 r).
  return k_min < 0.0 ? -k_min * 4.0 * radius / 3.0 : 0.0;
}

}  // namespace

EdgeAngles own_angles(const Topology& topo) {
  EdgeAngles out;
  out.angles = topo.edge_angles;
  out.kinds = topo.edge_kinds;
  return out;
}

SurfaceScale surface_at_scale(const TriMesh& mesh, const Topology& topo,
                              const ConcavityParams& params,
                              const std::function<void()>& interrupt) {
  if (topo.num_faces() != mesh.num_faces() || topo.num_vertices() != mesh.num_vertices()) {
    throw std::invalid_argument("surface_at_scale: topology does not match the mesh");
  }
  if (!(params.radius >= 0.0) || !std::isfinite(params.radius) || !(params.range_deg > 0.0) ||
      params.iterations < 0 ||
      !(params.noise_angle_deg >= 0.0 && params.noise_angle_deg <= 180.0)) {
    throw std::invalid_argument(
        "surface_at_scale: need radius >= 0 (finite), range_deg > 0, iterations >= 0 and "
        "noise_angle_deg in [0, 180]");
  }
  const size_t nf = static_cast<size_t>(topo.num_faces());
  SurfaceScale out;
  const double radius = params.radius * std::sqrt(topo.total_area);
  auto own = [&](SurfaceScale& s) {
    s.radius = 0.0;
    s.at_scale = false;
    s.face_normals = topo.face_normals;
    s.edges = own_angles(topo);
    s.face_concavity.resize(nf);
    for (size_t f = 0; f < nf; ++f) s.face_concavity[f] = own_concavity(topo, f);
  };
  if (!(radius > 0.0)) {
    own(out);
    return out;
  }
  const Disks disks = build_disks(topo, radius, interrupt);
  out.face_normals = topo.face_normals;
  const double sigma_r = params.range_deg * kPi / 180.0;  // |n - m| is about their angle
  for (int i = 0; i < params.iterations; ++i) {
    out.face_normals = filter_pass(disks, out.face_normals, sigma_r, interrupt);
  }
  out.edges = angles_between(topo, out.face_normals);
  out.roughness_deg = roughness_deg(topo, out.edges);
  out.disk_faces = median_disk_faces(disks);
  const bool fine = params.fine_disk_faces > 0 && out.disk_faces >= params.fine_disk_faces;
  if (out.roughness_deg < params.noise_angle_deg && !fine) {
    const double roughness = out.roughness_deg;
    const int32_t disk_faces = out.disk_faces;
    own(out);
    out.roughness_deg = roughness;
    out.disk_faces = disk_faces;
    return out;
  }
  out.radius = radius;
  out.at_scale = true;
  out.face_concavity.assign(nf, 0.0);
  parallel_for(nf, 4096, [&](size_t begin, size_t end) {
    if (interrupt) interrupt();
    for (size_t f = begin; f < end; ++f) {
      out.face_concavity[f] = disk_concavity(topo, disks, f, radius);
    }
  });
  return out;
}

}  // namespace cefm
