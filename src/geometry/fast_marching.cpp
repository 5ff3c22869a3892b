// Fast marching on triangle meshes: Kimmel and Sethian, "Computing geodesic paths on
// manifolds", PNAS 95 (1998); the update of their Sec. 3 in the Gram-matrix form (the front is
// a plane wave through the two supporting vertices), and the unfolding of Sec. 4 for obtuse
// angles, precomputed per face corner whenever the region changes.
#include "geometry/fast_marching.h"

#include <algorithm>
#include <cmath>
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

// Sizes v to at least n elements, leaving their values unspecified. Storage too small is
// released before the new one is taken, so the two never coexist.
template <typename T>
void grow(std::vector<T>& v, size_t n) {
  if (v.size() >= n) return;
  if (v.capacity() < n) std::vector<T>().swap(v);
  v.resize(n);
}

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

FastMarching::FastMarching(const TriMesh& mesh, const Topology& topo, Update update, Start start)
    : mesh_(mesh), topo_(topo), update_(update) {
  if (topo.num_faces() != mesh.num_faces() || topo.num_vertices() != mesh.num_vertices()) {
    throw std::invalid_argument("FastMarching: topology does not match the mesh");
  }
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  face_in_.assign(nf, 0);
  local_.assign(nv, -1);
  dist_.assign(nv, kInf);
  upwind_.assign(nv, -1);
  source_.assign(nv, -1);
  order_.reserve(nv);
  update_offsets_.assign(1, 0);
  if (start == Start::kWholeMesh) set_whole_mesh();
}

void FastMarching::set_whole_mesh() {
  std::fill(face_in_.begin(), face_in_.end(), uint8_t{1});
  finish_region();
}

void FastMarching::set_region(const std::vector<int32_t>& faces) {
  const int32_t nf = mesh_.num_faces();
  for (int32_t f : faces) {
    if (f < 0 || f >= nf) {
      throw std::invalid_argument("FastMarching::set_region: face index " + std::to_string(f) +
                                  " out of range");
    }
  }
  // face_in_ is 1 exactly on the last region's faces.
  for (int32_t f : region_faces_) face_in_[static_cast<size_t>(f)] = 0;
  clear_region();
  collect_listed_region(faces);
  build_region_tables();
}

void FastMarching::set_region_mask(const std::vector<uint8_t>& face_mask) {
  if (face_mask.size() != face_in_.size()) {
    throw std::invalid_argument("FastMarching::set_region_mask: mask size != face count");
  }
  for (size_t f = 0; f < face_mask.size(); ++f) face_in_[f] = face_mask[f] != 0 ? 1 : 0;
  finish_region();
}

// The per-region tables in five steps: the previous region cleared, the new one's faces and
// vertices, its obtuse corners, the update lists' offsets, then their entries and geometry.
void FastMarching::finish_region() {
  clear_region();
  collect_region();
  build_region_tables();
}

// The obtuse corners, the update lists' offsets, then their entries and geometry.
void FastMarching::build_region_tables() {
  // The obtuse corners first, so that the geometry table is allocated once at its final size.
  std::vector<ObtuseCorner> obtuse;
  const int32_t num_virtual = find_obtuse_corners(obtuse);
  count_updates(obtuse);
  // Every listed entry is written below; the buffers only grow, so a solver reused across
  // parts does not clear them again.
  grow(updates_, static_cast<size_t>(update_offsets_.back()));
  grow(geometry_, 3 * region_faces_.size() + static_cast<size_t>(num_virtual));
  fill_face_updates(obtuse);
  fill_virtual_updates(obtuse);
  const size_t m = region_vertices_.size();
  state_.resize(m);
  from_.resize(m);
  heap_.reserve(m);
}

// Vertices touched by the previous region go back to infinity so that outside vertices
// always read +inf, whatever ran before.
void FastMarching::clear_region() {
  for (int32_t v : region_vertices_) {
    dist_[static_cast<size_t>(v)] = kInf;
    upwind_[static_cast<size_t>(v)] = -1;
    source_[static_cast<size_t>(v)] = -1;
    local_[static_cast<size_t>(v)] = -1;
  }
  order_.clear();
  region_faces_.clear();
  region_vertices_.clear();
}

