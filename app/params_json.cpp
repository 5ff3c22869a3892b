#include "app/params_json.h"

#include <nlohmann/json.hpp>

#include <stdexcept>

namespace cefm {
namespace {

using nlohmann::json;

// An enum member travels as its integer value (the comment at each use lists them).
template <typename Visitor, typename Enum>
void visit_enum(Visitor& v, const char* stage, const char* name, Enum& member) {
  int value = static_cast<int>(member);
  v(stage, name, value);
  member = static_cast<Enum>(value);
}

// One table drives both directions, so a member cannot be printed but not settable.
template <typename Visitor>
void visit_params(Params& p, Visitor&& v) {
  v("sdf", "rays", p.sdf.rays);
  v("sdf", "cone_angle_deg", p.sdf.cone_angle_deg);
  // 0 uniform in angle, 1 tangent disk (CGAL-like)
  visit_enum(v, "sdf", "cone_spacing", p.sdf.cone_spacing);
  // 0 face's first vertex, 1 world axes (CGAL)
  visit_enum(v, "sdf", "cone_frame", p.sdf.cone_frame);
  visit_enum(v, "sdf", "outliers", p.sdf.outliers);  // 0 median abs deviation, 1 std dev, 2 none
  v("sdf", "outlier_mad", p.sdf.outlier_mad);
  v("sdf", "outlier_stddev", p.sdf.outlier_stddev);
  v("sdf", "inverse_angle_weights", p.sdf.inverse_angle_weights);
  v("sdf", "weight_angle_floor_deg", p.sdf.weight_angle_floor_deg);
  v("sdf", "normalize_alpha", p.sdf.normalize_alpha);
  v("sdf", "smoothing_rings", p.sdf.smoothing_rings);
  v("sdf", "smoothing_range_sigma", p.sdf.smoothing_range_sigma);
  v("sdf", "smoothing_spatial_sigma", p.sdf.smoothing_spatial_sigma);
  v("sdf", "morton_order", p.sdf.morton_order);
  v("sdf", "self_hit_offset", p.sdf.self_hit_offset);
  v("gmm", "clusters", p.gmm.clusters);
  v("gmm", "auto_min_clusters", p.gmm.auto_min_clusters);
  v("gmm", "auto_max_clusters", p.gmm.auto_max_clusters);
  v("gmm", "max_iterations", p.gmm.max_iterations);
  v("gmm", "tolerance", p.gmm.tolerance);
  v("gmm", "variance_floor", p.gmm.variance_floor);
  v("gmm", "seed", p.gmm.seed);
  v("gmm", "histogram_bins", p.gmm.histogram_bins);
  visit_enum(v, "gmm", "init", p.gmm.init);  // 0 k-means++, 1 quantiles
  v("graph_cut", "lambda", p.graph_cut.lambda);
  v("graph_cut", "mu", p.graph_cut.mu);
  v("graph_cut", "eps", p.graph_cut.eps);
  v("graph_cut", "convex_edge_factor", p.graph_cut.convex_edge_factor);
  v("graph_cut", "normalize_edge_lengths", p.graph_cut.normalize_edge_lengths);
  v("graph_cut", "max_cycles", p.graph_cut.max_cycles);
  v("parts", "min_faces", p.parts.min_faces);
  v("parts", "min_area_fraction", p.parts.min_area_fraction);
  v("convexity", "threshold", p.convexity.threshold);
  v("convexity", "degenerate_hull_ratio", p.convexity.degenerate_hull_ratio);
  v("local_depth", "rings", p.local_depth.rings);
  v("split", "samples", p.split.samples);
  v("split", "top_pairs", p.split.top_pairs);
  v("split", "clamp_negative_depth", p.split.clamp_negative_depth);
  v("split", "mu", p.split.mu);
  v("split", "eps", p.split.eps);
  v("split", "normalize_edge_lengths", p.split.normalize_edge_lengths);
  v("split", "max_cycles", p.split.max_cycles);
  // 0 plane wave, 1 point source
  visit_enum(v, "split", "geodesic_update", p.split.geodesic_update);
  v("iteration", "max_depth", p.iteration.max_depth);
  v("iteration", "min_part_faces", p.iteration.min_part_faces);
  v("iteration", "min_part_area_fraction", p.iteration.min_part_area_fraction);
  v("merge", "enabled", p.merge.enabled);
  // 0 concave fraction, 1 local depth, 2 signed angle
  visit_enum(v, "merge", "criterion", p.merge.criterion);
  v("merge", "concave_angle_deg", p.merge.concave_angle_deg);
  v("merge", "max_concave_fraction", p.merge.max_concave_fraction);
  // 0 angle, 1 curvature (resolution-independent)
  visit_enum(v, "merge", "concave_test", p.merge.concave_test);
  v("merge", "concave_curvature", p.merge.concave_curvature);
  v("merge", "sharp_concave_deg", p.merge.sharp_concave_deg);
  v("merge", "max_local_depth", p.merge.max_local_depth);
  v("merge", "max_signed_angle_deg", p.merge.max_signed_angle_deg);
  v("merge", "require_convex_union", p.merge.require_convex_union);
  v("merge", "small_area_fraction", p.merge.small_area_fraction);
  v("repair", "weld_tolerance", p.repair.weld_tolerance);
}

}  // namespace

std::string params_to_json(const Params& params, int indent) {
  Params copy = params;
  json j = json::object();
  visit_params(copy, [&](const char* stage, const char* name, auto& value) {
    j[stage][name] = value;
  });
  return j.dump(indent);
}

void apply_param_override(Params& params, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
    throw std::invalid_argument("parameter override '" + assignment +
                                "' is not of the form stage.name=value");
  }
  const std::string stage = assignment.substr(0, dot);
  const std::string name = assignment.substr(dot + 1, eq - dot - 1);
  const std::string text = assignment.substr(eq + 1);
  bool found = false;
  visit_params(params, [&](const char* s, const char* n, auto& value) {
    if (found || stage != s || name != n) return;
    found = true;
    json parsed;
    try {
      parsed = json::parse(text);
    } catch (const json::exception&) {
      throw std::invalid_argument("parameter " + stage + "." + name + ": cannot parse '" + text +
                                  "'");
    }
    using T = std::decay_t<decltype(value)>;
    const bool ok = std::is_same_v<T, bool> ? parsed.is_boolean()
                    : std::is_floating_point_v<T> ? parsed.is_number()
                                                  : parsed.is_number_integer();
    if (!ok) {
      throw std::invalid_argument("parameter " + stage + "." + name + ": '" + text +
                                  "' has the wrong type");
    }
    value = parsed.get<T>();
  });
  if (!found) throw std::invalid_argument("unknown parameter '" + stage + "." + name + "'");
}

}  // namespace cefm
