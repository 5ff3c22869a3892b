// Boundary refinement onto concave creases (method/refine.h).
#include "method/refine.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <utility>

#include "core/labels.h"
#include "core/parallel.h"
#include "geometry/graph_cut.h"
#include "method/parts.h"

namespace cefm {
namespace {

// A unary cost no cut can pay: keeps a face off a label that is not near it.
constexpr double kForbidden = 1e9;

// The faces with a manifold neighbour of another label, ascending.
std::vector<int32_t> boundary_faces(const Topology& topo, const std::vector<int32_t>& labels) {
  std::vector<int32_t> out;
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    for (int s = 0; s < 3; ++s) {
      const int32_t g = manifold_neighbor(topo, f, s);
      if (g >= 0 && labels[static_cast<size_t>(g)] != labels[static_cast<size_t>(f)]) {
        out.push_back(f);
        break;
      }
    }
  }
  return out;
}

// One step from face f to its neighbour g: the distance between their centroids, or one ring.
double step(const Topology& topo, int32_t f, int32_t g, bool rings) {
  if (rings) return 1.0;
  return (topo.face_centroids[static_cast<size_t>(g)] - topo.face_centroids[static_cast<size_t>(f)])
      .norm();
}

// Geodesic distance from the part boundaries (Dijkstra over manifold edges, steps of centroid
// distance, or of one with `rings`: face rings): 0 on the boundary faces, up to `width`; -1 beyond.
std::vector<double> band_distance(const Topology& topo, const std::vector<int32_t>& boundary,
                                  double width, bool rings) {
  std::vector<double> dist(static_cast<size_t>(topo.num_faces()), -1.0);
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int32_t f : boundary) {
    dist[static_cast<size_t>(f)] = 0.0;
    heap.emplace(0.0, f);
  }
  while (!heap.empty()) {
    const auto [d, f] = heap.top();
    heap.pop();
    if (d > dist[static_cast<size_t>(f)]) continue;
    for (int s = 0; s < 3; ++s) {
      const int32_t g = manifold_neighbor(topo, f, s);
      if (g < 0) continue;
      const double dg = d + step(topo, f, g, rings);
      double& at = dist[static_cast<size_t>(g)];
      if (dg <= width && (at < 0.0 || dg < at)) {
        at = dg;
        heap.emplace(dg, g);
      }
    }
  }
  return dist;
}

// A part the band covers whole keeps its core: its faces at least half its deepest distance
// from a boundary leave the band (dist -1), so that the cut, which has no cost for a label,
// cannot remove the part to save its boundaries, and may move them at most halfway in.
void keep_cores(const std::vector<int32_t>& labels, bool rings, std::vector<double>& dist) {
  const int32_t n = labels.empty() ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  std::vector<double> deepest(static_cast<size_t>(n), 0.0);
  std::vector<uint8_t> covered(static_cast<size_t>(n), 1);
  for (size_t f = 0; f < labels.size(); ++f) {
    const size_t l = static_cast<size_t>(labels[f]);
    if (dist[f] < 0.0) covered[l] = 0;
    deepest[l] = std::max(deepest[l], dist[f]);
  }
  for (size_t f = 0; f < labels.size(); ++f) {
    const size_t l = static_cast<size_t>(labels[f]);
    if (covered[l] && (rings || deepest[l] > 0.0) && dist[f] >= 0.5 * deepest[l]) dist[f] = -1.0;
  }
}

// The band's connected pieces (over manifold edges between band faces), each ascending, in
// the order of their smallest faces.
std::vector<std::vector<int32_t>> band_components(const Topology& topo,
                                                  const std::vector<double>& dist) {
  std::vector<int32_t> in_band(dist.size());
  for (size_t f = 0; f < dist.size(); ++f) in_band[f] = dist[f] >= 0.0 ? 1 : 0;
  const std::vector<int32_t> component = connected_parts(topo, in_band);
  std::vector<int32_t> piece_of(dist.size(), -1);
  std::vector<std::vector<int32_t>> out;
  for (size_t f = 0; f < dist.size(); ++f) {
    if (!in_band[f]) continue;
    int32_t& piece = piece_of[static_cast<size_t>(component[f])];
    if (piece < 0) {
      piece = static_cast<int32_t>(out.size());
      out.emplace_back();
    }
    out[static_cast<size_t>(piece)].push_back(static_cast<int32_t>(f));
  }
  return out;
}

