// Alpha-expansion and max flow against brute force on small random graphs; the two max-flow
// back ends against each other; the mesh energy of Eqs. 1-4 on a folded sheet.
#include "geometry/graph_cut.h"
#include "method/cut_energy.h"
#include "testing/shapes.h"
#include "core/topology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace cefm {
namespace {

class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed) {}
  double unit() { return static_cast<double>(gen_() >> 11) / 9007199254740992.0; }
  int below(int n) { return static_cast<int>(gen_() % static_cast<uint64_t>(n)); }

 private:
  std::mt19937_64 gen_;
};

LabelingProblem random_problem(Rng& rng, int n, int labels, double edge_prob) {
  LabelingProblem p;
  p.num_nodes = n;
  p.num_labels = labels;
  for (int i = 0; i < n * labels; ++i) p.unary.push_back(3.0 * rng.unit());
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v) {
      if (rng.unit() < edge_prob) {
        p.edges.push_back({u, v});
        p.edge_weights.push_back(2.0 * rng.unit());
      }
    }
  }
  return p;
}

double brute_force_minimum(const LabelingProblem& p) {
  std::vector<int32_t> x(static_cast<size_t>(p.num_nodes), 0);
  double best = std::numeric_limits<double>::infinity();
  while (true) {
    best = std::min(best, labeling_energy(p, x));
    int i = 0;
    while (i < p.num_nodes && ++x[i] == p.num_labels) x[i++] = 0;
    if (i == p.num_nodes) break;
  }
  return best;
}

// Lowest energy reachable from `labels` by one alpha-expansion, over all alphas and subsets.
double best_expansion(const LabelingProblem& p, const std::vector<int32_t>& labels) {
  double best = std::numeric_limits<double>::infinity();
  for (int32_t alpha = 0; alpha < p.num_labels; ++alpha) {
    for (uint32_t mask = 0; mask < (1u << p.num_nodes); ++mask) {
      std::vector<int32_t> x = labels;
      for (int i = 0; i < p.num_nodes; ++i) {
        if (mask & (1u << i)) x[i] = alpha;
      }
      best = std::min(best, labeling_energy(p, x));
    }
  }
  return best;
}

TEST(AlphaExpansion, TwoLabelsReachTheGlobalOptimum) {
  Rng rng(1);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + rng.below(10);
    const auto p = random_problem(rng, n, 2, 0.5);
    const double optimum = brute_force_minimum(p);
    for (auto backend : {MaxFlowBackend::kCefm, MaxFlowBackend::kBoost}) {
      const auto labels = alpha_expansion(p, {}, 10, backend);
      EXPECT_NEAR(labeling_energy(p, labels), optimum, 1e-9) << "trial " << trial;
    }
  }
}

TEST(AlphaExpansion, ThreeLabelsWithinFactorTwoAndALocalMinimum) {
  Rng rng(2);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 2 + rng.below(9);
    const auto p = random_problem(rng, n, 3, 0.5);
    const double optimum = brute_force_minimum(p);
    const auto labels = alpha_expansion(p, {}, 20);
    const double energy = labeling_energy(p, labels);
    EXPECT_GE(energy, optimum - 1e-9);
    EXPECT_LE(energy, 2.0 * optimum + 1e-9) << "trial " << trial;  // BVZ 2001, Theorem 6.1
    EXPECT_GE(best_expansion(p, labels), energy - 1e-9) << "trial " << trial;
  }
}

TEST(AlphaExpansion, EnergyNeverRisesAcrossCycles) {
  Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const auto p = random_problem(rng, 40, 4, 0.15);
    const auto start = argmin_labels(p);
    double previous = labeling_energy(p, start);
    for (int cycles = 1; cycles <= 6; ++cycles) {
      const double e = labeling_energy(p, alpha_expansion(p, start, cycles));
      EXPECT_LE(e, previous) << "trial " << trial << " cycles " << cycles;
      previous = e;
    }
  }
}

