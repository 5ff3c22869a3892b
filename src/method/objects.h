// The pieces of one file, before the method reads a normal (cefm's own; docs/METHOD.md,
// "Input repair" and "Objects"): which way each component faces, and which components make
// one object.
//
// Components are the faces connected over manifold edges (Topology::face_component), each
// oriented consistently by the repair (core/tri_mesh.h). Here each one is turned to face
// outward:
// - a closed component (every edge of its faces shared by exactly two of them) encloses a
//   volume, whose sign says which way it faces: outward when it is positive and the component
//   lies inside an even number of other closed components, inward (a cavity) when it lies
//   inside an odd number. Whether it lies inside another is the parity of the crossings of
//   rays from it with that one (three rays, the majority);
// - an open component is turned towards the side from which more rays leave the file
//   without meeting a face (seven rays on each side of up to 64 of its faces, weighted by
//   area); a component from which no ray leaves either way keeps its faces.
//
// Objects are the groups of components that touch (share a vertex, come within
// ObjectParams::touch_distance of each other, or cut through each other) or nest (one
// inside a closed other), and a group under ObjectParams::min_area_fraction of the largest
// group's area (an eye, a button) joins the object nearest to it. Each object is segmented
// on its own, so its parts do not depend on what else the file holds.
#pragma once

#include <cefm/params.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"
#include "geometry/ray_caster.h"

namespace cefm {

// What the rays found about the file's components.
struct Components {
  int32_t count = 0;
  std::vector<std::vector<int32_t>> faces;  // per component, ascending
  std::vector<uint8_t> closed;              // per component
  std::vector<double> area;                 // per component
  std::vector<int32_t> depth;               // per component: the closed components it lies inside
  std::vector<int32_t> container;           // per component: the innermost of them, -1 for none
};

// The file's components and how they nest. `caster` is a scene of the whole mesh built with
// RayCasterOptions::face_groups = topo.face_component; it may be null when the mesh has one
// component (nothing can nest). `interrupt` as in merge_parts.
Components file_components(const TriMesh& mesh, const Topology& topo, const RayCaster* caster,
                           const std::function<void()>& interrupt = {});

// Per face, 1 where it must be flipped to face outward (above); `caster` as above, needed
// only when a component is open.
struct Outward {
  std::vector<uint8_t> flip;   // per face
  int64_t faces = 0;           // faces flipped
  int32_t closed_flipped = 0;  // closed components turned
  int32_t open_flipped = 0;    // open components turned by visibility
};
Outward outward_orientation(const TriMesh& mesh, const Topology& topo, const Components& c,
                            const RayCaster* caster);

// `mesh` with the faces `flip` names listed the other way round (face order kept).
TriMesh flipped(const TriMesh& mesh, const std::vector<uint8_t>& flip);

// The faces of `whole` named by `faces` (ascending) as a mesh of their own, in a frame of
// their own: vertices in the order of their index in `whole`, positions moved so that the
// faces' bounding box starts at the origin and rounded to a grid of 2^-26 of its diagonal
// (rounded down to a power of two), so that two copies of one object placed anywhere get the
// same mesh, bit for bit, save where a coordinate lies within rounding of a grid line.
TriMesh object_mesh(const TriMesh& whole, const std::vector<int32_t>& faces);

// The objects: per object its faces, ascending, objects in the order of their smallest face.
// With params.enabled false, or one component, one object of every face. `caster` as above.
struct Objects {
  std::vector<std::vector<int32_t>> faces;
  int32_t joined = 0;  // small groups that joined a larger object
};
Objects find_objects(const TriMesh& mesh, const Topology& topo, const Components& c,
                     const RayCaster* caster, const ObjectParams& params,
                     const std::function<void()>& interrupt = {});

}  // namespace cefm
