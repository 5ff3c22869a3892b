// The surface at the scale of parts (cefm's own; docs/METHOD.md, "Concavity at a scale").
//
// The crease cut, the boundary refinement, the final merge and the SDF's ray cones ask of the
// surface how it bends. Read off the two face normals of one edge, the answer is a property of
// the triangulation as much as of the shape: light scan noise turns a third of a smooth
// surface's edges concave by more than five degrees, and a finer mesh of the same seam bends
// each edge less. Here every reading is taken at a scale: a geodesic disk around each face,
// of ConcavityParams::radius times the square root of the surface's area (the faces whose
// centroids lie that close, reached over manifold edges through such faces; Gaussian weights
// of sigma half the radius, times the face area).
//
// - Face normals are filtered over the disks with bilateral weights (Zheng, Fu, Au and Tai,
//   "Bilateral normal filtering for mesh denoising", IEEE TVCG 2011): a neighbour whose normal
//   differs by much more than ConcavityParams::range_deg counts little, so a sharp crease
//   stays sharp while noise far below the radius averages out. Each pass filters the last
//   one's normals (ConcavityParams::iterations).
// - Each manifold edge's angle is the angle between its two faces' filtered normals, concave
//   where they turn towards each other across it (their difference points against the step
//   from one centroid to the other), flat below 1e-9 rad.
// - Each face's concavity is the crease angle that the most concave principal curvature of
//   its disk stands for: the least-squares fit of the normals' variation to the positions'
//   in the disk's tangent plane, m = S x, whose symmetric part's smaller eigenvalue k (< 0
//   where some direction bends concavely) gives -k * 4 r / 3, the angle of a crease through
//   the disk's centre that fits the same slope. It does not depend on how the faces' edges
//   run across the crease. A disk of fewer than seven faces (a mesh coarse beside the
//   radius) reads the face's own edges instead, as radius 0 does.
//
// Read at the scale only where it is rough. The filter also measures how rough the surface
// is: the median over manifold edges of |own signed angle - filtered signed angle|. Where it
// is below ConcavityParams::noise_angle_deg (a surface as a modeller or the benchmark makes
// it, whose own edges already say where it bends), the reading is the one of radius 0 and
// `at_scale` is false; the stages then use their own-edge thresholds. A scan's noise turns
// that median into several degrees, and the surface is read at the scale. So is a surface
// meshed so finely that its median disk holds ConcavityParams::fine_disk_faces faces or more,
// finer than the meshes the own-edge settings (counted in face rings) were chosen on.
//
// A disk holds at most 160 faces, nearest to the walk first: on a mesh so fine that a disk
// would hold more (about 80,000 faces at the default radius), the reading is taken over a
// smaller disk rather than at a cost growing with the square of the resolution. `interrupt`,
// when given, is called now and then and may throw to stop.
//
// Input: one mesh (or object) and its topology. A zero-area face keeps a zero normal and
// takes no part in any average; a face whose disk is too thin to fit a curvature (fewer than
// three faces, or all in a line) has concavity 0. With radius 0 the normals are the faces' own,
// the angles the topology's, and a face's concavity the largest concave angle of its edges.
#pragma once

#include <cefm/params.h>

#include <functional>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"

namespace cefm {

// How much the surface bends across each edge: an angle in [0, pi] and a kind. Boundary and
// non-manifold edges keep their kind, with angle 0.
struct EdgeAngles {
  std::vector<double> angles;   // per edge
  std::vector<EdgeKind> kinds;  // per edge
};

struct SurfaceScale {
  double radius = 0.0;                 // the disks' radius, mesh units (0: each face's own)
  std::vector<Vec3> face_normals;      // per face, unit (zero for a zero-area face)
  EdgeAngles edges;                    // between the filtered normals
  std::vector<double> face_concavity;  // per face, radians >= 0
  bool at_scale = false;    // read at the scale (rough enough); else each face's own
  double roughness_deg = 0.0;  // median |own - at-scale signed edge angle| (0 with radius 0)
  int32_t disk_faces = 0;      // median faces per disk (0 with radius 0)
};

// Each edge's own dihedral angle and kind, as the topology has them.
EdgeAngles own_angles(const Topology& topo);

// Everything above. Throws std::invalid_argument when the topology does not match the mesh
// or a parameter is out of range (negative or non-finite radius, range not positive,
// negative iterations).
SurfaceScale surface_at_scale(const TriMesh& mesh, const Topology& topo,
                              const ConcavityParams& params,
                              const std::function<void()>& interrupt = {});

}  // namespace cefm
