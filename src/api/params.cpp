// The parameter struct by name: `--print-params`, `--param stage.name=value`, the JSON record,
// and the range of values each parameter takes.
#include <cefm/error.h>
#include <cefm/params.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

namespace cefm {
namespace {

using nlohmann::json;

constexpr int kIntMax = std::numeric_limits<int>::max();

// The values one parameter takes: from lo to hi, each end included unless marked open
// (floating point only). An enum's are its integer values 0..n-1, `names` saying what each
// means. Every floating-point value must be finite, whatever its range.
template <typename T>
struct Range {
  T lo, hi;
  bool lo_open = false, hi_open = false;
  const char* names = nullptr;
};

template <typename T>
Range<T> closed(T lo, T hi) {
  return {lo, hi};
}
// (lo, hi]
Range<double> above(double lo, double hi) { return {lo, hi, true, false}; }
// (lo, hi)
Range<double> between(double lo, double hi) { return {lo, hi, true, true}; }
const Range<bool> kBool{false, true};
const Range<uint64_t> kAnyUint64{0, std::numeric_limits<uint64_t>::max()};

// An enum member travels as its integer value, one of `names` ("0 a, 1 b, ...", n entries).
template <typename Visitor, typename Enum>
void visit_enum(Visitor& v, const char* stage, const char* name, Enum& member, int n,
                const char* names) {
  int value = static_cast<int>(member);
  v(stage, name, value, Range<int>{0, n - 1, false, false, names});
  member = static_cast<Enum>(value);
}

// One table drives every direction (print, set, validate), so a member cannot be printed but
// not settable, nor settable without its range. Ranges: what the method is defined for
// (angles, fractions, a positive epsilon inside a logarithm), capped where a larger value
// only costs time (ray and ring counts) or could overflow the cut's weights.
template <typename Visitor>
void visit_params(Params& p, Visitor&& v) {
  v("sdf", "rays", p.sdf.rays, closed(1, 1024));
  v("sdf", "cone_angle_deg", p.sdf.cone_angle_deg, between(0.0, 180.0));
  visit_enum(v, "sdf", "cone_spacing", p.sdf.cone_spacing, 2,
             "0 (uniform in angle), 1 (tangent disk, CGAL-like)");
  visit_enum(v, "sdf", "cone_frame", p.sdf.cone_frame, 3,
             "0 (the face's first vertex), 1 (world axes, CGAL), 2 (its farthest corner)");
  v("sdf", "cone_phase_deg", p.sdf.cone_phase_deg, closed(0.0, 360.0));
  v("sdf", "smoothed_axis", p.sdf.smoothed_axis, kBool);
  visit_enum(v, "sdf", "outliers", p.sdf.outliers, 3,
             "0 (median absolute deviation), 1 (standard deviation), 2 (none)");
  v("sdf", "outlier_mad", p.sdf.outlier_mad, closed(0.0, 1e6));
  v("sdf", "outlier_stddev", p.sdf.outlier_stddev, closed(0.0, 1e6));
  v("sdf", "inverse_angle_weights", p.sdf.inverse_angle_weights, kBool);
  v("sdf", "weight_angle_floor_deg", p.sdf.weight_angle_floor_deg, closed(0.0, 90.0));
  // Below 1e-6 the normalisation log(1 + alpha x) / log(1 + alpha) loses its precision.
  v("sdf", "normalize_alpha", p.sdf.normalize_alpha, closed(1e-6, 1e6));
  v("sdf", "smoothing_rings", p.sdf.smoothing_rings, closed(0, 10));
  v("sdf", "smoothing_radius", p.sdf.smoothing_radius, closed(0.0, 1.0));
  v("sdf", "smoothing_range_sigma", p.sdf.smoothing_range_sigma, above(0.0, 1e6));
  v("sdf", "smoothing_spatial_sigma", p.sdf.smoothing_spatial_sigma, above(0.0, 1e6));
  v("sdf", "max_casting_faces", p.sdf.max_casting_faces, closed(0, kIntMax));
  v("sdf", "morton_order", p.sdf.morton_order, kBool);
  // A start beyond 1% of the diagonal loses real hits on thin parts.
  v("sdf", "self_hit_offset", p.sdf.self_hit_offset, closed(0.0, 0.01));
  v("gmm", "clusters", p.gmm.clusters, closed(0, 16));  // 0: by BIC
  v("gmm", "auto_min_clusters", p.gmm.auto_min_clusters, closed(1, 16));
  v("gmm", "auto_max_clusters", p.gmm.auto_max_clusters, closed(1, 16));  // >= the min
  v("gmm", "max_iterations", p.gmm.max_iterations, closed(1, 100000));
  v("gmm", "tolerance", p.gmm.tolerance, closed(0.0, 1.0));
  // The normalised SDF lies in [0, 1], so no variance exceeds 1/4.
  v("gmm", "variance_floor", p.gmm.variance_floor, above(0.0, 1.0));
  v("gmm", "seed", p.gmm.seed, kAnyUint64);
  v("gmm", "histogram_bins", p.gmm.histogram_bins, closed(0, 1 << 24));  // 0: every value
  visit_enum(v, "gmm", "init", p.gmm.init, 2, "0 (k-means++), 1 (quantiles)");
  v("graph_cut", "lambda", p.graph_cut.lambda, closed(0.0, 1e6));
  v("graph_cut", "mu", p.graph_cut.mu, closed(0.0, 1e6));
  // Inside -log(x + eps) of Eqs. 2-4, x in [0, 1]: up to 1 every edge weight stays positive.
  v("graph_cut", "eps", p.graph_cut.eps, above(0.0, 1.0));
  v("graph_cut", "convex_edge_factor", p.graph_cut.convex_edge_factor, closed(0.0, 1e6));
  v("graph_cut", "normalize_edge_lengths", p.graph_cut.normalize_edge_lengths, kBool);
  v("graph_cut", "max_cycles", p.graph_cut.max_cycles, closed(0, 10000));
  v("parts", "min_faces", p.parts.min_faces, closed(0, kIntMax));
  v("parts", "min_area_fraction", p.parts.min_area_fraction, closed(0.0, 1.0));
  v("convexity", "threshold", p.convexity.threshold, closed(0.0, 1.0));  // C(P) is in [0, 1]
  v("convexity", "degenerate_hull_ratio", p.convexity.degenerate_hull_ratio, closed(0.0, 1.0));
  v("local_depth", "rings", p.local_depth.rings, closed(0, 10));
  v("local_depth", "radius", p.local_depth.radius, closed(0.0, 1.0));
  v("local_depth", "hub_valence", p.local_depth.hub_valence, closed(1, kIntMax));
  v("split", "samples", p.split.samples, closed(2, 1000));
  v("split", "top_pairs", p.split.top_pairs, closed(1, 1000000));
  v("split", "clamp_negative_depth", p.split.clamp_negative_depth, kBool);
  v("split", "mu", p.split.mu, closed(0.0, 1e6));
  v("split", "eps", p.split.eps, above(0.0, 1.0));
  v("split", "normalize_edge_lengths", p.split.normalize_edge_lengths, kBool);
  v("split", "max_cycles", p.split.max_cycles, closed(0, 10000));
  visit_enum(v, "split", "geodesic_update", p.split.geodesic_update, 2,
             "0 (plane wave), 1 (point source)");
  v("iteration", "max_depth", p.iteration.max_depth, closed(0, 64));
  v("iteration", "min_part_faces", p.iteration.min_part_faces, closed(1, kIntMax));
  v("iteration", "min_part_area_fraction", p.iteration.min_part_area_fraction, closed(0.0, 1.0));
  v("concavity", "radius", p.concavity.radius, closed(0.0, 1.0));
  v("concavity", "range_deg", p.concavity.range_deg, above(0.0, 180.0));
  v("concavity", "iterations", p.concavity.iterations, closed(0, 100));
  v("concavity", "noise_angle_deg", p.concavity.noise_angle_deg, closed(0.0, 180.0));
  v("concavity", "fine_disk_faces", p.concavity.fine_disk_faces, closed(0, 1000000));
  v("crease", "enabled", p.crease.enabled, kBool);
  v("crease", "angle_deg", p.crease.angle_deg, closed(0.0, 180.0));
  v("crease", "weak_angle_deg", p.crease.weak_angle_deg, closed(0.0, 180.0));
  v("crease", "weak_angle_at_scale_deg", p.crease.weak_angle_at_scale_deg, closed(0.0, 180.0));
  v("crease", "min_region_fraction", p.crease.min_region_fraction, closed(0.0, 1.0));
  v("crease", "min_piece_fraction", p.crease.min_piece_fraction, closed(0.0, 1.0));
  v("refine", "enabled", p.refine.enabled, kBool);
  v("refine", "band_rings", p.refine.band_rings, closed(0, 64));
  v("refine", "band_width", p.refine.band_width, above(0.0, 1.0));
  v("refine", "convex_eta", p.refine.convex_eta, closed(0.0, 1e6));
  v("refine", "max_cycles", p.refine.max_cycles, closed(1, 10000));
  v("refine", "min_piece_area_fraction", p.refine.min_piece_area_fraction, closed(0.0, 1.0));
  v("merge", "enabled", p.merge.enabled, kBool);
  visit_enum(v, "merge", "criterion", p.merge.criterion, 3,
             "0 (concave fraction), 1 (local depth), 2 (signed angle)");
  v("merge", "concave_angle_deg", p.merge.concave_angle_deg, closed(0.0, 180.0));
  v("merge", "max_concave_fraction", p.merge.max_concave_fraction, closed(0.0, 1.0));
  v("merge", "max_concave_fraction_at_scale", p.merge.max_concave_fraction_at_scale,
    closed(0.0, 1.0));
  visit_enum(v, "merge", "concave_test", p.merge.concave_test, 2,
             "0 (angle), 1 (curvature, resolution-independent)");
  v("merge", "concave_curvature", p.merge.concave_curvature, closed(0.0, 1e6));
  v("merge", "concave_curvature_at_scale", p.merge.concave_curvature_at_scale, closed(0.0, 1e6));
  v("merge", "sharp_concave_deg", p.merge.sharp_concave_deg, closed(0.0, 180.0));
  v("merge", "max_local_depth", p.merge.max_local_depth, closed(-1e6, 1e6));
  v("merge", "max_signed_angle_deg", p.merge.max_signed_angle_deg, closed(-180.0, 180.0));
  v("merge", "require_convex_union", p.merge.require_convex_union, kBool);
  v("merge", "small_area_fraction", p.merge.small_area_fraction, closed(0.0, 1.0));
  // 0: unset (the threshold's cut).
  v("merge", "parts", p.merge.parts, closed(0, kIntMax));
  v("merge", "min_parts", p.merge.min_parts, closed(0, kIntMax));
  v("merge", "max_parts", p.merge.max_parts, closed(0, kIntMax));
  v("merge", "patch_exponent", p.merge.patch_exponent, closed(0.0, 8.0));
  v("merge", "patch_reference", p.merge.patch_reference, above(0.0, 1e3));
  v("narrowing", "enabled", p.narrowing.enabled, kBool);
  v("narrowing", "band_fraction", p.narrowing.band_fraction, above(0.0, 0.5));
  v("narrowing", "jump", p.narrowing.jump, closed(1.0, 1e3));
  v("narrowing", "window", p.narrowing.window, above(0.0, 100.0));
  v("narrowing", "thickness_jump", p.narrowing.thickness_jump, closed(0.0, 1e3));
  v("narrowing", "flat_section", p.narrowing.flat_section, closed(0.0, 1e3));
  v("narrowing", "max_protrusion", p.narrowing.max_protrusion, above(0.0, 1e3));
  v("narrowing", "min_area_fraction", p.narrowing.min_area_fraction, closed(0.0, 0.5));
  v("narrowing", "max_cuts", p.narrowing.max_cuts, closed(0, 1000));
  v("objects", "enabled", p.objects.enabled, kBool);
  v("objects", "touch_distance", p.objects.touch_distance, closed(0.0, 0.01));
  v("objects", "min_area_fraction", p.objects.min_area_fraction, closed(0.0, 1.0));
  v("lod", "enabled", p.lod.enabled, kBool);
  // Past 5% of the object's size a stand-in loses the parts themselves.
  v("lod", "fine_edge", p.lod.fine_edge, closed(0.0, 0.05));
  v("lod", "edge_length", p.lod.edge_length, closed(0.0, 0.05));
  v("lod", "at_scale", p.lod.at_scale, kBool);
  // A weld beyond 1% of the diagonal joins features, not seams.
  v("repair", "weld_tolerance", p.repair.weld_tolerance, closed(0.0, 0.01));
}

// Shortest text that reads back as the same number.
template <typename T>
std::string number_text(T x) {
  if constexpr (std::is_same_v<T, bool>) {
    return x ? "true" : "false";
  } else {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, x);
    return std::string(buf, r.ptr);
  }
}

// "from 1 to 1024", "greater than 0 and at most 1", "one of 0 (...), 1 (...)".
template <typename T>
std::string range_text(const Range<T>& r) {
  if (r.names != nullptr) return std::string("one of ") + r.names;
  if constexpr (std::is_same_v<T, bool>) {
    return "true or false";
  } else {
    const std::string lo = number_text(r.lo), hi = number_text(r.hi);
    if (!r.lo_open && !r.hi_open) return "from " + lo + " to " + hi;
    return (r.lo_open ? "greater than " : "at least ") + lo + " and " +
           (r.hi_open ? "less than " : "at most ") + hi;
  }
}

template <typename T>
bool in_range(const Range<T>& r, T x) {
  if constexpr (std::is_floating_point_v<T>) {
    // Subnormal values are out: threads that flush them to zero (Embree's, and the task
    // arenas they leave behind) would read them as 0.
    if (!std::isfinite(x) || std::fpclassify(x) == FP_SUBNORMAL) return false;
    return (r.lo_open ? x > r.lo : x >= r.lo) && (r.hi_open ? x < r.hi : x <= r.hi);
  } else {
    return x >= r.lo && x <= r.hi;
  }
}

Error out_of_range(const std::string& name, const std::string& value, const std::string& range) {
  return Error(Error::Kind::kUsage,
               "parameter " + name + ": " + value + " is out of range (valid: " + range + ")");
}

// The value of `parsed` as a T when it is one and within `r`; throws Error (kUsage) naming
// the parameter otherwise.
template <typename T>
T checked_value(const json& parsed, const Range<T>& r, const std::string& name,
                const std::string& text) {
  auto usage = [&](const std::string& what) {
    return Error(Error::Kind::kUsage, "parameter " + name + ": '" + text + "' " + what);
  };
  if constexpr (std::is_same_v<T, bool>) {
    if (!parsed.is_boolean()) throw usage("has the wrong type (true or false)");
    return parsed.get<bool>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!parsed.is_number()) throw usage("has the wrong type (a number)");
    const T x = parsed.get<T>();
    if (!in_range(r, x)) throw out_of_range(name, text, range_text(r));
    return x;
  } else {
    if (!parsed.is_number_integer()) throw usage("has the wrong type (an integer)");
    // Compared before narrowing, as the widest integer of the value's sign.
    bool inside = false;
    if constexpr (std::is_unsigned_v<T>) {
      if (parsed.is_number_unsigned()) {
        const uint64_t u = parsed.get<uint64_t>();
        inside = u >= r.lo && u <= r.hi;
      }
    } else if (parsed.is_number_unsigned()) {
      const uint64_t u = parsed.get<uint64_t>();
      inside = r.hi >= 0 && u <= static_cast<uint64_t>(r.hi) &&
               (r.lo <= 0 || u >= static_cast<uint64_t>(r.lo));
    } else {
      const int64_t i = parsed.get<int64_t>();
      inside = i >= r.lo && i <= r.hi;
    }
    if (!inside) throw out_of_range(name, text, range_text(r));
    return parsed.get<T>();
  }
}

}  // namespace

