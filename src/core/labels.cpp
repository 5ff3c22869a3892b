#include "core/labels.h"

#include <algorithm>

namespace cefm {

std::vector<int32_t> compact_labels(const std::vector<int32_t>& labels, int32_t* count) {
  // The distinct non-negative labels, sorted; each takes the next number at its first face.
  std::vector<int32_t> distinct;
  distinct.reserve(labels.size());
  for (int32_t l : labels) {
    if (l >= 0) distinct.push_back(l);
  }
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<int32_t> number(distinct.size(), -1);
  std::vector<int32_t> out(labels.size(), -1);
  int32_t next = 0;
  for (size_t f = 0; f < labels.size(); ++f) {
    if (labels[f] < 0) continue;
    const size_t rank = static_cast<size_t>(
        std::lower_bound(distinct.begin(), distinct.end(), labels[f]) - distinct.begin());
    if (number[rank] < 0) number[rank] = next++;
    out[f] = number[rank];
  }
  if (count != nullptr) *count = next;
  return out;
}

int32_t count_labels(const std::vector<int32_t>& labels) {
  std::vector<int32_t> sorted(labels);
  std::sort(sorted.begin(), sorted.end());
  return static_cast<int32_t>(std::unique(sorted.begin(), sorted.end()) - sorted.begin());
}

}  // namespace cefm
