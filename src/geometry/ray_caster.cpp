#include "geometry/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>


namespace cefm {

namespace {

// The intersection context every query passes to Embree; the filter reads it back.
struct FilterContext {
  RTCIntersectContext base;  // must stay first: Embree hands the filter a pointer to it
  Facing facing;
  const int32_t* groups = nullptr;  // per face (RayCasterOptions::face_groups), or none
  int32_t skip_group = -1;          // faces of this group are passed over; -1: none
};

// Whether a face is passed over for belonging to the query's skipped group.
bool in_skipped_group(const FilterContext& context, int32_t face) {
  return context.skip_group >= 0 && context.groups != nullptr &&
         context.groups[face] == context.skip_group;
}

// Whether a ray with direction `dir` meets a face of geometric normal `ng` from inside:
// Embree's Ng is (p1 - p0) x (p2 - p0) of the scene's float triangle, the mesh's outward
// normal up to length.
bool seen_from_inside(float ng_x, float ng_y, float ng_z, const float dir[3]) {
  return ng_x * dir[0] + ng_y * dir[1] + ng_z * dir[2] > 0.0f;
}

// The faces around one hub vertex (core/topology.h) and a hierarchy over them. Faces of a fan
// with many thousands of faces are slivers radiating from the hub: their axis-aligned boxes
// all overlap near it, so in a bounding-box hierarchy every ray that passes there tests them
// all. Here each node bounds its faces also by a cone from the hub (every point of a face is
// a positive combination of its corners' directions), and a ray is tested only against the
// nodes its plane through the hub cuts: near two spokes of a fan, O(log n) nodes.
struct FanNode {
  std::array<double, 3> lo, hi;  // bounding box
  Vec3 axis = Vec3::Zero();      // the cone from the hub holding every corner's direction
  double sin_half = 1.0;         // sine of its half-angle; no cone when the angle is >= 90 deg
  bool has_cone = false;
  int32_t begin = 0, end = 0;  // the node's faces (a leaf's are tested one by one)
  int32_t left = -1, right = -1;
};

struct Fan {
  Vec3 hub = Vec3::Zero();
  std::vector<std::array<Vec3, 3>> corners;  // per face, in the scene's float frame
  std::vector<int32_t> face;                 // the mesh face of each
  std::vector<FanNode> nodes;                // nodes[0] is the root
};

// What the scene holds besides Embree's triangles: the mesh face of each of its triangles
// (empty: triangle i is face i) and the hub fans, one Embree user primitive each.
struct SceneFaces {
  std::vector<int32_t> of_triangle;
  std::vector<Fan> fans;
  bool skip_by_id = true;  // rays skip the face their id names (false with a skip offset)
};

constexpr int32_t kFanLeaf = 8;

// Fills node `index` for the faces order[begin, end) of `fan` and, above kFanLeaf faces,
// splits them at the median of their directions from the hub along the widest axis (ties by
// face, so the hierarchy is the same on every run). Depth is about log2(faces / kFanLeaf).
void build_fan_node(Fan& fan, const std::vector<Vec3>& direction, std::vector<int32_t>& order,
                    int32_t begin, int32_t end, int32_t index) {
  FanNode node;
  node.begin = begin;
  node.end = end;
  node.lo = {DBL_MAX, DBL_MAX, DBL_MAX};
  node.hi = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
  auto corners = [&](int32_t k) -> const std::array<Vec3, 3>& {
    return fan.corners[static_cast<size_t>(order[static_cast<size_t>(k)])];
  };
  Vec3 sum = Vec3::Zero();
  for (int32_t k = begin; k < end; ++k) {
    for (const Vec3& p : corners(k)) {
      for (size_t c = 0; c < 3; ++c) {
        node.lo[c] = std::min(node.lo[c], p[static_cast<int>(c)]);
        node.hi[c] = std::max(node.hi[c], p[static_cast<int>(c)]);
      }
      const Vec3 d = p - fan.hub;
      if (d.squaredNorm() > 0.0) sum += d.normalized();
    }
  }
  if (sum.squaredNorm() > 0.0) {
    node.axis = sum.normalized();
    double min_cos = 1.0;
    for (int32_t k = begin; k < end; ++k) {
      for (const Vec3& p : corners(k)) {
        const Vec3 d = p - fan.hub;
        if (d.squaredNorm() > 0.0) min_cos = std::min(min_cos, node.axis.dot(d.normalized()));
      }
    }
    node.has_cone = min_cos > 1e-6;
    node.sin_half = std::sqrt(std::max(0.0, 1.0 - min_cos * min_cos));
  }
  fan.nodes[static_cast<size_t>(index)] = node;
  if (end - begin <= kFanLeaf) return;
  Vec3 dlo = Vec3::Constant(DBL_MAX), dhi = Vec3::Constant(-DBL_MAX);
  for (int32_t k = begin; k < end; ++k) {
    dlo = dlo.cwiseMin(direction[static_cast<size_t>(order[static_cast<size_t>(k)])]);
    dhi = dhi.cwiseMax(direction[static_cast<size_t>(order[static_cast<size_t>(k)])]);
  }
  int axis = 0;
  (dhi - dlo).maxCoeff(&axis);
  const int32_t mid = begin + (end - begin) / 2;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](int32_t a, int32_t b) {
                     const double x = direction[static_cast<size_t>(a)][axis];
                     const double y = direction[static_cast<size_t>(b)][axis];
                     return x != y ? x < y : a < b;
                   });
  const auto left = static_cast<int32_t>(fan.nodes.size());
  fan.nodes.emplace_back();
  fan.nodes.emplace_back();
  fan.nodes[static_cast<size_t>(index)].left = left;
  fan.nodes[static_cast<size_t>(index)].right = left + 1;
  build_fan_node(fan, direction, order, begin, mid, left);
  build_fan_node(fan, direction, order, mid, end, left + 1);
}

