// The pieces of one file (method/objects.h).
#include "method/objects.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "core/disjoint_sets.h"
#include "core/gaps.h"
#include "core/parallel.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Three fixed directions, none along an axis or a diagonal, so that rays from a lathe's or a
// grid's vertices do not run along its edges.
const std::array<Vec3, 3> kParityDirections = {Vec3(0.5773, 0.5774, 0.5776).normalized(),
                                               Vec3(-0.2673, 0.8018, -0.5346).normalized(),
                                               Vec3(0.8165, -0.4083, 0.4085).normalized()};
// A ray crosses at most this many faces before the parity count gives up on it.
constexpr size_t kMaxCrossings = 1 << 16;
// Faces of an open component whose rays vote on its side, and rays per side of each.
constexpr size_t kVotingFaces = 64;
constexpr int kRaysPerSide = 7;

// Whether every edge of the component's faces is shared by exactly two faces.
bool is_closed(const Topology& topo, const std::vector<int32_t>& faces) {
  for (int32_t f : faces) {
    for (int32_t e : topo.face_edges[static_cast<size_t>(f)]) {
      if (topo.edge_face_count[static_cast<size_t>(e)] != 2) return false;
    }
  }
  return true;
}

// Six times the signed volume the faces enclose (about their first vertex), and the sum of
// the terms' magnitudes.
std::pair<double, double> volume6(const TriMesh& mesh, const std::vector<int32_t>& faces) {
  if (faces.empty()) return {0.0, 0.0};
  const Vec3& o = mesh.position(mesh.triangle(faces.front())[0]);
  double v = 0.0, magnitude = 0.0;
  for (int32_t f : faces) {
    const Tri& t = mesh.triangle(f);
    const double x =
        (mesh.position(t[0]) - o).dot((mesh.position(t[1]) - o).cross(mesh.position(t[2]) - o));
    v += x;
    magnitude += std::abs(x);
  }
  return {v, magnitude};
}

// The centroid of the component's largest face: where its parity rays start.
Vec3 ray_start(const Topology& topo, const std::vector<int32_t>& faces) {
  int32_t best = faces.front();
  for (int32_t f : faces) {
    if (topo.face_areas[static_cast<size_t>(f)] > topo.face_areas[static_cast<size_t>(best)]) {
      best = f;
    }
  }
  return topo.face_centroids[static_cast<size_t>(best)];
}

// Per component: the closed components it lies inside, by the parity of its rays' crossings
// (a majority of the three).
std::vector<std::vector<int32_t>> containers(const Topology& topo, const Components& c,
                                             const RayCaster& caster, double reach,
                                             const std::function<void()>& interrupt) {
  std::vector<std::vector<int32_t>> out(static_cast<size_t>(c.count));
  parallel_for(static_cast<size_t>(c.count), 16, [&](size_t begin, size_t end) {
    std::vector<int32_t> odd(static_cast<size_t>(c.count), 0);
    std::vector<int32_t> crossed;
    for (size_t k = begin; k < end; ++k) {
      if (interrupt) interrupt();
      const int32_t self = static_cast<int32_t>(k);
      const Vec3 start = ray_start(topo, c.faces[k]);
      std::vector<int32_t> touched;
      for (const Vec3& dir : kParityDirections) {
        CasterRay ray;
        ray.origin = start;
        ray.direction = dir;
        ray.tfar = reach;
        crossed.clear();
        for (const CasterHit& h : caster.all_hits(ray, self, kMaxCrossings)) {
          crossed.push_back(topo.face_component[static_cast<size_t>(h.face)]);
        }
        std::sort(crossed.begin(), crossed.end());
        for (size_t i = 0; i < crossed.size();) {
          size_t j = i;
          while (j < crossed.size() && crossed[j] == crossed[i]) ++j;
          if ((j - i) % 2 == 1) {
            if (odd[static_cast<size_t>(crossed[i])]++ == 0) touched.push_back(crossed[i]);
          }
          i = j;
        }
      }
      std::sort(touched.begin(), touched.end());
      for (int32_t d : touched) {
        if (odd[static_cast<size_t>(d)] >= 2 && c.closed[static_cast<size_t>(d)])
          out[k].push_back(d);
        odd[static_cast<size_t>(d)] = 0;
      }
    }
  });
  return out;
}

