#include "method/local_depth.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>
#include <stdexcept>
#include <string>

namespace cefm {
namespace {

void check_inputs(const TriMesh& mesh, const Topology& topo, const LocalDepthParams& params) {
  if (topo.num_vertices() != mesh.num_vertices() || topo.num_faces() != mesh.num_faces())
    throw std::invalid_argument("local_depth: topology does not match the mesh");
  if (!(params.radius >= 0.0) || !std::isfinite(params.radius))
    throw std::invalid_argument("local_depth: radius must be finite and >= 0");
}

// max over u in ball, u != v, of n . (u - v); 0 when the ball holds only v.
template <typename PositionOf>
double depth_over(int32_t v, const Vec3& n, const Vec3& pv, const std::vector<int32_t>& ball,
                  const PositionOf& position_of) {
  double best = -std::numeric_limits<double>::infinity();
  bool any = false;
  for (int32_t u : ball) {
    if (u == v) continue;
    best = std::max(best, n.dot(position_of(u) - pv));
    any = true;
  }
  return any ? best : 0.0;
}

// The geodesic ball of v: the vertices whose shortest path along edges from v is at most
// `radius`, and v's one-ring whatever its length, found by Dijkstra over `adj` (row u: u's
// neighbours), not passing through vertices of more than `pass_limit` neighbours other than
// v. `dist` (one entry per vertex, +inf on entry) is restored on exit; `ball` gets the
// vertices, v first.
template <typename PositionOf>
void geodesic_ball(const Csr& adj, int32_t v, double radius, int32_t pass_limit,
                   const PositionOf& position_of, std::vector<double>& dist,
                   std::vector<int32_t>& ball) {
  using Item = std::pair<double, int32_t>;
  std::vector<Item> heap;  // a min-heap by (distance, vertex)
  ball.clear();
  dist[static_cast<size_t>(v)] = 0.0;
  heap.emplace_back(0.0, v);
  std::vector<int32_t> touched{v};
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), std::greater<Item>());
    const auto [d, u] = heap.back();
    heap.pop_back();
    if (d > dist[static_cast<size_t>(u)]) continue;
    ball.push_back(u);
    if (u != v && adj.size(u) > pass_limit) continue;
    const Vec3& pu = position_of(u);
    for (const int32_t* w = adj.begin(u); w != adj.end(u); ++w) {
      const double dw = d + (position_of(*w) - pu).norm();
      if (!(dw <= radius) && u != v) continue;
      if (dw < dist[static_cast<size_t>(*w)]) {
        if (std::isinf(dist[static_cast<size_t>(*w)])) touched.push_back(*w);
        dist[static_cast<size_t>(*w)] = dw;
        heap.emplace_back(dw, *w);
        std::push_heap(heap.begin(), heap.end(), std::greater<Item>());
      }
    }
  }
  for (int32_t u : touched) dist[static_cast<size_t>(u)] = std::numeric_limits<double>::infinity();
}

// Chunks large enough that the per-chunk scratch (#V distances) stays small beside the work.
size_t grain_for(size_t n) { return std::max<size_t>(1024, n / 64); }

}  // namespace

std::vector<double> local_depth(const TriMesh& mesh, const Topology& topo,
                                const LocalDepthParams& params) {
  check_inputs(mesh, topo, params);
  const auto nv = static_cast<size_t>(mesh.num_vertices());
  std::vector<double> out(nv, 0.0);
  const double radius = params.radius * std::sqrt(topo.total_area);
  auto position_of = [&mesh](int32_t u) -> const Vec3& { return mesh.position(u); };
  parallel_for(nv, grain_for(nv), [&](size_t begin, size_t end) {
    std::vector<double> dist(nv, std::numeric_limits<double>::infinity());
    std::vector<int32_t> ball;
    for (size_t i = begin; i < end; ++i) {
      const auto v = static_cast<int32_t>(i);
      geodesic_ball(topo.vertex_neighbors, v, radius, params.hub_valence, position_of, dist,
                    ball);
      out[i] = depth_over(v, topo.vertex_normals[i], mesh.position(v), ball, position_of);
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

  const double radius = params.radius * std::sqrt(topo.total_area);
  auto position_of = [&](int32_t u) -> const Vec3& { return mesh.position(verts[u]); };
  const auto count = static_cast<size_t>(n);
  parallel_for(count, grain_for(count), [&](size_t begin, size_t end) {
    std::vector<double> dist(count, std::numeric_limits<double>::infinity());
    std::vector<int32_t> ball;
    for (size_t i = begin; i < end; ++i) {
      const auto v = static_cast<int32_t>(i);
      geodesic_ball(adj, v, radius, params.hub_valence, position_of, dist, ball);
      const int32_t g = verts[i];
      out[static_cast<size_t>(g)] =
          depth_over(v, topo.vertex_normals[static_cast<size_t>(g)], mesh.position(g), ball,
                     position_of);
    }
  });
  return out;
}

}  // namespace cefm
