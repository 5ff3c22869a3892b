// Analytic meshes with known answers, for tests, benchmarks and demos.
//
// Every shape is closed, consistently oriented with outward normals and manifold, except
// `grid` (an open flat sheet, normals +z). Sizes are exact: a unit cube has volume 1, an
// icosphere's vertices lie on the sphere of the given radius.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/tri_mesh.h"

namespace cefm {

TriMesh tetrahedron();
// Axis-aligned box [0,sx]x[0,sy]x[0,sz], each face split into n x n quads (2 triangles each).
TriMesh box(double sx = 1.0, double sy = 1.0, double sz = 1.0, int n = 1);
// Icosahedron subdivided `levels` times (20 * 4^levels faces), projected to the sphere.
TriMesh icosphere(int levels, double radius = 1.0, const Vec3& center = Vec3::Zero());
// Torus around the z axis: major radius R, minor radius r, n x m quads.
TriMesh torus(double major_radius, double minor_radius, int n, int m);
// Capped cylinder along z from 0 to height, `segments` around, `rings` along, fan caps.
TriMesh cylinder(double radius, double height, int segments, int rings);
// Surface of revolution about the z axis: the polyline through `profile` (r, z) points,
// from bottom to top, turned through `segments` steps, each profile segment cut into steps no
// longer than `max_step`. An end with r = 0 is a pole; an end with r > 0 is closed by a flat
// fan to the axis. Outward normals when the profile runs upwards on the outside.
TriMesh lathe(const std::vector<Eigen::Vector2d>& profile, int segments, double max_step);
// Profiles for `lathe` with parts that meet at concave 90-degree creases. A shaft of radius
// 0.3 from z = 0 to 2.3 with a collar of radius 0.6 over z in [1, 1.3]: three parts. A
// table: a foot (radius 0.5, z in [0, 0.1]), a column (radius 0.08, up to z = 1) and a top
// (radius 1, z in [1, 1.1]).
std::vector<Eigen::Vector2d> collar_profile();
std::vector<Eigen::Vector2d> table_profile();
// Which of the collar's three parts (0 lower shaft, 1 collar, 2 upper shaft) a point of its
// surface lies on, and which of the table's (0 foot, 1 column, 2 top).
int collar_part(const Vec3& p);
int table_part(const Vec3& p);
// How far `labels` (per face of `mesh`) are from a shape's parts, `part(p)` naming the part
// a face's centroid p lies on: the area fraction of faces whose label is not their part's (a
// part's label being the one covering most of its area), or 1 when two parts share a label.
double misplaced_area(const TriMesh& mesh, const std::vector<int32_t>& labels,
                      const std::function<int(const Vec3&)>& part);

// Flat sheet [0,sx]x[0,sy] at z = 0 with n x m quads, normals +z (open).
TriMesh grid(double sx, double sy, int n, int m);
// L-shaped prism: the L of [0,2]x[0,2] minus [1,2]x[1,2], extruded to height 1 (volume 3,
// hull volume 3.5), each unit square of the L split into n x n quads.
TriMesh l_solid(int n = 1);
// Concatenates meshes (vertex indices offset; no welding).
TriMesh concatenate(const std::vector<TriMesh>& parts);
// Applies p -> rotation * p * scale + translation to every vertex.
TriMesh transformed(const TriMesh& mesh, const Eigen::Matrix3d& rotation, double scale,
                 const Vec3& translation);

}  // namespace cefm