// Per band face (dist >= 0), ascending: the labels of the faces within `width` of it along
// the surface, its own included; empty elsewhere. One Dijkstra walk per label, from its faces
// in `boundary` and through faces of other labels only: the nearest face of a label is
// reached first on such a path.
std::vector<std::vector<int32_t>> nearby_labels(const Topology& topo,
                                                const std::vector<int32_t>& labels,
                                                const std::vector<int32_t>& boundary,
                                                const std::vector<double>& dist, double width,
                                                bool rings) {
  const int32_t nf = topo.num_faces();
  const int32_t n = nf == 0 ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  std::vector<std::vector<int32_t>> seeds(static_cast<size_t>(n));
  for (int32_t f : boundary)
    seeds[static_cast<size_t>(labels[static_cast<size_t>(f)])].push_back(f);
  std::vector<std::vector<int32_t>> out(static_cast<size_t>(nf));
  for (int32_t f = 0; f < nf; ++f) {
    if (dist[static_cast<size_t>(f)] >= 0.0) {
      out[static_cast<size_t>(f)].push_back(labels[static_cast<size_t>(f)]);
    }
  }
  using Item = std::pair<double, int32_t>;
  std::vector<Item> heap;
  std::vector<double> reach(static_cast<size_t>(nf), std::numeric_limits<double>::infinity());
  std::vector<int32_t> touched;
  for (int32_t l = 0; l < n; ++l) {
    heap.clear();
    for (int32_t f : seeds[static_cast<size_t>(l)]) {
      reach[static_cast<size_t>(f)] = 0.0;
      touched.push_back(f);
      heap.emplace_back(0.0, f);
    }
    std::make_heap(heap.begin(), heap.end(), std::greater<Item>());
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<Item>());
      const auto [d, h] = heap.back();
      heap.pop_back();
      if (d > reach[static_cast<size_t>(h)]) continue;
      for (int s = 0; s < 3; ++s) {
        const int32_t g = manifold_neighbor(topo, h, s);
        if (g < 0 || labels[static_cast<size_t>(g)] == l) continue;
        const double dg = d + step(topo, h, g, rings);
        if (!(dg <= width) || !(dg < reach[static_cast<size_t>(g)])) continue;
        if (std::isinf(reach[static_cast<size_t>(g)])) {
          touched.push_back(g);
          if (dist[static_cast<size_t>(g)] >= 0.0) out[static_cast<size_t>(g)].push_back(l);
        }
        reach[static_cast<size_t>(g)] = dg;
        heap.emplace_back(dg, g);
        std::push_heap(heap.begin(), heap.end(), std::greater<Item>());
      }
    }
    for (int32_t f : touched)
      reach[static_cast<size_t>(f)] = std::numeric_limits<double>::infinity();
    touched.clear();
  }
  for (std::vector<int32_t>& found : out) std::sort(found.begin(), found.end());
  return out;
}

// One band piece's multi-label cut: its faces' new labels, in the order of `faces`; `nearby`
// as nearby_labels gives it.
std::vector<int32_t> refine_component(const Topology& topo, const std::vector<int32_t>& labels,
                                      const std::vector<double>& dist,
                                      const std::vector<int32_t>& faces,
                                      const std::vector<double>& cost,
                                      const std::vector<std::vector<int32_t>>& nearby,
                                      const RefineParams& params) {
  // The labels the piece may take; each face may take those near it.
  std::vector<int32_t> label_set;
  for (int32_t f : faces) {
    const std::vector<int32_t>& near = nearby[static_cast<size_t>(f)];
    label_set.insert(label_set.end(), near.begin(), near.end());
  }
  std::sort(label_set.begin(), label_set.end());
  label_set.erase(std::unique(label_set.begin(), label_set.end()), label_set.end());
  const int32_t k = static_cast<int32_t>(label_set.size());
  if (k < 2) return std::vector<int32_t>(faces.size(), label_set.empty() ? 0 : label_set[0]);
  auto local_label = [&](int32_t l) {
    return static_cast<int32_t>(std::lower_bound(label_set.begin(), label_set.end(), l) -
                                label_set.begin());
  };
  auto node_of = [&](int32_t f) {
    const auto it = std::lower_bound(faces.begin(), faces.end(), f);
    return it != faces.end() && *it == f ? static_cast<int32_t>(it - faces.begin()) : -1;
  };
  LabelingProblem problem;
  problem.num_nodes = static_cast<int32_t>(faces.size());
  problem.num_labels = k;
  problem.unary.assign(faces.size() * static_cast<size_t>(k), kForbidden);
  std::vector<int32_t> initial(faces.size());
  for (size_t i = 0; i < faces.size(); ++i) {
    double* u = problem.unary.data() + i * static_cast<size_t>(k);
    for (int32_t l : nearby[static_cast<size_t>(faces[i])]) u[local_label(l)] = 0.0;
    initial[i] = local_label(labels[static_cast<size_t>(faces[i])]);
  }
  // Edges inside the piece are pairwise terms; an edge to a face outside it (which keeps its
  // label) is a unary term: cutting it costs the edge's cost.
  for (size_t i = 0; i < faces.size(); ++i) {
    const int32_t f = faces[i];
    for (int s = 0; s < 3; ++s) {
      const int32_t g = manifold_neighbor(topo, f, s);
      if (g < 0) continue;
      const double w = cost[static_cast<size_t>(
          topo.face_edges[static_cast<size_t>(f)][static_cast<size_t>(s)])];
      const int32_t j = node_of(g);
      if (j >= 0) {
        if (j > static_cast<int32_t>(i)) {
          problem.edges.push_back({static_cast<int32_t>(i), j});
          problem.edge_weights.push_back(w);
        }
        continue;
      }
      if (dist[static_cast<size_t>(g)] >= 0.0) continue;  // another band piece: not adjacent
      const int32_t fixed = local_label(labels[static_cast<size_t>(g)]);
      double* u = problem.unary.data() + i * static_cast<size_t>(k);
      for (int32_t l = 0; l < k; ++l) {
        if (l != fixed && u[l] < kForbidden) u[l] += w;
      }
    }
  }
  const std::vector<int32_t> cut = alpha_expansion(problem, initial, params.max_cycles);
  std::vector<int32_t> out(faces.size());
  for (size_t i = 0; i < faces.size(); ++i) out[i] = label_set[static_cast<size_t>(cut[i])];
  return out;
}

}  // namespace

