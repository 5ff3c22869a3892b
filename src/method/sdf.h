// Shape diameter function per face (paper Sec. 3.1; Shapira, Shamir, Cohen-Or 2008).
//
// For each face, `SdfParams::rays` rays leave its centroid inside a cone around the inward
// normal; a ray's length is its distance to the first face it hits, counted only when that
// face is seen from inside and nearer than the bounding-box diagonal. Lengths far from the
// median are dropped, the rest averaged with weights 1 / max(angle to the axis, floor). Output:
// #F raw values (mesh units) and #F values normalised to [0,1] (Shapira's log map). A face
// whose rays all miss takes the mean of its valued neighbours (repeatedly), else the
// minimum raw value of the mesh, else 0; no value is ever NaN.
//
// Shared ray sets: on a mesh of more than `SdfParams::max_casting_faces` faces only that many
// cast (evenly along the Morton curve), every face takes the value of the casting face nearest
// it along the surface, and the bilateral smoothing runs over the casting faces.
#pragma once

#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "geometry/ray_caster.h"
#include "core/topology.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace cefm {

struct SdfResult {
  std::vector<double> raw;         // per face, mesh units, after filling (and smoothing)
  std::vector<double> normalized;  // per face, in [0,1]: normalize_sdf(raw, alpha)
  int64_t faces_without_hits = 0;  // faces without a value from rays (own or shared; filled)
  int64_t rays = 0;                // rays cast
};

// One ray of the cone, in the face's frame: `angle` to the axis (radians, > 0), `azimuth`
// around it, and the ray's weight in the mean. The pattern is the same for every face: by
// default spaced like CGAL's Vogel disk (tan(angle_i) = tan(half) (i + 1/2) / n; or, with
// ConeSpacing::kUniformAngle, angle_i = half (i + 1/2) / n), azimuth i times the golden angle
// from the direction centroid -> the face's corner farthest from it (ConeFrame; or its first
// corner, or CGAL's world-axes base vector). No ray lies on the axis; weights are
// 1 / max(angle, weight_angle_floor_deg), so the inner rays weigh alike and no near-axis ray
// dominates the mean. (On a sphere, the default pattern's chords lie 0.008 MAD from the
// 1.5-MAD threshold, so one ray may fall either side of it from face to face.)
struct ConeSample {
  double angle = 0.0;
  double azimuth = 0.0;
  double weight = 1.0;
};
std::vector<ConeSample> sdf_cone_pattern(const SdfParams& params);

// Rays -> hits for one face's rays (all from its centroid, skip_face = the face). A hit
// counts only when face >= 0; the Embree overload uses Facing::kFirstHitInside. Called
// concurrently from many threads.
using SdfRayFunction = std::function<void(const CasterRay* rays, std::size_t n, CasterHit* hits)>;

// Throws std::invalid_argument when topology does not match the mesh or params are out of
// range (rays < 1, cone angle outside (0, 180) degrees, alpha <= 0, a negative smoothing radius).
SdfResult compute_sdf(const TriMesh& mesh, const Topology& topo, const SdfParams& params);
SdfResult compute_sdf(const TriMesh& mesh, const Topology& topo, const SdfParams& params,
                      const RayCaster& caster);
// `axes`, when given, holds per face the outward normal its cone is built around (the rays
// leave along its opposite); by default the face's own normal. Zero-area faces cast nothing
// either way.
SdfResult compute_sdf(const TriMesh& mesh, const Topology& topo, const SdfParams& params,
                      const SdfRayFunction& cast, const std::vector<Vec3>* axes = nullptr);

// The options of the ray caster compute_sdf(mesh, topo, params) builds, for callers that
// build it themselves (e.g. alongside the topology).
RayCasterOptions sdf_caster_options(const SdfParams& params);

// nsdf = log((sdf - min) / (max - min) * alpha + 1) / log(alpha + 1) (Shapira 2008).
// When max == min (or the input is empty) every value is 0. alpha must be > 0.
std::vector<double> normalize_sdf(const std::vector<double>& raw, double alpha);

}  // namespace cefm
