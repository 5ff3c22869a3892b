// The fast-marching split of one part into two (paper Sec. 3.2.3, Eq. 8; docs/METHOD.md step 7).
//
// Input: a mesh, its topology, the part (mesh face indices, any order), per-vertex local
// depth (#V, kernels/local_depth.h) and per-face normalised SDF (#F, in [0,1]). Output: a
// label 0/1 per part face (in the order of `part_faces`), the two sides as sorted face
// lists, the seed pair and the samples. Where the part cannot be split (fewer than two
// distinct reachable samples, or one side empty after smoothing) `split` is false and every
// face has label 0. Each side may be disconnected: splitting sides into connected parts is
// the caller's job (kernels/heuristic.h).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/fast_marching.h"
#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"

namespace cefm {

struct SplitResult {
  std::vector<int32_t> labels;             // per part face, in the order of part_faces: 0 or 1
  std::vector<int32_t> faces[2];           // mesh faces of each side, ascending
  bool split = false;                      // both sides non-empty
  std::array<int32_t, 2> seeds{{-1, -1}};  // seed vertices (label 0, label 1)
  std::vector<int32_t> samples;            // farthest-point samples, in the order chosen
  double seed_geodesic = 0.0;              // GD of the seed pair
  double seed_ratio = 0.0;                 // r = GD / ED of the seed pair (Eq. 8)
  int32_t changed_by_smoothing = 0;        // faces whose label the graph cut changed
};

// Splits a part in five steps (Sec. 3.2.3), on `scratch`'s buffers (its region is set to
// the part; its update rule is set from params.geodesic_update):
//  1. Sampling: farthest-point sampling of params.samples vertices by geodesic distance. The
//     first sample is the part vertex farthest from the part's lowest-index vertex; each next
//     one maximises the distance to the samples so far, that distance being the minimum of
//     the single-source runs from every earlier sample (what a multi-source run computes, up
//     to discretisation), so each sample's one run serves both the sampling and the GD table.
//     Ties go to the lower vertex index; sampling stops early when no vertex is farther than 0.
//  2. Seeds (Eq. 8): GD(i, j) for i < j is read from sample j's run, ED is the straight
//     distance; pairs are sorted by GD descending (ties by (i, j)), and among the first
//     params.top_pairs the one with the largest r = GD / ED wins (ties to the earlier pair).
//  3. Local-depth sums: one run per seed; in accept order S(v) = LD'(v) + S(upwind(v)) with
//     S(seed) = LD'(seed), LD' = LD or max(LD, 0) when params.clamp_negative_depth.
//     Vertices a seed cannot reach get S = +inf for it.
//  4. Labels: a vertex takes the seed with the smaller sum (ties to seed 0); a face takes the
//     majority of its three vertex labels.
//  5. Smoothing: alpha-expansion (kernels/graph_cut.h) from those labels, with unary e1 and
//     pairwise e3 only (Eq. 1 without e2; mu = params.mu, eps = params.eps, edge lengths
//     normalised by the mean edge length). For face f with mean sums S0, S1 over its
//     vertices, P(f|0) = S1 / (S0 + S1) and P(f|1) = S0 / (S0 + S1). Sums can be negative
//     (LD < 0 on convex regions) or zero, so every sum is first shifted by the same amount,
//     s -> s - min + tau with min the smallest face mean over the part and tau = 1e-6 times
//     the spread of the means (1e-12 if they are all equal); when every mean is already
//     positive nothing is shifted and the paper's ratio is used as is. A face with an
//     infinite mean on one side gets P = 1 for the other side (0.5 each if both are
//     infinite).
// Throws std::invalid_argument when array sizes do not match the mesh or a face is out of
// range; an empty part gives split = false.
SplitResult split_part(const TriMesh& mesh, const Topology& topo,
                       const std::vector<int32_t>& part_faces,
                       const std::vector<double>& local_depth, const std::vector<double>& nsdf,
                       const SplitParams& params, FastMarching& scratch);

}  // namespace cefm
