// Multi-label energy minimisation by alpha-expansion (Boykov, Veksler, Zabih, PAMI 2001) for
// the Potts energy E(x) = sum_p unary(p, x_p) + sum_(p,q) w_pq [x_p != x_q] (paper Eq. 1),
// each expansion solved exactly by a minimum s-t cut (Kolmogorov and Zabih 2004).
//
// Input: a graph as plain arrays (node-major unary costs, undirected edges with weights >= 0);
// output: one label in [0, num_labels) per node. Max flow runs on cefm's own Boykov-Kolmogorov
// solver over contiguous arrays (Boykov and Kolmogorov, PAMI 2004) or on Boost.Graph's
// boykov_kolmogorov_max_flow; both give the same flow value.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace cefm {

struct LabelingProblem {
  int32_t num_nodes = 0;
  int32_t num_labels = 0;
  std::vector<double> unary;                  // node-major, num_nodes x num_labels
  std::vector<std::array<int32_t, 2>> edges;  // undirected, endpoints in [0, num_nodes)
  std::vector<double> edge_weights;           // Potts cost when labels differ, >= 0
};

// Whole alpha-expansion (k = 3, paper energy, GMM posteriors of the Embree SDF), CPU time per
// run, GCC 12 -O3, bench/bench_stage1.cpp (BM_AlphaExpansion):
//   PSB mesh   faces    kCefm    kBoost (adjacency_list<vecS, vecS>)
//   1          9,408    4.8 ms   36 ms
//   61        10,796    7.9 ms   64 ms
//   2         20,096   14 ms    187 ms
// Both give identical labels (the source side of a minimum cut is unique); kCefm is the
// default, kBoost stays selectable for cross-checks.
enum class MaxFlowBackend { kCefm = 0, kBoost = 1, kDefault = kCefm };

// An s-t network: per node the capacities from the source and to the sink, and arcs (u, v)
// with capacity u->v and v->u. All capacities must be finite and >= 0.
struct FlowNetwork {
  int32_t num_nodes = 0;
  std::vector<double> source_caps;  // num_nodes
  std::vector<double> sink_caps;    // num_nodes
  std::vector<std::array<int32_t, 2>> arcs;
  std::vector<double> caps;          // per arc, u -> v
  std::vector<double> reverse_caps;  // per arc, v -> u
};

struct MaxFlowResult {
  double flow = 0.0;
  // 1 where the node is on the sink's side of a minimum cut (it cannot be reached from the
  // source in the residual network), else 0.
  std::vector<uint8_t> sink_side;
};

// Maximum flow and a minimum cut. Throws std::invalid_argument on malformed input.
MaxFlowResult max_flow(const FlowNetwork& network,
                       MaxFlowBackend backend = MaxFlowBackend::kDefault);

// Sum of unary costs plus the weights of edges whose endpoints' labels differ.
double labeling_energy(const LabelingProblem& problem, const std::vector<int32_t>& labels);

// Alpha-expansion from `initial` (argmin of the unary costs when empty). A cycle tries every
// label once, in order 0..num_labels-1; an expansion is kept only when it lowers the energy
// strictly (by more than 1e-12 relative, so rounding cannot make it cycle); it stops after a
// cycle that changes nothing or after max_cycles cycles. Throws std::invalid_argument on
// malformed input (sizes, labels out of range, negative or non-finite weights).
std::vector<int32_t> alpha_expansion(const LabelingProblem& problem, std::vector<int32_t> initial,
                                     int max_cycles,
                                     MaxFlowBackend backend = MaxFlowBackend::kDefault);

// Index of the smallest unary cost of every node (ties to the lower label).
std::vector<int32_t> argmin_labels(const LabelingProblem& problem);

}  // namespace cefm
