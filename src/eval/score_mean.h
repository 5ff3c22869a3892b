// Means of PSB scores as the benchmark's scripts take them (collectEvaluation.py of
// MeshsegBenchmark-1.0): every metric is the mean of its comparisons; the cut discrepancy only
// over the comparisons that have one. In human mode each unordered pair of human
// segmentations is one comparison, with the Hamming rates counted once each way, as the
// benchmark's groupSegEval writes them.
#pragma once

#include <cefm/evaluate.h>

#include <cstdint>
#include <nlohmann/json.hpp>

namespace cefm {

// Scores with how many items were averaged into them.
struct PsbScores : Scores {
  int32_t count = 0;     // items averaged
  int32_t cd_count = 0;  // of which had a cut discrepancy
};

class ScoreMean {
 public:
  // One comparison (or one model's or category's mean, when averaging those).
  void add(const Scores& s);
  // One pair of human segmentations: the Hamming rates both ways, everything else once.
  void add_pair(const Scores& s);
  PsbScores mean() const;
  Scores scores() const { return mean(); }
  int32_t count() const { return count_; }  // items added

 private:
  void add_common(const Scores& s);
  void add_hamming(double hd, double rm, double rf);
  double cd_ = 0, hd_ = 0, rm_ = 0, rf_ = 0, ri_ = 0, gce_ = 0, lce_ = 0, gce_f_ = 0, lce_f_ = 0;
  int32_t count_ = 0, hd_count_ = 0, cd_count_ = 0;
};

// {"cd": number or null, "hd", "rm", "rf", "ri", "gce", "lce", "gce_faces", "lce_faces"}.
nlohmann::json scores_json(const Scores& s);
// The same with "count" and "cd_count".
nlohmann::json scores_json(const PsbScores& s);

}  // namespace cefm
