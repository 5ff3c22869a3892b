#include "testing/shapes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Appends an n x n grid of quads spanning origin + [0,1]u + [0,1]v, wound so that u x v is
// the outward normal.
void add_patch(std::vector<Vec3>& pos, std::vector<Tri>& tris, const Vec3& origin, const Vec3& u,
               const Vec3& v, int n) {
  const auto base = static_cast<int32_t>(pos.size());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      pos.push_back(origin + u * (static_cast<double>(i) / n) + v * (static_cast<double>(j) / n));
  auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
}

TriMesh welded(std::vector<Vec3> pos, std::vector<Tri> tris) {
  return weld_vertices(TriMesh(std::move(pos), std::move(tris))).mesh;
}

}  // namespace

TriMesh tetrahedron() {
  std::vector<Vec3> p = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  std::vector<Tri> t = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return TriMesh(std::move(p), std::move(t));
}

TriMesh box(double sx, double sy, double sz, int n) {
  std::vector<Vec3> p;
  std::vector<Tri> t;
  const Vec3 X(sx, 0, 0), Y(0, sy, 0), Z(0, 0, sz), O = Vec3::Zero();
  add_patch(p, t, O, Y, X, n);       // z = 0, normal -z
  add_patch(p, t, Z, X, Y, n);       // z = sz, normal +z
  add_patch(p, t, O, X, Z, n);       // y = 0, normal -y
  add_patch(p, t, Y, Z, X, n);       // y = sy, normal +y
  add_patch(p, t, O, Z, Y, n);       // x = 0, normal -x
  add_patch(p, t, X, Y, Z, n);       // x = sx, normal +x
  return welded(std::move(p), std::move(t));
}

TriMesh icosphere(int levels, double radius, const Vec3& center) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> p = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                         {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                         {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<Tri> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                        {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                        {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                        {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (Vec3& q : p) q.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int32_t, int32_t>, int32_t> mid;
    auto midpoint = [&](int32_t a, int32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const auto id = static_cast<int32_t>(p.size());
      const Vec3 m = (p[a] + p[b]).normalized();
      p.push_back(m);
      mid.emplace(key, id);
      return id;
    };
    std::vector<Tri> next;
    next.reserve(t.size() * 4);
    for (const Tri& f : t) {
      const int32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    t.swap(next);
  }
  for (Vec3& q : p) q = center + radius * q;
  return TriMesh(std::move(p), std::move(t));
}

TriMesh torus(double major_radius, double minor_radius, int n, int m) {
  std::vector<Vec3> p;
  std::vector<Tri> t;
  for (int i = 0; i < n; ++i) {
    const double u = 2 * kPi * i / n;
    for (int j = 0; j < m; ++j) {
      const double v = 2 * kPi * j / m;
      const double r = major_radius + minor_radius * std::cos(v);
      p.emplace_back(r * std::cos(u), r * std::sin(u), minor_radius * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return ((i % n) * m) + (j % m); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return TriMesh(std::move(p), std::move(t));
}

TriMesh cylinder(double radius, double height, int segments, int rings) {
  std::vector<Vec3> p;
  std::vector<Tri> t;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * kPi * s / segments;
      p.emplace_back(radius * std::cos(a), radius * std::sin(a), height * r / rings);
    }
  auto id = [&](int r, int s) { return r * segments + (s % segments); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      t.push_back({id(r, s), id(r, s + 1), id(r + 1, s + 1)});
      t.push_back({id(r, s), id(r + 1, s + 1), id(r + 1, s)});
    }
  const auto bottom = static_cast<int32_t>(p.size());
  p.emplace_back(0, 0, 0);
  const auto top = static_cast<int32_t>(p.size());
  p.emplace_back(0, 0, height);
  for (int s = 0; s < segments; ++s) {
    t.push_back({bottom, id(0, s + 1), id(0, s)});
    t.push_back({top, id(rings, s), id(rings, s + 1)});
  }
  return TriMesh(std::move(p), std::move(t));
}

TriMesh lathe(const std::vector<Eigen::Vector2d>& profile, int segments, double max_step) {
  // The profile with the steps in between; poles are kept as r = 0 points.
  std::vector<Eigen::Vector2d> rz{profile.front()};
  for (size_t i = 1; i < profile.size(); ++i) {
    const Eigen::Vector2d a = profile[i - 1], b = profile[i];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / max_step - 1e-9)));
    for (int k = 1; k <= steps; ++k) rz.push_back(a + (b - a) * (static_cast<double>(k) / steps));
  }
  std::vector<Vec3> p;
  std::vector<Tri> t;
  // Ring i's first vertex; a pole is one vertex.
  std::vector<int32_t> first(rz.size());
  auto pole = [](const Eigen::Vector2d& q) { return q.x() == 0.0; };
  for (size_t i = 0; i < rz.size(); ++i) {
    first[i] = static_cast<int32_t>(p.size());
    if (pole(rz[i])) {
      p.emplace_back(0.0, 0.0, rz[i].y());
      continue;
    }
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * kPi * s / segments;
      p.emplace_back(rz[i].x() * std::cos(a), rz[i].x() * std::sin(a), rz[i].y());
    }
  }
  auto id = [&](size_t i, int s) {
    return pole(rz[i]) ? first[i] : first[i] + (s % segments);
  };
  for (size_t i = 0; i + 1 < rz.size(); ++i)
    for (int s = 0; s < segments; ++s) {
      if (!pole(rz[i])) t.push_back({id(i, s), id(i, s + 1), id(i + 1, s + 1)});
      if (!pole(rz[i + 1])) t.push_back({id(i, s), id(i + 1, s + 1), id(i + 1, s)});
    }
  if (!pole(rz.front())) {
    const auto c = static_cast<int32_t>(p.size());
    p.emplace_back(0.0, 0.0, rz.front().y());
    for (int s = 0; s < segments; ++s) t.push_back({c, id(0, s + 1), id(0, s)});
  }
  if (!pole(rz.back())) {
    const auto c = static_cast<int32_t>(p.size());
    p.emplace_back(0.0, 0.0, rz.back().y());
    const size_t n = rz.size() - 1;
    for (int s = 0; s < segments; ++s) t.push_back({c, id(n, s), id(n, s + 1)});
  }
  return TriMesh(std::move(p), std::move(t));
}

TriMesh grid(double sx, double sy, int n, int m) {
  std::vector<Vec3> p;
  std::vector<Tri> t;
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i <= n; ++i) p.emplace_back(sx * i / n, sy * j / m, 0.0);
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return TriMesh(std::move(p), std::move(t));
}

TriMesh l_solid(int n) {
  // Voxels of size 1/n filling the L; emit every voxel face whose neighbour is empty.
  auto inside = [n](int i, int j, int k) {
    if (k < 0 || k >= n || i < 0 || j < 0 || i >= 2 * n || j >= 2 * n) return false;
    return i < n || j < n;
  };
  std::vector<Vec3> p;
  std::vector<Tri> t;
  const double h = 1.0 / n;
  const Vec3 X(h, 0, 0), Y(0, h, 0), Z(0, 0, h);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < 2 * n; ++j)
      for (int i = 0; i < 2 * n; ++i) {
        if (!inside(i, j, k)) continue;
        const Vec3 o(i * h, j * h, k * h);
        if (!inside(i, j, k - 1)) add_patch(p, t, o, Y, X, 1);
        if (!inside(i, j, k + 1)) add_patch(p, t, o + Z, X, Y, 1);
        if (!inside(i, j - 1, k)) add_patch(p, t, o, X, Z, 1);
        if (!inside(i, j + 1, k)) add_patch(p, t, o + Y, Z, X, 1);
        if (!inside(i - 1, j, k)) add_patch(p, t, o, Z, Y, 1);
        if (!inside(i + 1, j, k)) add_patch(p, t, o + X, Y, Z, 1);
      }
  // Voxel corners are computed as i*h on every face, so identical points weld exactly.
  return welded(std::move(p), std::move(t));
}