// The area-weighted count of rays leaving the file from the component's outer side minus
// those from its inner side.
double outward_vote(const TriMesh& mesh, const Topology& topo, const std::vector<int32_t>& faces,
                    const RayCaster& caster, double reach) {
  const size_t stride = std::max<size_t>(1, (faces.size() + kVotingFaces - 1) / kVotingFaces);
  double vote = 0.0;
  std::vector<CasterRay> rays(2 * kRaysPerSide);
  std::vector<CasterHit> hits(rays.size());
  for (size_t i = 0; i < faces.size(); i += stride) {
    const int32_t f = faces[i];
    const Vec3& n = topo.face_normals[static_cast<size_t>(f)];
    if (!(n.squaredNorm() > 0.5)) continue;
    const Vec3& c = topo.face_centroids[static_cast<size_t>(f)];
    Vec3 u = mesh.position(mesh.triangle(f)[0]) - c;
    u -= u.dot(n) * n;
    if (!(u.squaredNorm() > 0.0)) continue;
    u.normalize();
    const Vec3 v = n.cross(u);
    for (int side = 0; side < 2; ++side) {
      const Vec3 axis = side == 0 ? n : Vec3(-n);
      for (int k = 0; k < kRaysPerSide; ++k) {
        CasterRay& r = rays[static_cast<size_t>(side * kRaysPerSide + k)];
        // The axis, and six rays 45 degrees off it.
        const double a = 2.0 * kPi * k / (kRaysPerSide - 1);
        r.direction = k == 0 ? axis
                             : Vec3(std::cos(kPi / 4) * axis +
                                    std::sin(kPi / 4) * (std::cos(a) * u + std::sin(a) * v));
        r.origin = c;
        r.tfar = reach;
        r.skip_face = f;
      }
    }
    caster.intersect(rays.data(), rays.size(), hits.data(), Facing::kAny);
    int out = 0, in = 0;
    for (size_t k = 0; k < hits.size(); ++k) {
      if (hits[k].face >= 0) continue;
      (k < static_cast<size_t>(kRaysPerSide) ? out : in) += 1;
    }
    vote += topo.face_areas[static_cast<size_t>(f)] * (out - in);
  }
  return vote;
}