std::vector<double> crease_cut_costs(const Topology& topo, const EdgeAngles& angles,
                                     const RefineParams& params) {
  const int32_t ne = topo.num_edges();
  std::vector<double> d(static_cast<size_t>(ne), 0.0), cost(static_cast<size_t>(ne), 0.0);
  double sum_l = 0.0, sum_d = 0.0;
  int64_t count = 0;
  for (int32_t e = 0; e < ne; ++e) {
    if (topo.edge_face_count[static_cast<size_t>(e)] != 2) continue;
    const double eta =
        angles.kinds[static_cast<size_t>(e)] == EdgeKind::kConcave ? 1.0 : params.convex_eta;
    d[static_cast<size_t>(e)] = eta * (1.0 - std::cos(angles.angles[static_cast<size_t>(e)]));
    sum_l += topo.edge_lengths[static_cast<size_t>(e)];
    sum_d += d[static_cast<size_t>(e)];
    ++count;
  }
  if (count == 0) return cost;
  const double mean_l = sum_l / static_cast<double>(count);
  const double mean_d = sum_d / static_cast<double>(count);
  for (int32_t e = 0; e < ne; ++e) {
    if (topo.edge_face_count[static_cast<size_t>(e)] != 2) continue;
    const double relative = mean_d > 0.0 ? d[static_cast<size_t>(e)] / mean_d : 0.0;
    cost[static_cast<size_t>(e)] =
        (topo.edge_lengths[static_cast<size_t>(e)] / mean_l) / (1.0 + relative);
  }
  return cost;
}

std::vector<int32_t> refine_boundaries(const TriMesh& mesh, const Topology& topo,
                                       const EdgeAngles& angles, const std::vector<int32_t>& labels,
                                       const RefineParams& params) {
  if (topo.num_faces() != mesh.num_faces() ||
      labels.size() != static_cast<size_t>(mesh.num_faces()) ||
      angles.angles.size() != static_cast<size_t>(topo.num_edges()) ||
      angles.kinds.size() != static_cast<size_t>(topo.num_edges())) {
    throw std::invalid_argument("refine_boundaries: labels or topology do not match the mesh");
  }
  for (int32_t l : labels) {
    if (l < 0) throw std::invalid_argument("refine_boundaries: negative label");
  }
  if (params.band_rings < 0 ||
      (params.band_rings == 0 &&
       (!(params.band_width > 0.0) || !std::isfinite(params.band_width))) ||
      params.max_cycles < 1 || !(params.convex_eta >= 0.0)) {
    throw std::invalid_argument(
        "refine_boundaries: need band_rings >= 0 (0: band_width > 0), max_cycles >= 1, eta >= 0");
  }
  const bool rings = params.band_rings > 0;
  const double width = rings ? static_cast<double>(params.band_rings)
                             : params.band_width * std::sqrt(topo.total_area);
  const std::vector<int32_t> boundary = boundary_faces(topo, labels);
  std::vector<double> dist = band_distance(topo, boundary, width, rings);
  keep_cores(labels, rings, dist);
  const std::vector<std::vector<int32_t>> pieces = band_components(topo, dist);
  const std::vector<double> cost = crease_cut_costs(topo, angles, params);
  const std::vector<std::vector<int32_t>> nearby =
      nearby_labels(topo, labels, boundary, dist, width, rings);
  std::vector<std::vector<int32_t>> refined(pieces.size());
  parallel_for(pieces.size(), 1, [&](size_t begin, size_t end) {
    for (size_t p = begin; p < end; ++p) {
      refined[p] = refine_component(topo, labels, dist, pieces[p], cost, nearby, params);
    }
  });
  std::vector<int32_t> out = labels;
  for (size_t p = 0; p < pieces.size(); ++p) {
    for (size_t i = 0; i < pieces[p].size(); ++i) {
      out[static_cast<size_t>(pieces[p][i])] = refined[p][i];
    }
  }
  // A part the cut left in pieces: each piece is a part of its own; slivers join a neighbour.
  PartsParams slivers;
  slivers.min_faces = 0;
  slivers.min_area_fraction = params.min_piece_area_fraction;
  return merge_small_parts(topo, connected_parts(topo, out), slivers);
}

}  // namespace cefm
