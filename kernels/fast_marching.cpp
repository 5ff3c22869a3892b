// Fast marching on triangle meshes: Kimmel and Sethian, "Computing geodesic paths on
// manifolds", PNAS 95 (1998); the update of their Sec. 3 in the Gram-matrix form (the front is
// a plane wave through the two supporting vertices), and the unfolding of Sec. 4 for obtuse
// angles, precomputed per face corner whenever the region changes.
#include "kernels/fast_marching.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

namespace cefm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Unfoldings tried per obtuse corner before falling back to edge updates. Kimmel and
// Sethian bound the count by the obtuseness; a handful suffices on meshes from scanners
// and modellers, and the fallback stays correct (only less accurate).
constexpr int kMaxUnfoldings = 12;

struct V2 {
  double x = 0.0, y = 0.0;
};
inline V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
inline V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
inline V2 operator*(double s, V2 a) { return {s * a.x, s * a.y}; }
inline double dot(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }

// The triangle update at a vertex v with supporting vertices p, q (vectors P = p - v,
// Q = q - v with Gram entries pp, pq, qq) and values tp, tq. Returns +inf when the plane
// wave through p and q does not reach v from inside the angle (p v q). `prefer_p` tells
// whether the characteristic's direction is nearer to P than to Q.
inline double triangle_update(double tp, double tq, double pp, double pq, double qq, double lp,
                              double lq, bool& prefer_p) {
  const double det = pp * qq - pq * pq;
  if (!(det > 1e-14 * pp * qq)) return kInf;  // degenerate (collinear) triangle
  // With t = tp + s and delta = tq - tp, |grad T| = 1 reads qa s^2 - 2 qb s + qc = 0.
  const double delta = tq - tp;
  const double qa = (pp + qq - 2.0 * pq) / det;
  const double qb = (pp - pq) * delta / det;
  const double qc = pp * delta * delta / det - 1.0;
  const double disc = qb * qb - qa * qc;
  if (disc < 0.0) return kInf;
  const double s = (qb + std::sqrt(disc)) / qa;
  if (s < 0.0 || s < delta) return kInf;
  // Coefficients of the arrival direction -grad T = wp P + wq Q; causal iff both >= 0.
  const double wp = (qq * s - pq * (s - delta)) / det;
  const double wq = (pp * (s - delta) - pq * s) / det;
  const double tol = -1e-9 * (std::abs(wp) + std::abs(wq));  // arrival along an edge
  if (wp < tol || wq < tol) return kInf;
  const double dp = wp * pp + wq * pq;  // d . P
  const double dq = wp * pq + wq * qq;  // d . Q
  prefer_p = dp * lq >= dq * lp;        // cos(d, P) >= cos(d, Q)
  return tp + s;
}

// The point-source update (Novotni and Klein 2002, "Computing geodesic distances on triangular
// meshes"): the front through p and q is a circle around a virtual source S with
// |S - p| = tp, |S - q| = tq, on the far side of pq from v; T(v) = |S - v| when the segment
// from S to v crosses pq. Exact on a flat mesh whose supporting values are exact.
inline double point_source_update(double tp, double tq, double pp, double pq, double qq, double lp,
                                  double lq, bool& prefer_p) {
  // 2D frame: v at the origin, P on the x axis, Q above it.
  const double qx = pq / lp;
  const double qy2 = qq - qx * qx;
  if (!(qy2 > 1e-14 * qq)) return kInf;
  const double qy = std::sqrt(qy2);
  const double ex = qx - lp, ey = qy;  // Q - P
  const double len = std::sqrt(ex * ex + ey * ey);
  const double along = (tp * tp - tq * tq + len * len) / (2.0 * len);
  const double h2 = tp * tp - along * along;
  if (h2 < 0.0) return kInf;
  const double ux = ex / len, uy = ey / len;
  double nx = -uy, ny = ux;
  if (nx * (-lp) + ny * 0.0 > 0.0) {  // the normal must point away from v (the origin)
    nx = -nx;
    ny = -ny;
  }
  const double h = std::sqrt(h2);
  const double sx = lp + along * ux + h * nx;
  const double sy = along * uy + h * ny;
  // S = alpha P + beta Q with alpha, beta >= 0: the segment v-S crosses the edge pq.
  const double beta = sy / qy;
  const double alpha = (sx - beta * qx) / lp;
  const double tol = -1e-9 * (std::abs(alpha) + std::abs(beta));
  if (alpha < tol || beta < tol) return kInf;
  const double t = std::sqrt(sx * sx + sy * sy);
  if (t < tp || t < tq) return kInf;
  prefer_p = sx * lq >= sx * qx + sy * qy;  // cos(S, P) >= cos(S, Q)
  return t;
}

}  // namespace