// Components that touch: sharing a vertex, or with vertices within `tolerance` of each other
// (a grid of that cell size), or an edge of one passing through a face of another.
void unite_touching(const TriMesh& mesh, const Topology& topo, const Components& c,
                    const RayCaster& caster, double tolerance, DisjointSets& groups) {
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  std::vector<int32_t> owner(nv, -1);
  for (int32_t k = 0; k < c.count; ++k) {
    for (int32_t f : c.faces[static_cast<size_t>(k)]) {
      for (int32_t v : mesh.triangle(f)) {
        int32_t& o = owner[static_cast<size_t>(v)];
        if (o < 0) {
          o = k;
        } else if (o != k) {
          groups.unite(o, k);
        }
      }
    }
  }
  // Vertices within the tolerance: cells of that size, each point against its own cell and
  // the 26 around it. With tolerance 0 only shared vertices and crossing edges touch (the
  // repair has welded vertices at identical positions); a cell is at least 2^-40 of the
  // diagonal, so that the cell keys stay far inside int64.
  using Key = std::array<int64_t, 3>;
  const Vec3 lo = mesh.check().bbox.min;
  const double cell = std::max(tolerance, mesh.check().bbox.diagonal() * 0x1p-40);
  if (tolerance > 0.0 && cell > 0.0) {
    std::vector<std::pair<Key, int32_t>> points;
    points.reserve(nv);
    for (size_t v = 0; v < nv; ++v) {
      if (owner[v] < 0) continue;
      const Vec3 x = (mesh.position(static_cast<int32_t>(v)) - lo) / cell;
      points.emplace_back(
          Key{static_cast<int64_t>(std::floor(x.x())), static_cast<int64_t>(std::floor(x.y())),
              static_cast<int64_t>(std::floor(x.z()))},
          static_cast<int32_t>(v));
    }
    std::sort(points.begin(), points.end());
    auto range_of = [&](const Key& key) {
      const auto first = std::lower_bound(points.begin(), points.end(),
                                          std::make_pair(key, std::numeric_limits<int32_t>::min()));
      auto last = first;
      while (last != points.end() && last->first == key) ++last;
      return std::make_pair(first, last);
    };
    for (size_t i = 0; i < points.size();) {
      size_t j = i;
      while (j < points.size() && points[j].first == points[i].first) ++j;
      const Key key = points[i].first;
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            const Key other{key[0] + dx, key[1] + dy, key[2] + dz};
            if (other < key) continue;
            const auto [first, last] = range_of(other);
            for (size_t a = i; a < j; ++a) {
              const int32_t va = points[a].second;
              for (auto b = first; b != last; ++b) {
                const int32_t vb = b->second;
                const int32_t ca = owner[static_cast<size_t>(va)],
                              cb = owner[static_cast<size_t>(vb)];
                if (ca == cb || groups.find(ca) == groups.find(cb)) continue;
                if ((mesh.position(va) - mesh.position(vb)).norm() <= tolerance)
                  groups.unite(ca, cb);
              }
            }
          }
        }
      }
      i = j;
    }
  }
  // Edges through other components' faces, and vertices on or near them: a ray along each
  // edge, and rays of the tolerance's length either way along each vertex's normal.
  const size_t ne = static_cast<size_t>(topo.num_edges());
  std::vector<int32_t> from(ne + 2 * nv, -1), to(ne + 2 * nv, -1);
  parallel_for(ne + nv, 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      CasterRay rays[2];
      size_t count = 0;
      int32_t self = -1;
      if (i < ne) {
        const auto& ev = topo.edge_vertices[i];
        self = topo.face_component[static_cast<size_t>(topo.edge_faces[i][0])];
        rays[0].origin = mesh.position(ev[0]);
        rays[0].direction = mesh.position(ev[1]) - mesh.position(ev[0]);
        rays[0].tfar = 1.0;
        count = 1;
      } else {
        const size_t v = i - ne;
        self = owner[v];
        const Vec3& n = topo.vertex_normals[v];
        if (self < 0 || !(n.squaredNorm() > 0.5) || !(tolerance > 0.0)) continue;
        for (int side = 0; side < 2; ++side) {
          rays[side].origin = mesh.position(static_cast<int32_t>(v));
          rays[side].direction = side == 0 ? n : Vec3(-n);
          rays[side].tfar = tolerance;
        }
        count = 2;
      }
      CasterHit hits[2];
      caster.intersect_outside(rays, count, hits, self);
      for (size_t k = 0; k < count; ++k) {
        if (hits[k].face < 0) continue;
        const size_t slot = i < ne ? i : ne + 2 * (i - ne) + k;
        from[slot] = self;
        to[slot] = topo.face_component[static_cast<size_t>(hits[k].face)];
      }
    }
  });
  for (size_t i = 0; i < from.size(); ++i) {
    if (from[i] >= 0) groups.unite(from[i], to[i]);
  }
}

}  // namespace

Components file_components(const TriMesh& mesh, const Topology& topo, const RayCaster* caster,
                           const std::function<void()>& interrupt) {
  Components c;
  c.count = topo.num_components;
  c.faces.resize(static_cast<size_t>(c.count));
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    c.faces[static_cast<size_t>(topo.face_component[static_cast<size_t>(f)])].push_back(f);
  }
  c.closed.resize(static_cast<size_t>(c.count));
  c.area.assign(static_cast<size_t>(c.count), 0.0);
  for (int32_t k = 0; k < c.count; ++k) {
    const std::vector<int32_t>& faces = c.faces[static_cast<size_t>(k)];
    c.closed[static_cast<size_t>(k)] = is_closed(topo, faces) ? 1 : 0;
    for (int32_t f : faces)
      c.area[static_cast<size_t>(k)] += topo.face_areas[static_cast<size_t>(f)];
  }
  c.depth.assign(static_cast<size_t>(c.count), 0);
  c.container.assign(static_cast<size_t>(c.count), -1);
  if (c.count < 2) return c;
  if (caster == nullptr)
    throw std::invalid_argument("file_components: several components need a caster");
  const double reach = 4.0 * mesh.check().bbox.diagonal();
  const std::vector<std::vector<int32_t>> inside = containers(topo, c, *caster, reach, interrupt);
  for (int32_t k = 0; k < c.count; ++k) {
    const std::vector<int32_t>& around = inside[static_cast<size_t>(k)];
    c.depth[static_cast<size_t>(k)] = static_cast<int32_t>(around.size());
    // Nested shells enclose one another: the innermost has the least area.
    for (int32_t d : around) {
      const int32_t best = c.container[static_cast<size_t>(k)];
      if (best < 0 || c.area[static_cast<size_t>(d)] < c.area[static_cast<size_t>(best)]) {
        c.container[static_cast<size_t>(k)] = d;
      }
    }
  }
  return c;
}

