// Gaps between the pieces of a mesh: for pieces that share no edge (separate components,
// parts the merge leaves apart, loose objects in one file), the smallest distance between a
// vertex of one and a vertex of another, found on uniform grids of vertex positions.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "core/region_graph.h"
#include "core/tri_mesh.h"

namespace cefm {

// The smallest distance found between two pieces (RegionGraph's sum is the minimum here).
struct Gap {
  double d = std::numeric_limits<double>::infinity();
  Gap& operator+=(const Gap& o) {
    d = std::min(d, o.d);
    return *this;
  }
};

// Candidate gaps between pieces: `labels` gives each face a label, `piece` each label the
// piece it belongs to (a label id, so 0..piece.size()-1; -1 for a label without faces), and
// the graph returned links piece names. Found from vertex positions on uniform grids: first
// every (vertex, piece) point against every point in its and the neighbouring cells, a cell
// being diagonal / sqrt(#points), so that a gap below the cell size is exact; then cells twice
// as large each round, until the pieces form one connected graph (at the latest when one cell
// spans the mesh), comparing one point per cell and piece (its first) between pieces not yet
// connected, and then, for each pair of pieces, the two closest such groups point by point
// (up to 2^22 distances). A gap found on a coarse grid is an upper bound of the true one,
// exact when the closest points lie in the groups compared. Pieces sharing a vertex have gap
// 0. About linear in the points per round, rounds logarithmic in the points. `interrupt`,
// when given, is called now and then and may throw to stop.
RegionGraph<Gap> proximity_graph(const TriMesh& mesh, const std::vector<int32_t>& labels,
                                 const std::vector<int32_t>& piece, int32_t num_pieces,
                                 const std::function<void()>& interrupt);

}  // namespace cefm
