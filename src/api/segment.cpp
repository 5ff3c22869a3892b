// cefm::segment and cefm::sdf: the method's steps (method/steps.h) on one mesh.
#include <cefm/segment.h>
#include <cefm/version.h>
#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "api/mesh_data.h"
#include "method/merge.h"
#include "method/steps.h"

namespace cefm {
namespace {

// Runs `body` in an arena of `threads` workers, or in the caller's when threads == 0.
template <typename Body>
auto with_threads(int threads, Body&& body) -> decltype(body()) {
  if (threads <= 0) return body();
  tbb::task_arena arena(threads);
  return arena.execute(body);
}

const char* stage_name(Stage stage) { return stage == Stage::kFull ? "full" : "initial"; }

}  // namespace

const char* version() { return CEFM_VERSION_STRING; }

Segmentation segment(const Mesh& mesh) { return segment(mesh, Params{}, SegmentOptions{}); }

Segmentation segment(const Mesh& mesh, const Params& params, const SegmentOptions& options) {
  validate(params);
  return steps::guarded(mesh.name(), [&] {
    steps::MeshState state(detail::step_input(mesh), params, options);
    return with_threads(options.threads, [&] { return steps::run(state); });
  });
}

SdfValues sdf(const Mesh& mesh, const Params& params, const SegmentOptions& options) {
  validate(params);
  // The SDF of the mesh's own faces, never of a coarse stand-in (LodParams).
  Params own = params;
  own.lod.enabled = false;
  return steps::guarded(mesh.name(), [&] {
    steps::MeshState state(detail::step_input(mesh), own, options);
    return with_threads(options.threads, [&] {
      steps::prepare(state);
      for (auto& object : state.objects) {
        steps::object_prepare(state, *object);
        steps::shape_diameter(state, *object);
      }
      return steps::sdf_values(state);
    });
  });
}

std::vector<int32_t> triangle_labels_at(const Segmentation& s, int32_t parts) {
  if (parts < 1) {
    throw Error(Error::Kind::kUsage,
                "labels_at: parts must be at least 1 (got " + std::to_string(parts) + ")");
  }
  const int32_t n = s.premerge_parts;
  const int32_t fewest = n - static_cast<int32_t>(s.merges.size());
  const int32_t want = std::max(fewest, std::min(parts, n));
  std::vector<MergeStep> steps;
  steps.reserve(s.merges.size());
  for (const Merge& m : s.merges) steps.push_back({m.a, m.b, m.score, MergeStep::Kind::kBoundary, m.parts});
  for (int32_t l : s.premerge_triangle_labels) {
    if (l < 0 || l >= n) {
      throw Error(Error::Kind::kUsage, "labels_at: a pre-merge label is out of range");
    }
  }
  std::vector<int32_t> group;
  try {
    group = cut_groups(steps, n - want, n);
  } catch (const std::invalid_argument& e) {
    throw Error(Error::Kind::kUsage, std::string("labels_at: ") + e.what());
  }
  // A part's name is its smallest pre-merge label, and those are in order of smallest
  // triangle, so the names' order is the parts' order.
  std::vector<int32_t> number(static_cast<size_t>(n), -1);
  int32_t next = 0;
  for (int32_t l = 0; l < n; ++l) {
    if (group[static_cast<size_t>(l)] == l) number[static_cast<size_t>(l)] = next++;
  }
  std::vector<int32_t> out(s.premerge_triangle_labels.size());
  for (size_t t = 0; t < out.size(); ++t) {
    out[t] = number[static_cast<size_t>(group[static_cast<size_t>(s.premerge_triangle_labels[t])])];
  }
  return out;
}

std::vector<int32_t> labels_at(const Segmentation& s, int32_t parts) {
  std::vector<int32_t> t = triangle_labels_at(s, parts);
  if (s.triangle_faces.empty()) return t;
  return steps::face_labels(s.triangle_faces, s.faces, t);
}

std::string to_json(const Segmentation& s, int indent) {
  using nlohmann::json;
  json j;
  j["input"] = s.input;
  j["faces"] = s.faces;
  j["triangles"] = s.triangles;
  j["stage"] = stage_name(s.stage);
  j["objects"] = s.objects;
  j["objects_at_scale"] = s.objects_at_scale;
  j["clusters"] = s.clusters;
  j["initial_parts"] = s.initial_parts;
  j["rays"] = s.rays;
  j["parts"] = s.num_parts;
  json seconds = json::object();
  for_each_field(s.seconds, [&](const char* name, double v) { seconds[name] = v; });
  j["seconds"] = std::move(seconds);
  json parts = json::array();
  for (size_t i = 0; i < s.parts.size(); ++i) {
    json part = {{"label", i}};
    for_each_field(s.parts[i], [&](const char* name, const auto& v) { part[name] = v; });
    parts.push_back(std::move(part));
  }
  j["part_list"] = parts;
  j["warnings"] = s.warnings;
  j["parameters"] = json::parse(params_to_json(s.params));
  j["premerge_parts"] = s.premerge_parts;
  j["threshold_merges"] = s.threshold_merges;
  j["merges_applied"] = s.heuristic.merges;
  json merges = json::array();
  for (const Merge& m : s.merges) {
    json step = {{"a", m.a},
                 {"b", m.b},
                 {"score", nullptr},
                 {"kind", m.kind == Merge::Kind::kBoundary ? "boundary" : "proximity"},
                 {"parts", m.parts}};
    if (std::isfinite(m.score)) step["score"] = m.score;
    merges.push_back(std::move(step));
  }
  j["merges"] = std::move(merges);
  return j.dump(indent);
}

}  // namespace cefm