FastMarching::FastMarching(const Mesh& mesh, const Topology& topo, Update update)
    : mesh_(mesh), topo_(topo), update_(update) {
  if (topo.num_faces() != mesh.num_faces() || topo.num_vertices() != mesh.num_vertices()) {
    throw std::invalid_argument("FastMarching: topology does not match the mesh");
  }
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  face_in_.assign(nf, 0);
  vertex_in_.assign(nv, 0);
  corners_.resize(3 * nf);
  unfold_.resize(3 * nf);
  dist_.assign(nv, kInf);
  upwind_.assign(nv, -1);
  source_.assign(nv, -1);
  accepted_.assign(nv, 0);
  virtual_offsets_.assign(nv + 1, 0);
  order_.reserve(nv);
  heap_.reserve(nv);
  set_whole_mesh();
}

void FastMarching::set_whole_mesh() {
  std::fill(face_in_.begin(), face_in_.end(), uint8_t{1});
  finish_region();
}

void FastMarching::set_region(const std::vector<int32_t>& faces) {
  std::fill(face_in_.begin(), face_in_.end(), uint8_t{0});
  const int32_t nf = mesh_.num_faces();
  for (int32_t f : faces) {
    if (f < 0 || f >= nf) {
      throw std::invalid_argument("FastMarching::set_region: face index " + std::to_string(f) +
                                  " out of range");
    }
    face_in_[static_cast<size_t>(f)] = 1;
  }
  finish_region();
}

void FastMarching::set_region_mask(const std::vector<uint8_t>& face_mask) {
  if (face_mask.size() != face_in_.size()) {
    throw std::invalid_argument("FastMarching::set_region_mask: mask size != face count");
  }
  for (size_t f = 0; f < face_mask.size(); ++f) face_in_[f] = face_mask[f] != 0 ? 1 : 0;
  finish_region();
}

