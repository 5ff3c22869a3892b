// Geodesic distance on a triangle mesh by fast marching (Kimmel and Sethian 1998, "Computing
// geodesic paths on manifolds"), with their unfolding step for obtuse triangles (Sec. 4).
//
// Input: a mesh, its topology, an optional region (a set of faces; default all faces) and one
// or more source vertices in the region. Output: per mesh vertex (#V) the distance to the
// nearest source measured inside the region, the upwind vertex each value came from and
// the order vertices were accepted in. Vertices outside the region, or not reachable from a
// source inside it, keep +infinity and upwind -1.
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "core/tri_mesh.h"
#include "core/topology.h"

namespace cefm {

// A reusable solver: buffers are allocated once per mesh and reused by every run, so many
// runs on one region (farthest-point sampling, one run per seed) allocate nothing.
//
// Update rule. When a vertex u is accepted, every not yet accepted vertex v of every region
// face around u is updated from that face, using accepted values only:
//  - edge (Dijkstra-like) updates T(a) + |va| from each accepted corner a;
//  - the triangle update from the two other corners when both are accepted and the angle at
//    v is not obtuse, valid only when the characteristic arrives from inside the triangle
//    (else the edge updates stand). The front through the two corners is a plane wave
//    (Kimmel-Sethian, the default) or a circle around a virtual point source (Novotni-Klein
//    2002, exact on flat meshes);
//  - at an obtuse corner, the region faces beyond the opposite edge are unfolded into the
//    triangle's plane until a vertex w lies in the section where both angles (a v w) and
//    (w v b) are at most 90 degrees; the triangle update then runs on the two virtual acute
//    triangles (v, a, w) and (v, w, b), plus an edge update along the segment v-w'
//    (accepting w revisits v). If no such vertex is found within a few unfoldings, only the
//    edge updates are used.
// Upwind. For an edge update the upwind vertex is the other end of the edge. For a triangle
// update it is the one of the two supporting vertices whose direction from v makes the
// smaller angle with the characteristic (the direction the front arrived from). After an
// unfolding the virtual vertex w can be upwind: it is no neighbour of v but a vertex of the
// unfolded strip beyond the opposite edge, reached by a straight segment across it. Either
// way the upwind vertex was accepted before v with a value no larger, so following it from
// any vertex reaches a source along a polyline close to the geodesic.
// Several sources. A triangle update needs both supporting vertices reached from the same
// source; where two fronts meet only edge updates apply, so two adjacent sources are never
// taken for a line source (which would give values below the straight-line distance).
class FastMarching {
 public:
  // The front through the two supporting vertices of a triangle update: a plane wave
  // (Kimmel-Sethian) or a circle around a virtual point source (Novotni-Klein).
  enum class Update { kPlaneWave, kPointSource };
  // The region a new solver starts on: the whole mesh, or none (every run throws until a
  // region is set), which saves building the whole mesh's tables when all runs are on parts.
  enum class Start { kWholeMesh, kEmptyRegion };
  FastMarching(const TriMesh& mesh, const Topology& topo, Update update = Update::kPlaneWave,
               Start start = Start::kWholeMesh);

  // The local solver used by later runs.
  void set_update(Update update) { update_ = update; }
  Update update() const { return update_; }

  // Restricts later runs to these faces (any order, duplicates ignored; a face with a
  // repeated vertex index carries no distance and is left out). Throws
  // std::invalid_argument on an index out of range (the region is then unchanged). Takes
  // time in the sizes of this region and the last one, not the mesh's, when both are small.
  void set_region(const std::vector<int32_t>& faces);
  // Same, from a per-face mask (#F, nonzero = in the region).
  void set_region_mask(const std::vector<uint8_t>& face_mask);
  // The whole mesh (the state after construction).
  void set_whole_mesh();

  // Distances from the nearest of `sources` (vertices of the region; throws
  // std::invalid_argument otherwise or when empty). The reference stays valid until the next
  // run or region change.
  const std::vector<double>& run(const std::vector<int32_t>& sources);

  // Called at the start of every run (none by default): a caller's chance to stop a long
  // sequence of runs by throwing from it. The solver's state is then that of the last run.
  void set_interrupt(std::function<void()> interrupt) { interrupt_ = std::move(interrupt); }

  // Results of the last run, indexed by mesh vertex (#V).
  const std::vector<double>& distances() const { return dist_; }
  const std::vector<int32_t>& upwind() const { return upwind_; }  // -1: source or unreached
  // Index into `sources` of the source each vertex's value came from; -1 where unreached.
  const std::vector<int32_t>& nearest_source() const { return source_; }
  // Vertices in the order they were accepted (non-decreasing distance); unreached omitted.
  const std::vector<int32_t>& accepted_order() const { return order_; }

  // The current region.
  const std::vector<int32_t>& region_faces() const { return region_faces_; }
  const std::vector<int32_t>& region_vertices() const { return region_vertices_; }  // ascending
  bool face_in_region(int32_t f) const { return face_in_[static_cast<size_t>(f)] != 0; }
  bool vertex_in_region(int32_t v) const { return local_[static_cast<size_t>(v)] >= 0; }
  // Position of mesh vertex v in region_vertices(); -1 outside the region.
  int32_t region_index(int32_t v) const { return local_[static_cast<size_t>(v)]; }

  const TriMesh& mesh() const { return mesh_; }
  const Topology& topology() const { return topo_; }

