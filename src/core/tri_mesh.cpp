#include "core/tri_mesh.h"

#include "core/disjoint_sets.h"
#include "core/sort_sides.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <unordered_map>

namespace cefm {
namespace {

uint64_t edge_key(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
}

bool repeated_index(const Tri& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }


// One entry per (face, side): the undirected edge key and the corner index 3f + i of the
// side's first vertex. Faces with a repeated index contribute nothing.
struct Side {
  uint64_t key;
  int32_t corner;
};

std::vector<Side> sorted_sides(const std::vector<Tri>& tris) {
  std::vector<Side> sides;
  sides.reserve(tris.size() * 3);
  for (size_t f = 0; f < tris.size(); ++f) {
    const Tri& t = tris[f];
    if (repeated_index(t)) continue;
    for (int i = 0; i < 3; ++i) {
      sides.push_back({edge_key(t[i], t[(i + 1) % 3]), static_cast<int32_t>(3 * f + i)});
    }
  }
  detail::sort_sides(sides);
  return sides;
}

// Groups corners into fans: corners of one vertex joined across edges used by exactly two
// faces. A vertex whose corners form more than one fan is non-manifold.
DisjointSets corner_fans(const std::vector<Tri>& tris, const std::vector<Side>& sides) {
  DisjointSets fans(tris.size() * 3);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    if (j - i == 2) {
      const int32_t c0 = sides[i].corner, c1 = sides[i + 1].corner;
      const int32_t f0 = c0 / 3, f1 = c1 / 3;
      const int32_t a = tris[f0][c0 % 3], b = tris[f0][(c0 % 3 + 1) % 3];
      for (int32_t v : {a, b}) {
        int32_t k0 = 0, k1 = 0;
        while (tris[f0][k0] != v) ++k0;
        while (tris[f1][k1] != v) ++k1;
        fans.unite(3 * f0 + k0, 3 * f1 + k1);
      }
    }
    i = j;
  }
  return fans;
}

double tri_area2(const std::vector<Vec3>& p, const Tri& t) {
  return (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm();
}

MeshCheck compute_check(const std::vector<Vec3>& pos, const std::vector<Tri>& tris) {
  MeshCheck c;
  c.vertices = static_cast<int64_t>(pos.size());
  c.faces = static_cast<int64_t>(tris.size());
  if (!pos.empty()) {
    c.bbox.min = c.bbox.max = pos[0];
    for (const Vec3& p : pos) {
      c.bbox.min = c.bbox.min.cwiseMin(p);
      c.bbox.max = c.bbox.max.cwiseMax(p);
    }
  }
  const double diag = c.bbox.diagonal();
  const double zero_area2 = kDegenerateAreaTolerance * diag * diag;

  std::vector<char> used(pos.size(), 0);
  std::vector<std::array<int32_t, 3>> sorted_tris;
  sorted_tris.reserve(tris.size());
  for (const Tri& t : tris) {
    for (int32_t v : t) used[v] = 1;
    const double a2 = tri_area2(pos, t);
    c.surface_area += 0.5 * a2;
    if (repeated_index(t)) {
      ++c.repeated_index_faces;
      ++c.degenerate_faces;
    } else if (a2 <= zero_area2) {
      ++c.degenerate_faces;
    }
    std::array<int32_t, 3> s = t;
    std::sort(s.begin(), s.end());
    sorted_tris.push_back(s);
  }
  std::sort(sorted_tris.begin(), sorted_tris.end());
  for (size_t i = 1; i < sorted_tris.size(); ++i) {
    if (sorted_tris[i] == sorted_tris[i - 1]) ++c.duplicate_faces;
  }
  const int64_t referenced = std::count(used.begin(), used.end(), 1);
  c.unreferenced_vertices = c.vertices - referenced;

  const std::vector<Side> sides = sorted_sides(tris);
  DisjointSets face_sets(tris.size());
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    ++c.edges;
    const size_t n = j - i;
    if (n == 1) ++c.boundary_edges;
    if (n > 2) ++c.non_manifold_edges;
    const int32_t first_face = sides[i].corner / 3;
    for (auto it = sides.begin() + static_cast<std::ptrdiff_t>(i) + 1,
              stop = sides.begin() + static_cast<std::ptrdiff_t>(j);
         it != stop; ++it) {
      face_sets.unite(first_face, it->corner / 3);
    }
    i = j;
  }
  // Components over shared edges; isolated repeated-index faces count as their own.
  for (size_t f = 0; f < tris.size(); ++f) {
    if (face_sets.find(static_cast<int32_t>(f)) == static_cast<int32_t>(f)) ++c.components;
  }

  DisjointSets fans = corner_fans(tris, sides);
  std::vector<int32_t> first_fan(pos.size(), -1);
  std::vector<char> non_manifold(pos.size(), 0);
  for (size_t f = 0; f < tris.size(); ++f) {
    if (repeated_index(tris[f])) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = tris[f][k];
      const int32_t root = fans.find(static_cast<int32_t>(3 * f + k));
      if (first_fan[v] < 0) {
        first_fan[v] = root;
      } else if (first_fan[v] != root) {
        non_manifold[v] = 1;
      }
    }
  }
  c.non_manifold_vertices = std::count(non_manifold.begin(), non_manifold.end(), 1);
  const int64_t valid_faces = c.faces - c.repeated_index_faces;
  c.euler_characteristic = referenced - c.edges + valid_faces;
  c.closed = c.boundary_edges == 0 && c.faces > 0;
  c.manifold = c.non_manifold_edges == 0 && c.non_manifold_vertices == 0;
  if (c.closed && c.manifold && c.repeated_index_faces == 0) {
    // Sum over components of (2 - chi_c) / 2.
    const int64_t two_g = 2 * c.components - c.euler_characteristic;
    c.genus = two_g >= 0 && two_g % 2 == 0 ? two_g / 2 : -1;
  }
  return c;
}

