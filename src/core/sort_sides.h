// Sorting a mesh's face sides by undirected edge, the step edge tables start from.
//
// `Side` has a `key` = (lower vertex << 32) | upper vertex (uint64_t) and a `corner`
// (int32_t) unique among the sides. sort_sides orders them by (key, corner), the same order
// std::sort with that comparison gives, in time linear in the sides and vertices when every
// vertex has few sides: a counting sort on the lower vertex, then each vertex's sides sorted
// by (key, corner) on their own.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cefm::detail {

template <typename Side>
void sort_sides(std::vector<Side>& sides) {
  if (sides.size() < 2) return;
  auto less = [](const Side& x, const Side& y) {
    return x.key != y.key ? x.key < y.key : x.corner < y.corner;
  };
  size_t max_lower = 0;
  for (const Side& s : sides) max_lower = std::max(max_lower, static_cast<size_t>(s.key >> 32));
  std::vector<size_t> offsets(max_lower + 2, 0);
  for (const Side& s : sides) ++offsets[static_cast<size_t>(s.key >> 32) + 1];
  for (size_t v = 0; v <= max_lower; ++v) offsets[v + 1] += offsets[v];
  std::vector<Side> out(sides.size());
  {
    std::vector<size_t> fill(offsets.begin(), offsets.end() - 1);
    for (const Side& s : sides) out[fill[static_cast<size_t>(s.key >> 32)]++] = s;
  }
  // A vertex's sides: by insertion when few (the usual case), else by std::sort.
  constexpr size_t kInsertionMax = 16;
  for (size_t v = 0; v <= max_lower; ++v) {
    Side* first = out.data() + offsets[v];
    Side* last = out.data() + offsets[v + 1];
    if (static_cast<size_t>(last - first) > kInsertionMax) {
      std::sort(first, last, less);
      continue;
    }
    for (Side* it = first + (first != last ? 1 : 0); it < last; ++it) {
      const Side s = *it;
      Side* j = it;
      for (; j != first && less(s, *(j - 1)); --j) *j = *(j - 1);
      *j = s;
    }
  }
  sides.swap(out);
}

}  // namespace cefm::detail