// Builds the hierarchy of a fan whose corners and faces are filled in, and puts the faces in
// its leaves' order.
void build_fan(Fan& fan) {
  const size_t n = fan.face.size();
  std::vector<Vec3> direction(n);
  for (size_t k = 0; k < n; ++k) {
    const Vec3 c = (fan.corners[k][0] + fan.corners[k][1] + fan.corners[k][2]) / 3.0 - fan.hub;
    direction[k] = c.squaredNorm() > 0.0 ? Vec3(c.normalized()) : Vec3::Zero();
  }
  std::vector<int32_t> order(n);
  for (size_t k = 0; k < n; ++k) order[k] = static_cast<int32_t>(k);
  fan.nodes.assign(1, FanNode{});
  build_fan_node(fan, direction, order, 0, static_cast<int32_t>(n), 0);
  std::vector<std::array<Vec3, 3>> corners(n);
  std::vector<int32_t> face(n);
  for (size_t k = 0; k < n; ++k) {
    corners[k] = fan.corners[static_cast<size_t>(order[k])];
    face[k] = fan.face[static_cast<size_t>(order[k])];
  }
  fan.corners.swap(corners);
  fan.face.swap(face);
}

// One ray against a fan, in the scene's frame.
struct FanRay {
  Vec3 org, dir;
  double tnear = 0.0, tfar = 0.0;
  int64_t skip = -1;  // a face never hit
  bool inside_only = false;
  const FilterContext* context = nullptr;  // its skipped group
};
struct FanHit {
  double t = 0.0, u = 0.0, v = 0.0;
  Vec3 ng = Vec3::Zero();
  int32_t face = -1;
};

