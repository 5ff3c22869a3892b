// Per-face label arrays: numbering parts by first appearance, and counting them.
//
// Labels are any int32 values; equal values form one part. A part's number is the order of
// its first face, so two labellings that group faces alike get equal arrays.
#pragma once

#include <cstdint>
#include <vector>

namespace cefm {

// Labels renumbered 0..n-1 in the order of each label's first face; negative labels (no
// part) stay -1 and are not counted. `count`, when given, receives n.
std::vector<int32_t> compact_labels(const std::vector<int32_t>& labels, int32_t* count = nullptr);

// Number of distinct values, negative ones included.
int32_t count_labels(const std::vector<int32_t>& labels);

}  // namespace cefm