void FastMarching::finish_region() {
  // Vertices touched by the previous region go back to infinity so that outside vertices
  // always read +inf, whatever ran before.
  for (int32_t v : region_vertices_) {
    dist_[static_cast<size_t>(v)] = kInf;
    upwind_[static_cast<size_t>(v)] = -1;
    source_[static_cast<size_t>(v)] = -1;
    accepted_[static_cast<size_t>(v)] = 0;
    vertex_in_[static_cast<size_t>(v)] = 0;
  }
  order_.clear();
  region_faces_.clear();
  region_vertices_.clear();
  const int32_t nf = mesh_.num_faces();
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_in_[static_cast<size_t>(f)]) continue;
    const Tri& t = mesh_.triangle(f);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      face_in_[static_cast<size_t>(f)] = 0;  // a repeated index carries no distance
      continue;
    }
    region_faces_.push_back(f);
    for (int32_t v : t) {
      if (!vertex_in_[static_cast<size_t>(v)]) {
        vertex_in_[static_cast<size_t>(v)] = 1;
        region_vertices_.push_back(v);
      }
    }
  }
  std::sort(region_vertices_.begin(), region_vertices_.end());
  for (int32_t f : region_faces_) {
    const Tri& t = mesh_.triangle(f);
    for (int i = 0; i < 3; ++i) {
      Corner& c = corners_[3 * static_cast<size_t>(f) + static_cast<size_t>(i)];
      const Vec3& pv = mesh_.position(t[i]);
      const Vec3 ea = mesh_.position(t[(i + 1) % 3]) - pv;
      const Vec3 eb = mesh_.position(t[(i + 2) % 3]) - pv;
      c = Corner{};
      unfold_[3 * static_cast<size_t>(f) + static_cast<size_t>(i)] = Unfolding{};
      c.aa = ea.squaredNorm();
      c.bb = eb.squaredNorm();
      c.ab = ea.dot(eb);
      c.la = std::sqrt(c.aa);
      c.lb = std::sqrt(c.bb);
      c.obtuse = c.ab < -1e-12 * c.la * c.lb;
      if (c.obtuse) {
        unfold_corner(f, i, c, unfold_[3 * static_cast<size_t>(f) + static_cast<size_t>(i)]);
      }
    }
  }
  // Reverse map of the unfoldings, in CSR form.
  std::fill(virtual_offsets_.begin(), virtual_offsets_.end(), 0);
  for (int32_t f : region_faces_) {
    for (size_t i = 0; i < 3; ++i) {
      const int32_t w = corners_[3 * static_cast<size_t>(f) + i].w;
      if (w >= 0) ++virtual_offsets_[static_cast<size_t>(w) + 1];
    }
  }
  for (size_t v = 1; v < virtual_offsets_.size(); ++v) {
    virtual_offsets_[v] += virtual_offsets_[v - 1];
  }
  virtual_corners_.resize(static_cast<size_t>(virtual_offsets_.back()));
  std::vector<int32_t>& fill = heap_fill_;
  fill.assign(virtual_offsets_.begin(), virtual_offsets_.end() - 1);
  for (int32_t f : region_faces_) {
    for (size_t i = 0; i < 3; ++i) {
      const size_t k = 3 * static_cast<size_t>(f) + i;
      const int32_t w = corners_[k].w;
      if (w >= 0)
        virtual_corners_[static_cast<size_t>(fill[static_cast<size_t>(w)]++)] =
            static_cast<int32_t>(k);
    }
  }
}

// Kimmel-Sethian Sec. 4: unfold the strip of faces beyond the edge opposite the obtuse
// corner v into the plane of (v, a, b) until a vertex lands in the section of directions
// within 90 degrees of both va and vb. The strip follows the bisector of the angle at v.
void FastMarching::unfold_corner(int32_t f, int i, Corner& c, Unfolding& u) const {
  const Tri& t = mesh_.triangle(f);
  const int32_t v = t[i];
  const int32_t a = t[(i + 1) % 3];
  const int32_t b = t[(i + 2) % 3];
  const V2 A{c.la, 0.0};
  const double bx = c.ab / c.la;
  const V2 B{bx, std::sqrt(std::max(0.0, c.bb - bx * bx))};
  if (!(B.y > 0.0)) return;
  const V2 D = (1.0 / c.la) * A + (1.0 / c.lb) * B;  // bisector of the angle at v
  // Current edge (p, q) with 2D positions P, Q; `cur` is the face on v's side and X its
  // third vertex (in 2D).
  int32_t p = a, q = b, cur = f;
  V2 P = A, Q = B, X{0.0, 0.0};
  for (int step = 0; step < kMaxUnfoldings; ++step) {
    // The face across edge (p, q) of `cur`.
    const Tri& tc = mesh_.triangle(cur);
    int k = 0;
    for (; k < 3; ++k) {
      const int32_t e0 = tc[k], e1 = tc[(k + 1) % 3];
      if ((e0 == p && e1 == q) || (e0 == q && e1 == p)) break;
    }
    if (k == 3) return;
    const int32_t g = topo_.face_neighbors[static_cast<size_t>(cur)][static_cast<size_t>(k)];
    if (g < 0 || !face_in_[static_cast<size_t>(g)]) return;
    const Tri& tg = mesh_.triangle(g);
    int32_t r = -1;
    for (int32_t x : tg) {
      if (x != p && x != q) r = x;
    }
    if (r < 0 || r == v || r == a || r == b) return;
    const Vec3& pr = mesh_.position(r);
    const double d1 = (pr - mesh_.position(p)).norm();
    const double d2 = (pr - mesh_.position(q)).norm();
    const V2 PQ = Q - P;
    const double len = std::sqrt(dot(PQ, PQ));
    if (!(len > 0.0)) return;
    const V2 e = (1.0 / len) * PQ;
    V2 n{-e.y, e.x};
    if (dot(X - P, n) > 0.0) n = -1.0 * n;  // R lies on the side away from `cur`
    const double along = (d1 * d1 - d2 * d2 + len * len) / (2.0 * len);
    const double h = std::sqrt(std::max(0.0, d1 * d1 - along * along));
    const V2 R = P + along * e + h * n;
    if (dot(R, A) > 0.0 && dot(R, B) > 0.0) {
      c.w = r;
      u.ww = dot(R, R);
      u.aw = dot(A, R);
      u.wb = dot(R, B);
      return;
    }
    // The bisector leaves triangle (p, q, r) through (r, q) when r is on p's side of it.
    const bool r_on_p_side = (cross(D, R) < 0.0) == (cross(D, P) < 0.0);
    X = r_on_p_side ? P : Q;
    if (r_on_p_side) {
      p = r;
      P = R;
    } else {
      q = r;
      Q = R;
    }
    cur = g;
  }
}

