// Connected parts of a face labeling (paper Sec. 3.1, last step; docs/METHOD.md step 4).
//
// Faces of one label that are not connected over manifold edges become separate parts (flood
// fill over Topology::face_neighbors). Parts are numbered 0..n-1 in the order of their
// smallest face index. merge_small_parts is cefm's own guard, not the paper's: a part below
// PartsParams::min_faces faces or min_area_fraction of the area joins the neighbour it shares
// the longest boundary with; a part with no neighbour stays. Inputs are per-face arrays.
#pragma once

#include <cefm/params.h>

#include "core/labels.h"
#include "core/topology.h"

#include <cstdint>
#include <vector>

namespace cefm {

// One part id per face. Labels may be any integers (only equality matters).
std::vector<int32_t> connected_parts(const Topology& topo, const std::vector<int32_t>& labels);

// Merges small parts (smallest area first, ties by face count then part id; core/region_graph.h)
// until none is left that has a neighbour, then renumbers 0..n-1 by smallest face index.
// `parts` may be any non-negative per-face labeling; parts are not required to be connected.
// Throws std::invalid_argument on a size mismatch or a negative label.
std::vector<int32_t> merge_small_parts(const Topology& topo, std::vector<int32_t> parts,
                                       const PartsParams& params);

}  // namespace cefm