// The region's faces (ascending, faces with a repeated index dropped) and its vertices with
// local indices in ascending vertex order.
void FastMarching::collect_region() {
  const int32_t nf = mesh_.num_faces();
  for (int32_t f = 0; f < nf; ++f) {
    if (!face_in_[static_cast<size_t>(f)]) continue;
    const Tri& t = mesh_.triangle(f);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      face_in_[static_cast<size_t>(f)] = 0;  // a repeated index carries no distance
      continue;
    }
    region_faces_.push_back(f);
    for (int32_t v : t) local_[static_cast<size_t>(v)] = 0;
  }
  const int32_t nv = mesh_.num_vertices();
  for (int32_t v = 0; v < nv; ++v) {
    if (local_[static_cast<size_t>(v)] < 0) continue;
    local_[static_cast<size_t>(v)] = static_cast<int32_t>(region_vertices_.size());
    region_vertices_.push_back(v);
  }
}

// As collect_region, for a region given by its faces (any order, duplicates, face_in_ all 0):
// a large one by a pass over the mesh, a small one by sorting its own faces and vertices.
void FastMarching::collect_listed_region(const std::vector<int32_t>& faces) {
  if (faces.size() * 8 >= face_in_.size()) {
    for (int32_t f : faces) face_in_[static_cast<size_t>(f)] = 1;
    collect_region();
    return;
  }
  region_faces_.assign(faces.begin(), faces.end());
  if (!std::is_sorted(region_faces_.begin(), region_faces_.end())) {
    std::sort(region_faces_.begin(), region_faces_.end());
  }
  region_faces_.erase(std::unique(region_faces_.begin(), region_faces_.end()), region_faces_.end());
  size_t kept = 0;
  for (int32_t f : region_faces_) {
    const Tri& t = mesh_.triangle(f);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // no distance across it
    region_faces_[kept++] = f;
    face_in_[static_cast<size_t>(f)] = 1;
    for (int32_t v : t) {
      if (local_[static_cast<size_t>(v)] >= 0) continue;
      local_[static_cast<size_t>(v)] = 0;
      region_vertices_.push_back(v);
    }
  }
  region_faces_.resize(kept);
  std::sort(region_vertices_.begin(), region_vertices_.end());
  for (size_t i = 0; i < region_vertices_.size(); ++i) {
    local_[static_cast<size_t>(region_vertices_[i])] = static_cast<int32_t>(i);
  }
}

// Edge lengths, Gram entries and obtuseness of corner i of triangle t (inline: it runs twice
// per region face corner).
inline FastMarching::Corner FastMarching::corner_geometry(const Tri& t, int i) const {
  Corner c;
  const Vec3& pv = mesh_.position(t[i]);
  const Vec3 ea = mesh_.position(t[(i + 1) % 3]) - pv;
  const Vec3 eb = mesh_.position(t[(i + 2) % 3]) - pv;
  c.aa = ea.squaredNorm();
  c.bb = eb.squaredNorm();
  c.ab = ea.dot(eb);
  c.la = std::sqrt(c.aa);
  c.lb = std::sqrt(c.bb);
  c.obtuse = c.ab < -1e-12 * c.la * c.lb;
  return c;
}

// The obtuse corners of the region faces and their unfoldings, in corner order; returns how
// many found a virtual vertex (each gets a geometry slot past the 3 per face).
int32_t FastMarching::find_obtuse_corners(std::vector<ObtuseCorner>& obtuse) const {
  const size_t nrf = region_faces_.size();
  int32_t num_virtual = 0;
  for (size_t lf = 0; lf < nrf; ++lf) {
    const int32_t f = region_faces_[lf];
    const Tri& t = mesh_.triangle(f);
    for (int i = 0; i < 3; ++i) {
      Corner c = corner_geometry(t, i);
      if (!c.obtuse) continue;
      ObtuseCorner o;
      o.corner = static_cast<int32_t>(3 * lf) + i;
      unfold_corner(f, i, c, o.unfolding);
      if (c.w >= 0) {
        o.w = local_[static_cast<size_t>(c.w)];
        o.virt = static_cast<int32_t>(3 * nrf) + num_virtual++;
      }
      obtuse.push_back(o);
    }
  }
  return num_virtual;
}

// The update lists' CSR offsets: each face corner is listed at its two other corners, and
// twice at its unfolding's virtual vertex. fill_ receives each list's start, where the
// face corners' entries go first.
void FastMarching::count_updates(const std::vector<ObtuseCorner>& obtuse) {
  const size_t m = region_vertices_.size();
  update_offsets_.assign(m + 1, 0);
  for (int32_t f : region_faces_) {
    for (int32_t v : mesh_.triangle(f)) {
      update_offsets_[static_cast<size_t>(local_[static_cast<size_t>(v)]) + 1] += 2;
    }
  }
  fill_.assign(m, 0);  // virtual entries per vertex
  for (const ObtuseCorner& o : obtuse) {
    if (o.w >= 0) fill_[static_cast<size_t>(o.w)] += 2;
  }
  for (size_t u = 0; u < m; ++u) {
    const int32_t incident = update_offsets_[u + 1];
    update_offsets_[u + 1] = update_offsets_[u] + incident + fill_[u];
    fill_[u] = update_offsets_[u];
  }
}

