#include "method/local_depth.h"

#include "core/parallel.h"

#include <algorithm>
#include <limits>
#include <utility>
#include <stdexcept>
#include <string>

namespace cefm {
namespace {

void check_inputs(const TriMesh& mesh, const Topology& topo, const LocalDepthParams& params) {
  if (topo.num_vertices() != mesh.num_vertices() || topo.num_faces() != mesh.num_faces())
    throw std::invalid_argument("local_depth: topology does not match the mesh");
  if (params.rings < 1) throw std::invalid_argument("local_depth: rings must be >= 1");
}

// max over u in ring, u != v, of n . (u - v); 0 when the ring holds only v.
template <typename PositionOf>
double depth_over(int32_t v, const Vec3& n, const Vec3& pv, const std::vector<int32_t>& ring,
                  const PositionOf& position_of) {
  double best = -std::numeric_limits<double>::infinity();
  bool any = false;
  for (int32_t u : ring) {
    if (u == v) continue;
    best = std::max(best, n.dot(position_of(u) - pv));
    any = true;
  }
  return any ? best : 0.0;
}

// Chunks large enough that the per-chunk scratch (#V marks) stays small beside the work.
size_t grain_for(size_t n) { return std::max<size_t>(1024, n / 64); }

}  // namespace

std::vector<double> local_depth(const TriMesh& mesh, const Topology& topo,
                                const LocalDepthParams& params) {
  check_inputs(mesh, topo, params);
  const auto nv = static_cast<size_t>(mesh.num_vertices());
  std::vector<double> out(nv, 0.0);
  auto position_of = [&mesh](int32_t u) -> const Vec3& { return mesh.position(u); };
  parallel_for(nv, grain_for(nv), [&](size_t begin, size_t end) {
    std::vector<int32_t> mark(nv, -1), ring;
    for (size_t i = begin; i < end; ++i) {
      const auto v = static_cast<int32_t>(i);
      k_ring(topo, v, params.rings, mark, ring, /*sorted=*/false,  // a max: order is moot
             params.hub_valence);
      out[i] = depth_over(v, topo.vertex_normals[i], mesh.position(v), ring, position_of);
    }
  });
  return out;
}

std::vector<double> local_depth_in_part(const TriMesh& mesh, const Topology& topo,
                                        const LocalDepthParams& params,
                                        const std::vector<int32_t>& part_faces) {
  check_inputs(mesh, topo, params);
  std::vector<double> out(static_cast<size_t>(mesh.num_vertices()), 0.0);
  // Part-local vertex numbering and the part's own one-rings (CSR, from its faces' edges).
  std::vector<int32_t> verts;
  verts.reserve(part_faces.size() * 3);
  for (int32_t f : part_faces) {
    if (f < 0 || f >= mesh.num_faces())
      throw std::invalid_argument("local_depth_in_part: face index " + std::to_string(f) +
                                  " out of range");
    for (int32_t v : mesh.triangle(f)) verts.push_back(v);
  }
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  const auto n = static_cast<int32_t>(verts.size());
  auto local = [&verts](int32_t v) {
    return static_cast<int32_t>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
  };
  std::vector<std::pair<int32_t, int32_t>> arcs;
  arcs.reserve(part_faces.size() * 6);
  for (int32_t f : part_faces) {
    const Tri& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) {
      const int32_t a = local(t[k]), b = local(t[(k + 1) % 3]);
      if (a == b) continue;
      arcs.emplace_back(a, b);
      arcs.emplace_back(b, a);
    }
  }
  std::sort(arcs.begin(), arcs.end());
  arcs.erase(std::unique(arcs.begin(), arcs.end()), arcs.end());
  Csr adj;
  adj.offsets.assign(static_cast<size_t>(n) + 1, 0);
  for (const auto& a : arcs) ++adj.offsets[static_cast<size_t>(a.first) + 1];
  for (int32_t i = 0; i < n; ++i) adj.offsets[i + 1] += adj.offsets[i];
  adj.items.reserve(arcs.size());
  for (const auto& a : arcs) adj.items.push_back(a.second);

  auto position_of = [&](int32_t u) -> const Vec3& { return mesh.position(verts[u]); };
  const auto count = static_cast<size_t>(n);
  parallel_for(count, grain_for(count), [&](size_t begin, size_t end) {
    std::vector<char> seen(count, 0);
    std::vector<int32_t> ring;
    for (size_t i = begin; i < end; ++i) {
      const auto v = static_cast<int32_t>(i);
      // Breadth-first over the part's edges, k rings deep, not through hubs.
      ring.assign(1, v);
      seen[i] = 1;
      size_t first = 0;
      for (int r = 0; r < params.rings; ++r) {
        const size_t last = ring.size();
        for (size_t j = first; j < last; ++j) {
          if (j > 0 && adj.size(ring[j]) > params.hub_valence) continue;
          for (const int32_t* w = adj.begin(ring[j]); w != adj.end(ring[j]); ++w)
            if (!seen[static_cast<size_t>(*w)]) {
              seen[static_cast<size_t>(*w)] = 1;
              ring.push_back(*w);
            }
        }
        first = last;
      }
      for (int32_t u : ring) seen[static_cast<size_t>(u)] = 0;
      const int32_t g = verts[i];
      out[static_cast<size_t>(g)] =
          depth_over(v, topo.vertex_normals[static_cast<size_t>(g)], mesh.position(g), ring,
                     position_of);
    }
  });
  return out;
}

}  // namespace cefm
