// Cuts along closed concave creases (method/creases.h).
#include "method/creases.h"

#include <algorithm>
#include <limits>
#include <queue>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "core/labels.h"
#include "core/region_graph.h"
#include "method/parts.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Per face, the component over manifold edges of the faces off the creases, 0..n-1 by
// smallest face; -1 on a crease.
std::vector<int32_t> components_off(const Topology& topo, const std::vector<uint8_t>& crease) {
  std::vector<int32_t> comp =
      connected_parts(topo, std::vector<int32_t>(crease.begin(), crease.end()));
  for (size_t f = 0; f < comp.size(); ++f) {
    if (crease[f]) comp[f] = -1;
  }
  return compact_labels(comp);
}

bool concave_by(const EdgeAngles& edges, const Topology& topo, size_t e, double degrees) {
  return topo.edge_face_count[e] == 2 && edges.kinds[e] == EdgeKind::kConcave &&
         edges.angles[e] > degrees * kPi / 180.0;
}

// Face components over manifold edges that are not crease edges, 0..n-1 by smallest face.
std::vector<int32_t> components_between(const Topology& topo, const std::vector<uint8_t>& cut) {
  const int32_t nf = topo.num_faces();
  std::vector<int32_t> comp(static_cast<size_t>(nf), -1);
  std::vector<int32_t> stack;
  int32_t next = 0;
  for (int32_t seed = 0; seed < nf; ++seed) {
    if (comp[static_cast<size_t>(seed)] >= 0) continue;
    comp[static_cast<size_t>(seed)] = next;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const size_t f = static_cast<size_t>(stack.back());
      stack.pop_back();
      for (int s = 0; s < 3; ++s) {
        const int32_t g = topo.face_neighbors[f][static_cast<size_t>(s)];
        const size_t e = static_cast<size_t>(topo.face_edges[f][static_cast<size_t>(s)]);
        if (g < 0 || topo.edge_face_count[e] != 2 || cut[e]) continue;
        if (comp[static_cast<size_t>(g)] >= 0) continue;
        comp[static_cast<size_t>(g)] = next;
        stack.push_back(g);
      }
    }
    ++next;
  }
  return comp;
}

// Every face without a component (-1) takes the one nearest to it along the surface (Dijkstra
// from all labelled faces over manifold edges, steps of centroid distance; ties: the face
// settled first). Faces no labelled face reaches share one new component.
void assign_nearest(const Topology& topo, std::vector<int32_t>& comp) {
  const size_t nf = comp.size();
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  std::vector<double> dist(nf, std::numeric_limits<double>::infinity());
  int32_t next = 0;
  for (size_t f = 0; f < nf; ++f) {
    if (comp[f] < 0) continue;
    next = std::max(next, comp[f] + 1);
    dist[f] = 0.0;
    heap.emplace(0.0, static_cast<int32_t>(f));
  }
  while (!heap.empty()) {
    const auto [d, f] = heap.top();
    heap.pop();
    if (d > dist[static_cast<size_t>(f)]) continue;
    for (int s = 0; s < 3; ++s) {
      const int32_t g = manifold_neighbor(topo, f, s);
      if (g < 0) continue;
      const size_t ug = static_cast<size_t>(g);
      const double dg =
          d + (topo.face_centroids[ug] - topo.face_centroids[static_cast<size_t>(f)]).norm();
      if (dg < dist[ug]) {
        dist[ug] = dg;
        comp[ug] = comp[static_cast<size_t>(f)];
        heap.emplace(dg, g);
      }
    }
  }
  for (int32_t& c : comp) {
    if (c < 0) c = next;
  }
}

// Sizes and shared boundary lengths of the regions of `labels` (0..n-1); `weight(e)` gives
// what a manifold edge between two regions adds to their boundary.
template <typename Weight>
RegionGraph<double> region_graph(const Topology& topo, const std::vector<int32_t>& labels,
                                 int32_t n, std::vector<RegionSize>& sizes, Weight weight) {
  sizes.assign(static_cast<size_t>(n), RegionSize{});
  for (size_t f = 0; f < labels.size(); ++f) {
    RegionSize& s = sizes[static_cast<size_t>(labels[f])];
    ++s.faces;
    s.area += topo.face_areas[f];
  }
  RegionGraph<double> graph(n);
  for (size_t e = 0; e < static_cast<size_t>(topo.num_edges()); ++e) {
    if (topo.edge_face_count[e] != 2) continue;
    const int32_t a = labels[static_cast<size_t>(topo.edge_faces[e][0])];
    const int32_t b = labels[static_cast<size_t>(topo.edge_faces[e][1])];
    if (a != b) graph.add(a, b, weight(e));
  }
  return graph;
}

// `labels` after absorb_small_regions joined every region under `min_area`.
std::vector<int32_t> absorbed(RegionGraph<double>& graph, std::vector<RegionSize>& sizes,
                              std::vector<int32_t> labels, double min_area) {
  absorb_small_regions(graph, sizes, [min_area](const RegionSize& s) { return s.area < min_area; });
  for (int32_t& l : labels) l = graph.find(l);
  return compact_labels(labels);
}

}  // namespace

