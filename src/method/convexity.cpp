#include "method/convexity.h"

#include "geometry/convex_hull.h"
#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace cefm {
namespace {

// Six times the signed volume of the tetrahedron (o, a, b, c).
double tet6(const Vec3& o, const Vec3& a, const Vec3& b, const Vec3& c) {
  return (a - o).dot((b - o).cross(c - o));
}

// A directed side a -> b of a part face, in part-local vertex numbers.
struct Side {
  int32_t lo, hi;  // undirected key
  int32_t a, b;    // direction as the face traverses it
};

// The part's boundary, walked into loops and closed by fans. Returns six times the signed
// volume the caps add (about `o`) and counts the loops in `loops`.
class BoundaryCloser {
 public:
  BoundaryCloser(const std::vector<Vec3>& points, std::vector<Side>& boundary, const Vec3& o)
      : points_(points), o_(o) {
    const auto nv = static_cast<int32_t>(points.size());
    // Outgoing boundary sides of each vertex, sorted by (from, to) so the walk is
    // deterministic.
    std::sort(boundary.begin(), boundary.end(),
              [](const Side& x, const Side& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    offsets_.assign(static_cast<size_t>(nv) + 1, 0);
    for (const Side& s : boundary) ++offsets_[static_cast<size_t>(s.a) + 1];
    for (int32_t v = 0; v < nv; ++v) offsets_[v + 1] += offsets_[v];
    to_.reserve(boundary.size());
    for (const Side& s : boundary) to_.push_back(s.b);
    used_.assign(boundary.size(), 0);
    cursor_.assign(offsets_.begin(), offsets_.end() - 1);
    position_.assign(static_cast<size_t>(nv), -1);
  }

  double close(int& loops) {
    double volume6 = 0.0;
    loops = 0;
    const auto nv = static_cast<int32_t>(points_.size());
    for (int32_t start = 0; start < nv; ++start) {
      while (next_side(start) >= 0) {
        // Walk from `start`, cutting off a loop whenever the walk returns to a vertex already
        // on the current path; this splits pinched boundaries into simple loops.
        path_.clear();
        path_.push_back(start);
        position_[start] = 0;
        int32_t current = start;
        for (;;) {
          const int32_t e = next_side(current);
          if (e < 0) {
            // Stuck: only possible with inconsistently oriented faces. Close the open chain
            // by its chord.
            if (path_.size() >= 2) {
              volume6 += fan(path_.begin(), path_.end());
              ++loops;
            }
            for (int32_t v : path_) position_[v] = -1;
            break;
          }
          used_[e] = 1;
          const int32_t next = to_[e];
          const int32_t at = position_[next];
          if (at < 0) {
            position_[next] = static_cast<int32_t>(path_.size());
            path_.push_back(next);
            current = next;
            continue;
          }
          volume6 += fan(path_.begin() + at, path_.end());
          ++loops;
          for (auto it = path_.begin() + at + 1; it != path_.end(); ++it) position_[*it] = -1;
          path_.resize(static_cast<size_t>(at) + 1);
          current = next;
          if (path_.size() == 1 && next_side(current) < 0) {
            position_[current] = -1;
            break;
          }
        }
      }
    }
    return volume6;
  }

 private:
  // First unused outgoing side of v, or -1.
  int32_t next_side(int32_t v) {
    int32_t& c = cursor_[v];
    while (c < offsets_[v + 1] && used_[c]) ++c;
    return c < offsets_[v + 1] ? c : -1;
  }

  // Six times the signed volume of the fan closing the cyclic loop [first, last): for each
  // side a -> b the cap triangle (centroid, b, a), opposite to the part's own traversal.
  template <typename It>
  double fan(It first, It last) const {
    Vec3 c = Vec3::Zero();
    for (It it = first; it != last; ++it) c += points_[*it];
    c /= static_cast<double>(last - first);
    double v6 = 0.0;
    for (It it = first; it != last; ++it) {
      It nx = it + 1;
      if (nx == last) nx = first;
      v6 += tet6(o_, c, points_[*nx], points_[*it]);
    }
    return v6;
  }

  const std::vector<Vec3>& points_;
  Vec3 o_;
  std::vector<int32_t> offsets_, to_, cursor_, position_, path_;
  std::vector<char> used_;
};

PartConvexity convexity_of_sorted(const TriMesh& mesh, const std::vector<int32_t>& faces,
                                  const ConvexityParams& params) {
  PartConvexity out;
  if (faces.empty()) {
    out.degenerate = true;
    return out;
  }
  // Part-local vertex numbering, ascending by mesh index: each vertex once (`seen` holds,
  // per mesh vertex, the number of the last call that met it), then sorted. `slot` maps a
  // mesh vertex to its local number; entries of other parts' vertices are stale but never
  // read here.
  thread_local std::vector<uint32_t> seen;
  thread_local uint32_t call = 0;
  thread_local std::vector<int32_t> slot;
  const size_t mesh_vertices = static_cast<size_t>(mesh.num_vertices());
  if (++call == 0) {
    std::fill(seen.begin(), seen.end(), 0u);
    call = 1;
  }
  if (seen.size() < mesh_vertices) seen.resize(mesh_vertices, 0u);
  if (slot.size() < mesh_vertices) slot.assign(mesh_vertices, -1);
  std::vector<int32_t> verts;
  verts.reserve(faces.size() + 2);
  for (int32_t f : faces) {
    for (int32_t v : mesh.triangle(f)) {
      if (seen[static_cast<size_t>(v)] == call) continue;
      seen[static_cast<size_t>(v)] = call;
      verts.push_back(v);
    }
  }
  std::sort(verts.begin(), verts.end());
  for (size_t i = 0; i < verts.size(); ++i) {
    slot[static_cast<size_t>(verts[i])] = static_cast<int32_t>(i);
  }
  std::vector<Vec3> points;
  points.reserve(verts.size());
  Vec3 o = Vec3::Zero();
  BoundingBox box{mesh.position(verts[0]), mesh.position(verts[0])};
  for (int32_t v : verts) {
    const Vec3& p = mesh.position(v);
    points.push_back(p);
    o += p;
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  o /= static_cast<double>(points.size());

  // The part's own faces, and its sides bucketed by their lower end (counting sort).
  const size_t nv = verts.size();
  double volume6 = 0.0;
  std::vector<Side> sides;
  sides.reserve(faces.size() * 3);
  std::vector<int32_t> offsets(nv + 1, 0);
  for (int32_t f : faces) {
    const Tri& t = mesh.triangle(f);
    const int32_t l[3] = {slot[static_cast<size_t>(t[0])], slot[static_cast<size_t>(t[1])],
                          slot[static_cast<size_t>(t[2])]};
    volume6 += tet6(o, points[l[0]], points[l[1]], points[l[2]]);
    for (int k = 0; k < 3; ++k) {
      const int32_t a = l[k], b = l[(k + 1) % 3];
      if (a == b) continue;
      sides.push_back({std::min(a, b), std::max(a, b), a, b});
      ++offsets[static_cast<size_t>(std::min(a, b)) + 1];
    }
  }
  for (size_t v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  std::vector<Side> bucketed(sides.size());
  {
    std::vector<int32_t> fill(offsets.begin(), offsets.end() - 1);
    for (const Side& side : sides) bucketed[static_cast<size_t>(fill[side.lo]++)] = side;
  }
  // A side is on the boundary when no other side of the part joins the same two vertices:
  // within its lower end's bucket, sorted by upper end, it is alone in its run. (Sorting keeps
  // this O(d log d) at a vertex of d sides; the boundary's order does not matter, the closer
  // sorts it.)
  std::vector<Side> boundary;
  for (size_t v = 0; v < nv; ++v) {
    const auto first = bucketed.begin() + offsets[v], last = bucketed.begin() + offsets[v + 1];
    std::sort(first, last, [](const Side& x, const Side& y) { return x.hi < y.hi; });
    for (auto it = first; it != last;) {
      auto run = it + 1;
      while (run != last && run->hi == it->hi) ++run;
      if (run - it == 1) boundary.push_back(*it);
      it = run;
    }
  }
  if (!boundary.empty()) {
    BoundaryCloser closer(points, boundary, o);
    volume6 += closer.close(out.boundary_loops);
  }
  out.volume = std::abs(volume6) / 6.0;

  const double diag = box.diagonal();
  out.hull_volume = points.size() >= 4 ? convex_hull_volume(points) : 0.0;
  out.degenerate = points.size() < 4 ||
                   out.hull_volume <= params.degenerate_hull_ratio * diag * diag * diag;
  out.convexity =
      out.degenerate ? 1.0 : std::clamp(out.volume / out.hull_volume, 0.0, 1.0);
  return out;
}

void check_topology(const TriMesh& mesh, const Topology& topo) {
  if (topo.num_faces() != mesh.num_faces() || topo.num_vertices() != mesh.num_vertices())
    throw std::invalid_argument("convexity: topology does not match the mesh");
}

}  // namespace

PartConvexity part_convexity(const TriMesh& mesh, const Topology& topo,
                             const std::vector<int32_t>& part_faces,
                             const ConvexityParams& params) {
  check_topology(mesh, topo);
  std::vector<int32_t> faces = part_faces;
  for (int32_t f : faces)
    if (f < 0 || f >= mesh.num_faces())
      throw std::invalid_argument("part_convexity: face index " + std::to_string(f) +
                                  " out of range");
  if (!std::is_sorted(faces.begin(), faces.end())) std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  return convexity_of_sorted(mesh, faces, params);
}

std::vector<PartConvexity> parts_convexity(const TriMesh& mesh, const Topology& topo,
                                           const std::vector<int32_t>& labels, int num_parts,
                                           const ConvexityParams& params) {
  check_topology(mesh, topo);
  if (num_parts < 0) throw std::invalid_argument("parts_convexity: negative num_parts");
  if (labels.size() != static_cast<size_t>(mesh.num_faces()))
    throw std::invalid_argument("parts_convexity: labels.size() != number of faces");
  // Faces of each part, ascending, by counting sort.
  std::vector<size_t> offsets(static_cast<size_t>(num_parts) + 1, 0);
  for (int32_t l : labels) {
    if (l < 0 || l >= num_parts)
      throw std::invalid_argument("parts_convexity: label " + std::to_string(l) +
                                  " outside [0, num_parts)");
    ++offsets[static_cast<size_t>(l) + 1];
  }
  for (int p = 0; p < num_parts; ++p) offsets[p + 1] += offsets[p];
  std::vector<int32_t> order(labels.size());
  {
    std::vector<size_t> fill(offsets.begin(), offsets.end() - 1);
    for (int32_t f = 0; f < mesh.num_faces(); ++f) order[fill[labels[f]]++] = f;
  }
  std::vector<PartConvexity> out(static_cast<size_t>(num_parts));
  parallel_for(out.size(), 1, [&](size_t begin, size_t end) {
    for (size_t p = begin; p < end; ++p) {
      const std::vector<int32_t> faces(order.begin() + static_cast<std::ptrdiff_t>(offsets[p]),
                                       order.begin() +
                                           static_cast<std::ptrdiff_t>(offsets[p + 1]));
      out[p] = convexity_of_sorted(mesh, faces, params);
    }
  });
  return out;
}

bool needs_split(const PartConvexity& part, const ConvexityParams& params) {
  return !part.degenerate && part.convexity < params.threshold;
}

}  // namespace cefm
