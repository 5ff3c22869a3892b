// cefm::evaluate: the PSB metrics (eval/metrics.h) against references, and their mean.
#include <cefm/evaluate.h>

#include <nlohmann/json.hpp>

#include "api/mesh_data.h"
#include "eval/metrics.h"
#include "eval/score_mean.h"

namespace cefm {
namespace {

void check_length(const Mesh& mesh, const std::vector<int32_t>& labels, const char* what) {
  if (labels.size() != static_cast<size_t>(mesh.num_triangles())) {
    throw Error(Error::Kind::kInvalidInput,
                mesh.name() + ": " + what + " has " + std::to_string(labels.size()) +
                    " labels for " + std::to_string(mesh.num_triangles()) + " triangles");
  }
}

}  // namespace

Evaluation evaluate(const Mesh& mesh, const std::vector<int32_t>& labels,
                    const std::vector<std::vector<int32_t>>& references) {
  if (references.empty()) {
    throw Error(Error::Kind::kInvalidInput, mesh.name() + ": no reference segmentation");
  }
  check_length(mesh, labels, "the segmentation");
  for (const std::vector<int32_t>& r : references) check_length(mesh, r, "a reference");
  const SegmentationEvaluator evaluator(detail::geometry(mesh));
  const SegmentationEvaluator::Prepared seg = evaluator.prepare(labels);
  Evaluation out;
  ScoreMean mean;
  for (const std::vector<int32_t>& r : references) {
    out.references.push_back(evaluator.compare(seg, evaluator.prepare(r)));
    mean.add(out.references.back());
  }
  out.mean = mean.scores();
  return out;
}

Scores evaluate(const Mesh& mesh, const std::vector<int32_t>& labels,
                const std::vector<int32_t>& reference) {
  return evaluate(mesh, labels, std::vector<std::vector<int32_t>>{reference}).references.front();
}

std::string to_json(const Scores& s, int indent) { return scores_json(s).dump(indent); }

}  // namespace cefm