void FastMarching::push(int32_t v, double d) {
  heap_.emplace_back(d, v);
  std::push_heap(heap_.begin(), heap_.end(), std::greater<std::pair<double, int32_t>>());
}

std::pair<double, int32_t> FastMarching::pop() {
  std::pop_heap(heap_.begin(), heap_.end(), std::greater<std::pair<double, int32_t>>());
  const std::pair<double, int32_t> top = heap_.back();
  heap_.pop_back();
  return top;
}

template <FastMarching::LocalSolver solve>
void FastMarching::update_from_face(int32_t f, int32_t j) {
  const Tri& t = mesh_.triangle(f);
  const int32_t x = t[static_cast<size_t>(j)];
  const int32_t a = t[static_cast<size_t>((j + 1) % 3)];
  const int32_t b = t[static_cast<size_t>((j + 2) % 3)];
  const size_t corner = 3 * static_cast<size_t>(f) + static_cast<size_t>(j);
  const Corner& c = corners_[corner];
  const size_t xs = static_cast<size_t>(x);
  double best = dist_[xs];
  int32_t from = upwind_[xs];
  const bool ka = accepted_[static_cast<size_t>(a)] != 0;
  const bool kb = accepted_[static_cast<size_t>(b)] != 0;
  const int32_t sa = source_[static_cast<size_t>(a)];
  const int32_t sb = source_[static_cast<size_t>(b)];
  const double ta = dist_[static_cast<size_t>(a)];
  const double tb = dist_[static_cast<size_t>(b)];
  if (ka && ta + c.la < best) {
    best = ta + c.la;
    from = a;
  }
  if (kb && tb + c.lb < best) {
    best = tb + c.lb;
    from = b;
  }
  bool prefer_first = true;
  if (!c.obtuse) {
    if (ka && kb && sa == sb) {
      const double tt = solve(ta, tb, c.aa, c.ab, c.bb, c.la, c.lb, prefer_first);
      if (tt < best) {
        best = tt;
        from = prefer_first ? a : b;
      }
    }
  } else if (c.w >= 0 && accepted_[static_cast<size_t>(c.w)]) {
    const int32_t sw = source_[static_cast<size_t>(c.w)];
    const double tw = dist_[static_cast<size_t>(c.w)];
    const Unfolding& u = unfold_[corner];
    const double lw = std::sqrt(u.ww);
    // The straight segment v-w' runs inside the unfolded strip: an edge update along it.
    // It is what reaches v when w is nearer than a and b (strongly obtuse triangles).
    if (tw + lw < best) {
      best = tw + lw;
      from = c.w;
    }
    if (ka && sa == sw) {
      const double tt = solve(ta, tw, c.aa, u.aw, u.ww, c.la, lw, prefer_first);
      if (tt < best) {
        best = tt;
        from = prefer_first ? a : c.w;
      }
    }
    if (kb && sb == sw) {
      const double tt = solve(tw, tb, u.ww, u.wb, c.bb, lw, c.lb, prefer_first);
      if (tt < best) {
        best = tt;
        from = prefer_first ? c.w : b;
      }
    }
  }
  if (best < dist_[xs]) {
    dist_[xs] = best;
    upwind_[xs] = from;
    source_[xs] = source_[static_cast<size_t>(from)];
    push(x, best);
  }
}

