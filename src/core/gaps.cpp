// Gaps between the pieces of a mesh (core/gaps.h).
#include "core/gaps.h"

#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>
#include <utility>

namespace cefm {

RegionGraph<Gap> proximity_graph(const TriMesh& mesh, const std::vector<int32_t>& labels,
                                 const std::vector<int32_t>& piece, int32_t num_pieces,
                                 const std::function<void()>& interrupt) {
  const int32_t n = static_cast<int32_t>(piece.size());
  RegionGraph<Gap> graph(n);
  // Distinct (vertex, piece) points, in vertex order.
  std::vector<std::pair<int32_t, int32_t>> points;
  points.reserve(labels.size() * 3);
  for (size_t f = 0; f < labels.size(); ++f) {
    const int32_t p = piece[static_cast<size_t>(labels[f])];
    for (int32_t v : mesh.triangles()[f]) points.emplace_back(v, p);
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  std::vector<int32_t> component(static_cast<size_t>(n));
  std::iota(component.begin(), component.end(), 0);
  std::function<int32_t(int32_t)> root = [&](int32_t x) {
    while (component[static_cast<size_t>(x)] != x) {
      component[static_cast<size_t>(x)] =
          component[static_cast<size_t>(component[static_cast<size_t>(x)])];
      x = component[static_cast<size_t>(x)];
    }
    return x;
  };
  int32_t components = num_pieces;
  auto link = [&](int32_t a, int32_t b, double d) {
    graph.add(a, b, Gap{d});
    const int32_t ra = root(a), rb = root(b);
    if (ra != rb) {
      component[static_cast<size_t>(std::max(ra, rb))] = std::min(ra, rb);
      --components;
    }
  };
  // Shared vertices.
  for (size_t i = 1; i < points.size(); ++i) {
    if (points[i].first == points[i - 1].first) link(points[i - 1].second, points[i].second, 0.0);
  }
  const auto& box = mesh.check().bbox;
  const Eigen::Vector3d lo = box.min;
  const double diagonal = std::max(box.diagonal(), std::numeric_limits<double>::min());
  double cell = diagonal / std::sqrt(static_cast<double>(std::max<size_t>(points.size(), 1)));
  using Key = std::array<int64_t, 3>;
  auto distance = [&](size_t i, size_t j) {
    return (mesh.position(points[i].first) - mesh.position(points[j].first)).norm();
  };
  for (bool first = true; components > 1; first = false, cell *= 2.0) {
    if (interrupt) interrupt();
    // Every point by cell, then piece, then index; a run is one piece's points in one cell.
    std::vector<std::pair<Key, int32_t>> cells;
    cells.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d x = (mesh.position(points[i].first) - lo) / cell;
      cells.emplace_back(
          Key{static_cast<int64_t>(std::floor(x.x())), static_cast<int64_t>(std::floor(x.y())),
              static_cast<int64_t>(std::floor(x.z()))},
          static_cast<int32_t>(i));
    }
    auto piece_at = [&](size_t c) { return points[static_cast<size_t>(cells[c].second)].second; };
    std::sort(cells.begin(), cells.end(), [&](const auto& x, const auto& y) {
      const int32_t px = points[static_cast<size_t>(x.second)].second;
      const int32_t py = points[static_cast<size_t>(y.second)].second;
      return std::tie(x.first, px, x.second) < std::tie(y.first, py, y.second);
    });
    std::vector<std::pair<size_t, size_t>> runs;     // [begin, end) in `cells`
    std::map<Key, std::pair<size_t, size_t>> range;  // a cell's runs
    for (size_t i = 0; i < cells.size();) {
      size_t j = i;
      while (j < cells.size() && cells[j].first == cells[i].first && piece_at(j) == piece_at(i))
        ++j;
      const auto [it, inserted] =
          range.emplace(cells[i].first, std::make_pair(runs.size(), runs.size()));
      static_cast<void>(inserted);
      runs.emplace_back(i, j);
      it->second.second = runs.size();
      i = j;
    }
    // The exact smallest distance between two runs' points.
    size_t work = 0;
    auto exact = [&](size_t ra, size_t rb) {
      double best = std::numeric_limits<double>::infinity();
      for (size_t i = runs[ra].first; i < runs[ra].second; ++i) {
        for (size_t j = runs[rb].first; j < runs[rb].second; ++j) {
          if (interrupt && ++work % (1 << 20) == 0) interrupt();
          best = std::min(best, distance(static_cast<size_t>(cells[i].second),
                                         static_cast<size_t>(cells[j].second)));
        }
      }
      return best;
    };
    // Per pair of pieces: the smallest distance found and the two runs it was found between.
    struct Found {
      double d;
      size_t ra, rb;
    };
    std::map<std::pair<int32_t, int32_t>, Found> found;
    for (const auto& [key, r] : range) {
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            const Key other{key[0] + dx, key[1] + dy, key[2] + dz};
            if (other < key) continue;
            const auto it = range.find(other);
            if (it == range.end()) continue;
            for (size_t a = r.first; a < r.second; ++a) {
              const int32_t pa = piece_at(runs[a].first);
              for (size_t b = other == key ? a + 1 : it->second.first; b < it->second.second; ++b) {
                const int32_t pb = piece_at(runs[b].first);
                if (pa == pb || (!first && root(pa) == root(pb))) continue;
                // The finest grid compares every point; coarser ones each run's first point.
                const double d = first ? exact(a, b)
                                       : distance(static_cast<size_t>(cells[runs[a].first].second),
                                                  static_cast<size_t>(cells[runs[b].first].second));
                const auto pair = std::minmax(pa, pb);
                const auto [slot, inserted] = found.emplace(pair, Found{d, a, b});
                if (!inserted && d < slot->second.d) slot->second = Found{d, a, b};
              }
            }
          }
        }
      }
    }
    for (auto& [pair, f] : found) {
      // On a coarse grid, the closest two runs compared point by point (when not too large).
      if (!first) {
        const size_t na = runs[f.ra].second - runs[f.ra].first;
        const size_t nb = runs[f.rb].second - runs[f.rb].first;
        if (na * nb <= (size_t{1} << 22)) f.d = std::min(f.d, exact(f.ra, f.rb));
      }
      link(pair.first, pair.second, f.d);
    }
    if (cell > 4.0 * diagonal) break;  // every point was in a neighbouring cell of every other
  }
  return graph;
}

}  // namespace cefm