// A repair that changed nothing: the same mesh (its check is copied, not recomputed) and the
// identity face map.
Repaired unchanged(const TriMesh& mesh) {
  Repaired r;
  r.mesh = mesh;
  r.face_origin.resize(static_cast<size_t>(mesh.num_faces()));
  std::iota(r.face_origin.begin(), r.face_origin.end(), 0);
  return r;
}

}  // namespace

TriMesh::TriMesh(std::vector<Vec3> positions, std::vector<Tri> triangles)
    : positions_(std::move(positions)), triangles_(std::move(triangles)) {
  for (size_t v = 0; v < positions_.size(); ++v) {
    if (!positions_[v].allFinite()) {
      throw MeshError("vertex " + std::to_string(v) + " has a non-finite coordinate");
    }
  }
  const auto n = static_cast<int64_t>(positions_.size());
  if (n > INT32_MAX) throw MeshError("more than 2^31 - 1 vertices");
  for (size_t f = 0; f < triangles_.size(); ++f) {
    for (int32_t v : triangles_[f]) {
      if (v < 0 || v >= n) {
        throw MeshError("face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                        ", out of range 0.." + std::to_string(n - 1));
      }
    }
  }
  check_ = compute_check(positions_, triangles_);
}

Repaired weld_vertices(const TriMesh& mesh, double tolerance) {
  const auto& pos = mesh.positions();
  const size_t n = pos.size();
  std::vector<int32_t> remap(n, -1);
  std::vector<Vec3> out;
  if (tolerance <= 0.0) {
    std::vector<int32_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    auto less = [&](int32_t a, int32_t b) {
      const Vec3 &p = pos[a], &q = pos[b];
      if (p.x() != q.x()) return p.x() < q.x();
      if (p.y() != q.y()) return p.y() < q.y();
      if (p.z() != q.z()) return p.z() < q.z();
      return a < b;
    };
    std::sort(order.begin(), order.end(), less);
    // The representative of each group is its lowest index, so output order follows input.
    std::vector<int32_t> rep(n);
    for (size_t i = 0; i < n;) {
      size_t j = i;
      while (j < n && pos[order[j]] == pos[order[i]]) ++j;
      for (size_t k = i; k < j; ++k) rep[order[k]] = order[i];
      i = j;
    }
    for (size_t v = 0; v < n; ++v) {
      if (rep[v] == static_cast<int32_t>(v)) {
        remap[v] = static_cast<int32_t>(out.size());
        out.push_back(pos[v]);
      }
    }
    for (size_t v = 0; v < n; ++v) remap[v] = remap[rep[v]];
  } else {
    // Cells of the tolerance's size; a vertex joins the first earlier kept vertex within
    // tolerance in its own or a neighbouring cell.
    auto cell_of = [&](const Vec3& p) {
      return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / tolerance)),
                             static_cast<int>(std::floor(p.y() / tolerance)),
                             static_cast<int>(std::floor(p.z() / tolerance)));
    };
    auto hash = [](const Eigen::Vector3i& c) {
      return (static_cast<uint64_t>(static_cast<uint32_t>(c.x())) * 73856093u) ^
             (static_cast<uint64_t>(static_cast<uint32_t>(c.y())) * 19349663u) ^
             (static_cast<uint64_t>(static_cast<uint32_t>(c.z())) * 83492791u);
    };
    std::unordered_multimap<uint64_t, int32_t> cells;
    cells.reserve(n);
    for (size_t v = 0; v < n; ++v) {
      const Eigen::Vector3i c = cell_of(pos[v]);
      int32_t found = -1;
      for (int dx = -1; dx <= 1 && found < 0; ++dx)
        for (int dy = -1; dy <= 1 && found < 0; ++dy)
          for (int dz = -1; dz <= 1 && found < 0; ++dz) {
            auto range = cells.equal_range(hash(c + Eigen::Vector3i(dx, dy, dz)));
            for (auto it = range.first; it != range.second; ++it) {
              if ((out[it->second] - pos[v]).norm() <= tolerance &&
                  (found < 0 || it->second < found)) {
                found = it->second;
              }
            }
          }
      if (found < 0) {
        found = static_cast<int32_t>(out.size());
        out.push_back(pos[v]);
        cells.emplace(hash(c), found);
      }
      remap[v] = found;
    }
  }
  // Kept vertices keep their order, so nothing merged means the identity map.
  if (out.size() == n) return unchanged(mesh);
  std::vector<Tri> tris = mesh.triangles();
  for (Tri& t : tris)
    for (int32_t& v : t) v = remap[v];
  Repaired r;
  r.changed = static_cast<int64_t>(n - out.size());
  r.face_origin.resize(tris.size());
  std::iota(r.face_origin.begin(), r.face_origin.end(), 0);
  r.mesh = TriMesh(std::move(out), std::move(tris));
  return r;
}