// Per region face: the triangle geometry of its three corners (the virtual triangles of an
// unfolded obtuse corner), and at each of its vertices the updates of the two other corners.
void FastMarching::fill_face_updates(const std::vector<ObtuseCorner>& obtuse) {
  const size_t nrf = region_faces_.size();
  TriangleGeometry* geometry = geometry_.data();
  size_t next_obtuse = 0;
  int32_t lv[3];
  const ObtuseCorner* oc[3];  // per corner of the face: its obtuse record, or null
  for (size_t lf = 0; lf < nrf; ++lf) {
    const Tri& t = mesh_.triangle(region_faces_[lf]);
    for (int i = 0; i < 3; ++i) {
      lv[i] = local_[static_cast<size_t>(t[i])];
      const int32_t k = static_cast<int32_t>(3 * lf) + i;
      const Corner c = corner_geometry(t, i);
      oc[i] = nullptr;
      if (next_obtuse < obtuse.size() && obtuse[next_obtuse].corner == k) {
        oc[i] = &obtuse[next_obtuse++];
      }
      TriangleGeometry& g = geometry[k];
      if (oc[i] != nullptr && oc[i]->w >= 0) {
        const Unfolding& uf = oc[i]->unfolding;
        const double lw = std::sqrt(uf.ww);
        g = TriangleGeometry{{lw, c.la}, c.aa, uf.aw, uf.ww};                      // (v, a, w)
        geometry[oc[i]->virt] = TriangleGeometry{{c.lb, lw}, uf.ww, uf.wb, c.bb};  // (v, w, b)
      } else {
        g = TriangleGeometry{{c.lb, c.la}, c.aa, c.ab, c.bb};
      }
    }
    for (int iu = 0; iu < 3; ++iu) {
      const size_t u = static_cast<size_t>(lv[iu]);
      for (int j = 0; j < 3; ++j) {
        if (j == iu) continue;
        const int32_t k = static_cast<int32_t>(3 * lf) + j;
        const int32_t a = lv[(j + 1) % 3];
        const int32_t b = lv[(j + 2) % 3];
        const bool u_is_a = iu == (j + 1) % 3;
        CornerUpdate& e = updates_[static_cast<size_t>(fill_[u]++)];
        e = CornerUpdate{lv[j], u_is_a ? -1 : -2, k};  // edge updates only
        if (oc[j] == nullptr) {
          e.other = u_is_a ? 2 * b + 1 : 2 * a;
        } else if (oc[j]->w >= 0 && u_is_a) {  // the virtual triangle (v, a, w)
          e.other = 2 * oc[j]->w + 1;
        } else if (oc[j]->w >= 0) {  // the virtual triangle (v, w, b)
          e.other = 2 * oc[j]->w;
          e.geometry = oc[j]->virt;
        }
      }
    }
  }
}

