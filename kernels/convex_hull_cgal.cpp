#include "kernels/convex_hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

namespace cefm {
namespace {

template <typename Point>
bool is_flat(const std::vector<Point>& pts) {
  const size_t n = pts.size();
  size_t j = 1;
  while (j < n && pts[j] == pts[0]) ++j;
  size_t k = j + 1;
  while (k < n && CGAL::collinear(pts[0], pts[j], pts[k])) ++k;
  if (k >= n) return true;
  for (size_t i = k + 1; i < n; ++i) {
    if (CGAL::orientation(pts[0], pts[j], pts[k], pts[i]) != CGAL::COPLANAR) return false;
  }
  return true;
}

}  // namespace

double convex_hull_volume(const std::vector<Vec3>& points) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  if (points.size() < 4) return 0.0;
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const Vec3& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  // Reject flat sets before building: convex_hull_3 then yields a polygon, not a polyhedron.
  if (is_flat(pts)) return 0.0;

  CGAL::Surface_mesh<Point> hull;
  CGAL::convex_hull_3(pts.begin(), pts.end(), hull);
  if (hull.number_of_faces() < 4) return 0.0;
  // Divergence theorem about the first hull vertex: every tetrahedron is non-negative.
  const Point origin = hull.point(*hull.vertices().begin());
  double volume = 0.0;
  for (auto f : hull.faces()) {
    auto h = hull.halfedge(f);
    const Point& a = hull.point(hull.target(h));
    const Point& b = hull.point(hull.target(hull.next(h)));
    const Point& c = hull.point(hull.target(hull.next(hull.next(h))));
    volume += CGAL::volume(origin, a, b, c);
  }
  return volume;
}

}  // namespace cefm