Outward outward_orientation(const TriMesh& mesh, const Topology& topo, const Components& c,
                            const RayCaster* caster) {
  Outward out;
  out.flip.assign(static_cast<size_t>(mesh.num_faces()), 0);
  const double reach = 4.0 * mesh.check().bbox.diagonal();
  for (int32_t k = 0; k < c.count; ++k) {
    const std::vector<int32_t>& faces = c.faces[static_cast<size_t>(k)];
    bool turn = false;
    if (c.closed[static_cast<size_t>(k)]) {
      const auto [volume, magnitude] = volume6(mesh, faces);
      // A flat closed shell (both sides of a sheet) encloses no volume: its sign is rounding.
      if (!(std::abs(volume) > 1e-9 * magnitude)) continue;
      const bool outward = c.depth[static_cast<size_t>(k)] % 2 == 0;
      turn = (volume > 0.0) != outward;
      if (turn) ++out.closed_flipped;
    } else {
      if (caster == nullptr)
        throw std::invalid_argument("outward_orientation: an open component needs a caster");
      turn = outward_vote(mesh, topo, faces, *caster, reach) < 0.0;
      if (turn) ++out.open_flipped;
    }
    if (!turn) continue;
    for (int32_t f : faces) out.flip[static_cast<size_t>(f)] = 1;
    out.faces += static_cast<int64_t>(faces.size());
  }
  return out;
}

TriMesh flipped(const TriMesh& mesh, const std::vector<uint8_t>& flip) {
  std::vector<Tri> tris = mesh.triangles();
  for (size_t f = 0; f < tris.size(); ++f) {
    if (flip[f]) std::swap(tris[f][1], tris[f][2]);
  }
  return TriMesh(mesh.positions(), std::move(tris));
}

TriMesh object_mesh(const TriMesh& whole, const std::vector<int32_t>& faces) {
  // Each vertex's number in the object (-1: unused), in the order of its index in `whole`.
  std::vector<int32_t> index(static_cast<size_t>(whole.num_vertices()), -1);
  for (int32_t f : faces) {
    for (int32_t v : whole.triangle(f)) index[static_cast<size_t>(v)] = 0;
  }
  std::vector<int32_t> used;
  for (int32_t v = 0; v < whole.num_vertices(); ++v) {
    if (index[static_cast<size_t>(v)] < 0) continue;
    index[static_cast<size_t>(v)] = static_cast<int32_t>(used.size());
    used.push_back(v);
  }
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int32_t v : used) {
    lo = lo.cwiseMin(whole.position(v));
    hi = hi.cwiseMax(whole.position(v));
  }
  const double diagonal = used.empty() ? 0.0 : (hi - lo).norm();
  // A power of two, so that every grid point is exact.
  const double step = diagonal > 0.0 ? std::ldexp(1.0, std::ilogb(diagonal) - 26) : 0.0;
  std::vector<Vec3> positions(used.size());
  for (size_t i = 0; i < used.size(); ++i) {
    const Vec3 d = whole.position(used[i]) - lo;
    positions[i] = step > 0.0 ? Vec3((d / step).array().round().matrix() * step) : d;
  }
  std::vector<Tri> tris(faces.size());
  for (size_t i = 0; i < faces.size(); ++i) {
    const Tri& t = whole.triangle(faces[i]);
    for (size_t k = 0; k < 3; ++k) tris[i][k] = index[static_cast<size_t>(t[k])];
  }
  return TriMesh(std::move(positions), std::move(tris));
}