const std::vector<double>& FastMarching::run(const std::vector<int32_t>& sources) {
  if (update_ == Update::kPointSource) {
    march<point_source_update>(sources);
  } else {
    march<triangle_update>(sources);
  }
  return dist_;
}

template <FastMarching::LocalSolver solve>
void FastMarching::march(const std::vector<int32_t>& sources) {
  if (sources.empty()) throw std::invalid_argument("FastMarching::run: no source");
  const int32_t nv = mesh_.num_vertices();
  for (int32_t s : sources) {
    if (s < 0 || s >= nv || !vertex_in_[static_cast<size_t>(s)]) {
      throw std::invalid_argument("FastMarching::run: source " + std::to_string(s) +
                                  " is not a vertex of the region");
    }
  }
  for (int32_t v : region_vertices_) {
    dist_[static_cast<size_t>(v)] = kInf;
    upwind_[static_cast<size_t>(v)] = -1;
    source_[static_cast<size_t>(v)] = -1;
    accepted_[static_cast<size_t>(v)] = 0;
  }
  order_.clear();
  heap_.clear();
  for (size_t i = 0; i < sources.size(); ++i) {
    const size_t s = static_cast<size_t>(sources[i]);
    if (dist_[s] == 0.0) continue;  // a repeated source keeps its first index
    dist_[s] = 0.0;
    source_[s] = static_cast<int32_t>(i);
    push(sources[i], 0.0);
  }
  while (!heap_.empty()) {
    const auto [d, v] = pop();
    const size_t vs = static_cast<size_t>(v);
    if (accepted_[vs] || d > dist_[vs]) continue;  // stale entry (lazy deletion)
    accepted_[vs] = 1;
    order_.push_back(v);
    for (const int32_t* it = topo_.vertex_faces.begin(v); it != topo_.vertex_faces.end(v); ++it) {
      const int32_t f = *it;
      if (!face_in_[static_cast<size_t>(f)]) continue;
      const Tri& t = mesh_.triangle(f);
      for (int32_t j = 0; j < 3; ++j) {
        const int32_t x = t[static_cast<size_t>(j)];
        if (x != v && !accepted_[static_cast<size_t>(x)]) update_from_face<solve>(f, j);
      }
    }
    for (int32_t k = virtual_offsets_[vs]; k < virtual_offsets_[vs + 1]; ++k) {
      const int32_t corner = virtual_corners_[static_cast<size_t>(k)];
      const int32_t f = corner / 3;
      const int32_t j = corner % 3;
      if (!accepted_[static_cast<size_t>(mesh_.triangle(f)[static_cast<size_t>(j)])]) {
        update_from_face<solve>(f, j);
      }
    }
  }
}

std::vector<double> geodesic_distance(const Mesh& mesh, const Topology& topo,
                                      const std::vector<int32_t>& sources) {
  FastMarching fm(mesh, topo);
  return fm.run(sources);
}

}  // namespace cefm
