// Disjoint sets over 0..n-1 (union-find with path halving). A set's root is always its
// smallest element, so a set can be named by its smallest member.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace cefm {

struct DisjointSets {
  std::vector<int32_t> parent;
  explicit DisjointSets(size_t n = 0) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int32_t find(int32_t x) {
    while (parent[static_cast<size_t>(x)] != x) {
      x = parent[static_cast<size_t>(x)] =
          parent[static_cast<size_t>(parent[static_cast<size_t>(x)])];
    }
    return x;
  }
  // Joins the sets of a and b under the smaller root; false when they were one already.
  bool unite(int32_t a, int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
    return true;
  }
};

}  // namespace cefm
