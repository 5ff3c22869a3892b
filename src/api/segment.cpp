// cefm::segment and cefm::sdf: the method's steps (method/steps.h) on one mesh.
#include <cefm/segment.h>
#include <cefm/version.h>
#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>

#include "api/mesh_data.h"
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
  return steps::guarded(mesh.name(), [&] {
    steps::MeshState state(detail::step_input(mesh), params, options);
    return with_threads(options.threads, [&] {
      steps::prepare(state);
      steps::shape_diameter(state);
      return steps::sdf_values(state);
    });
  });
}

std::string to_json(const Segmentation& s, int indent) {
  using nlohmann::json;
  json j;
  j["input"] = s.input;
  j["faces"] = s.faces;
  j["triangles"] = s.triangles;
  j["stage"] = stage_name(s.stage);
  j["clusters"] = s.clusters;
  j["initial_parts"] = s.initial_parts;
  j["parts"] = s.num_parts;
  j["seconds"] = {{"total", s.seconds.total},
                  {"topology", s.seconds.topology},
                  {"sdf", s.seconds.sdf},
                  {"gmm", s.seconds.gmm},
                  {"graph_cut", s.seconds.graph_cut},
                  {"parts", s.seconds.parts},
                  {"heuristic", s.seconds.heuristic}};
  json parts = json::array();
  for (size_t i = 0; i < s.parts.size(); ++i) {
    const PartInfo& p = s.parts[i];
    parts.push_back({{"label", i},
                     {"faces", p.faces},
                     {"area", p.area},
                     {"convexity", p.convexity},
                     {"depth", p.depth}});
  }
  j["part_list"] = parts;
  j["warnings"] = s.warnings;
  j["parameters"] = json::parse(params_to_json(s.params));
  return j.dump(indent);
}

}  // namespace cefm