// Whether the ray's segment [tnear, t_max] meets the node's box (slab test).
bool meets_box(const FanNode& node, const FanRay& r, double t_max) {
  double t0 = r.tnear, t1 = t_max;
  for (int c = 0; c < 3; ++c) {
    const double lo = node.lo[static_cast<size_t>(c)], hi = node.hi[static_cast<size_t>(c)];
    if (r.dir[c] == 0.0) {
      if (r.org[c] < lo || r.org[c] > hi) return false;
      continue;
    }
    const double inv = 1.0 / r.dir[c];
    double a = (lo - r.org[c]) * inv, b = (hi - r.org[c]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

// Moller-Trumbore in double; edges and corners count as inside, so adjacent faces of the fan
// leave no gap between them.
bool hit_triangle(const std::array<Vec3, 3>& p, const FanRay& r, double t_max, FanHit* hit) {
  const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
  const Vec3 pv = r.dir.cross(e2);
  const double det = e1.dot(pv);
  if (!(std::abs(det) > 0.0)) return false;
  const double inv = 1.0 / det;
  const Vec3 tv = r.org - p[0];
  const double u = tv.dot(pv) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const Vec3 qv = tv.cross(e1);
  const double v = r.dir.dot(qv) * inv;
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = e2.dot(qv) * inv;
  if (!(t >= r.tnear && t < t_max)) return false;
  const Vec3 ng = e1.cross(e2);
  if (r.inside_only && !(ng.dot(r.dir) > 0.0)) return false;
  hit->t = t;
  hit->u = u;
  hit->v = v;
  hit->ng = ng;
  return true;
}

// The closest face of `fan` the ray hits before r.tfar. The ray lies in the plane through
// the hub spanned by (org - hub) and dir; a node whose cone lies wholly on one side of that
// plane holds no face the ray can meet.
bool intersect_fan(const Fan& fan, const FanRay& r, FanHit* best) {
  const Vec3 normal = (r.org - fan.hub).cross(r.dir);
  const double length = normal.norm();
  const bool use_plane = length > 1e-12 * (r.org - fan.hub).norm() * r.dir.norm();
  const Vec3 m = use_plane ? Vec3(normal / length) : Vec3::Zero();
  double t_max = r.tfar;
  bool found = false;
  int32_t stack[128];
  int depth = 0;
  stack[depth++] = 0;
  while (depth > 0) {
    const FanNode& node = fan.nodes[static_cast<size_t>(stack[--depth])];
    if (use_plane && node.has_cone && std::abs(m.dot(node.axis)) > node.sin_half + 1e-12) {
      continue;
    }
    if (!meets_box(node, r, t_max)) continue;
    if (node.left < 0) {
      for (int32_t k = node.begin; k < node.end; ++k) {
        const int32_t face = fan.face[static_cast<size_t>(k)];
        if (face == r.skip || (r.context != nullptr && in_skipped_group(*r.context, face))) {
          continue;
        }
        FanHit h;
        if (hit_triangle(fan.corners[static_cast<size_t>(k)], r, t_max, &h)) {
          h.face = face;
          *best = h;
          t_max = h.t;
          found = true;
        }
      }
      continue;
    }
    if (depth + 2 > 128) continue;  // deeper than any fan of 2^31 faces
    stack[depth++] = node.right;
    stack[depth++] = node.left;
  }
  return found;
}

// Embree's callbacks for the user geometry whose primitive i is fan i.
void fan_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* faces = static_cast<const SceneFaces*>(args->geometryUserPtr);
  const FanNode& root = faces->fans[args->primID].nodes[0];
  RTCBounds* b = args->bounds_o;
  // The corners are floats already, so the box converts exactly.
  b->lower_x = static_cast<float>(root.lo[0]);
  b->lower_y = static_cast<float>(root.lo[1]);
  b->lower_z = static_cast<float>(root.lo[2]);
  b->upper_x = static_cast<float>(root.hi[0]);
  b->upper_y = static_cast<float>(root.hi[1]);
  b->upper_z = static_cast<float>(root.hi[2]);
}

FanRay fan_ray(const SceneFaces& faces, RTCRayN* ray, unsigned n, unsigned i,
               const FilterContext& context) {
  const Facing facing = context.facing;
  FanRay r;
  r.org = Vec3(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
  r.dir = Vec3(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
  r.tnear = RTCRayN_tnear(ray, n, i);
  r.tfar = RTCRayN_tfar(ray, n, i);
  const unsigned id = RTCRayN_id(ray, n, i);
  r.skip = faces.skip_by_id && id != RTC_INVALID_GEOMETRY_ID ? static_cast<int64_t>(id) : -1;
  r.inside_only = facing == Facing::kInsideOnly;
  r.context = &context;
  return r;
}

void fan_intersect(const RTCIntersectFunctionNArguments* args) {
  const auto* faces = static_cast<const SceneFaces*>(args->geometryUserPtr);
  const auto* context = reinterpret_cast<const FilterContext*>(args->context);
  const Fan& fan = faces->fans[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const FanRay r = fan_ray(*faces, ray, n, i, *context);
    FanHit h;
    if (!intersect_fan(fan, r, &h)) continue;
    const auto t = static_cast<float>(h.t);
    if (!(t <= RTCRayN_tfar(ray, n, i))) continue;
    RTCRayN_tfar(ray, n, i) = t;
    RTCHitN_Ng_x(hit, n, i) = static_cast<float>(h.ng.x());
    RTCHitN_Ng_y(hit, n, i) = static_cast<float>(h.ng.y());
    RTCHitN_Ng_z(hit, n, i) = static_cast<float>(h.ng.z());
    RTCHitN_u(hit, n, i) = static_cast<float>(h.u);
    RTCHitN_v(hit, n, i) = static_cast<float>(h.v);
    RTCHitN_primID(hit, n, i) = static_cast<unsigned>(h.face);
    RTCHitN_geomID(hit, n, i) = args->geomID;
    RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
  }
}

void fan_occluded(const RTCOccludedFunctionNArguments* args) {
  const auto* faces = static_cast<const SceneFaces*>(args->geometryUserPtr);
  const auto* context = reinterpret_cast<const FilterContext*>(args->context);
  const Fan& fan = faces->fans[args->primID];
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    FanHit h;
    if (intersect_fan(fan, fan_ray(*faces, args->ray, n, i, *context), &h)) {
      RTCRayN_tfar(args->ray, n, i) = -std::numeric_limits<float>::infinity();
    }
  }
}

// Rejects the ray's own face (its `id` carries the face to skip) and, for kInsideOnly, faces
// not seen from inside. Embree then keeps looking for the next closest candidate.
void hit_filter(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const FilterContext*>(args->context);
  const auto* faces = static_cast<const SceneFaces*>(args->geometryUserPtr);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] == 0) continue;
    unsigned prim = RTCHitN_primID(args->hit, n, i);
    if (!faces->of_triangle.empty()) prim = static_cast<unsigned>(faces->of_triangle[prim]);
    if (prim == RTCRayN_id(args->ray, n, i) ||
        in_skipped_group(*context, static_cast<int32_t>(prim))) {
      args->valid[i] = 0;
      continue;
    }
    if (context->facing == Facing::kInsideOnly) {
      const float dir[3] = {RTCRayN_dir_x(args->ray, n, i), RTCRayN_dir_y(args->ray, n, i),
                            RTCRayN_dir_z(args->ray, n, i)};
      if (!seen_from_inside(RTCHitN_Ng_x(args->hit, n, i), RTCHitN_Ng_y(args->hit, n, i),
                            RTCHitN_Ng_z(args->hit, n, i), dir)) {
        args->valid[i] = 0;
      }
    }
  }
}

