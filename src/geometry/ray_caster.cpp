#include "geometry/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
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
};

// Whether a ray with direction `dir` meets a face of geometric normal `ng` from inside:
// Embree's Ng is (p1 - p0) x (p2 - p0) of the scene's float triangle, the mesh's outward
// normal up to length.
bool seen_from_inside(float ng_x, float ng_y, float ng_z, const float dir[3]) {
  return ng_x * dir[0] + ng_y * dir[1] + ng_z * dir[2] > 0.0f;
}

// Rejects the ray's own face (its `id` carries the face to skip) and, for kInsideOnly, faces
// not seen from inside. Embree then keeps looking for the next closest candidate.
void hit_filter(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const FilterContext*>(args->context);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] == 0) continue;
    const unsigned prim = RTCHitN_primID(args->hit, n, i);
    if (prim == RTCRayN_id(args->ray, n, i)) {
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
    hit.face = static_cast<int32_t>(prim);
    return hit;
  }

  void init_context(FilterContext& context, Facing facing) const {
    rtcInitIntersectContext(&context.base);
    context.base.flags = options.coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                                          : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    context.facing = facing;
  }

  void cast_single(const CasterRay* rays, size_t n, CasterHit* hits, Facing facing) const {
    FilterContext context;
    init_context(context, facing);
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
  if (!tris.empty()) {
    RTCGeometry geom = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), pos.size()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), tris.size()));
    if (vb == nullptr || ib == nullptr) {
      rtcReleaseGeometry(geom);
      s.check("allocating geometry buffers");
      throw std::runtime_error("RayCaster: allocating geometry buffers failed");
    }
    for (size_t v = 0; v < pos.size(); ++v) {
      const Vec3 p = (pos[v] - s.offset) / s.scale;
      for (int k = 0; k < 3; ++k) vb[3 * v + k] = static_cast<float>(p[k]);
    }
    for (size_t f = 0; f < tris.size(); ++f) {
      const Tri& t = tris[f];
      for (int k = 0; k < 3; ++k) ib[3 * f + k] = static_cast<unsigned>(t[k]);
    }
    if (s.skip_tnear_unit == 0.0) rtcSetGeometryIntersectFilterFunction(geom, &hit_filter);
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

}  // namespace cefm
