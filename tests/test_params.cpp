// Every parameter's range, as params.h's comments and the method define it (angles, fractions,
// a positive epsilon inside a logarithm, counts that start at 1), written out here on its
// own: set_param takes the values just inside each end and refuses those just outside with a
// usage error that names the parameter and gives its range; validate() checks the struct the
// same way; and segment() succeeds with each parameter at each end of its range, so no valid
// value ends in an internal error.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "api/mesh_data.h"
#include "testing/shapes.h"

namespace cefm {
namespace {

enum class Kind { kInt, kReal, kBool, kEnum, kSeed };

struct Bound {
  const char* name;
  Kind kind;
  double lo = 0, hi = 0;  // kEnum: 0 .. hi
  bool lo_open = false, hi_open = false;
};

constexpr double kIntMax = std::numeric_limits<int>::max();

Bound integer(const char* name, double lo, double hi) { return {name, Kind::kInt, lo, hi}; }
Bound real(const char* name, double lo, double hi, bool lo_open = false, bool hi_open = false) {
  return {name, Kind::kReal, lo, hi, lo_open, hi_open};
}
Bound boolean(const char* name) { return {name, Kind::kBool}; }
Bound choice(const char* name, int values) { return {name, Kind::kEnum, 0, values - 1.0}; }

const std::vector<Bound>& bounds() {
  static const std::vector<Bound> b = {
      integer("sdf.rays", 1, 1024),
      real("sdf.cone_angle_deg", 0, 180, true, true),
      choice("sdf.cone_spacing", 2),
      choice("sdf.cone_frame", 3),
      real("sdf.cone_phase_deg", 0, 360),
      boolean("sdf.smoothed_axis"),
      choice("sdf.outliers", 3),
      real("sdf.outlier_mad", 0, 1e6),
      real("sdf.outlier_stddev", 0, 1e6),
      boolean("sdf.inverse_angle_weights"),
      real("sdf.weight_angle_floor_deg", 0, 90),
      real("sdf.normalize_alpha", 1e-6, 1e6),
      integer("sdf.smoothing_rings", 0, 10),
      real("sdf.smoothing_radius", 0, 1),
      real("sdf.smoothing_range_sigma", 0, 1e6, true),
      real("sdf.smoothing_spatial_sigma", 0, 1e6, true),
      integer("sdf.max_casting_faces", 0, kIntMax),
      boolean("sdf.morton_order"),
      real("sdf.self_hit_offset", 0, 0.01),
      integer("gmm.clusters", 0, 16),
      integer("gmm.auto_min_clusters", 1, 16),  // and at most auto_max_clusters
      integer("gmm.auto_max_clusters", 1, 16),  // and at least auto_min_clusters
      integer("gmm.max_iterations", 1, 100000),
      real("gmm.tolerance", 0, 1),
      real("gmm.variance_floor", 0, 1, true),
      {"gmm.seed", Kind::kSeed},
      integer("gmm.histogram_bins", 0, 1 << 24),
      choice("gmm.init", 2),
      real("graph_cut.lambda", 0, 1e6),
      real("graph_cut.mu", 0, 1e6),
      real("graph_cut.eps", 0, 1, true),
      real("graph_cut.convex_edge_factor", 0, 1e6),
      boolean("graph_cut.normalize_edge_lengths"),
      integer("graph_cut.max_cycles", 0, 10000),
      integer("parts.min_faces", 0, kIntMax),
      real("parts.min_area_fraction", 0, 1),
      real("convexity.threshold", 0, 1),
      real("convexity.degenerate_hull_ratio", 0, 1),
      integer("local_depth.rings", 0, 10),
      real("local_depth.radius", 0, 1),
      integer("local_depth.hub_valence", 1, kIntMax),
      integer("split.samples", 2, 1000),
      integer("split.top_pairs", 1, 1000000),
      boolean("split.clamp_negative_depth"),
      real("split.mu", 0, 1e6),
      real("split.eps", 0, 1, true),
      boolean("split.normalize_edge_lengths"),
      integer("split.max_cycles", 0, 10000),
      choice("split.geodesic_update", 2),
      integer("iteration.max_depth", 0, 64),
      integer("iteration.min_part_faces", 1, kIntMax),
      real("iteration.min_part_area_fraction", 0, 1),
      real("concavity.radius", 0, 1),
      real("concavity.range_deg", 0, 180, true),
      integer("concavity.iterations", 0, 100),
      real("concavity.noise_angle_deg", 0, 180),
      integer("concavity.fine_disk_faces", 0, 1000000),
      boolean("crease.enabled"),
      real("crease.angle_deg", 0, 180),
      real("crease.weak_angle_deg", 0, 180),
      real("crease.weak_angle_at_scale_deg", 0, 180),
      real("crease.min_region_fraction", 0, 1),
      real("crease.min_piece_fraction", 0, 1),
      boolean("refine.enabled"),
      integer("refine.band_rings", 0, 64),
      real("refine.band_width", 0, 1, true),
      real("refine.convex_eta", 0, 1e6),
      integer("refine.max_cycles", 1, 10000),
      real("refine.min_piece_area_fraction", 0, 1),
      boolean("merge.enabled"),
      choice("merge.criterion", 3),
      real("merge.concave_angle_deg", 0, 180),
      real("merge.max_concave_fraction", 0, 1),
      real("merge.max_concave_fraction_at_scale", 0, 1),
      choice("merge.concave_test", 2),
      real("merge.concave_curvature", 0, 1e6),
      real("merge.concave_curvature_at_scale", 0, 1e6),
      real("merge.sharp_concave_deg", 0, 180),
      real("merge.max_local_depth", -1e6, 1e6),
      real("merge.max_signed_angle_deg", -180, 180),
      boolean("merge.require_convex_union"),
      real("merge.small_area_fraction", 0, 1),
      integer("merge.parts", 0, kIntMax),
      integer("merge.min_parts", 0, kIntMax),
      integer("merge.max_parts", 0, kIntMax),
      real("merge.patch_exponent", 0, 8),
      real("merge.patch_reference", 0, 1e3, true),
      boolean("narrowing.enabled"),
      real("narrowing.band_fraction", 0, 0.5, true),
      real("narrowing.jump", 1, 1e3),
      real("narrowing.window", 0, 100, true),
      real("narrowing.thickness_jump", 0, 1e3),
      real("narrowing.flat_section", 0, 1e3),
      real("narrowing.max_protrusion", 0, 1e3, true),
      real("narrowing.min_area_fraction", 0, 0.5),
      integer("narrowing.max_cuts", 0, 1000),
      real("repair.weld_tolerance", 0, 0.01),
      boolean("objects.enabled"),
      real("objects.touch_distance", 0, 0.01),
      real("objects.min_area_fraction", 0, 1),
      boolean("lod.enabled"),
      real("lod.fine_edge", 0, 0.05),
      real("lod.edge_length", 0, 0.05),
      boolean("lod.at_scale"),
  };
  return b;
}

// Shortest text that reads back as `x` (what the messages print too).
std::string text(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string integer_text(double x) { return std::to_string(static_cast<long long>(x)); }

// The smallest value above `lo` that a parameter may take: subnormals are out of every range.
double just_above(double lo, double hi) {
  const double next = std::nextafter(lo, hi);
  return lo == 0.0 ? std::max(next, std::numeric_limits<double>::min()) : next;
}

// The values just inside each end, and those just outside, as `--param` text.
std::vector<std::string> inside(const Bound& b) {
  switch (b.kind) {
    case Kind::kBool:
      return {"false", "true"};
    case Kind::kSeed:
      return {"0", "18446744073709551615"};
    case Kind::kInt:
    case Kind::kEnum:
      return {integer_text(b.lo), integer_text(b.hi)};
    case Kind::kReal:
      return {text(b.lo_open ? just_above(b.lo, b.hi) : b.lo),
              text(b.hi_open ? std::nextafter(b.hi, b.lo) : b.hi)};
  }
  return {};
}

std::vector<std::string> outside(const Bound& b) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  switch (b.kind) {
    case Kind::kBool:
      return {};  // every value of the type is valid (wrong types: BadTypes below)
    case Kind::kSeed:
      return {"-1"};
    case Kind::kInt:
    case Kind::kEnum:
      return {integer_text(b.lo - 1), integer_text(b.hi + 1)};
    case Kind::kReal:
      return {text(b.lo_open ? b.lo : std::nextafter(b.lo, -kInf)),
              text(b.hi_open ? b.hi : std::nextafter(b.hi, kInf))};
  }
  return {};
}

// The defaults, with the other end of the automatic cluster range moved out of the way of
// the one under test (the two must also keep min <= max).
Params base_for(const Bound& b) {
  Params p;
  if (std::string(b.name) == "gmm.auto_min_clusters") p.gmm.auto_max_clusters = 16;
  if (std::string(b.name) == "gmm.auto_max_clusters") p.gmm.auto_min_clusters = 1;
  return p;
}

TEST(ParamRanges, TheTableCoversEveryParameter) {
  std::set<std::string> table;
  for (const Bound& b : bounds()) EXPECT_TRUE(table.insert(b.name).second) << b.name;
  const std::vector<std::string> names = param_names();
  EXPECT_EQ(table, std::set<std::string>(names.begin(), names.end()));
  EXPECT_NO_THROW(validate(Params{}));  // the defaults are valid
}

TEST(ParamRanges, JustInsidePassesAndJustOutsideFailsNamingTheRange) {
  for (const Bound& b : bounds()) {
    for (const std::string& v : inside(b)) {
      SCOPED_TRACE(std::string(b.name) + "=" + v);
      Params p = base_for(b);
      ASSERT_NO_THROW(set_param(p, b.name, v));
      EXPECT_NO_THROW(validate(p));
    }
    for (const std::string& v : outside(b)) {
      SCOPED_TRACE(std::string(b.name) + "=" + v);
      Params p = base_for(b);
      const Params before = p;
      try {
        set_param(p, b.name, v);
        ADD_FAILURE() << "accepted";
      } catch (const Error& e) {
        EXPECT_EQ(e.kind(), Error::Kind::kUsage);
        const std::string m = e.what();
        EXPECT_NE(m.find(std::string("parameter ") + b.name + ": " + v + " is out of range"),
                  std::string::npos)
            << m;
        if (b.kind == Kind::kEnum) {
          EXPECT_NE(m.find("one of 0 ("), std::string::npos) << m;
          EXPECT_NE(m.find(integer_text(b.hi) + " ("), std::string::npos) << m;
        } else if (b.kind != Kind::kSeed) {
          const bool ints = b.kind == Kind::kInt;
          EXPECT_NE(m.find(ints ? integer_text(b.lo) : text(b.lo)), std::string::npos) << m;
          EXPECT_NE(m.find(ints ? integer_text(b.hi) : text(b.hi)), std::string::npos) << m;
        }
      }
      EXPECT_EQ(params_to_json(p), params_to_json(before)) << "a refused value was set";
    }
  }
}

TEST(ParamRanges, BadTypesAndNonNumbersAreUsageErrors) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"sdf.rays", "2.5"},
      {"sdf.rays", "true"},
      {"merge.enabled", "1"},
      {"sdf.cone_angle_deg", "x"},
      {"sdf.cone_angle_deg", "1e999"},
      {"gmm.seed", "1.5"},
      {"sdf.rays", "18446744073709551616"},
  };
  for (const auto& [name, value] : cases) {
    SCOPED_TRACE(name + "=" + value);
    Params p;
    try {
      set_param(p, name, value);
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kUsage);
      EXPECT_NE(std::string(e.what()).find("parameter " + name), std::string::npos) << e.what();
    }
  }
}