float to_float_tfar(double tfar) {
  if (!(tfar > 0.0)) return 0.0f;
  return tfar >= static_cast<double>(FLT_MAX) ? FLT_MAX : static_cast<float>(tfar);
}

unsigned skip_id(int32_t skip_face) {
  return skip_face < 0 ? RTC_INVALID_GEOMETRY_ID : static_cast<unsigned>(skip_face);
}

}  // namespace

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  // The scene holds (p - offset) / scale in float: centred and of unit size, so Embree's
  // single-precision tests neither overflow nor underflow at any mesh scale.
  Vec3 offset = Vec3::Zero();
  double scale = 1.0;
  int32_t faces = 0;
  RayCasterOptions options;
  // RayCasterOptions::skip_offset in scene units (the scene's diagonal is 1); 0: the filter
  // skips faces.
  double skip_tnear_unit = 0.0;
  // Which face each hit names; the Embree geometry of the plain triangles.
  SceneFaces faces_of;
  unsigned triangle_geometry = RTC_INVALID_GEOMETRY_ID;
  std::mutex error_mutex;
  std::string error;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  static void on_error(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (self->error.empty()) {
      self->error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " +
                    (message != nullptr ? message : "");
    }
  }

  void check(const char* what) {
    const RTCError code = rtcGetDeviceError(device);
    std::lock_guard<std::mutex> lock(error_mutex);
    if (code != RTC_ERROR_NONE || !error.empty()) {
      throw std::runtime_error(std::string("RayCaster: ") + what + " failed: " +
                               (error.empty() ? "Embree error " + std::to_string(code) : error));
    }
  }

  // Converts one ray into the float frame of the scene; `tnear` is where it starts.
  void load(const CasterRay& r, float org[3], float dir[3], float& tnear, float& tfar) const {
    const Vec3 o = (r.origin - offset) / scale;
    for (int k = 0; k < 3; ++k) {
      org[k] = static_cast<float>(o[k]);
      dir[k] = static_cast<float>(r.direction[k]);
    }
    tfar = to_float_tfar(r.tfar / scale);
    tnear = r.skip_face >= 0 && skip_tnear_unit > 0.0 ? to_float_tfar(skip_tnear_unit /
                                                                      r.direction.norm())
                                                      : 0.0f;
    if (r.tnear > 0.0) tnear = std::max(tnear, to_float_tfar(r.tnear / scale));
  }

  // One RTCRayHit for rtcIntersect1 / rtcIntersect1M, unhit; `dir` keeps the float direction.
  void fill(const CasterRay& r, RTCRayHit& rh, float dir[3]) const {
    float org[3], tnear, tfar;
    load(r, org, dir, tnear, tfar);
    rh.ray.org_x = org[0];
    rh.ray.org_y = org[1];
    rh.ray.org_z = org[2];
    rh.ray.dir_x = dir[0];
    rh.ray.dir_y = dir[1];
    rh.ray.dir_z = dir[2];
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = skip_id(r.skip_face);
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }

  // Turns Embree's answer for one ray (`ng`: the hit's geometric normal) into a CasterHit.
  CasterHit finish(unsigned geom_id, unsigned prim, float tfar, const float dir[3],
                   const float ng[3], Facing facing) const {
    CasterHit hit;
    if (geom_id == RTC_INVALID_GEOMETRY_ID) {
      hit.t = std::numeric_limits<double>::infinity();
      return hit;
    }
    if (facing == Facing::kFirstHitInside) {
      if (!seen_from_inside(ng[0], ng[1], ng[2], dir)) {
        hit.t = std::numeric_limits<double>::infinity();
        return hit;
      }
    }
    hit.t = static_cast<double>(tfar) * scale;
    hit.face = geom_id == triangle_geometry && !faces_of.of_triangle.empty()
                   ? faces_of.of_triangle[prim]
                   : static_cast<int32_t>(prim);
    return hit;
  }

  void init_context(FilterContext& context, Facing facing, int32_t skip_group = -1) const {
    rtcInitIntersectContext(&context.base);
    context.base.flags = options.coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                                          : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    context.facing = facing;
    context.groups = options.face_groups.empty() ? nullptr : options.face_groups.data();
    context.skip_group = skip_group;
  }

  void cast_single(const CasterRay* rays, size_t n, CasterHit* hits, Facing facing,
                   int32_t skip_group = -1) const {
    FilterContext context;
    init_context(context, facing, skip_group);
    for (size_t i = 0; i < n; ++i) {
      RTCRayHit rh;
      float dir[3];
      fill(rays[i], rh, dir);
      rtcIntersect1(scene, &context.base, &rh);
      const float ng[3] = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
      hits[i] = finish(rh.hit.geomID, rh.hit.primID, rh.ray.tfar, dir, ng, facing);
    }
  }

  void cast_stream(const CasterRay* rays, size_t n, CasterHit* hits, Facing facing) const {
    constexpr size_t kChunk = 64;
    FilterContext context;
    init_context(context, facing);
    RTCRayHit buffer[kChunk];
    for (size_t start = 0; start < n; start += kChunk) {
      const size_t m = std::min(kChunk, n - start);
      for (size_t j = 0; j < m; ++j) {
        RTCRayHit& rh = buffer[j];
        float dir[3];
        fill(rays[start + j], rh, dir);
      }
      rtcIntersect1M(scene, &context.base, buffer, static_cast<unsigned>(m), sizeof(RTCRayHit));
      for (size_t j = 0; j < m; ++j) {
        const RTCRayHit& rh = buffer[j];
        const float dir[3] = {rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z};
        const float ng[3] = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
        hits[start + j] = finish(rh.hit.geomID, rh.hit.primID, rh.ray.tfar, dir, ng, facing);
      }
    }
  }

  // One packet type: RTCRayHit4, RTCRayHit8 or RTCRayHit16 and its rtcIntersect function.
  template <int W, typename RayHitW, typename IntersectW>
  void cast_packets(const CasterRay* rays, size_t n, CasterHit* hits, Facing facing,
                    IntersectW intersect_w) const {
    FilterContext context;
    init_context(context, facing);
    alignas(64) RayHitW rh;
    alignas(64) int valid[W];
    for (size_t start = 0; start < n; start += W) {
      const size_t m = std::min(static_cast<size_t>(W), n - start);
      for (int j = 0; j < W; ++j) {
        const bool on = static_cast<size_t>(j) < m;
        valid[j] = on ? -1 : 0;
        float org[3] = {0, 0, 0}, dir[3] = {0, 0, 1}, tnear = 0.0f, tfar = 0.0f;
        if (on) load(rays[start + j], org, dir, tnear, tfar);
        rh.ray.org_x[j] = org[0];
        rh.ray.org_y[j] = org[1];
        rh.ray.org_z[j] = org[2];
        rh.ray.dir_x[j] = dir[0];
        rh.ray.dir_y[j] = dir[1];
        rh.ray.dir_z[j] = dir[2];
        rh.ray.tnear[j] = tnear;
        rh.ray.tfar[j] = tfar;
        rh.ray.time[j] = 0.0f;
        rh.ray.mask[j] = 0xFFFFFFFFu;
        rh.ray.id[j] = on ? skip_id(rays[start + j].skip_face) : RTC_INVALID_GEOMETRY_ID;
        rh.ray.flags[j] = 0;
        rh.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
      }
      intersect_w(valid, scene, &context.base, &rh);
      for (size_t j = 0; j < m; ++j) {
        const float dir[3] = {rh.ray.dir_x[j], rh.ray.dir_y[j], rh.ray.dir_z[j]};
        const float ng[3] = {rh.hit.Ng_x[j], rh.hit.Ng_y[j], rh.hit.Ng_z[j]};
        hits[start + j] =
            finish(rh.hit.geomID[j], rh.hit.primID[j], rh.ray.tfar[j], dir, ng, facing);
      }
    }
  }
};

