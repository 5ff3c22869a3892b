// Regions of a mesh (parts, pieces of a part) as a graph, and its greedy contraction.
//
// A `RegionGraph<Boundary>` has one node per region 0..n-1 and one entry per pair of regions
// that share a boundary, carrying what was measured along it: a length for the small-region
// merges, a sum of edge measures for the final merge (method/merge.h). `Boundary` needs
// `operator+=`. Contracting region `from` into `into` removes their shared boundary and adds
// every other boundary of `from` to into's boundary with the same neighbour, so each value is
// the sum of the values it was made of, summed pairwise in the order contractions happen.
// Neighbour order is unspecified: callers choose among neighbours with explicit tie rules.
//
// `absorb_small_regions` is the greedy merge two stages share (method/parts.h after the cut,
// method/heuristic.h after a split): the smallest small region joins the neighbour it shares
// the longest boundary with, until no small region has a neighbour. Linear in the regions and
// boundaries up to a logarithmic factor, whatever the graph's shape.
#pragma once

#include <cstdint>
#include <functional>
#include <numeric>
#include <set>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <vector>

namespace cefm {

template <typename Boundary>
class RegionGraph {
 public:
  using Neighbors = std::unordered_map<int32_t, Boundary>;

  explicit RegionGraph(int32_t num_regions)
      : adjacency_(static_cast<size_t>(num_regions)), parent_(static_cast<size_t>(num_regions)) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }

  int32_t size() const { return static_cast<int32_t>(parent_.size()); }

  // Adds `x` to the boundary between regions a and b (a != b), on both sides; a pair seen
  // for the first time starts from `x`. Throws std::invalid_argument when a == b.
  void add(int32_t a, int32_t b, const Boundary& x) {
    if (a == b)
      throw std::invalid_argument("RegionGraph::add: a region has no boundary with itself");
    accumulate(adjacency_[static_cast<size_t>(a)], b, x);
    accumulate(adjacency_[static_cast<size_t>(b)], a, x);
  }

  // The regions sharing a boundary with r, and each boundary (empty once r was contracted).
  const Neighbors& neighbors(int32_t r) const { return adjacency_[static_cast<size_t>(r)]; }

  // `from` joins `into` (two distinct live regions): their shared boundary disappears, every
  // other neighbour of `from` now borders `into` with the two boundaries summed, and `from`
  // is left without neighbours. O(degree of from).
  void contract(int32_t into, int32_t from) {
    Neighbors moved = std::move(adjacency_[static_cast<size_t>(from)]);
    adjacency_[static_cast<size_t>(from)].clear();
    Neighbors& target = adjacency_[static_cast<size_t>(into)];
    target.erase(from);
    for (const auto& [other, boundary] : moved) {
      if (other == into) continue;
      accumulate(target, other, boundary);
      Neighbors& theirs = adjacency_[static_cast<size_t>(other)];
      theirs.erase(from);
      accumulate(theirs, into, boundary);
    }
    parent_[static_cast<size_t>(from)] = into;
  }

  // The region r belongs to after every contraction so far. Halves the path it walks, so a
  // long chain of contractions (pieces absorbed one into the next) is walked once, not once
  // per call: a find per face stays near-linear in the faces.
  int32_t find(int32_t r) {
    while (parent_[static_cast<size_t>(r)] != r) {
      int32_t& up = parent_[static_cast<size_t>(r)];
      up = parent_[static_cast<size_t>(up)];
      r = up;
    }
    return r;
  }

 private:
  static void accumulate(Neighbors& list, int32_t other, const Boundary& x) {
    const auto [it, inserted] = list.emplace(other, x);
    if (!inserted) it->second += x;
  }

  std::vector<Neighbors> adjacency_;
  std::vector<int32_t> parent_;
};

// Face count and area of a region, as absorb_small_regions keeps them.
struct RegionSize {
  int64_t faces = 0;
  double area = 0.0;
};

// Greedy merge of small regions over a graph of shared boundary lengths: while some region
// for which `is_small` holds has a neighbour, the smallest one (least area, then fewest
// faces, then lowest id) joins the neighbour it shares the longest boundary with (ties: the
// lower id), and their sizes are summed; a small region without neighbours stays as it is.
// `sizes` has one entry per region and is updated (a contracted region keeps its last size).
inline void absorb_small_regions(RegionGraph<double>& graph, std::vector<RegionSize>& sizes,
                                 const std::function<bool(const RegionSize&)>& is_small) {
  using Key = std::tuple<double, int64_t, int32_t>;
  auto key = [&sizes](int32_t r) {
    const RegionSize& s = sizes[static_cast<size_t>(r)];
    return Key(s.area, s.faces, r);
  };
  std::set<Key> queue;
  for (int32_t r = 0; r < graph.size(); ++r) {
    if (is_small(sizes[static_cast<size_t>(r)])) queue.insert(key(r));
  }
  while (!queue.empty()) {
    const int32_t small = std::get<2>(*queue.begin());
    queue.erase(queue.begin());
    int32_t into = -1;
    double longest = 0.0;
    for (const auto& [other, length] : graph.neighbors(small)) {
      if (into < 0 || length > longest || (length == longest && other < into)) {
        into = other;
        longest = length;
      }
    }
    if (into < 0) continue;  // no neighbour: it stays as it is
    if (is_small(sizes[static_cast<size_t>(into)])) queue.erase(key(into));
    graph.contract(into, small);
    RegionSize& grown = sizes[static_cast<size_t>(into)];
    grown.faces += sizes[static_cast<size_t>(small)].faces;
    grown.area += sizes[static_cast<size_t>(small)].area;
    if (is_small(grown)) queue.insert(key(into));
  }
}

}  // namespace cefm
