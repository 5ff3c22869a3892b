// The parameter struct by name: `--print-params`, `--param stage.name=value`, the JSON record.
#include <cefm/error.h>
#include <cefm/params.h>

#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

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
  visit_params(copy,
               [&](const char* stage, const char* name, auto& value) { j[stage][name] = value; });
  return j.dump(indent);
}

void set_param(Params& params, const std::string& name, const std::string& value) {
  const auto dot = name.find('.');
  const std::string stage = dot == std::string::npos ? std::string() : name.substr(0, dot);
  const std::string member = dot == std::string::npos ? name : name.substr(dot + 1);
  auto usage = [](const std::string& message) { return Error(Error::Kind::kUsage, message); };
  bool found = false;
  visit_params(params, [&](const char* s, const char* n, auto& target) {
    if (found || stage != s || member != n) return;
    found = true;
    json parsed;
    try {
      parsed = json::parse(value);
    } catch (const json::exception&) {
      throw usage("parameter " + name + ": cannot parse '" + value + "'");
    }
    using T = std::decay_t<decltype(target)>;
    const bool ok = std::is_same_v<T, bool>       ? parsed.is_boolean()
                    : std::is_floating_point_v<T> ? parsed.is_number()
                                                  : parsed.is_number_integer();
    if (!ok) throw usage("parameter " + name + ": '" + value + "' has the wrong type");
    target = parsed.get<T>();
  });
  if (!found) throw usage("unknown parameter '" + name + "'");
}

void set_param(Params& params, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
    throw Error(Error::Kind::kUsage,
                "parameter override '" + assignment + "' is not of the form stage.name=value");
  }
  set_param(params, assignment.substr(0, eq), assignment.substr(eq + 1));
}

std::vector<std::string> param_names() {
  Params p;
  std::vector<std::string> names;
  visit_params(p, [&](const char* stage, const char* name, auto&) {
    names.push_back(std::string(stage) + "." + name);
  });
  return names;
}

}  // namespace cefm
