// Flood fill into connected parts, and cefm's own small-part merge guard.
#include "method/parts.h"

#include <algorithm>
#include <set>
#include <string>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <utility>

namespace cefm {
namespace {

void check_size(const Topology& topo, const std::vector<int32_t>& labels, const char* what) {
  if (labels.size() != static_cast<size_t>(topo.num_faces())) {
    throw std::invalid_argument(std::string(what) + ": labels size differs from the face count");
  }
}

// The face across side s of face f when that edge is manifold, else -1.
int32_t manifold_neighbor(const Topology& topo, int32_t f, int s) {
  const int32_t g = topo.face_neighbors[f][s];
  if (g < 0) return -1;
  return topo.edge_face_count[topo.face_edges[f][s]] == 2 ? g : -1;
}

}  // namespace

std::vector<int32_t> renumber_labels(const std::vector<int32_t>& labels) {
  std::unordered_map<int32_t, int32_t> ids;
  std::vector<int32_t> out(labels.size());
  for (size_t f = 0; f < labels.size(); ++f) {
    const auto it = ids.emplace(labels[f], static_cast<int32_t>(ids.size())).first;
    out[f] = it->second;
  }
  return out;
}

int32_t count_labels(const std::vector<int32_t>& labels) {
  std::vector<int32_t> sorted(labels);
  std::sort(sorted.begin(), sorted.end());
  return static_cast<int32_t>(std::unique(sorted.begin(), sorted.end()) - sorted.begin());
}

std::vector<int32_t> connected_parts(const Topology& topo, const std::vector<int32_t>& labels) {
  check_size(topo, labels, "connected_parts");
  const int32_t n = topo.num_faces();
  std::vector<int32_t> part(static_cast<size_t>(n), -1);
  std::vector<int32_t> stack;
  int32_t next = 0;
  for (int32_t seed = 0; seed < n; ++seed) {
    if (part[seed] >= 0) continue;
    part[seed] = next;
    stack.push_back(seed);
    while (!stack.empty()) {
      const int32_t f = stack.back();
      stack.pop_back();
      for (int s = 0; s < 3; ++s) {
        const int32_t g = manifold_neighbor(topo, f, s);
        if (g >= 0 && part[g] < 0 && labels[g] == labels[f]) {
          part[g] = next;
          stack.push_back(g);
        }
      }
    }
    ++next;
  }
  return part;
}

std::vector<int32_t> merge_small_parts(const Topology& topo, std::vector<int32_t> parts,
                                       const PartsParams& params) {
  check_size(topo, parts, "merge_small_parts");
  parts = renumber_labels(parts);
  const int32_t n = topo.num_faces();
  const int32_t num_parts = n == 0 ? 0 : *std::max_element(parts.begin(), parts.end()) + 1;
  std::vector<int64_t> faces(static_cast<size_t>(num_parts), 0);
  std::vector<double> area(static_cast<size_t>(num_parts), 0.0);
  for (int32_t f = 0; f < n; ++f) {
    ++faces[parts[f]];
    area[parts[f]] += topo.face_areas[f];
  }
  const double min_area = params.min_area_fraction * topo.total_area;
  auto is_small = [&](int32_t p) { return faces[p] < params.min_faces || area[p] < min_area; };

  // Boundary length between parts, per part: neighbour -> length.
  std::vector<std::unordered_map<int32_t, double>> boundary(static_cast<size_t>(num_parts));
  for (int32_t e = 0; e < topo.num_edges(); ++e) {
    const int32_t f = topo.edge_faces[e][0], g = topo.edge_faces[e][1];
    if (f < 0 || g < 0 || topo.edge_face_count[e] != 2) continue;
    const int32_t a = parts[f], b = parts[g];
    if (a == b) continue;
    boundary[a][b] += topo.edge_lengths[e];
    boundary[b][a] += topo.edge_lengths[e];
  }

  // Union by redirect: merged_into[p] is the part p now belongs to (path-compressed).
  std::vector<int32_t> merged_into(static_cast<size_t>(num_parts));
  for (int32_t p = 0; p < num_parts; ++p) merged_into[p] = p;
  using Key = std::tuple<double, int64_t, int32_t>;
  std::set<Key> queue;
  for (int32_t p = 0; p < num_parts; ++p) {
    if (is_small(p)) queue.emplace(area[p], faces[p], p);
  }
  while (!queue.empty()) {
    const int32_t p = std::get<2>(*queue.begin());
    queue.erase(queue.begin());
    if (boundary[p].empty()) continue;  // an isolated component stays as it is
    int32_t best = -1;
    double best_len = -1.0;
    for (const auto& [q, len] : boundary[p]) {
      if (len > best_len || (len == best_len && q < best)) {
        best = q;
        best_len = len;
      }
    }
    // Merge p into best: move p's boundaries over, rewrite its neighbours' entries.
    const bool best_was_small = is_small(best);
    if (best_was_small) queue.erase(Key(area[best], faces[best], best));
    for (const auto& [q, len] : boundary[p]) {
      boundary[q].erase(p);
      if (q == best) continue;
      boundary[q][best] += len;
      boundary[best][q] += len;
    }
    boundary[p].clear();
    faces[best] += faces[p];
    area[best] += area[p];
    faces[p] = 0;
    area[p] = 0.0;
    merged_into[p] = best;
    if (is_small(best)) queue.emplace(area[best], faces[best], best);
  }
  for (int32_t f = 0; f < n; ++f) {
    int32_t p = parts[f];
    while (merged_into[p] != p) p = merged_into[p];
    parts[f] = p;
  }
  return renumber_labels(parts);
}

}  // namespace cefm
