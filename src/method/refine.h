// Boundary refinement onto concave creases (cefm's own; not in the paper). The minima rule
// (Hoffman and Richards 1984) says parts meet along concave creases; the SDF cut and the
// fast-marching splits put boundaries near them but rarely on them. This step moves every
// part boundary, within a band of faces around it, to the cheapest cut by a measure that makes
// concave edges cheap to cut and convex and flat ones dearer (the min cut in a fuzzy region of
// Katz and Tal 2003, here one multi-label alpha expansion per connected piece of the band).
// It runs after the crease cut and before the final merge, when RefineParams::enabled and
// the merge runs (docs/METHOD.md, "Boundary refinement").
//
// Input: a mesh, its topology, per-face labels 0..n-1 (parts need not be connected) and
// RefineParams. Output: per-face labels 0..m-1 in the order of each part's smallest face,
// parts connected over manifold edges. Faces outside the band keep their part; a face in the
// band may only take the label of a part within the band's width of it. Deterministic.
#pragma once

#include <cefm/params.h>

#include <cstdint>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"
#include "method/concavity.h"

namespace cefm {

// The cost of cutting the manifold edge e (Katz and Tal 2003, Sec. 4.3):
//   (l_e / mean l) / (1 + d_e / mean d),   d_e = eta_e (1 - cos theta_e),
// eta_e = 1 on concave edges and params.convex_eta on convex and flat ones, theta_e and the
// kind as `angles` has them (the surface at the scale of parts, method/concavity.h), the means
// over the mesh's manifold edges.
std::vector<double> crease_cut_costs(const Topology& topo, const EdgeAngles& angles,
                                     const RefineParams& params);

// Throws std::invalid_argument when labels do not match the mesh or one is negative.
std::vector<int32_t> refine_boundaries(const TriMesh& mesh, const Topology& topo,
                                       const EdgeAngles& angles, const std::vector<int32_t>& labels,
                                       const RefineParams& params);

}  // namespace cefm