namespace {

Repaired keep_faces(const TriMesh& mesh, const std::vector<char>& keep) {
  if (std::find(keep.begin(), keep.end(), 0) == keep.end()) return unchanged(mesh);
  Repaired r;
  std::vector<Tri> tris;
  for (size_t f = 0; f < keep.size(); ++f) {
    if (keep[f]) {
      tris.push_back(mesh.triangles()[f]);
      r.face_origin.push_back(static_cast<int32_t>(f));
    }
  }
  r.changed = static_cast<int64_t>(keep.size() - tris.size());
  r.mesh = TriMesh(mesh.positions(), std::move(tris));
  return r;
}

}  // namespace

Repaired drop_degenerate_faces(const TriMesh& mesh) {
  const double diag = mesh.check().bbox.diagonal();
  const double zero_area2 = kDegenerateAreaTolerance * diag * diag;
  std::vector<char> keep(mesh.triangles().size());
  for (size_t f = 0; f < keep.size(); ++f) {
    const Tri& t = mesh.triangles()[f];
    keep[f] = !repeated_index(t) && tri_area2(mesh.positions(), t) > zero_area2;
  }
  return keep_faces(mesh, keep);
}

Repaired drop_duplicate_faces(const TriMesh& mesh) {
  if (mesh.check().duplicate_faces == 0) return unchanged(mesh);
  const auto& tris = mesh.triangles();
  std::vector<int32_t> order(tris.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<std::array<int32_t, 3>> sorted(tris.size());
  for (size_t f = 0; f < tris.size(); ++f) {
    sorted[f] = tris[f];
    std::sort(sorted[f].begin(), sorted[f].end());
  }
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    return sorted[a] != sorted[b] ? sorted[a] < sorted[b] : a < b;
  });
  std::vector<char> keep(tris.size(), 1);
  for (size_t i = 1; i < order.size(); ++i) {
    if (sorted[order[i]] == sorted[order[i - 1]]) keep[order[i]] = 0;
  }
  return keep_faces(mesh, keep);
}

