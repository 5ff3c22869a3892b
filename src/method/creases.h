// Cuts along closed concave creases (cefm's own; not in the paper). The minima rule (Hoffman
// and Richards 1984) says parts meet along concave creases. Where a sphere sits on a box, a
// collar rings a shaft or a leg meets a table top, the surface has a sharp concave crease that
// closes on itself, yet the SDF cut and the fast-marching splits put their boundaries beside
// it, on the convex rims and on smooth surface, and the final merge, which sees no concave
// boundary, can join everything into one part.
//
// The creases are read at the scale of parts (method/concavity.h): a face lies on a crease
// when the concave bend of its disk stands for a crease of more than CreaseParams::angle_deg,
// or of more than weak_angle_deg when it shares a corner with such a face, and so on
// (hysteresis: a crease that softens for a few faces still closes). The crease regions are
// the components of the faces off the creases; every face on a crease joins the region it
// is nearest to along the surface (centroid to centroid), so that two regions meet along the
// middle of the crease between them. A crease that does not close separates nothing, so
// faint seams and open grooves leave the regions whole. Regions under min_region_fraction of
// the area join the neighbour they share the longest boundary with (an eye socket, a rivet).
//
// split_at_creases cuts every part by the regions: a part that crosses a closed crease
// becomes one piece per side, so part boundaries that ran beside a crease now run on it and
// the final merge, which never joins across a boundary made of concave edges, keeps them.
// Pieces under min_piece_fraction of the area join a neighbouring piece, of their own
// region where there is one.
#pragma once

#include <cefm/params.h>

#include <cstdint>
#include <vector>

#include "core/topology.h"
#include "method/concavity.h"

namespace cefm {

// Per face: 1 on a crease, from each face's concavity (radians, SurfaceScale::face_concavity).
std::vector<uint8_t> crease_faces(const Topology& topo, const std::vector<double>& concavity,
                                  const CreaseParams& params);

// Per face: its crease region, 0..n-1 in the order of each region's smallest face. Throws
// std::invalid_argument when `concavity` does not hold one value per face.
std::vector<int32_t> crease_regions(const Topology& topo, const std::vector<double>& concavity,
                                    const CreaseParams& params);

// On a surface read at its own edges (SurfaceScale::at_scale false), the creases are edges: a
// manifold edge concave by more than angle_deg, or by more than weak_angle_deg when it meets
// a crease edge at a vertex, and so on; the regions are the faces' components when crease
// edges are not crossed, small ones joined as above. A crease one edge wide needs no band,
// and the edges of a clean mesh say exactly where it runs. Throws std::invalid_argument when
// `edges` does not hold one value per edge.
std::vector<uint8_t> crease_edges(const Topology& topo, const EdgeAngles& edges,
                                  const CreaseParams& params);
std::vector<int32_t> crease_regions(const Topology& topo, const EdgeAngles& edges,
                                    const CreaseParams& params);

// Per face: labels 0..m-1 (in the order of each part's smallest face) of the parts of
// `labels` cut by `regions`, with small pieces joined as above. Throws std::invalid_argument
// when the arrays do not match the topology or a label is negative.
std::vector<int32_t> split_at_creases(const Topology& topo, const std::vector<int32_t>& labels,
                                      const std::vector<int32_t>& regions,
                                      const CreaseParams& params);

}  // namespace cefm
