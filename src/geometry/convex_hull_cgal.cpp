#include "geometry/convex_hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_3.h>
#include <CGAL/hilbert_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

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

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangulation = CGAL::Triangulation_3<Kernel>;
using Face = std::array<std::array<double, 3>, 3>;

// The points extreme along 13 directions (the axes, the face and the body diagonals of a
// cube), both ways: each on the hull, and together a polytope close to it. Each
// extreme is the first point of `pts` reaching it; returned ascending, without repeats.
std::vector<size_t> extreme_points(const std::vector<Kernel::Point_3>& pts) {
  static constexpr double kDirections[13][3] = {
      {1, 0, 0}, {0, 1, 0}, {0, 0, 1},  {1, 1, 0},  {1, -1, 0},  {1, 0, 1},  {1, 0, -1},
      {0, 1, 1}, {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, -1, -1}};
  std::array<size_t, 26> best{};
  std::array<double, 26> value{};
  value.fill(-std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Kernel::Point_3& p = pts[i];
    for (size_t d = 0; d < 13; ++d) {
      const double s = kDirections[d][0] * p.x() + kDirections[d][1] * p.y() +
                       kDirections[d][2] * p.z();
      if (s > value[2 * d]) {
        value[2 * d] = s;
        best[2 * d] = i;
      }
      if (-s > value[2 * d + 1]) {
        value[2 * d + 1] = -s;
        best[2 * d + 1] = i;
      }
    }
  }
  std::vector<size_t> out(best.begin(), best.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The hull's boundary triangles, outward-oriented, from a triangulation of the points' hull.
// The extreme points go in first, then the others along a Hilbert curve (so each point
// location starts next to the last one), and a point that falls inside the triangulation
// built so far is not inserted: it cannot be a hull vertex, and the triangulation stays no
// larger than the hull needs. Starting from the extremes, most points of a part that is not
// convex already lie inside and cost one point location. Unlike quickhull, which treats
// points coplanar with a hull facet as seeing it and so rebuilds the whole facet for each of
// them (quadratic on a disk of many rim points), the triangulation handles coplanar points in
// the time of a point location. Empty when the hull is flat.
std::vector<Face> hull_faces(std::vector<Kernel::Point_3> pts) {
  CGAL::hilbert_sort(pts.begin(), pts.end());
  Triangulation t;
  Triangulation::Cell_handle hint;
  auto add = [&](const Kernel::Point_3& p) {
    if (t.dimension() < 3) {
      hint = t.insert(p, hint)->cell();
      return;
    }
    Triangulation::Locate_type type;
    int li = 0, lj = 0;
    const Triangulation::Cell_handle c = t.locate(p, type, li, lj, hint);
    hint = c;
    if (type != Triangulation::OUTSIDE_CONVEX_HULL) return;
    hint = t.insert(p, type, c, li, lj)->cell();
  };
  const std::vector<size_t> extremes = extreme_points(pts);
  for (size_t i : extremes) add(pts[i]);
  size_t next_extreme = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (next_extreme < extremes.size() && extremes[next_extreme] == i) {
      ++next_extreme;
      continue;
    }
    add(pts[i]);
  }
  std::vector<Face> faces;
  if (t.dimension() < 3) return faces;
  // Each infinite cell holds one hull facet, opposite its infinite vertex; cells are
  // positively oriented, so that facet's outward order depends on the vertex's index parity.
  for (auto c = t.all_cells_begin(); c != t.all_cells_end(); ++c) {
    if (!t.is_infinite(c)) continue;
    const int i = c->index(t.infinite_vertex());
    std::array<int, 3> corner = {(i + 1) & 3, (i + 2) & 3, (i + 3) & 3};
    if (i % 2 == 0) std::swap(corner[0], corner[1]);
    Face face;
    for (int k = 0; k < 3; ++k) {
      const Kernel::Point_3& q = c->vertex(corner[static_cast<size_t>(k)])->point();
      face[static_cast<size_t>(k)] = {q.x(), q.y(), q.z()};
    }
    faces.push_back(face);
  }
  return faces;
}

}  // namespace

double convex_hull_volume(const std::vector<Vec3>& points) {
  using Point = Kernel::Point_3;
  if (points.size() < 4) return 0.0;
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const Vec3& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  // Reject flat sets before building: their hull is a polygon, not a polyhedron.
  if (is_flat(pts)) return 0.0;

  std::vector<Face> faces = hull_faces(std::move(pts));
  if (faces.size() < 4) return 0.0;
  // Where hull points are coplanar, how the hull facet is triangulated depends on the order
  // the points went in. So the faces are put in a canonical order (each rotated to start at
  // its lexicographically smallest corner, then sorted), the divergence theorem is summed
  // about the smallest hull point with compensated (Neumaier) summation, and the result is
  // rounded to 12 significant digits: a different triangulation of a coplanar facet changes
  // the sum only by rounding, far below that.
  for (Face& face : faces) {
    const int first = static_cast<int>(std::min_element(face.begin(), face.end()) - face.begin());
    std::rotate(face.begin(), face.begin() + first, face.end());
  }
  // Lexicographic on the nine coordinates: Face's operator<, without its nested calls.
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) {
    for (size_t i = 0; i < 3; ++i) {
      for (size_t k = 0; k < 3; ++k) {
        if (a[i][k] < b[i][k]) return true;
        if (b[i][k] < a[i][k]) return false;
      }
    }
    return false;
  });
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