Repaired split_non_manifold_vertices(const TriMesh& mesh) {
  const auto& tris = mesh.triangles();
  const std::vector<Side> sides = sorted_sides(tris);
  DisjointSets fans = corner_fans(tris, sides);
  std::vector<Vec3> pos = mesh.positions();
  std::vector<int32_t> first_fan(pos.size(), -1);
  std::unordered_map<int32_t, int32_t> fan_vertex;  // fan root -> new vertex, for extra fans
  std::vector<Tri> out = tris;
  int64_t added = 0;
  for (size_t f = 0; f < tris.size(); ++f) {
    if (repeated_index(tris[f])) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = tris[f][k];
      const int32_t root = fans.find(static_cast<int32_t>(3 * f + k));
      if (first_fan[v] < 0) first_fan[v] = root;
      if (first_fan[v] == root) continue;
      auto it = fan_vertex.find(root);
      if (it == fan_vertex.end()) {
        it = fan_vertex.emplace(root, static_cast<int32_t>(pos.size())).first;
        const Vec3 p = pos[v];
        pos.push_back(p);
        ++added;
      }
      out[f][k] = it->second;
    }
  }
  Repaired r;
  r.changed = added;
  r.face_origin.resize(out.size());
  std::iota(r.face_origin.begin(), r.face_origin.end(), 0);
  r.mesh = TriMesh(std::move(pos), std::move(out));
  return r;
}

Repaired drop_unreferenced_vertices(const TriMesh& mesh) {
  std::vector<int32_t> remap(mesh.positions().size(), -1);
  std::vector<Tri> tris = mesh.triangles();
  for (const Tri& t : tris)
    for (int32_t v : t) remap[v] = 0;
  if (std::find(remap.begin(), remap.end(), -1) == remap.end()) return unchanged(mesh);
  std::vector<Vec3> pos;
  for (size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] == 0) {
      remap[v] = static_cast<int32_t>(pos.size());
      pos.push_back(mesh.positions()[v]);
    }
  }
  for (Tri& t : tris)
    for (int32_t& v : t) v = remap[v];
  Repaired r;
  r.changed = static_cast<int64_t>(remap.size() - pos.size());
  r.face_origin.resize(tris.size());
  std::iota(r.face_origin.begin(), r.face_origin.end(), 0);
  r.mesh = TriMesh(std::move(pos), std::move(tris));
  return r;
}

std::vector<std::string> RepairLog::messages() const {
  std::vector<std::string> m;
  if (welded_vertices) m.push_back("welded " + std::to_string(welded_vertices) +
                                   " vertices at identical positions");
  if (dropped_degenerate) m.push_back("dropped " + std::to_string(dropped_degenerate) +
                                      " degenerate (zero-area or repeated-index) faces");
  if (dropped_duplicate) m.push_back("dropped " + std::to_string(dropped_duplicate) +
                                     " duplicate faces");
  if (split_vertices) m.push_back("split " + std::to_string(split_vertices) +
                                  " non-manifold vertices");
  if (dropped_unreferenced) m.push_back("dropped " + std::to_string(dropped_unreferenced) +
                                        " unreferenced vertices");
  if (flipped_faces) m.push_back("flipped " + std::to_string(flipped_faces) +
                                 " faces to agree with their neighbours");
  return m;
}

