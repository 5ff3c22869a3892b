// Flood fill into connected parts, and cefm's own small-part merge guard.
#include "method/parts.h"

#include <stdexcept>
#include <string>

#include "core/labels.h"
#include "core/region_graph.h"

namespace cefm {
namespace {

void check_size(const Topology& topo, const std::vector<int32_t>& labels, const char* what) {
  if (labels.size() != static_cast<size_t>(topo.num_faces())) {
    throw std::invalid_argument(std::string(what) + ": labels size differs from the face count");
  }
}

}  // namespace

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
  for (int32_t l : parts) {
    if (l < 0) throw std::invalid_argument("merge_small_parts: negative label");
  }
  int32_t num_parts = 0;
  parts = compact_labels(parts, &num_parts);
  const int32_t n = topo.num_faces();
  std::vector<RegionSize> sizes(static_cast<size_t>(num_parts));
  for (int32_t f = 0; f < n; ++f) {
    ++sizes[parts[f]].faces;
    sizes[parts[f]].area += topo.face_areas[f];
  }
  // Boundary length between parts, summed in edge order.
  RegionGraph<double> graph(num_parts);
  for (int32_t e = 0; e < topo.num_edges(); ++e) {
    const int32_t f = topo.edge_faces[e][0], g = topo.edge_faces[e][1];
    if (f < 0 || g < 0 || topo.edge_face_count[e] != 2) continue;
    if (parts[f] != parts[g]) graph.add(parts[f], parts[g], topo.edge_lengths[e]);
  }
  const double min_area = params.min_area_fraction * topo.total_area;
  absorb_small_regions(graph, sizes, [&](const RegionSize& s) {
    return s.faces < params.min_faces || s.area < min_area;
  });
  for (int32_t f = 0; f < n; ++f) parts[f] = graph.find(parts[f]);
  return compact_labels(parts);
}

}  // namespace cefm
