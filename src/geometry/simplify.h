// A coarser stand-in for a finely meshed surface: edge collapse (CGAL's
// Surface_mesh_simplification), the shortest edge first, each collapsed to its midpoint
// (unless that would turn a face over), until every edge is at least `edge_length` long.
// CGAL's link condition keeps the surface's topology: no handle closes, no hole opens, and
// no piece vanishes.
//
// Input: a triangle mesh whose every edge has at most two faces, each pair listing it in
// opposite directions (an oriented manifold, open or closed). Output: the coarse mesh
// (its faces in the order of the input faces they continue, vertices renumbered) and, per
// input face, the coarse face standing for it: the face itself where it survived the
// collapses, else the coarse face around the vertices its corners collapsed into whose
// centroid is nearest its own (ties: the lowest index). std::nullopt when the input is not
// such a manifold or a face has no coarse face to stand for it. `interrupt`, when given, is
// called every few thousand collapses; what it throws stops the collapse and leaves here.
// This translation unit and convex_hull_cgal.cpp are the only ones that include CGAL.
#pragma once

#include "core/tri_mesh.h"

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace cefm {

struct Simplified {
  TriMesh mesh;
  std::vector<int32_t> face_of;  // per input face: a face of `mesh`
};

std::optional<Simplified> simplify_to_edge_length(const TriMesh& mesh, double edge_length,
                                                  const std::function<void()>& interrupt = {});

}  // namespace cefm