namespace {

// Per face, the faces across its edges shared by exactly two faces, and whether the two run
// the edge the same way (then one of them must flip).
struct EdgeAdjacency {
  std::vector<std::array<int32_t, 3>> across;  // -1: none
  std::vector<std::array<uint8_t, 3>> same;
};

EdgeAdjacency edge_adjacency(const TriMesh& mesh) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  const std::vector<Side> sides = sorted_sides(mesh.triangles());
  // Whether the side of `corner` runs its edge from the smaller vertex.
  auto forward = [&mesh](int32_t corner) {
    const Tri& t = mesh.triangles()[static_cast<size_t>(corner / 3)];
    return t[corner % 3] < t[(corner % 3 + 1) % 3];
  };
  EdgeAdjacency adj;
  adj.across.assign(nf, {-1, -1, -1});
  adj.same.assign(nf, {0, 0, 0});
  auto link = [&adj](int32_t f, int32_t g, bool same) {
    const size_t uf = static_cast<size_t>(f);
    for (size_t k = 0; k < 3; ++k) {
      if (adj.across[uf][k] >= 0) continue;
      adj.across[uf][k] = g;
      adj.same[uf][k] = same;
      return;
    }
  };
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    if (j - i == 2) {
      const int32_t x = sides[i].corner, y = sides[i + 1].corner;
      const bool same = forward(x) == forward(y);
      link(x / 3, y / 3, same);
      link(y / 3, x / 3, same);
    }
    i = j;
  }
  return adj;
}


}  // namespace

int32_t manifold_component_count(const TriMesh& mesh) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  const EdgeAdjacency adj = edge_adjacency(mesh);
  std::vector<uint8_t> seen(nf, 0);
  std::vector<int32_t> stack;
  int32_t count = 0;
  for (size_t seed = 0; seed < nf; ++seed) {
    if (seen[seed]) continue;
    ++count;
    seen[seed] = 1;
    stack.assign(1, static_cast<int32_t>(seed));
    while (!stack.empty()) {
      const size_t f = static_cast<size_t>(stack.back());
      stack.pop_back();
      for (int32_t g : adj.across[f]) {
        if (g < 0 || seen[static_cast<size_t>(g)]) continue;
        seen[static_cast<size_t>(g)] = 1;
        stack.push_back(g);
      }
    }
  }
  return count;
}

Repaired orient_faces(const TriMesh& mesh) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  const EdgeAdjacency adj = edge_adjacency(mesh);
  std::vector<int8_t> flip(nf, -1);  // -1 unvisited, else 0 or 1
  std::vector<int32_t> component, stack;
  for (size_t seed = 0; seed < nf; ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    component.assign(1, static_cast<int32_t>(seed));
    stack.assign(1, static_cast<int32_t>(seed));
    while (!stack.empty()) {
      const size_t f = static_cast<size_t>(stack.back());
      stack.pop_back();
      for (size_t k = 0; k < 3; ++k) {
        const int32_t g = adj.across[f][k];
        if (g < 0 || flip[static_cast<size_t>(g)] >= 0) continue;
        flip[static_cast<size_t>(g)] = static_cast<int8_t>(flip[f] ^ adj.same[f][k]);
        component.push_back(g);
        stack.push_back(g);
      }
    }
    // The orientation most of the component's area has.
    double flipped_area = 0.0, area = 0.0;
    for (int32_t f : component) {
      const Tri& t = mesh.triangles()[static_cast<size_t>(f)];
      const double a =
          (mesh.position(t[1]) - mesh.position(t[0])).cross(mesh.position(t[2]) - mesh.position(t[0])).norm();
      area += a;
      if (flip[static_cast<size_t>(f)]) flipped_area += a;
    }
    if (2.0 * flipped_area > area) {
      for (int32_t f : component) flip[static_cast<size_t>(f)] ^= 1;
    }
  }
  std::vector<Tri> tris = mesh.triangles();
  Repaired out;
  for (size_t f = 0; f < nf; ++f) {
    if (flip[f] != 0) {
      std::swap(tris[f][1], tris[f][2]);
      ++out.changed;
    }
  }
  out.face_origin.resize(nf);
  std::iota(out.face_origin.begin(), out.face_origin.end(), 0);
  out.mesh = out.changed ? TriMesh(mesh.positions(), std::move(tris)) : mesh;
  return out;
}

