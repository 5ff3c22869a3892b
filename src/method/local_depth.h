// Local depth of every vertex (Lin et al. 2010; paper Eq. 7, Sec. 3.2.2).
//
// LD(v) = max over u in N(v), u != v, of n_v . (u - v), where n_v is the area-weighted
// unit vertex normal (Eq. 6, Topology::vertex_normals) and N(v) the paper's N3(v), the
// vertices within LocalDepthParams::rings edge rings of v, or with rings 0 the geodesic disk of
// v: the vertices reached from v along edges through vertices within LocalDepthParams::radius
// times the square root of the mesh's area of it, and v's one-ring (a distance keeps the
// neighbourhood when the same surface is meshed finer). The paper's n_u . uv is read with v's own normal so that LD > 0 at a concave vertex (some neighbour lies above v's
// tangent plane) and LD < 0 at a vertex convex in every direction (a tip); v itself is
// excluded, else LD could never be negative. On a flat region and along a straight convex
// crease LD = 0 (the neighbours on the crease lie in the tangent plane). Output: one value
// per mesh vertex, in mesh units (LD scales with the mesh); a vertex with no neighbours gets
// 0. N(v) enters hubs (vertices with more than params.hub_valence neighbours) without passing
// through them, so LD stays local and takes time linear in the mesh on fans of any size.
#pragma once

#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"

#include <cstdint>
#include <vector>

namespace cefm {

// LD of every vertex over the whole mesh, in parallel (deterministic). Throws
// std::invalid_argument when the topology does not match the mesh or the radius is negative.
std::vector<double> local_depth(const TriMesh& mesh, const Topology& topo,
                                const LocalDepthParams& params);

// LD restricted to a part: for each vertex of the part's faces, N(v) is walked over the
// edges of the part's faces only, so the part is treated as a surface of its own (normals
// stay the mesh's). Returns #V values, 0 for vertices outside the part. Throws as above and on
// a face index out of range.
std::vector<double> local_depth_in_part(const TriMesh& mesh, const Topology& topo,
                                        const LocalDepthParams& params,
                                        const std::vector<int32_t>& part_faces);

}  // namespace cefm