TEST(AlphaExpansion, InitialLabelingIsArgminOfUnary) {
  LabelingProblem p;
  p.num_nodes = 3;
  p.num_labels = 3;
  p.unary = {0.5, 0.1, 0.9, 0.2, 0.2, 0.1, 0.0, 1.0, 1.0};
  EXPECT_EQ(argmin_labels(p), (std::vector<int32_t>{1, 2, 0}));
  EXPECT_EQ(alpha_expansion(p, {}, 5), (std::vector<int32_t>{1, 2, 0}));  // no edges
}

TEST(AlphaExpansion, BackendsGiveIdenticalLabels) {
  Rng rng(4);
  for (int trial = 0; trial < 5; ++trial) {
    const auto p = random_problem(rng, 120, 3, 0.05);
    EXPECT_EQ(alpha_expansion(p, {}, 10, MaxFlowBackend::kCefm),
              alpha_expansion(p, {}, 10, MaxFlowBackend::kBoost));
  }
}

TEST(AlphaExpansion, RejectsBrokenInput) {
  LabelingProblem p;
  p.num_nodes = 2;
  p.num_labels = 2;
  p.unary = {0, 1, 1, 0};
  p.edges = {{0, 1}};
  p.edge_weights = {-1.0};
  EXPECT_THROW(alpha_expansion(p, {}, 3), std::invalid_argument);
  p.edge_weights = {1.0};
  EXPECT_THROW(alpha_expansion(p, {0, 2}, 3), std::invalid_argument);
  p.edges = {{0, 2}};
  EXPECT_THROW(alpha_expansion(p, {}, 3), std::invalid_argument);
}

FlowNetwork random_network(Rng& rng, int n, double arc_prob) {
  FlowNetwork net;
  net.num_nodes = n;
  for (int i = 0; i < n; ++i) {
    net.source_caps.push_back(rng.unit() < 0.5 ? 4.0 * rng.unit() : 0.0);
    net.sink_caps.push_back(rng.unit() < 0.5 ? 4.0 * rng.unit() : 0.0);
  }
  for (int u = 0; u < n; ++u) {
    for (int v = u + 1; v < n; ++v) {
      if (rng.unit() < arc_prob) {
        net.arcs.push_back({u, v});
        net.caps.push_back(rng.unit() < 0.8 ? 3.0 * rng.unit() : 0.0);
        net.reverse_caps.push_back(rng.unit() < 0.5 ? 3.0 * rng.unit() : 0.0);
      }
    }
  }
  return net;
}

double cut_capacity(const FlowNetwork& net, const std::vector<uint8_t>& sink_side) {
  double c = 0.0;
  for (int i = 0; i < net.num_nodes; ++i) {
    c += sink_side[i] ? net.source_caps[i] : net.sink_caps[i];
  }
  for (size_t e = 0; e < net.arcs.size(); ++e) {
    const bool u = sink_side[net.arcs[e][0]], v = sink_side[net.arcs[e][1]];
    if (!u && v) c += net.caps[e];
    if (u && !v) c += net.reverse_caps[e];
  }
  return c;
}

TEST(MaxFlow, BackendsAgreeAndMatchTheBruteForceMinimumCut) {
  Rng rng(5);
  for (int trial = 0; trial < 80; ++trial) {
    const int n = 1 + rng.below(10);
    const auto net = random_network(rng, n, 0.5);
    double min_cut = std::numeric_limits<double>::infinity();
    for (uint32_t mask = 0; mask < (1u << n); ++mask) {
      std::vector<uint8_t> side(static_cast<size_t>(n));
      for (int i = 0; i < n; ++i) side[i] = (mask >> i) & 1u;
      min_cut = std::min(min_cut, cut_capacity(net, side));
    }
    const auto own = max_flow(net, MaxFlowBackend::kCefm);
    const auto boost = max_flow(net, MaxFlowBackend::kBoost);
    EXPECT_NEAR(own.flow, min_cut, 1e-9) << "trial " << trial;
    EXPECT_NEAR(boost.flow, min_cut, 1e-9) << "trial " << trial;
    EXPECT_NEAR(cut_capacity(net, own.sink_side), own.flow, 1e-9);
    // The set reachable from the source is the same for every maximum flow.
    EXPECT_EQ(own.sink_side, boost.sink_side) << "trial " << trial;
  }
}