TriMesh concatenate(const std::vector<TriMesh>& parts) {
  std::vector<Vec3> p;
  std::vector<Tri> t;
  for (const TriMesh& m : parts) {
    const auto base = static_cast<int32_t>(p.size());
    p.insert(p.end(), m.positions().begin(), m.positions().end());
    for (Tri f : m.triangles()) {
      for (int32_t& v : f) v += base;
      t.push_back(f);
    }
  }
  return TriMesh(std::move(p), std::move(t));
}

TriMesh transformed(const TriMesh& mesh, const Eigen::Matrix3d& rotation, double scale,
                 const Vec3& translation) {
  std::vector<Vec3> p = mesh.positions();
  for (Vec3& q : p) q = rotation * q * scale + translation;
  return TriMesh(std::move(p), mesh.triangles());
}

std::vector<Eigen::Vector2d> collar_profile() {
  return {{0.3, 0.0}, {0.3, 1.0}, {0.6, 1.0}, {0.6, 1.3}, {0.3, 1.3}, {0.3, 2.3}};
}

std::vector<Eigen::Vector2d> table_profile() {
  return {{0.5, 0.0}, {0.5, 0.1}, {0.08, 0.1}, {0.08, 1.0}, {1.0, 1.0}, {1.0, 1.1}, {0.0, 1.1}};
}

int collar_part(const Vec3& c) {
  if (c.z() < 1.0 - 1e-9 || (c.z() < 1.0 + 1e-9 && std::hypot(c.x(), c.y()) < 0.3)) return 0;
  if (c.z() > 1.3 + 1e-9 || (c.z() > 1.3 - 1e-9 && std::hypot(c.x(), c.y()) < 0.3)) return 2;
  return 1;
}

int table_part(const Vec3& c) {
  const double r = std::hypot(c.x(), c.y());
  if (c.z() < 0.1 - 1e-9 || (c.z() < 0.1 + 1e-9 && r > 0.08)) return 0;
  if (c.z() < 1.0 - 1e-9) return 1;
  return 2;
}

double misplaced_area(const TriMesh& m, const std::vector<int32_t>& labels,
                      const std::function<int(const Vec3&)>& part) {
  std::map<int, std::map<int32_t, double>> area;
  double total = 0.0;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Tri& t = m.triangle(f);
    const Vec3 &p0 = m.position(t[0]), &p1 = m.position(t[1]), &p2 = m.position(t[2]);
    const double a = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    area[part((p0 + p1 + p2) / 3.0)][labels[static_cast<size_t>(f)]] += a;
    total += a;
  }
  std::map<int32_t, int> owner;
  double wrong = 0.0;
  for (const auto& [p, by_label] : area) {
    int32_t best = -1;
    double most = -1.0, all = 0.0;
    for (const auto& [label, a] : by_label) {
      all += a;
      if (a > most) {
        most = a;
        best = label;
      }
    }
    if (!owner.emplace(best, p).second) return 1.0;
    wrong += all - most;
  }
  return wrong / total;
}

}  // namespace cefm