 private:
  // Geometry of one face corner (vertex v = corner i, a = corner i+1, b = corner i+2) and the
  // unfolding of an obtuse corner, as computed while the region is being set up.
  struct Corner {
    double la = 0.0, lb = 0.0;            // |va|, |vb|
    double aa = 0.0, ab = 0.0, bb = 0.0;  // Gram entries of (a - v, b - v)
    int32_t w = -1;                       // virtual vertex of the unfolding; -1 if none
    bool obtuse = false;
  };
  struct Unfolding {
    double ww = 0.0, aw = 0.0, wb = 0.0;  // |vw'|^2, (a-v).(w'-v), (w'-v).(b-v)
  };
  // The geometry of one triangle update at a vertex x with supporting vertices p and q, in the
  // Gram form the local solver takes. A region face corner has one, shared by its two corner
  // updates (p = a, q = b); an obtuse corner whose unfolding found a vertex w has one per
  // virtual triangle, (x, a, w) in the corner's own slot and (x, w, b) past the corners.
  struct TriangleGeometry {
    double len[2] = {0.0, 0.0};           // |xq|, |xp|: the edge update from u reads len[u is p]
    double pp = 0.0, pq = 0.0, qq = 0.0;  // Gram entries of (p - x, q - x)
  };
  // What accepting a vertex u does to one corner x of a region face: the edge update from u
  // and at most one triangle update through supporting vertices p and q, one of them u.
  // Only the updates that involve u are listed: those without u ran when their last
  // supporting vertex was accepted and cannot lower x further. Vertices are local indices
  // (positions in region_vertices_). The edge update's length |ux| is the geometry's |xp|
  // when u is p, else |xq| (along the unfolded segment for a virtual vertex). A vertex that is
  // the virtual vertex of a corner's unfolding has two entries for it, one per virtual
  // triangle, listed one after the other: the second repeats the first's edge update, which
  // then cannot lower x again.
  struct CornerUpdate {
    int32_t x = -1;  // the vertex updated
    // 2 * (the supporting vertex that is not u) + (1 if u is p); without a triangle update
    // (an obtuse corner with no unfolding) -1 if u is p, -2 if u is q.
    int32_t other = -2;
    int32_t geometry = -1;  // index into geometry_
  };
  // An obtuse region face corner found while the region is being set up.
  struct ObtuseCorner {
    int32_t corner = -1;  // 3 * (position in region_faces_) + corner
    int32_t w = -1;       // local index of the unfolding's virtual vertex; -1 if none
    int32_t virt = -1;    // index into geometry_ of the triangle (x, w, b); -1 if none
    Unfolding unfolding;
  };
  // Per region vertex during a run.
  struct State {
    double dist = 0.0;
    int32_t source = -1;  // index into the run's sources; -1 where unreached
    int32_t heap = -1;    // position in heap_; kAccepted once accepted; -1 otherwise
  };
  static constexpr int32_t kAccepted = -2;
  struct HeapEntry {
    double dist;
    int32_t v;  // local index; the order of local indices is that of mesh indices
  };

  // Builds the region's tables (below) from face_in_; finish_region runs the steps in order.
  void finish_region();
  void clear_region();
  void collect_region();
  void collect_listed_region(const std::vector<int32_t>& faces);
  void build_region_tables();
  Corner corner_geometry(const Tri& t, int i) const;
  int32_t find_obtuse_corners(std::vector<ObtuseCorner>& obtuse) const;
  void count_updates(const std::vector<ObtuseCorner>& obtuse);
  void fill_face_updates(const std::vector<ObtuseCorner>& obtuse);
  void fill_virtual_updates(const std::vector<ObtuseCorner>& obtuse);
  void unfold_corner(int32_t f, int i, Corner& c, Unfolding& u) const;
  // A local update (triangle_update or point_source_update in the .cpp), a template
  // argument so that the hot loop inlines it.
  using LocalSolver = double (*)(double tp, double tq, double pp, double pq, double qq, double lp,
                                 double lq, bool& prefer_p);
  template <LocalSolver solve>
  void march(const std::vector<int32_t>& sources);
  // Indexed binary min-heap on (distance, local vertex): insert or lower the key of v.
  void push(int32_t v, double d);
  int32_t pop();  // the vertex with the smallest (distance, vertex); the heap is not empty

  const TriMesh& mesh_;
  const Topology& topo_;
  Update update_;
  std::function<void()> interrupt_;
  std::vector<uint8_t> face_in_;  // 1 exactly on region_faces_ once a region is built
  std::vector<int32_t> local_;  // #V: index into region_vertices_, -1 outside the region
  std::vector<int32_t> region_faces_;
  std::vector<int32_t> region_vertices_;
  std::vector<int32_t> fill_;  // region set-up scratch, per region vertex
  // For each region vertex u (local), the updates accepting u triggers, in CSR form: the
  // corners of its region faces (faces ascending, corners in face order), then the corners
  // whose unfolding found u.
  std::vector<int32_t> update_offsets_;
  std::vector<CornerUpdate> updates_;
  // The triangle updates' geometry: 3 per region face (region_faces_ order), then one per
  // obtuse corner with an unfolding.
  std::vector<TriangleGeometry> geometry_;

  std::vector<State> state_;    // per region vertex
  std::vector<int32_t> from_;   // per region vertex: upwind (local), -1 if none
  std::vector<HeapEntry> heap_;

  // Results, per mesh vertex.
  std::vector<double> dist_;
  std::vector<int32_t> upwind_;
  std::vector<int32_t> source_;
  std::vector<int32_t> order_;
};

// One-off convenience: distances from `sources` over the whole mesh.
std::vector<double> geodesic_distance(const TriMesh& mesh, const Topology& topo,
                                      const std::vector<int32_t>& sources);

}  // namespace cefm
