// The labeling problem of the paper's graph cut over mesh faces (Eqs. 1-4, docs/METHOD.md step 3):
// unary e1(f, x) = -log(P(f | x) + eps); across every manifold edge (f, g) the Potts weight
// lambda * l_fg * (1 - log(theta_fg / pi + eps)) + mu * l_fg * (1 - log(d_fg + eps)).
//
// Inputs: a Topology, per-face probabilities (#faces x k, row-major, each clamped to [0,1]),
// per-face normalised SDF (in [0,1]; only read when e3 is on). theta_fg / pi is clamped to
// [0,1] and multiplied by convex_edge_factor first on convex edges (CGAL's 0.08 idea); d_fg is
// clamped to [0,1], so every weight is >= 0. l_fg is the edge length, divided by the mesh's
// mean edge length when normalize_edge_lengths. Boundary and non-manifold edges carry no term.
#pragma once

#include "geometry/graph_cut.h"
#include <cefm/params.h>
#include "core/topology.h"

#include <cstdint>
#include <vector>

namespace cefm {

// The terms and constants of one cut. Built from GraphCutParams for the initial
// segmentation (face_cut_energy); the split's smoothing sets use_angle_term = false.
struct CutEnergy {
  double lambda = 1.0;              // weight of e2 (Eq. 1)
  double mu = 0.8;                  // weight of e3 (Eq. 1)
  double eps = 1e-3;                // eps of Eqs. 2-4
  double convex_edge_factor = 1.0;  // theta multiplier on convex edges
  bool normalize_edge_lengths = true;
  bool use_angle_term = true;  // include e2
  bool use_sdf_term = true;    // include e3
};

// The energy of the initial segmentation: both smoothness terms, constants from params.
CutEnergy initial_cut_energy(const GraphCutParams& params);

// docs/METHOD.md step 3 over all faces: nodes are faces, labels the k GMM components.
LabelingProblem initial_cut_problem(const Topology& topo, const std::vector<double>& nsdf,
                                    const std::vector<double>& posteriors, int k,
                                    const GraphCutParams& params);

// General form over a subset of faces: node i is face faces[i] (distinct, ascending or not);
// probabilities are #faces.size() x k, row-major, in that order; only edges whose two faces
// are both in the subset are kept. nsdf is indexed by mesh face and may be empty when
// use_sdf_term is false. An empty `faces` means every face, in order.
LabelingProblem face_cut_problem(const Topology& topo, const std::vector<int32_t>& faces,
                                 const std::vector<double>& probabilities, int k,
                                 const std::vector<double>& nsdf, const CutEnergy& energy);

}  // namespace cefm