Objects find_objects(const TriMesh& mesh, const Topology& topo, const Components& c,
                     const RayCaster* caster, const ObjectParams& params,
                     const std::function<void()>& interrupt) {
  Objects out;
  if (!params.enabled || c.count < 2) {
    out.faces.emplace_back(static_cast<size_t>(mesh.num_faces()));
    std::iota(out.faces.back().begin(), out.faces.back().end(), 0);
    return out;
  }
  if (caster == nullptr)
    throw std::invalid_argument("find_objects: several components need a caster");
  DisjointSets groups(static_cast<size_t>(c.count));
  unite_touching(mesh, topo, c, *caster, params.touch_distance * mesh.check().bbox.diagonal(),
                 groups);
  for (int32_t k = 0; k < c.count; ++k) {
    if (c.container[static_cast<size_t>(k)] >= 0)
      groups.unite(k, c.container[static_cast<size_t>(k)]);
  }
  // Each group's area; groups under the fraction of the largest join the nearest other.
  std::vector<double> area(static_cast<size_t>(c.count), 0.0);
  for (int32_t k = 0; k < c.count; ++k)
    area[static_cast<size_t>(groups.find(k))] += c.area[static_cast<size_t>(k)];
  const double largest = *std::max_element(area.begin(), area.end());
  auto small = [&](int32_t g) {
    return area[static_cast<size_t>(g)] < params.min_area_fraction * largest;
  };
  std::vector<int32_t> piece(static_cast<size_t>(c.count));
  int32_t pieces = 0;
  for (int32_t k = 0; k < c.count; ++k) {
    piece[static_cast<size_t>(k)] = groups.find(k);
    pieces += piece[static_cast<size_t>(k)] == k;
  }
  bool any_small = false;
  for (int32_t k = 0; k < c.count; ++k) any_small = any_small || (groups.find(k) == k && small(k));
  if (any_small) {
    const RegionGraph<Gap> gaps =
        proximity_graph(mesh, topo.face_component, piece, pieces, interrupt);
    std::vector<int32_t> into(static_cast<size_t>(c.count), -1);
    for (int32_t g = 0; g < c.count; ++g) {
      if (groups.find(g) != g || !small(g)) continue;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& [other, gap] : gaps.neighbors(g)) {
        if (small(other)) continue;
        if (gap.d < best || (gap.d == best && other < into[static_cast<size_t>(g)])) {
          best = gap.d;
          into[static_cast<size_t>(g)] = other;
        }
      }
    }
    // A small group that the gaps link only to other small ones: the larger group whose
    // bounding box is nearest to its own.
    std::vector<Vec3> lo(static_cast<size_t>(c.count),
                         Vec3::Constant(std::numeric_limits<double>::max()));
    std::vector<Vec3> hi(static_cast<size_t>(c.count),
                         Vec3::Constant(-std::numeric_limits<double>::max()));
    for (int32_t f = 0; f < mesh.num_faces(); ++f) {
      const size_t g =
          static_cast<size_t>(groups.find(topo.face_component[static_cast<size_t>(f)]));
      for (int32_t v : mesh.triangle(f)) {
        lo[g] = lo[g].cwiseMin(mesh.position(v));
        hi[g] = hi[g].cwiseMax(mesh.position(v));
      }
    }
    for (int32_t g = 0; g < c.count; ++g) {
      if (groups.find(g) != g || !small(g) || into[static_cast<size_t>(g)] >= 0) continue;
      double best = std::numeric_limits<double>::infinity();
      for (int32_t h = 0; h < c.count; ++h) {
        if (groups.find(h) != h || small(h)) continue;
        const Vec3 gap = (lo[static_cast<size_t>(h)] - hi[static_cast<size_t>(g)])
                             .cwiseMax(lo[static_cast<size_t>(g)] - hi[static_cast<size_t>(h)])
                             .cwiseMax(Vec3::Zero());
        if (gap.norm() < best) {
          best = gap.norm();
          into[static_cast<size_t>(g)] = h;
        }
      }
    }
    for (int32_t g = 0; g < c.count; ++g) {
      if (into[static_cast<size_t>(g)] >= 0) {
        groups.unite(g, into[static_cast<size_t>(g)]);
        ++out.joined;
      }
    }
  }
  // Objects in the order of their smallest face.
  std::vector<int32_t> object_of(static_cast<size_t>(c.count), -1);
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t g = groups.find(topo.face_component[static_cast<size_t>(f)]);
    int32_t& o = object_of[static_cast<size_t>(g)];
    if (o < 0) {
      o = static_cast<int32_t>(out.faces.size());
      out.faces.emplace_back();
    }
    out.faces[static_cast<size_t>(o)].push_back(f);
  }
  return out;
}

}  // namespace cefm
