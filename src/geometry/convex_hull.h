// Volume of the convex hull of a point set (from a CGAL triangulation with exact predicates,
// in O(n log n) also when many hull points are coplanar).
//
// Input: any number of points. Output: the hull's volume, 0 when the points are fewer than
// four or coplanar (the hull is then flat or empty). The volume is rounded to 12 significant
// digits so it is the same on every run however coplanar hull facets are triangulated. Its source and
// geometry/simplify_cgal.cpp are the only cefm files that include CGAL, so the rest of the
// project compiles without its headers.
#pragma once

#include "core/tri_mesh.h"

#include <vector>

namespace cefm {

double convex_hull_volume(const std::vector<Vec3>& points);

}  // namespace cefm
