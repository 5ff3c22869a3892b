// Geometry and connectivity of a mesh, computed once and shared by every kernel.
//
// Faces: unit normals (zero for a zero-area face), areas, centroids. Edges: each unique
// undirected edge once, its length, the faces using it; across a manifold edge (exactly two
// faces) the angle between the two face normals (0 on a flat surface, up to pi) and whether
// it is convex, concave or flat. Vertices: area-weighted unit normals (paper Eq. 6), one-ring
// neighbours and incident faces in CSR form. Components of faces connected over manifold
// edges. All arrays are indexed by the mesh's own vertex, face and edge numbers.
#pragma once

#include "core/tri_mesh.h"

#include <cstdint>
#include <limits>
#include <vector>

namespace cefm {

// Compressed rows: row i is items[offsets[i] .. offsets[i+1]).
struct Csr {
  std::vector<int32_t> offsets;
  std::vector<int32_t> items;
  int32_t size(int32_t i) const { return offsets[i + 1] - offsets[i]; }
  const int32_t* begin(int32_t i) const { return items.data() + offsets[i]; }
  const int32_t* end(int32_t i) const { return items.data() + offsets[i + 1]; }
};

enum class EdgeKind : int8_t { kConcave = -1, kFlat = 0, kConvex = 1, kBoundary = 2,
                               kNonManifold = 3 };

struct Topology {
  // Per face.
  std::vector<Vec3> face_normals;
  std::vector<double> face_areas;
  std::vector<Vec3> face_centroids;
  std::vector<std::array<int32_t, 3>> face_edges;      // edge of (v[i], v[(i+1)%3])
  std::vector<std::array<int32_t, 3>> face_neighbors;  // across face_edges[i]; -1 if none
  // Per edge (v0 < v1).
  std::vector<std::array<int32_t, 2>> edge_vertices;
  std::vector<double> edge_lengths;
  std::vector<std::array<int32_t, 2>> edge_faces;  // -1 where absent; both set iff manifold
  std::vector<int32_t> edge_face_count;
  std::vector<double> edge_angles;  // angle between the two face normals, [0, pi]; 0 if none
  std::vector<EdgeKind> edge_kinds;
  // Per vertex.
  std::vector<Vec3> vertex_normals;  // area-weighted mean of face normals, normalised
  Csr vertex_neighbors;              // one-ring, sorted ascending
  Csr vertex_faces;                  // incident faces, ascending
  // Components over manifold edges.
  std::vector<int32_t> face_component;
  int32_t num_components = 0;
  double total_area = 0.0;
  double mean_edge_length = 0.0;

  int32_t num_faces() const { return static_cast<int32_t>(face_areas.size()); }
  int32_t num_vertices() const { return static_cast<int32_t>(vertex_normals.size()); }
  int32_t num_edges() const { return static_cast<int32_t>(edge_lengths.size()); }
};

// Builds everything above in O(F log F). Angles below `flat_angle` radians count as flat.
Topology build_topology(const TriMesh& mesh, double flat_angle = 1e-9);

// Vertices within k rings of v (v itself included; ascending when `sorted`, else ring by
// ring), using `mark` (size #V, all -1 on entry, restored on exit) as scratch so repeated
// calls allocate nothing. Rings are walked from v and from every gathered vertex with at most
// `pass_limit` neighbours; others (hubs: the apex of a huge fan) are gathered but not walked
// from, so that near a hub each call takes time in the hub's valence, not its square.
void k_ring(const Topology& topo, int32_t v, int k, std::vector<int32_t>& mark,
            std::vector<int32_t>& out, bool sorted = true,
            int32_t pass_limit = std::numeric_limits<int32_t>::max());

// The face across side s of face f when that edge is manifold (exactly two faces), else -1.
inline int32_t manifold_neighbor(const Topology& topo, int32_t f, int s) {
  const size_t fs = static_cast<size_t>(f);
  const int32_t g = topo.face_neighbors[fs][static_cast<size_t>(s)];
  if (g < 0) return -1;
  return topo.edge_face_count[static_cast<size_t>(topo.face_edges[fs][static_cast<size_t>(s)])] == 2
             ? g
             : -1;
}

// Signed volume enclosed by the given triangles (divergence theorem); positive for a closed
// outward-oriented surface.
double signed_volume(const TriMesh& mesh);

}  // namespace cefm
