// Closest-hit ray queries against one triangle mesh, on Embree 3.
//
// A `RayCaster` builds one Embree scene for a mesh (once, in its constructor) and answers
// batches of rays: for each ray, the closest face hit within (0, tfar] and its distance t
// (in units of the ray's direction length), or face -1 and t = +inf on a miss. Per ray, one
// face can be skipped (the face a ray starts on), and hits can be restricted to faces seen
// from inside; both are done by an Embree intersection filter by default. With
// RayCasterOptions::skip_offset > 0 the caster has no filter: a ray with a face to skip
// starts that far along instead (faster; every face nearer than that is skipped too).
// Coordinates are shifted to the mesh's bounding-box centre before conversion to float, so
// precision does not depend on where the mesh sits. Queries are thread-safe.
#pragma once

#include "core/tri_mesh.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace cefm {

struct CasterRay {
  Vec3 origin = Vec3::Zero();
  Vec3 direction = Vec3::UnitZ();  // need not be unit; t is in units of its length
  double tfar = 1e300;             // hits beyond this are misses
  int32_t skip_face = -1;          // this face is never hit; -1 = none
  double tnear = 0.0;              // hits nearer than this are misses too
};

struct CasterHit {
  double t = 0.0;      // +inf on a miss
  int32_t face = -1;   // -1 on a miss
};

// Which hits count. "Seen from inside": the hit face's normal (right-hand rule on its
// vertex order) makes an acute angle with the ray direction.
enum class Facing {
  kAny,              // the closest hit, whatever its orientation
  kInsideOnly,       // the closest hit among faces seen from inside (others are passed through)
  kFirstHitInside,   // the closest hit; a miss when that face is not seen from inside (CGAL, SDF)
};

// How rays reach Embree. All give the same hits up to float rounding; speed differs.
enum class RayPacket { kSingle, k4, k8, k16, kStream };

struct RayCasterOptions {
  RayPacket packet = RayPacket::kSingle;  // fastest for SDF cones here (bench/bench_sdf.cpp)
  bool high_quality_build = false;   // RTC_BUILD_QUALITY_HIGH: 3x slower build, 2% faster queries
  bool coherent = true;              // hint that the rays of one batch are coherent
  // 0: skip_face is honoured exactly, by Embree's intersection filter. > 0: rays with a
  // skip_face start at this distance (times the mesh's bounding-box diagonal) and the scene
  // has no filter, which saves a callback per candidate hit; Facing::kInsideOnly then throws.
  double skip_offset = 0.0;
  // The faces around a vertex of more incident faces than this (the apex of a huge fan) go
  // into a hierarchy of cones from that vertex instead of Embree's boxes, which all overlap
  // near it (every ray passing there would test them all). Hits are the same up to rounding:
  // those faces are intersected in double precision.
  int32_t fan_valence = 256;
  // Per face a group (a component, an object), for queries that pass over one group's faces;
  // empty: no groups. Needs the filter (skip_offset 0).
  std::vector<int32_t> face_groups;
};

class RayCaster {
 public:
  // Builds the scene. Throws std::runtime_error when Embree fails (the device's error message
  // is included) or lacks filter-function support.
  explicit RayCaster(const TriMesh& mesh, RayCasterOptions options = {});
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Writes hits[i] for rays[i], i < n. Safe to call from many threads at once.
  void intersect(const CasterRay* rays, std::size_t n, CasterHit* hits,
                 Facing facing = Facing::kAny) const;

  // Same query with another packet path (for measuring; the options' path is the default).
  void intersect(const CasterRay* rays, std::size_t n, CasterHit* hits, Facing facing,
                 RayPacket packet) const;

  // The closest hits whatever their facing, passing over every face of group `group`
  // (RayCasterOptions::face_groups; -1: none). Throws std::invalid_argument when the caster
  // has no groups or no filter.
  void intersect_outside(const CasterRay* rays, std::size_t n, CasterHit* hits,
                         int32_t group) const;

  // Every face the ray meets beyond its tnear and up to its tfar, nearest first, whatever its
  // facing, faces of `group` left out (-1: none): at most `limit` of them. A crossing through
  // a shared edge or corner counts once: hits within 1e-6 of the scene's diagonal of the
  // previous one are passed over.
  std::vector<CasterHit> all_hits(const CasterRay& ray, int32_t group, std::size_t limit) const;

  int32_t num_faces() const;
  const RayCasterOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cefm
