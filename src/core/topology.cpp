#include "core/topology.h"
#include "core/sort_sides.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace cefm {
namespace {

struct Side {
  uint64_t key;
  int32_t corner;  // 3 * face + side
};

uint64_t edge_key(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
}

Csr build_csr(int32_t rows, const std::vector<std::pair<int32_t, int32_t>>& pairs) {
  Csr csr;
  csr.offsets.assign(static_cast<size_t>(rows) + 1, 0);
  for (const auto& p : pairs) ++csr.offsets[p.first + 1];
  for (int32_t r = 0; r < rows; ++r) csr.offsets[r + 1] += csr.offsets[r];
  csr.items.resize(pairs.size());
  std::vector<int32_t> fill(csr.offsets.begin(), csr.offsets.end() - 1);
  for (const auto& p : pairs) csr.items[fill[p.first]++] = p.second;
  for (int32_t r = 0; r < rows; ++r) std::sort(csr.items.begin() + csr.offsets[r],
                                               csr.items.begin() + csr.offsets[r + 1]);
  return csr;
}

// Per face: area, unit normal (zero for a zero-area face), centroid; the total area; per
// vertex: the area-weighted normal of Eq. 6, normalised.
void face_geometry(const TriMesh& mesh, Topology& t) {
  const int32_t nf = mesh.num_faces();
  const auto& P = mesh.positions();
  const auto& T = mesh.triangles();
  t.face_normals.resize(nf);
  t.face_areas.resize(nf);
  t.face_centroids.resize(nf);
  t.vertex_normals.assign(mesh.num_vertices(), Vec3::Zero());
  for (int32_t f = 0; f < nf; ++f) {
    const Vec3 &a = P[T[f][0]], &b = P[T[f][1]], &c = P[T[f][2]];
    const Vec3 cr = (b - a).cross(c - a);
    const double len = cr.norm();
    t.face_areas[f] = 0.5 * len;
    t.face_normals[f] = len > 0.0 ? Vec3(cr / len) : Vec3::Zero();
    t.face_centroids[f] = (a + b + c) / 3.0;
    t.total_area += t.face_areas[f];
    // Eq. 6: sum of n_f * Area(f) = half the cross product; normalised below.
    for (int k = 0; k < 3; ++k) t.vertex_normals[T[f][k]] += 0.5 * cr;
  }
  for (Vec3& n : t.vertex_normals) {
    const double len = n.norm();
    n = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
  }
}

// The sides of all faces (edges with two distinct ends), sorted by undirected key, then corner.
std::vector<Side> sorted_sides(const TriMesh& mesh) {
  const int32_t nf = mesh.num_faces();
  const auto& T = mesh.triangles();
  std::vector<Side> sides;
  sides.reserve(static_cast<size_t>(nf) * 3);
  for (int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t a = T[f][k], b = T[f][(k + 1) % 3];
      if (a != b) sides.push_back({edge_key(a, b), 3 * f + k});
    }
  }
  detail::sort_sides(sides);
  return sides;
}

// The dihedral angle between faces f0 and f1 across edge (v0, v1) and whether the edge is
// flat (angle at most flat_angle), convex or concave.
EdgeKind manifold_edge_kind(const TriMesh& mesh, const Topology& t, int32_t v0, int32_t v1,
                            int32_t f0, int32_t f1, double flat_angle, double& angle) {
  const auto& P = mesh.positions();
  const auto& T = mesh.triangles();
  const Vec3& nf0 = t.face_normals[f0];
  const Vec3& nf1 = t.face_normals[f1];
  // atan2 stays accurate near 0 and pi, where acos of the dot product does not.
  angle = std::atan2(nf0.cross(nf1).norm(), nf0.dot(nf1));
  if (!(angle > flat_angle)) return EdgeKind::kFlat;
  // Convex where each face's far vertex lies below the other face's plane.
  auto far_vertex = [&](int32_t f) {
    for (int32_t v : T[f])
      if (v != v0 && v != v1) return v;
    return v0;
  };
  const Vec3& a = P[v0];
  const double s = nf0.dot(P[far_vertex(f1)] - a) + nf1.dot(P[far_vertex(f0)] - a);
  return s < 0.0 ? EdgeKind::kConvex : s > 0.0 ? EdgeKind::kConcave : EdgeKind::kFlat;
}