RayCaster::RayCaster(const TriMesh& mesh, RayCasterOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  s.faces = mesh.num_faces();
  s.device = rtcNewDevice(nullptr);
  if (s.device == nullptr) {
    throw std::runtime_error("RayCaster: rtcNewDevice failed (error " +
                             std::to_string(rtcGetDeviceError(nullptr)) + ")");
  }
  rtcSetDeviceErrorFunction(s.device, &Impl::on_error, &s);
  if (!(options.skip_offset >= 0.0) || !std::isfinite(options.skip_offset)) {
    throw std::invalid_argument("RayCaster: skip_offset must be finite and >= 0");
  }
  if (!options.face_groups.empty() &&
      (options.face_groups.size() != static_cast<size_t>(mesh.num_faces()) ||
       options.skip_offset > 0.0)) {
    throw std::invalid_argument(
        "RayCaster: face_groups needs one group per face and the filter (skip_offset 0)");
  }
  s.skip_tnear_unit = options.skip_offset;
  if (rtcGetDeviceProperty(s.device, RTC_DEVICE_PROPERTY_FILTER_FUNCTION_SUPPORTED) == 0) {
    throw std::runtime_error("RayCaster: this Embree build has no filter-function support");
  }

  const MeshCheck& chk = mesh.check();
  s.offset = 0.5 * (chk.bbox.min + chk.bbox.max);
  const double diagonal = chk.bbox.diagonal();
  s.scale = diagonal > 0.0 && std::isfinite(diagonal) ? diagonal : 1.0;
  const auto& pos = mesh.positions();
  const auto& tris = mesh.triangles();

  s.scene = rtcNewScene(s.device);
  rtcSetSceneBuildQuality(s.scene, options.high_quality_build ? RTC_BUILD_QUALITY_HIGH
                                                              : RTC_BUILD_QUALITY_MEDIUM);
  // Faces around hubs go into fans (each face to its corner with the most faces, ties to the
  // lower vertex); the rest, on every mesh without hubs all faces, are Embree triangles.
  std::vector<int32_t> incident(pos.size(), 0);
  for (const Tri& t : tris) {
    for (int k = 0; k < 3; ++k) {
      if (k > 0 && (t[k] == t[0] || (k == 2 && t[2] == t[1]))) continue;
      ++incident[static_cast<size_t>(t[k])];
    }
  }
  auto scene_point = [&](int32_t v) {
    const Vec3 p = (pos[static_cast<size_t>(v)] - s.offset) / s.scale;
    return Vec3(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  };
  std::vector<int32_t> fan_of_vertex(pos.size(), -1);
  std::vector<int32_t> plain;
  plain.reserve(tris.size());
  for (size_t f = 0; f < tris.size(); ++f) {
    const Tri& t = tris[f];
    int32_t hub = -1;
    for (int32_t v : t) {
      const int32_t c = incident[static_cast<size_t>(v)];
      if (c > options.fan_valence &&
          (hub < 0 || c > incident[static_cast<size_t>(hub)] ||
           (c == incident[static_cast<size_t>(hub)] && v < hub))) {
        hub = v;
      }
    }
    if (hub < 0) {
      plain.push_back(static_cast<int32_t>(f));
      continue;
    }
    int32_t& fan = fan_of_vertex[static_cast<size_t>(hub)];
    if (fan < 0) {
      fan = static_cast<int32_t>(s.faces_of.fans.size());
      s.faces_of.fans.emplace_back();
      s.faces_of.fans.back().hub = scene_point(hub);
    }
    Fan& fn = s.faces_of.fans[static_cast<size_t>(fan)];
    fn.corners.push_back({scene_point(t[0]), scene_point(t[1]), scene_point(t[2])});
    fn.face.push_back(static_cast<int32_t>(f));
  }
  s.faces_of.skip_by_id = s.skip_tnear_unit == 0.0;
  if (!s.faces_of.fans.empty()) s.faces_of.of_triangle = plain;
  if (!plain.empty()) {
    RTCGeometry geom = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), pos.size()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), plain.size()));
    if (vb == nullptr || ib == nullptr) {
      rtcReleaseGeometry(geom);
      s.check("allocating geometry buffers");
      throw std::runtime_error("RayCaster: allocating geometry buffers failed");
    }
    for (size_t v = 0; v < pos.size(); ++v) {
      const Vec3 p = (pos[v] - s.offset) / s.scale;
      for (int k = 0; k < 3; ++k) vb[3 * v + k] = static_cast<float>(p[k]);
    }
    for (size_t i = 0; i < plain.size(); ++i) {
      const Tri& t = tris[static_cast<size_t>(plain[i])];
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(t[k]);
    }
    rtcSetGeometryUserData(geom, &s.faces_of);
    if (s.skip_tnear_unit == 0.0) rtcSetGeometryIntersectFilterFunction(geom, &hit_filter);
    rtcCommitGeometry(geom);
    s.triangle_geometry = rtcAttachGeometry(s.scene, geom);
    rtcReleaseGeometry(geom);
  }
  if (!s.faces_of.fans.empty()) {
    for (Fan& fan : s.faces_of.fans) build_fan(fan);
    RTCGeometry geom = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(s.faces_of.fans.size()));
    rtcSetGeometryUserData(geom, &s.faces_of);
    rtcSetGeometryBoundsFunction(geom, &fan_bounds, nullptr);
    rtcSetGeometryIntersectFunction(geom, &fan_intersect);
    rtcSetGeometryOccludedFunction(geom, &fan_occluded);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(s.scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(s.scene);
  s.check("building the scene");
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

int32_t RayCaster::num_faces() const { return impl_->faces; }
const RayCasterOptions& RayCaster::options() const { return impl_->options; }

void RayCaster::intersect(const CasterRay* rays, std::size_t n, CasterHit* hits,
                          Facing facing) const {
  intersect(rays, n, hits, facing, impl_->options.packet);
}

void RayCaster::intersect(const CasterRay* rays, std::size_t n, CasterHit* hits, Facing facing,
                          RayPacket packet) const {
  const Impl& s = *impl_;
  if (facing == Facing::kInsideOnly && s.skip_tnear_unit > 0.0) {
    throw std::invalid_argument(
        "RayCaster: Facing::kInsideOnly needs the filter (a caster built with skip_offset 0)");
  }
  switch (packet) {
    case RayPacket::kSingle:
      s.cast_single(rays, n, hits, facing);
      break;
    case RayPacket::kStream:
      s.cast_stream(rays, n, hits, facing);
      break;
    case RayPacket::k4:
      s.cast_packets<4, RTCRayHit4>(rays, n, hits, facing, &rtcIntersect4);
      break;
    case RayPacket::k8:
      s.cast_packets<8, RTCRayHit8>(rays, n, hits, facing, &rtcIntersect8);
      break;
    case RayPacket::k16:
      s.cast_packets<16, RTCRayHit16>(rays, n, hits, facing, &rtcIntersect16);
      break;
  }
}

void RayCaster::intersect_outside(const CasterRay* rays, std::size_t n, CasterHit* hits,
                                  int32_t group) const {
  const Impl& s = *impl_;
  if (s.options.face_groups.empty() || s.skip_tnear_unit > 0.0) {
    throw std::invalid_argument("RayCaster: intersect_outside needs face groups and the filter");
  }
  s.cast_single(rays, n, hits, Facing::kAny, group);
}

std::vector<CasterHit> RayCaster::all_hits(const CasterRay& ray, int32_t group,
                                           std::size_t limit) const {
  const Impl& s = *impl_;
  if (group >= 0 && (s.options.face_groups.empty() || s.skip_tnear_unit > 0.0)) {
    throw std::invalid_argument(
        "RayCaster: all_hits over a group needs face groups and the filter");
  }
  std::vector<CasterHit> out;
  CasterRay r = ray;
  // 1e-6 of the scene's diagonal, in units of the ray's direction.
  const double step = 1e-6 * s.scale / std::max(r.direction.norm(), 1e-300);
  while (out.size() < limit) {
    CasterHit h;
    s.cast_single(&r, 1, &h, Facing::kAny, group);
    if (h.face < 0) break;
    out.push_back(h);
    r.tnear = h.t + step;
    r.skip_face = h.face;
  }
  return out;
}

}  // namespace cefm
