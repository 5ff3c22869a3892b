// Convexity of a part: C(P) = Volume(P) / Volume(ConvexHull(P)) (paper Eq. 5, Sec. 3.2.1).
//
// Input: a mesh, its topology and a part given as face indices (or a per-face label array
// for the batch form). The part is usually an open surface: each boundary loop is closed by
// a fan to the loop's vertex centroid and |signed volume| is taken by the divergence theorem
// about the part's vertex centroid. The hull is that of the part's vertices (CGAL, exact
// predicates). No value: a degenerate part (fewer than 4 distinct vertices, or hull volume
// <= ConvexityParams::degenerate_hull_ratio * bbox_diagonal^3) reports C = 1 and
// `degenerate = true`: it is treated as convex and never split.
//
// C is clamped to [0, 1]. The closed part lies inside the hull of its vertices (every cap
// triangle spans loop vertices and their centroid), so |volume| exceeds the hull volume only
// by rounding on convex parts or where the closed surface overlaps itself (winding number
// above 1); neither is evidence of a concavity. `volume` and `hull_volume` stay unclamped.
#pragma once

#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"

#include <cstdint>
#include <vector>

namespace cefm {

struct PartConvexity {
  double volume = 0.0;       // |signed volume| of the part closed along its boundary loops
  double hull_volume = 0.0;  // volume of the convex hull of the part's vertices
  double convexity = 1.0;    // volume / hull_volume, clamped to [0, 1]; 1 when degenerate
  bool degenerate = false;   // flat, tiny or fewer than 4 vertices: C has no meaning
  int boundary_loops = 0;    // closed loops of edges used once within the part
};

// Convexity of the part made of `part_faces` (any order; repeats ignored). Edges used by
// exactly one face of the part are its boundary; they are walked into closed loops, a loop
// that visits a vertex twice (pinched boundary) being split there into simple loops. Where
// a walk cannot close (faces of inconsistent orientation), the open chain is closed by its
// chord and the volume is approximate. Throws std::invalid_argument on a face index out of
// range or a topology that does not belong to the mesh.
PartConvexity part_convexity(const TriMesh& mesh, const Topology& topo,
                             const std::vector<int32_t>& part_faces,
                             const ConvexityParams& params = {});

// part_convexity of every part p in [0, num_parts), part p being the faces with labels[f]
// == p. Parts run in parallel; results do not depend on the thread count. Throws
// std::invalid_argument when labels.size() != #F or a label lies outside [0, num_parts).
std::vector<PartConvexity> parts_convexity(const TriMesh& mesh, const Topology& topo,
                                           const std::vector<int32_t>& labels, int num_parts,
                                           const ConvexityParams& params = {});

// The split criterion of Sec. 3.2.1: C(P) < threshold, never for a degenerate part.
bool needs_split(const PartConvexity& part, const ConvexityParams& params);

}  // namespace cefm
