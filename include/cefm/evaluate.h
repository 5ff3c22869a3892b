// Scoring a segmentation against references with the Princeton Segmentation Benchmark's
// metrics (Chen, Golovinskiy, Funkhouser, "A Benchmark for 3D Mesh Segmentation", SIGGRAPH
// 2009), computed as the benchmark's released evaluator computes them (reproduced to 1e-6).
//
// Labels are one integer per triangle of the mesh (any values; equal values form one
// segment), as the benchmark's `.seg` files hold them for its triangle meshes.
#pragma once

#include <cefm/error.h>
#include <cefm/mesh.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cefm {

// All lower-is-better and 0 for identical labellings. `labels` is the segmentation judged,
// the reference a human one.
struct Scores {
  // Cut discrepancy: mean geodesic distance between the two sides' cut boundaries, over the
  // mesh's average radius. Empty when either side has no cut (the evaluator's "NA").
  std::optional<double> cd;
  double hd = 0.0;              // Hamming distance (rm + rf) / 2, area weighted
  double rm = 0.0;              // missing rate
  double rf = 0.0;              // false-alarm rate
  double ri = 0.0;              // 1 - Rand index (what the benchmark reports as "Rand Index")
  double gce = 0.0, lce = 0.0;  // consistency errors by area (the paper's tables)
  double gce_faces = 0.0, lce_faces = 0.0;  // the same by face counts
};

struct Evaluation {
  std::vector<Scores> references;  // one per reference, in order
  // Means over the references, as the benchmark averages a model's comparisons: the cut
  // discrepancy over those that have one (empty when none has).
  Scores mean;
};

// Throws cefm::Error (kInvalidInput) when a labelling's length is not the triangle count or
// there is no reference.
Evaluation evaluate(const Mesh& mesh, const std::vector<int32_t>& labels,
                    const std::vector<std::vector<int32_t>>& references);
Scores evaluate(const Mesh& mesh, const std::vector<int32_t>& labels,
                const std::vector<int32_t>& reference);

// {"cd": number or null, "hd", "rm", "rf", "ri", "gce", "lce", "gce_faces", "lce_faces"}.
std::string to_json(const Scores& scores, int indent = 2);

}  // namespace cefm