// At each unfolding's virtual vertex w, the two virtual triangle updates of its corner.
void FastMarching::fill_virtual_updates(const std::vector<ObtuseCorner>& obtuse) {
  for (const ObtuseCorner& o : obtuse) {
    if (o.w < 0) continue;
    const size_t lf = static_cast<size_t>(o.corner) / 3;
    const int j = o.corner % 3;
    const Tri& t = mesh_.triangle(region_faces_[lf]);
    const int32_t x = local_[static_cast<size_t>(t[j])];
    const int32_t a = local_[static_cast<size_t>(t[(j + 1) % 3])];
    const int32_t b = local_[static_cast<size_t>(t[(j + 2) % 3])];
    const size_t at = static_cast<size_t>(fill_[static_cast<size_t>(o.w)]);
    fill_[static_cast<size_t>(o.w)] += 2;
    updates_[at] = CornerUpdate{x, 2 * a, o.corner};        // (v, a, w): w is q
    updates_[at + 1] = CornerUpdate{x, 2 * b + 1, o.virt};  // (v, w, b): w is p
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
  State& sv = state_[static_cast<size_t>(v)];
  size_t i = sv.heap >= 0 ? static_cast<size_t>(sv.heap) : heap_.size();
  if (sv.heap < 0) heap_.emplace_back();
  HeapEntry* h = heap_.data();
  while (i > 0) {
    const size_t parent = (i - 1) / 2;
    const HeapEntry& hp = h[parent];
    if (!(d < hp.dist || (d == hp.dist && v < hp.v))) break;
    h[i] = hp;
    state_[static_cast<size_t>(hp.v)].heap = static_cast<int32_t>(i);
    i = parent;
  }
  h[i] = HeapEntry{d, v};
  sv.heap = static_cast<int32_t>(i);
}

int32_t FastMarching::pop() {
  HeapEntry* h = heap_.data();
  const int32_t top = h[0].v;
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  const size_t n = heap_.size();
  if (n > 0) {
    size_t i = 0;
    for (;;) {
      size_t child = 2 * i + 1;
      if (child >= n) break;
      if (child + 1 < n) {
        const HeapEntry& l = h[child];
        const HeapEntry& r = h[child + 1];
        if (r.dist < l.dist || (r.dist == l.dist && r.v < l.v)) ++child;
      }
      const HeapEntry& hc = h[child];
      if (!(hc.dist < last.dist || (hc.dist == last.dist && hc.v < last.v))) break;
      h[i] = hc;
      state_[static_cast<size_t>(hc.v)].heap = static_cast<int32_t>(i);
      i = child;
    }
    h[i] = last;
    state_[static_cast<size_t>(last.v)].heap = static_cast<int32_t>(i);
  }
  state_[static_cast<size_t>(top)].heap = kAccepted;
  return top;
}

const std::vector<double>& FastMarching::run(const std::vector<int32_t>& sources) {
  if (interrupt_) interrupt_();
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
    if (s < 0 || s >= nv || local_[static_cast<size_t>(s)] < 0) {
      throw std::invalid_argument("FastMarching::run: source " + std::to_string(s) +
                                  " is not a vertex of the region");
    }
  }
  const size_t m = region_vertices_.size();
  std::fill(state_.begin(), state_.end(), State{kInf, -1, -1});
  std::fill(from_.begin(), from_.end(), -1);
  order_.clear();
  heap_.clear();
  for (size_t i = 0; i < sources.size(); ++i) {
    const int32_t s = local_[static_cast<size_t>(sources[i])];
    State& ss = state_[static_cast<size_t>(s)];
    if (ss.dist == 0.0) continue;  // a repeated source keeps its first index
    ss.dist = 0.0;
    ss.source = static_cast<int32_t>(i);
    push(s, 0.0);
  }
  State* st = state_.data();
  int32_t* from = from_.data();
  const CornerUpdate* updates = updates_.data();
  const TriangleGeometry* geometry = geometry_.data();
  const int32_t* offsets = update_offsets_.data();
  while (!heap_.empty()) {
    const int32_t u = pop();
    const double du = st[u].dist;
    const int32_t su = st[u].source;
    order_.push_back(region_vertices_[static_cast<size_t>(u)]);
    const int32_t end = offsets[u + 1];
    for (int32_t k = offsets[u]; k < end; ++k) {
      const CornerUpdate& e = updates[k];
      State& sx = st[e.x];
      if (sx.heap == kAccepted) continue;
      const TriangleGeometry& g = geometry[e.geometry];
      const int u_is_p = e.other & 1;
      const double l = g.len[u_is_p];
      double best = sx.dist;
      int32_t up = -1;
      if (du + l < best) {
        best = du + l;
        up = u;
      }
      if (e.other >= 0) {
        const int32_t o = e.other >> 1;
        const State& so = st[o];
        if (so.heap == kAccepted && so.source == su) {
          const int32_t p = u_is_p != 0 ? u : o;
          const int32_t q = u_is_p != 0 ? o : u;
          bool prefer_first = true;
          const double tt =
              solve(st[p].dist, st[q].dist, g.pp, g.pq, g.qq, g.len[1], g.len[0], prefer_first);
          if (tt < best) {
            best = tt;
            up = prefer_first ? p : q;
          }
        }
      }
      if (up >= 0) {
        sx.dist = best;
        sx.source = st[up].source;
        from[e.x] = up;
        push(e.x, best);
      }
    }
  }
  for (size_t i = 0; i < m; ++i) {
    const size_t v = static_cast<size_t>(region_vertices_[i]);
    dist_[v] = st[i].dist;
    source_[v] = st[i].source;
    const int32_t up = from_[i];
    upwind_[v] = up >= 0 ? region_vertices_[static_cast<size_t>(up)] : -1;
  }
}

std::vector<double> geodesic_distance(const TriMesh& mesh, const Topology& topo,
                                      const std::vector<int32_t>& sources) {
  FastMarching fm(mesh, topo);
  return fm.run(sources);
}

}  // namespace cefm