// validate() on values set directly in the struct, as a C++ or Python caller may.
TEST(ParamRanges, ValidateRefusesWhatSetParamWould) {
  auto expect_refused = [](const Params& p, const std::string& fragment) {
    try {
      validate(p);
      ADD_FAILURE() << "validate accepted " << fragment;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kUsage);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  Params p;
  p.sdf.rays = 0;
  expect_refused(p, "parameter sdf.rays: 0 is out of range (valid: from 1 to 1024)");
  p = Params{};
  p.gmm.clusters = -4;
  expect_refused(p, "parameter gmm.clusters: -4 is out of range (valid: from 0 to 16)");
  p = Params{};
  p.sdf.outliers = static_cast<SdfParams::Outliers>(7);
  expect_refused(p, "parameter sdf.outliers: 7 is out of range (valid: one of 0 (");
  p = Params{};
  p.graph_cut.lambda = std::nan("");
  expect_refused(p, "parameter graph_cut.lambda: nan is out of range");
  p = Params{};
  p.merge.concave_curvature = std::numeric_limits<double>::infinity();
  expect_refused(p, "parameter merge.concave_curvature: inf is out of range");
  p = Params{};
  p.gmm.auto_min_clusters = 4;
  p.gmm.auto_max_clusters = 3;
  expect_refused(p, "gmm.auto_min_clusters (4) and gmm.auto_max_clusters (3)");
}

// segment(), sdf() and segment_files() call validate() first: a C++ or Python caller gets the
// usage error, not an internal error from inside the method.
TEST(ParamRanges, SegmentRefusesInvalidParameters) {
  const Mesh mesh = detail::to_mesh(icosphere(1), "sphere");
  Params p;
  p.sdf.rays = 0;
  try {
    segment(mesh, p);
    ADD_FAILURE() << "segment accepted sdf.rays = 0";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kUsage) << e.what();
    EXPECT_NE(std::string(e.what()).find("sdf.rays"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sdf(mesh, p), Error);
  FilesOptions files;
  files.params = p;
  try {
    segment_files({"no_such_file.off"}, files, [](FileResult&) {});
    ADD_FAILURE() << "segment_files accepted sdf.rays = 0";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kUsage) << e.what();
  }
}

// A small mesh with parts (an L-shaped solid, split by the full method, and a sphere beside
// it), segmented with each parameter at each end of its range.
TEST(ParamRanges, SegmentSucceedsAtEveryBound) {
  const TriMesh shape = concatenate({l_solid(3), icosphere(2, 0.5, Vec3(-2, 0, 0))});
  const Mesh mesh = detail::to_mesh(shape, "l_and_sphere");
  for (const Bound& b : bounds()) {
    for (const std::string& v : inside(b)) {
      SCOPED_TRACE(std::string(b.name) + "=" + v);
      Params p = base_for(b);
      set_param(p, b.name, v);
      try {
        const Segmentation s = segment(mesh, p);
        EXPECT_EQ(s.labels.size(), static_cast<size_t>(shape.num_faces()));
        EXPECT_GE(s.num_parts, 1);
      } catch (const Error& e) {
        ADD_FAILURE() << to_string(e.kind()) << ": " << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace cefm
