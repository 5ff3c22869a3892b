#include "geometry/convex_hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <array>
#include <cmath>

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
  // CGAL's hull varies from run to run in the order of its faces and, where hull points are
  // coplanar, in how it triangulates them (it copies through maps keyed by handles). So the
  // faces are put in a canonical order (each rotated to start at its lexicographically
  // smallest corner, then sorted), the divergence theorem is summed about the smallest hull
  // point with compensated (Neumaier) summation, and the result is rounded to 12 significant
  // digits: a different triangulation of a coplanar facet changes the sum only by rounding,
  // far below that.
  using Face = std::array<std::array<double, 3>, 3>;
  std::vector<Face> faces;
  faces.reserve(hull.number_of_faces());
  for (auto f : hull.faces()) {
    auto h = hull.halfedge(f);
    Face face;
    for (int k = 0; k < 3; ++k, h = hull.next(h)) {
      const Point& q = hull.point(hull.target(h));
      face[k] = {q.x(), q.y(), q.z()};
    }
    const int first = static_cast<int>(std::min_element(face.begin(), face.end()) - face.begin());
    std::rotate(face.begin(), face.begin() + first, face.end());
    faces.push_back(face);
  }
  std::sort(faces.begin(), faces.end());
  const std::array<double, 3> o = faces.front()[0];
  double sum = 0.0, compensation = 0.0;
  for (const Face& face : faces) {
    const Vec3 a(face[0][0] - o[0], face[0][1] - o[1], face[0][2] - o[2]);
    const Vec3 b(face[1][0] - o[0], face[1][1] - o[1], face[1][2] - o[2]);
    const Vec3 c(face[2][0] - o[0], face[2][1] - o[1], face[2][2] - o[2]);
    const double term = a.dot(b.cross(c)) / 6.0;
    const double t = sum + term;
    compensation += std::abs(sum) >= std::abs(term) ? (sum - t) + term : (term - t) + sum;
    sum = t;
  }
  const double volume = sum + compensation;
  if (!(volume > 0.0)) return 0.0;
  const double scale = std::pow(10.0, 11 - static_cast<int>(std::floor(std::log10(volume))));
  return std::round(volume * scale) / scale;
}

}  // namespace cefm
