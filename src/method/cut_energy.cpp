// Builds the paper's face labeling problem (Eqs. 1-4) from a mesh's topology.
#include "method/cut_energy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cefm {

CutEnergy initial_cut_energy(const GraphCutParams& params) {
  CutEnergy e;
  e.lambda = params.lambda;
  e.mu = params.mu;
  e.eps = params.eps;
  e.convex_edge_factor = params.convex_edge_factor;
  e.normalize_edge_lengths = params.normalize_edge_lengths;
  e.use_angle_term = true;
  e.use_sdf_term = true;
  return e;
}

LabelingProblem initial_cut_problem(const Topology& topo, const std::vector<double>& nsdf,
                                    const std::vector<double>& posteriors, int k,
                                    const GraphCutParams& params) {
  return face_cut_problem(topo, {}, posteriors, k, nsdf, initial_cut_energy(params));
}

LabelingProblem face_cut_problem(const Topology& topo, const std::vector<int32_t>& faces,
                                 const std::vector<double>& probabilities, int k,
                                 const std::vector<double>& nsdf, const CutEnergy& energy) {
  const int32_t num_faces = topo.num_faces();
  if (k < 1) throw std::invalid_argument("face_cut_problem: k must be >= 1");
  if (!(energy.eps > 0.0) || !(energy.lambda >= 0.0) || !(energy.mu >= 0.0) ||
      !(energy.convex_edge_factor >= 0.0)) {
    throw std::invalid_argument("face_cut_problem: need eps > 0, lambda, mu, factor >= 0");
  }
  const bool all = faces.empty();
  const int32_t n = all ? num_faces : static_cast<int32_t>(faces.size());
  std::vector<int32_t> local;  // mesh face -> node, -1 outside the subset
  if (!all) {
    local.assign(static_cast<size_t>(num_faces), -1);
    for (int32_t i = 0; i < n; ++i) {
      const int32_t f = faces[i];
      if (f < 0 || f >= num_faces || local[f] >= 0) {
        throw std::invalid_argument("face_cut_problem: face index out of range or repeated");
      }
      local[f] = i;
    }
  }
  if (probabilities.size() != static_cast<size_t>(n) * static_cast<size_t>(k)) {
    throw std::invalid_argument("face_cut_problem: probabilities are not #faces x k");
  }
  if (energy.use_sdf_term && nsdf.size() != static_cast<size_t>(num_faces)) {
    throw std::invalid_argument("face_cut_problem: nsdf size differs from the face count");
  }

  LabelingProblem problem;
  problem.num_nodes = n;
  problem.num_labels = k;
  problem.unary.resize(probabilities.size());
  for (size_t i = 0; i < probabilities.size(); ++i) {
    const double p = probabilities[i];
    if (std::isnan(p)) throw std::invalid_argument("face_cut_problem: NaN probability");
    problem.unary[i] = -std::log(std::clamp(p, 0.0, 1.0) + energy.eps);  // Eq. 2
  }

  double length_scale = 1.0;
  if (energy.normalize_edge_lengths && topo.mean_edge_length > 0.0) {
    length_scale = 1.0 / topo.mean_edge_length;
  }
  constexpr double kPi = 3.14159265358979323846;
  const int32_t num_edges = topo.num_edges();
  problem.edges.reserve(static_cast<size_t>(num_edges));
  problem.edge_weights.reserve(static_cast<size_t>(num_edges));
  for (int32_t e = 0; e < num_edges; ++e) {
    const int32_t f = topo.edge_faces[e][0], g = topo.edge_faces[e][1];
    if (f < 0 || g < 0 || topo.edge_face_count[e] != 2) continue;  // boundary / non-manifold
    const int32_t u = all ? f : local[f];
    const int32_t v = all ? g : local[g];
    if (u < 0 || v < 0) continue;
    const double l = topo.edge_lengths[e] * length_scale;
    double w = 0.0;
    if (energy.use_angle_term) {  // Eq. 3
      double t = std::clamp(topo.edge_angles[e] / kPi, 0.0, 1.0);
      if (topo.edge_kinds[e] == EdgeKind::kConvex) {
        t = std::min(t * energy.convex_edge_factor, 1.0);
      }
      w += energy.lambda * l * (1.0 - std::log(t + energy.eps));
    }
    if (energy.use_sdf_term) {  // Eq. 4
      const double d = std::clamp(std::abs(nsdf[f] - nsdf[g]), 0.0, 1.0);
      if (std::isnan(d)) throw std::invalid_argument("face_cut_problem: NaN nsdf");
      w += energy.mu * l * (1.0 - std::log(d + energy.eps));
    }
    problem.edges.push_back({std::min(u, v), std::max(u, v)});
    problem.edge_weights.push_back(w);
  }
  return problem;
}

}  // namespace cefm