TEST(MaxFlow, BackendsAgreeOnLargerSparseGraphs) {
  Rng rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    // A 30 x 30 grid with random terminal links: many augmenting paths and orphans.
    const int side = 30;
    FlowNetwork net;
    net.num_nodes = side * side;
    for (int i = 0; i < net.num_nodes; ++i) {
      net.source_caps.push_back(rng.unit() < 0.3 ? 5.0 * rng.unit() : 0.0);
      net.sink_caps.push_back(rng.unit() < 0.3 ? 5.0 * rng.unit() : 0.0);
    }
    for (int y = 0; y < side; ++y) {
      for (int x = 0; x < side; ++x) {
        const int i = y * side + x;
        if (x + 1 < side) {
          net.arcs.push_back({i, i + 1});
          net.caps.push_back(rng.unit());
          net.reverse_caps.push_back(rng.unit());
        }
        if (y + 1 < side) {
          net.arcs.push_back({i, i + side});
          net.caps.push_back(rng.unit());
          net.reverse_caps.push_back(rng.unit());
        }
      }
    }
    const auto own = max_flow(net, MaxFlowBackend::kCefm);
    const auto boost = max_flow(net, MaxFlowBackend::kBoost);
    EXPECT_NEAR(own.flow, boost.flow, 1e-9 * std::max(1.0, boost.flow)) << "trial " << trial;
    EXPECT_NEAR(cut_capacity(net, own.sink_side), own.flow, 1e-9 * std::max(1.0, own.flow));
    EXPECT_EQ(own.sink_side, boost.sink_side);
  }
}

// A unit-spaced sheet [0,2] x [0,1] whose half x > 1 is folded up by `angle` about the line
// x = 1: a valley (concave crease) seen from the +z side its normals face.
TriMesh folded_sheet(int n, double angle) {
  const TriMesh flat = grid(2.0, 1.0, 2 * n, n);
  std::vector<Vec3> positions = flat.positions();
  for (auto& p : positions) {
    if (p.x() > 1.0) {
      const double t = p.x() - 1.0;
      p = Vec3(1.0 + t * std::cos(angle), p.y(), t * std::sin(angle));
    }
  }
  return TriMesh(positions, flat.triangles());
}

TEST(MeshEnergy, WeightsFollowEquationsTwoToFour) {
  const Topology topo = build_topology(folded_sheet(4, 1.0));
  const int32_t nf = topo.num_faces();
  std::vector<double> nsdf(static_cast<size_t>(nf));
  for (int32_t f = 0; f < nf; ++f) nsdf[f] = topo.face_centroids[f].y();  // varies in [0,1]
  std::vector<double> post(static_cast<size_t>(nf) * 2, 0.5);
  post[0] = 1.0;
  post[1] = 0.0;
  GraphCutParams params;
  const auto p = initial_cut_problem(topo, nsdf, post, 2, params);
  EXPECT_EQ(p.num_nodes, nf);
  EXPECT_NEAR(p.unary[0], -std::log(1.0 + params.eps), 1e-12);
  EXPECT_NEAR(p.unary[1], -std::log(params.eps), 1e-12);
  int manifold = 0;
  for (int32_t e = 0; e < topo.num_edges(); ++e) manifold += topo.edge_face_count[e] == 2;
  ASSERT_EQ(static_cast<int>(p.edges.size()), manifold);
  for (size_t i = 0; i < p.edges.size(); ++i) {
    EXPECT_GT(p.edge_weights[i], 0.0);
    // Recompute one weight from the definition.
    const int32_t f = p.edges[i][0], g = p.edges[i][1];
    int32_t e = -1;
    for (int s = 0; s < 3; ++s) {
      if (topo.face_neighbors[f][s] == g) e = topo.face_edges[f][s];
    }
    ASSERT_GE(e, 0);
    const double l = topo.edge_lengths[e] / topo.mean_edge_length;
    const double expected =
        params.lambda * l *
            (1.0 - std::log(topo.edge_angles[e] / 3.14159265358979323846 + params.eps)) +
        params.mu * l * (1.0 - std::log(std::abs(nsdf[f] - nsdf[g]) + params.eps));
    EXPECT_NEAR(p.edge_weights[i], expected, 1e-9);
  }
  // The split's form: e3 only, on a subset of faces.
  CutEnergy split = initial_cut_energy(params);
  split.use_angle_term = false;
  const std::vector<int32_t> subset = {0, 1, 2, 3, 4, 5};
  const auto q = face_cut_problem(topo, subset, std::vector<double>(12, 0.5), 2, nsdf, split);
  EXPECT_EQ(q.num_nodes, 6);
  for (const auto& edge : q.edges) {
    EXPECT_LT(edge[0], 6);
    EXPECT_LT(edge[1], 6);
  }
}