// Each unique undirected edge once (in key order) with its length, faces, angle and kind;
// per face its edges and its neighbours across manifold edges; the mean edge length.
void build_edges(const TriMesh& mesh, double flat_angle, Topology& t) {
  const int32_t nf = mesh.num_faces();
  const auto& P = mesh.positions();
  const std::vector<Side> sides = sorted_sides(mesh);
  t.face_edges.assign(nf, {-1, -1, -1});
  t.face_neighbors.assign(nf, {-1, -1, -1});
  // The edge arrays at their final size at once (not grown side by side, copy after copy).
  size_t edges = 0;
  for (size_t i = 0; i < sides.size(); ++i) {
    if (i == 0 || sides[i].key != sides[i - 1].key) ++edges;
  }
  t.edge_vertices.reserve(edges);
  t.edge_lengths.reserve(edges);
  t.edge_face_count.reserve(edges);
  t.edge_faces.reserve(edges);
  t.edge_angles.reserve(edges);
  t.edge_kinds.reserve(edges);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    const int32_t e = t.num_edges();
    const int32_t v0 = static_cast<int32_t>(sides[i].key >> 32);
    const int32_t v1 = static_cast<int32_t>(sides[i].key & 0xffffffffu);
    t.edge_vertices.push_back({v0, v1});
    t.edge_lengths.push_back((P[v0] - P[v1]).norm());
    t.edge_face_count.push_back(static_cast<int32_t>(j - i));
    std::array<int32_t, 2> ef = {sides[i].corner / 3, j - i >= 2 ? sides[i + 1].corner / 3 : -1};
    const bool manifold = j - i == 2 && ef[0] != ef[1];
    if (!manifold) ef[1] = -1;
    if (j - i > 2) ef[0] = -1;
    t.edge_faces.push_back(ef);
    for (size_t k = i; k < j; ++k) t.face_edges[sides[k].corner / 3][sides[k].corner % 3] = e;
    double angle = 0.0;
    EdgeKind kind = j - i == 1 ? EdgeKind::kBoundary : EdgeKind::kNonManifold;
    if (manifold) {
      t.face_neighbors[ef[0]][sides[i].corner % 3] = ef[1];
      t.face_neighbors[ef[1]][sides[i + 1].corner % 3] = ef[0];
      kind = manifold_edge_kind(mesh, t, v0, v1, ef[0], ef[1], flat_angle, angle);
    }
    t.edge_angles.push_back(angle);
    t.edge_kinds.push_back(kind);
    i = j;
  }
  if (!t.edge_lengths.empty()) {
    t.mean_edge_length = std::accumulate(t.edge_lengths.begin(), t.edge_lengths.end(), 0.0) /
                         static_cast<double>(t.edge_lengths.size());
  }
}

// Per vertex, in CSR form: its one-ring neighbours and its incident faces (a face with a
// repeated vertex once), both ascending.
void vertex_adjacency(const TriMesh& mesh, Topology& t) {
  const int32_t nf = mesh.num_faces();
  const int32_t nv = mesh.num_vertices();
  const auto& T = mesh.triangles();
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(t.edge_vertices.size() * 2);
  for (const auto& e : t.edge_vertices) {
    pairs.emplace_back(e[0], e[1]);
    pairs.emplace_back(e[1], e[0]);
  }
  t.vertex_neighbors = build_csr(nv, pairs);
  pairs.clear();
  for (int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t v = T[f][k];
      if (k > 0 && (v == T[f][0] || (k == 2 && v == T[f][1]))) continue;
      pairs.emplace_back(v, f);
    }
  }
  t.vertex_faces = build_csr(nv, pairs);
}

// Components of faces over manifold edges, numbered in order of their smallest face.
void face_components(Topology& t) {
  const int32_t nf = t.num_faces();
  t.face_component.assign(nf, -1);
  std::vector<int32_t> stack;
  for (int32_t f = 0; f < nf; ++f) {
    if (t.face_component[f] >= 0) continue;
    const int32_t c = t.num_components++;
    t.face_component[f] = c;
    stack.push_back(f);
    while (!stack.empty()) {
      const int32_t g = stack.back();
      stack.pop_back();
      for (int32_t h : t.face_neighbors[g]) {
        if (h >= 0 && t.face_component[h] < 0) {
          t.face_component[h] = c;
          stack.push_back(h);
        }
      }
    }
  }
}

}  // namespace

// Faces, then edges (which read the face normals), vertex adjacency and components.
Topology build_topology(const TriMesh& mesh, double flat_angle) {
  Topology t;
  face_geometry(mesh, t);
  build_edges(mesh, flat_angle, t);
  vertex_adjacency(mesh, t);
  face_components(t);
  return t;
}

void k_ring(const Topology& topo, int32_t v, int k, std::vector<int32_t>& mark,
            std::vector<int32_t>& out, bool sorted, int32_t pass_limit) {
  out.clear();
  out.push_back(v);
  mark[v] = 0;
  size_t begin = 0;
  for (int ring = 1; ring <= k; ++ring) {
    const size_t end = out.size();
    for (size_t i = begin; i < end; ++i) {
      const int32_t u = out[i];
      if (i > 0 && topo.vertex_neighbors.size(u) > pass_limit) continue;
      for (const int32_t* w = topo.vertex_neighbors.begin(u); w != topo.vertex_neighbors.end(u);
           ++w) {
        if (mark[*w] < 0) {
          mark[*w] = ring;
          out.push_back(*w);
        }
      }
    }
    begin = end;
  }
  for (int32_t u : out) mark[u] = -1;
  if (sorted) std::sort(out.begin(), out.end());
}

double signed_volume(const TriMesh& mesh) {
  if (mesh.num_vertices() == 0) return 0.0;
  Vec3 ref = Vec3::Zero();
  for (const Vec3& p : mesh.positions()) ref += p;
  ref /= static_cast<double>(mesh.num_vertices());
  double v = 0.0;
  for (const Tri& t : mesh.triangles()) {
    const Vec3 a = mesh.position(t[0]) - ref, b = mesh.position(t[1]) - ref,
               c = mesh.position(t[2]) - ref;
    v += a.dot(b.cross(c));
  }
  return v / 6.0;
}

}  // namespace cefm
