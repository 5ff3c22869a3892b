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
  if (params.rings < 0) throw std::invalid_argument("local_depth: rings must be >= 0");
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

// The geodesic ball of v: the vertices reached from v over edges through vertices within
// `radius` of it (straight-line distance; on the small scales of local depth the connected
// piece of a ball is the geodesic disk), and v's one-ring whatever its length, not passing
// through vertices of more than `pass_limit` neighbours other than v. `mark` (one entry per
// vertex, never equal to v on entry) is left marking the ball with v; `ball` gets the
// vertices, v first.
// With rings > 0, the vertices within `rings` edge rings of v instead (the paper's N3(v)),
// by the same walk. `depth` is scratch.
template <typename PositionOf>
void geodesic_ball(const Csr& adj, int32_t v, int rings, double radius, int32_t pass_limit,
                   const PositionOf& position_of, std::vector<int32_t>& mark,
                   std::vector<int32_t>& ball, std::vector<int32_t>& depth) {
  const double r2 = radius * radius;
  const Vec3& pv = position_of(v);
  ball.assign(1, v);
  depth.assign(1, 0);
  mark[static_cast<size_t>(v)] = v;
  for (size_t head = 0; head < ball.size(); ++head) {
    const int32_t u = ball[head];
    const int32_t d = depth[head];
    if (head > 0 && adj.size(u) > pass_limit) continue;
    if (rings > 0 && d >= rings) continue;
    for (const int32_t* w = adj.begin(u); w != adj.end(u); ++w) {
      if (mark[static_cast<size_t>(*w)] == v) continue;
      if (rings == 0 && head > 0 && (position_of(*w) - pv).squaredNorm() > r2) continue;
      mark[static_cast<size_t>(*w)] = v;
      ball.push_back(*w);
      depth.push_back(d + 1);
    }
  }
}

// Chunks large enough that the per-chunk scratch (#V distances) stays small beside the work.
size_t grain_for(size_t n) { return std::max<size_t>(1024, n / 16); }

}  // namespace

std::vector<double> local_depth(const TriMesh& mesh, const Topology& topo,
                                const LocalDepthParams& params) {
  check_inputs(mesh, topo, params);
  const auto nv = static_cast<size_t>(mesh.num_vertices());
  std::vector<double> out(nv, 0.0);
  const double radius = params.radius * std::sqrt(topo.total_area);
  auto position_of = [&mesh](int32_t u) -> const Vec3& { return mesh.position(u); };
  parallel_for(nv, grain_for(nv), [&](size_t begin, size_t end) {
    std::vector<int32_t> mark(nv, -1), ball, depth;
    for (size_t i = begin; i < end; ++i) {
      const auto v = static_cast<int32_t>(i);
      geodesic_ball(topo.vertex_neighbors, v, params.rings, radius, params.hub_valence,
                    position_of, mark, ball, depth);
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
    std::vector<int32_t> mark(count, -1), ball, depth;
    for (size_t i = begin; i < end; ++i) {
      const auto v = static_cast<int32_t>(i);
      geodesic_ball(adj, v, params.rings, radius, params.hub_valence, position_of, mark, ball,
                    depth);
      const int32_t g = verts[i];
      out[static_cast<size_t>(g)] =
          depth_over(v, topo.vertex_normals[static_cast<size_t>(g)], mesh.position(g), ball,
                     position_of);
    }
  });
  return out;
}

}  // namespace cefm