std::string params_to_json(const Params& params, int indent) {
  Params copy = params;
  json j = json::object();
  visit_params(copy, [&](const char* stage, const char* name, auto& value, const auto&) {
    j[stage][name] = value;
  });
  return j.dump(indent);
}

void set_param(Params& params, const std::string& name, const std::string& value) {
  const auto dot = name.find('.');
  const std::string stage = dot == std::string::npos ? std::string() : name.substr(0, dot);
  const std::string member = dot == std::string::npos ? name : name.substr(dot + 1);
  bool found = false;
  visit_params(params, [&](const char* s, const char* n, auto& target, const auto& range) {
    if (found || stage != s || member != n) return;
    found = true;
    json parsed;
    try {
      parsed = json::parse(value);
    } catch (const json::exception&) {
      throw Error(Error::Kind::kUsage, "parameter " + name + ": cannot parse '" + value + "'");
    }
    target = checked_value(parsed, range, name, value);
  });
  if (!found) throw Error(Error::Kind::kUsage, "unknown parameter '" + name + "'");
}

void validate(const Params& params) {
  Params copy = params;
  visit_params(copy, [&](const char* stage, const char* name, auto& value, const auto& range) {
    if (!in_range(range, value)) {
      throw out_of_range(std::string(stage) + "." + name, number_text(value), range_text(range));
    }
  });
  if (params.gmm.auto_min_clusters > params.gmm.auto_max_clusters) {
    throw Error(Error::Kind::kUsage, "parameters gmm.auto_min_clusters (" +
                                         std::to_string(params.gmm.auto_min_clusters) +
                                         ") and gmm.auto_max_clusters (" +
                                         std::to_string(params.gmm.auto_max_clusters) +
                                         "): the minimum exceeds the maximum");
  }
  const MergeParams& m = params.merge;
  if (m.min_parts > 0 && m.max_parts > 0 && m.min_parts > m.max_parts) {
    throw Error(Error::Kind::kUsage, "parameters merge.min_parts (" + std::to_string(m.min_parts) +
                                         ") and merge.max_parts (" +
                                         std::to_string(m.max_parts) +
                                         "): the minimum exceeds the maximum");
  }
  if (m.parts > 0 && (m.min_parts > 0 || m.max_parts > 0)) {
    throw Error(Error::Kind::kUsage,
                "parameter merge.parts (" + std::to_string(m.parts) +
                    ") cannot be combined with merge.min_parts or merge.max_parts");
  }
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
  visit_params(p, [&](const char* stage, const char* name, auto&, const auto&) {
    names.push_back(std::string(stage) + "." + name);
  });
  return names;
}

}  // namespace cefm