std::vector<uint8_t> crease_faces(const Topology& topo, const std::vector<double>& concavity,
                                  const CreaseParams& params) {
  const size_t nf = static_cast<size_t>(topo.num_faces());
  if (concavity.size() != nf) {
    throw std::invalid_argument("crease_faces: one concavity per face needed");
  }
  const double strong = params.angle_deg * kPi / 180.0;
  const double weak = std::min(params.weak_angle_deg, params.angle_deg) * kPi / 180.0;
  std::vector<uint8_t> crease(nf, 0);
  std::vector<int32_t> stack;
  for (size_t f = 0; f < nf; ++f) {
    if (concavity[f] > strong) {
      crease[f] = 1;
      stack.push_back(static_cast<int32_t>(f));
    }
  }
  // Hysteresis: faces concave beyond the weak angle that touch the crease (share a corner
  // with one of its faces) join it.
  while (!stack.empty()) {
    const int32_t f = stack.back();
    stack.pop_back();
    // Its corners are the ends of its edges.
    for (int32_t e : topo.face_edges[static_cast<size_t>(f)]) {
      for (int32_t v : topo.edge_vertices[static_cast<size_t>(e)]) {
        for (const int32_t* g = topo.vertex_faces.begin(v); g != topo.vertex_faces.end(v); ++g) {
          const size_t ug = static_cast<size_t>(*g);
          if (crease[ug] || !(concavity[ug] > weak)) continue;
          crease[ug] = 1;
          stack.push_back(*g);
        }
      }
    }
  }
  return crease;
}

std::vector<int32_t> crease_regions(const Topology& topo, const std::vector<double>& concavity,
                                    const CreaseParams& params) {
  std::vector<int32_t> regions = components_off(topo, crease_faces(topo, concavity, params));
  assign_nearest(topo, regions);
  PartsParams small;
  small.min_faces = 0;
  small.min_area_fraction = params.min_region_fraction;
  return merge_small_parts(topo, regions, small);
}

std::vector<uint8_t> crease_edges(const Topology& topo, const EdgeAngles& edges,
                                  const CreaseParams& params) {
  const size_t ne = static_cast<size_t>(topo.num_edges());
  if (edges.angles.size() != ne || edges.kinds.size() != ne) {
    throw std::invalid_argument("crease_edges: the angles need one value per edge");
  }
  std::vector<uint8_t> crease(ne, 0);
  std::vector<int32_t> queue;
  for (size_t e = 0; e < ne; ++e) {
    if (concave_by(edges, topo, e, params.angle_deg)) {
      crease[e] = 1;
      queue.push_back(static_cast<int32_t>(e));
    }
  }
  if (!(params.weak_angle_deg < params.angle_deg)) return crease;
  // Hysteresis: weakly concave edges that meet a crease edge at a vertex join it, and so on.
  while (!queue.empty()) {
    const size_t e = static_cast<size_t>(queue.back());
    queue.pop_back();
    for (int32_t v : topo.edge_vertices[e]) {
      for (const int32_t* f = topo.vertex_faces.begin(v); f != topo.vertex_faces.end(v); ++f) {
        for (int32_t g : topo.face_edges[static_cast<size_t>(*f)]) {
          const size_t ug = static_cast<size_t>(g);
          if (crease[ug] || !concave_by(edges, topo, ug, params.weak_angle_deg)) continue;
          const auto& ev = topo.edge_vertices[ug];
          if (ev[0] != v && ev[1] != v) continue;
          crease[ug] = 1;
          queue.push_back(g);
        }
      }
    }
  }
  return crease;
}

std::vector<int32_t> crease_regions(const Topology& topo, const EdgeAngles& edges,
                                    const CreaseParams& params) {
  PartsParams small;
  small.min_faces = 0;
  small.min_area_fraction = params.min_region_fraction;
  return merge_small_parts(topo, components_between(topo, crease_edges(topo, edges, params)),
                           small);
}

std::vector<int32_t> split_at_creases(const Topology& topo, const std::vector<int32_t>& labels,
                                      const std::vector<int32_t>& regions,
                                      const CreaseParams& params) {
  const size_t nf = static_cast<size_t>(topo.num_faces());
  if (labels.size() != nf || regions.size() != nf) {
    throw std::invalid_argument("split_at_creases: labels and regions need one value per face");
  }
  // One key per (part, region) pair, then its connected pieces.
  std::unordered_map<int64_t, int32_t> key_of;
  std::vector<int32_t> keyed(nf);
  for (size_t f = 0; f < nf; ++f) {
    if (labels[f] < 0 || regions[f] < 0) {
      throw std::invalid_argument("split_at_creases: negative label");
    }
    const int64_t k = (static_cast<int64_t>(labels[f]) << 32) | regions[f];
    keyed[f] = key_of.emplace(k, static_cast<int32_t>(key_of.size())).first->second;
  }
  const std::vector<int32_t> pieces = connected_parts(topo, keyed);
  int32_t n = 0;
  std::vector<int32_t> region_of;
  for (size_t f = 0; f < nf; ++f) {
    if (pieces[f] == n) {
      region_of.push_back(regions[f]);
      ++n;
    }
  }
  // A small piece joins the neighbour it shares the longest boundary with, any neighbour of
  // its own region before any across a crease: lengths within a region are scaled so that
  // the shortest edge outweighs all the mesh's edges together.
  double total_length = 0.0, shortest = 0.0;
  for (double l : topo.edge_lengths) {
    total_length += l;
    if (l > 0.0 && (shortest == 0.0 || l < shortest)) shortest = l;
  }
  const double scale = shortest > 0.0 ? total_length / shortest + 1.0 : 1.0;
  std::vector<RegionSize> sizes;
  RegionGraph<double> graph = region_graph(topo, pieces, n, sizes, [&](size_t e) {
    const int32_t a = pieces[static_cast<size_t>(topo.edge_faces[e][0])];
    const int32_t b = pieces[static_cast<size_t>(topo.edge_faces[e][1])];
    const bool same = region_of[static_cast<size_t>(a)] == region_of[static_cast<size_t>(b)];
    return topo.edge_lengths[e] * (same ? scale : 1.0);
  });
  return absorbed(graph, sizes, pieces, params.min_piece_fraction * topo.total_area);
}

}  // namespace cefm