Repaired repair_for_segmentation(const TriMesh& mesh, RepairLog* log) {
  RepairLog local;
  Repaired cur;
  cur.mesh = mesh;
  cur.face_origin.resize(static_cast<size_t>(mesh.num_faces()));
  std::iota(cur.face_origin.begin(), cur.face_origin.end(), 0);
  auto apply = [&](Repaired step, int64_t& counter) {
    for (int32_t& o : step.face_origin) o = cur.face_origin[o];
    counter = step.changed;
    cur.mesh = std::move(step.mesh);
    cur.face_origin = std::move(step.face_origin);
    cur.changed += step.changed;
  };
  apply(weld_vertices(cur.mesh), local.welded_vertices);
  apply(drop_degenerate_faces(cur.mesh), local.dropped_degenerate);
  apply(drop_duplicate_faces(cur.mesh), local.dropped_duplicate);
  if (cur.mesh.check().non_manifold_vertices > 0) {
    apply(split_non_manifold_vertices(cur.mesh), local.split_vertices);
  }
  apply(drop_unreferenced_vertices(cur.mesh), local.dropped_unreferenced);
  apply(orient_faces(cur.mesh), local.flipped_faces);
  if (log) *log = local;
  return cur;
}

std::vector<int32_t> labels_to_input(const TriMesh& input, const std::vector<int32_t>& face_origin,
                                     const std::vector<int32_t>& labels) {
  if (face_origin.size() != labels.size()) {
    throw std::invalid_argument("labels_to_input: one label per repaired face expected");
  }
  const size_t nf = static_cast<size_t>(input.num_faces());
  std::vector<int32_t> out(nf, -1);
  for (size_t i = 0; i < labels.size(); ++i) out[face_origin[i]] = labels[i];
  if (std::find(out.begin(), out.end(), -1) == out.end()) return out;

  // Breadth-first from labelled faces over shared vertices, in face order at each step.
  const size_t nv = static_cast<size_t>(input.num_vertices());
  std::vector<int32_t> offsets(nv + 1, 0), items;
  for (const Tri& t : input.triangles())
    for (int32_t v : t) ++offsets[v + 1];
  for (size_t v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  items.resize(offsets[nv]);
  std::vector<int32_t> fill(offsets.begin(), offsets.end() - 1);
  for (size_t f = 0; f < nf; ++f)
    for (int32_t v : input.triangles()[f]) items[fill[v]++] = static_cast<int32_t>(f);
  std::vector<int32_t> frontier;
  for (size_t f = 0; f < nf; ++f)
    if (out[f] >= 0) frontier.push_back(static_cast<int32_t>(f));
  // Once a vertex's faces have been scanned they are all labelled, so no vertex needs a
  // second scan: the fill is linear however many faces share a vertex (a fan's apex).
  std::vector<char> scanned(nv, 0);
  while (!frontier.empty()) {
    std::vector<int32_t> next;
    for (int32_t f : frontier) {
      for (int32_t v : input.triangles()[f]) {
        if (scanned[static_cast<size_t>(v)] != 0) continue;
        scanned[static_cast<size_t>(v)] = 1;
        for (int32_t k = offsets[v]; k < offsets[v + 1]; ++k) {
          const int32_t g = items[k];
          if (out[g] < 0) {
            out[g] = out[f];
            next.push_back(g);
          }
        }
      }
    }
    frontier.swap(next);
  }
  for (int32_t& l : out)
    if (l < 0) l = 0;
  return out;
}

}  // namespace cefm