TEST(MeshEnergy, ConvexFactorMakesRidgesDearer) {
  const Topology ridge = build_topology(folded_sheet(2, -1.2));  // folded down: a ridge
  std::vector<double> post(static_cast<size_t>(ridge.num_faces()) * 2, 0.5);
  std::vector<double> nsdf(static_cast<size_t>(ridge.num_faces()), 0.5);
  GraphCutParams paper, cgal;
  cgal.convex_edge_factor = 0.08;
  const auto a = initial_cut_problem(ridge, nsdf, post, 2, paper);
  const auto b = initial_cut_problem(ridge, nsdf, post, 2, cgal);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  int convex = 0;
  for (size_t i = 0; i < a.edges.size(); ++i) {
    EXPECT_GE(b.edge_weights[i], a.edge_weights[i]);
    convex += b.edge_weights[i] > a.edge_weights[i] + 1e-9;
  }
  EXPECT_GT(convex, 0);
}

TEST(MeshEnergy, NoisySheetIsCutAlongTheConcaveCrease) {
  const int n = 10;
  const Topology topo = build_topology(folded_sheet(n, 1.3));
  const int32_t nf = topo.num_faces();
  // The crease edges (x = 1 on both ends, faces on both sides) are concave.
  int crease = 0;
  for (int32_t e = 0; e < topo.num_edges(); ++e) {
    if (topo.edge_angles[e] > 0.5) {
      EXPECT_EQ(topo.edge_kinds[e], EdgeKind::kConcave);
      ++crease;
    }
  }
  EXPECT_EQ(crease, n);
  Rng rng(7);
  std::vector<double> post(static_cast<size_t>(nf) * 2);
  std::vector<int32_t> truth(static_cast<size_t>(nf));
  for (int32_t f = 0; f < nf; ++f) {
    const Vec3& c = topo.face_centroids[f];
    truth[f] = c.z() > 1e-9 ? 1 : 0;
    // Mostly right but noisy; 20% of the faces lean the wrong way, and the column of faces
    // just past the crease leans to the other side (the data alone would cut there).
    double p_true = 0.55 + 0.4 * rng.unit();
    if (rng.unit() < 0.2) p_true = 1.0 - p_true;
    const double from_crease = std::hypot(c.x() - 1.0, c.z());  // along the surface
    if (truth[f] == 1 && from_crease < 1.0 / n) p_true = 0.3;
    post[2 * f + truth[f]] = p_true;
    post[2 * f + 1 - truth[f]] = 1.0 - p_true;
  }
  // The halves differ in thickness, as two parts of a solid would.
  std::vector<double> nsdf(static_cast<size_t>(nf));
  for (int32_t f = 0; f < nf; ++f) nsdf[f] = truth[f] == 1 ? 0.6 : 0.3;
  const auto problem = initial_cut_problem(topo, nsdf, post, 2, GraphCutParams{});
  const auto start = argmin_labels(problem);
  EXPECT_NE(start, truth);  // the data alone is wrong
  const auto result = alpha_expansion(problem, {}, 10);
  EXPECT_EQ(result, truth) << "energy " << labeling_energy(problem, result) << " truth "
                           << labeling_energy(problem, truth);
}

}  // namespace
}  // namespace cefm
