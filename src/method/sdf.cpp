#include "method/sdf.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <utility>

namespace cefm {

namespace {

constexpr double kPi = 3.14159265358979323846;

void validate(const TriMesh& mesh, const Topology& topo, const SdfParams& p) {
  if (topo.num_faces() != mesh.num_faces() ||
      topo.face_centroids.size() != static_cast<size_t>(mesh.num_faces()) ||
      topo.face_neighbors.size() != static_cast<size_t>(mesh.num_faces())) {
    throw std::invalid_argument("compute_sdf: topology does not belong to this mesh");
  }
  if (p.rays < 1) throw std::invalid_argument("compute_sdf: rays must be >= 1");
  if (!(p.cone_angle_deg > 0.0 && p.cone_angle_deg < 180.0)) {
    throw std::invalid_argument("compute_sdf: cone_angle_deg must be in (0, 180)");
  }
  if (!(p.normalize_alpha > 0.0)) {
    throw std::invalid_argument("compute_sdf: normalize_alpha must be > 0");
  }
  if (p.max_casting_faces < 0) {
    throw std::invalid_argument("compute_sdf: max_casting_faces must be >= 0");
  }
  if (!(p.smoothing_radius >= 0.0) || !std::isfinite(p.smoothing_radius)) {
    throw std::invalid_argument("compute_sdf: smoothing_radius must be finite and >= 0");
  }
  if (p.smoothing_rings < 0) {
    throw std::invalid_argument("compute_sdf: smoothing_rings must be >= 0");
  }
  if ((p.smoothing_radius > 0.0 || p.smoothing_rings > 0) &&
      !(p.smoothing_range_sigma > 0.0 && p.smoothing_spatial_sigma > 0.0)) {
    throw std::invalid_argument("compute_sdf: smoothing sigmas must be > 0");
  }
  if (!(p.outlier_mad >= 0.0) || !(p.outlier_stddev >= 0.0)) {
    throw std::invalid_argument("compute_sdf: outlier thresholds must be >= 0");
  }
  if (!(p.self_hit_offset >= 0.0 && p.self_hit_offset < 1.0)) {
    throw std::invalid_argument("compute_sdf: self_hit_offset must be in [0, 1)");
  }
  if (p.cone_frame != SdfParams::ConeFrame::kFaceVertex &&
      p.cone_frame != SdfParams::ConeFrame::kWorldAxes &&
      p.cone_frame != SdfParams::ConeFrame::kFarthestCorner) {
    throw std::invalid_argument("compute_sdf: unknown cone_frame");
  }
}

// CGAL's Plane_3::base1() for a plane with normal n (Cartesian kernel): a vector in the plane
// built from the coordinates of n, dropping the smallest in magnitude.
Vec3 world_axes_base(const Vec3& n) {
  const double a = n.x(), b = n.y(), c = n.z();
  if (a == 0.0) return Vec3::UnitX();
  if (b == 0.0) return Vec3::UnitY();
  if (c == 0.0) return Vec3::UnitZ();
  const double aa = std::abs(a), ab = std::abs(b), ac = std::abs(c);
  if (aa <= ab && aa <= ac) return Vec3(0.0, -c, b);
  if (ab <= aa && ab <= ac) return Vec3(-c, 0.0, a);
  return Vec3(-b, a, 0.0);
}

// The direction from centroid c of face f to its corner farthest from c: the same whichever
// corner a file lists first, and in whichever winding. Corners within a millionth of the
// farthest distance tie (a near-equilateral face, whose order rounding alone would decide),
// and the tie goes to the lowest vertex index.
Vec3 farthest_corner(const TriMesh& mesh, int32_t f, const Vec3& c) {
  const Tri& t = mesh.triangle(f);
  double far = 0.0;
  for (int32_t v : t) far = std::max(far, (mesh.position(v) - c).squaredNorm());
  int32_t best = -1;
  for (int32_t v : t) {
    if ((mesh.position(v) - c).squaredNorm() >= (1.0 - 2e-6) * far && (best < 0 || v < best)) {
      best = v;
    }
  }
  return mesh.position(best) - c;
}

// Spreads the low 21 bits of x so that two zero bits follow each.
uint64_t spread_bits(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

// Faces sorted along a Morton curve through their centroids (ties by index).
std::vector<int32_t> morton_order(const Topology& topo) {
  const size_t n = topo.face_centroids.size();
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const Vec3& c : topo.face_centroids) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  const double extent = (hi - lo).maxCoeff();
  const double scale = extent > 0.0 ? 2097151.0 / extent : 0.0;
  std::vector<std::pair<uint64_t, int32_t>> keyed(n);
  for (size_t f = 0; f < n; ++f) {
    const Vec3 q = (topo.face_centroids[f] - lo) * scale;
    uint64_t code = 0;
    for (int k = 0; k < 3; ++k) {
      const double c = std::clamp(q[k], 0.0, 2097151.0);
      code |= spread_bits(static_cast<uint64_t>(c)) << k;
    }
    keyed[f] = {code, static_cast<int32_t>(f)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

// Sorts v ascending: insertion sort for the few values of one cone, std::sort beyond.
void sort_small(std::vector<double>& v) {
  if (v.size() > 48) {
    std::sort(v.begin(), v.end());
    return;
  }
  for (size_t i = 1; i < v.size(); ++i) {
    const double x = v[i];
    size_t j = i;
    for (; j > 0 && x < v[j - 1]; --j) v[j] = v[j - 1];
    v[j] = x;
  }
}

// The median of ascending values (mean of the two middle ones for an even count).
double median_of_sorted(const std::vector<double>& v) {
  const size_t h = v.size() / 2;
  return v.size() % 2 == 1 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// The median of |v[i] - center| for ascending v: the deviations below and above `center`
// are each sorted, so merging them from `center` outwards yields them in ascending order.
double median_abs_deviation_sorted(const std::vector<double>& v, double center) {
  const size_t n = v.size();
  const size_t h = n / 2;
  size_t hi = static_cast<size_t>(std::lower_bound(v.begin(), v.end(), center) - v.begin());
  size_t lo = hi;  // the next deviation below is v[lo - 1]
  double previous = 0.0, current = 0.0;
  for (size_t k = 0; k <= h; ++k) {
    previous = current;
    if (lo > 0 && (hi == n || std::abs(v[lo - 1] - center) <= std::abs(v[hi] - center))) {
      current = std::abs(v[--lo] - center);
    } else {
      current = std::abs(v[hi++] - center);
    }
  }
  return n % 2 == 1 ? current : 0.5 * (previous + current);
}

// Outlier-filtered weighted mean of (length, weight) pairs; `scratch` avoids allocation.
double robust_mean(const std::vector<std::pair<double, double>>& samples, const SdfParams& p,
                   std::vector<double>& scratch) {
  const size_t n = samples.size();
  if (n == 1) return samples[0].first;
  double center = 0.0, limit = std::numeric_limits<double>::infinity();
  scratch.resize(n);
  for (size_t i = 0; i < n; ++i) scratch[i] = samples[i].first;
  sort_small(scratch);
  const double median = median_of_sorted(scratch);
  if (p.outliers == SdfParams::Outliers::kMedianAbsDeviation) {
    center = median;
    limit = p.outlier_mad * median_abs_deviation_sorted(scratch, median);
  } else if (p.outliers == SdfParams::Outliers::kStdDev) {
    double mean = 0.0;
    for (const auto& s : samples) mean += s.first;
    mean /= static_cast<double>(n);
    double var = 0.0;
    for (const auto& s : samples) var += (s.first - mean) * (s.first - mean);
    center = mean;
    limit = p.outlier_stddev * std::sqrt(var / static_cast<double>(n));
  }
  double sum = 0.0, weights = 0.0;
  for (const auto& s : samples) {
    if (std::abs(s.first - center) > limit) continue;
    sum += s.first * s.second;
    weights += s.second;
  }
  return weights > 0.0 ? sum / weights : median;
}

// Faces without a value take the mean of their valued edge neighbours, in rounds (a round
// reads only values set before it), until none changes; the rest take the minimum value,
// or 0 when no face has one.
void fill_missing(const Topology& topo, std::vector<double>& value, std::vector<char>& has) {
  const int32_t n = topo.num_faces();
  std::vector<int32_t> pending;
  for (int32_t f = 0; f < n; ++f) {
    if (!has[f]) pending.push_back(f);
  }
  std::vector<std::pair<int32_t, double>> updates;
  while (!pending.empty()) {
    updates.clear();
    std::vector<int32_t> still;
    for (int32_t f : pending) {
      double sum = 0.0;
      int count = 0;
      for (int32_t g : topo.face_neighbors[f]) {
        if (g >= 0 && has[g]) {
          sum += value[g];
          ++count;
        }
      }
      if (count > 0) {
        updates.emplace_back(f, sum / count);
      } else {
        still.push_back(f);
      }
    }
    if (updates.empty()) break;
    for (const auto& [f, v] : updates) {
      value[f] = v;
      has[f] = 1;
    }
    pending.swap(still);
  }
  if (pending.empty()) return;
  double lowest = std::numeric_limits<double>::infinity();
  for (int32_t f = 0; f < n; ++f) {
    if (has[f]) lowest = std::min(lowest, value[f]);
  }
  if (!std::isfinite(lowest)) lowest = 0.0;
  for (int32_t f : pending) {
    value[f] = lowest;
    has[f] = 1;
  }
}

// Shared ray sets (SdfParams::max_casting_faces): `casting`, at most about `budget` faces
// spread evenly along `order` (the first face with a cone in each of `budget` equal runs of
// it), and for every face the index into `casting` of the casting face nearest it along the
// surface (Dijkstra over edge neighbours, steps of centroid distance), whose value it takes;
// -1 where none is reached. A piece of the mesh that no run's face reaches gets its own
// casting face, so every piece with a cone keeps its own values.
struct RaySources {
  std::vector<int32_t> casting;
  std::vector<int32_t> source;
};

RaySources shared_ray_sources(const Topology& topo, const std::vector<int32_t>& order,
                              int32_t budget) {
  const size_t n = order.size();
  auto has_cone = [&](int32_t f) { return topo.face_normals[f].squaredNorm() > 0.5; };
  RaySources out;
  out.source.assign(n, -1);
  int64_t taken = -1;
  for (size_t k = 0; k < n; ++k) {
    const int64_t run = static_cast<int64_t>(k) * budget / static_cast<int64_t>(n);
    if (run == taken || !has_cone(order[k])) continue;
    taken = run;
    out.casting.push_back(order[k]);
  }
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  auto flood = [&]() {
    while (!heap.empty()) {
      const auto [d, f] = heap.top();
      heap.pop();
      if (d > dist[f]) continue;
      for (int32_t g : topo.face_neighbors[f]) {
        if (g < 0) continue;
        const double dg = d + (topo.face_centroids[g] - topo.face_centroids[f]).norm();
        if (dg < dist[g]) {
          dist[g] = dg;
          out.source[g] = out.source[f];
          heap.emplace(dg, g);
        }
      }
    }
  };
  auto seed = [&](int32_t f, size_t i) {
    dist[f] = 0.0;
    out.source[f] = static_cast<int32_t>(i);
    heap.emplace(0.0, f);
  };
  for (size_t i = 0; i < out.casting.size(); ++i) seed(out.casting[i], i);
  flood();
  for (int32_t f : order) {
    if (out.source[f] >= 0 || !has_cone(f)) continue;
    out.casting.push_back(f);
    seed(f, out.casting.size() - 1);
    flood();
  }
  return out;
}

// How far the SDF's smoothing reaches: `rings` steps over the graph when rings > 0 (sigma_s =
// smoothing_spatial_sigma x rings x `spacing`, the mean distance between neighbours), else
// the nodes within `radius` reached through such nodes, and the direct neighbours (sigma_s =
// smoothing_spatial_sigma x radius).
struct Reach {
  int rings = 0;
  double radius = 0.0;
  double spacing = 0.0;
  bool any() const { return rings > 0 || radius > 0.0; }
  double sigma(const SdfParams& p) const {
    return rings > 0 ? p.smoothing_spatial_sigma * rings *
                           std::max(spacing, std::numeric_limits<double>::min())
                     : p.smoothing_spatial_sigma * radius;
  }
};

// Bilateral filter over a graph: node i (at `at[i]`) takes the weighted mean of the values of
// the nodes `reach` holds (`each_neighbour(i, fn)` calls fn on i's neighbours; -1 is no
// neighbour), weights exp(-d^2 / 2 sigma_s^2 - dv^2 / 2 sigma_r^2) with sigma_r =
// smoothing_range_sigma x the range of the values.
template <typename EachNeighbour>
std::vector<double> bilateral_smooth(const std::vector<Vec3>& at, const std::vector<double>& raw,
                                     const Reach& reach, const SdfParams& p,
                                     EachNeighbour&& each_neighbour) {
  const size_t n = raw.size();
  if (n == 0) return raw;
  const auto [lo, hi] = std::minmax_element(raw.begin(), raw.end());
  const double range = *hi - *lo;
  if (!(range > 0.0) || !reach.any()) return raw;
  const double sigma_r = p.smoothing_range_sigma * range;
  const double sigma_s = reach.sigma(p);
  const double inv_r = 1.0 / (2.0 * sigma_r * sigma_r);
  const double inv_s = 1.0 / (2.0 * sigma_s * sigma_s);
  const double r2 = reach.radius * reach.radius;
  std::vector<double> out(raw.size());
  // Chunks of at least 1/16 of the nodes, so each chunk's marks cost little beside the walks.
  const size_t grain = std::max<size_t>(1024, n / 16);
  parallel_for(n, grain, [&](size_t begin, size_t end) {
    std::vector<int32_t> mark(n, -1), disk, depth;
    for (size_t fi = begin; fi < end; ++fi) {
      const int32_t f = static_cast<int32_t>(fi);
      disk.assign(1, f);
      depth.assign(1, 0);
      mark[fi] = f;
      for (size_t head = 0; head < disk.size(); ++head) {
        const int32_t d = depth[head];
        if (reach.rings > 0 && d >= reach.rings) continue;
        each_neighbour(disk[head], [&](int32_t b) {
          if (b < 0 || mark[static_cast<size_t>(b)] == f) return;
          if (reach.rings == 0 && d > 0 && (at[static_cast<size_t>(b)] - at[fi]).squaredNorm() > r2)
            return;
          mark[static_cast<size_t>(b)] = f;
          disk.push_back(b);
          depth.push_back(d + 1);
        });
      }
      std::sort(disk.begin(), disk.end());  // a fixed summation order
      double sum = 0.0, weights = 0.0;
      for (int32_t g : disk) {
        const double d2 = (at[static_cast<size_t>(g)] - at[fi]).squaredNorm();
        const double dv = raw[static_cast<size_t>(g)] - raw[fi];
        const double w = std::exp(-d2 * inv_s - dv * dv * inv_r);
        sum += w * raw[static_cast<size_t>(g)];
        weights += w;
      }
      out[fi] = sum / weights;
    }
  });
  return out;
}

// Bilateral filter over the faces `reach` holds around each face.
std::vector<double> smooth_faces(const Topology& topo, const std::vector<double>& raw,
                                 Reach reach, const SdfParams& p) {
  reach.spacing = topo.mean_edge_length;
  return bilateral_smooth(topo.face_centroids, raw, reach, p, [&](int32_t f, auto&& fn) {
    for (int32_t g : topo.face_neighbors[static_cast<size_t>(f)]) fn(g);
  });
}

// With shared ray sets, the same filter over the casting faces, two of them neighbours when
// faces they give values to share an edge, with the mean distance between neighbours as the
// spacing: the smoothing a mesh with only the casting faces would get. Returns the casting
// faces' values (indexed like `sources.casting`).
std::vector<double> smooth_casting(const Topology& topo, const RaySources& sources,
                                   const std::vector<double>& raw, Reach reach,
                                   const SdfParams& p) {
  const size_t m = sources.casting.size();
  std::vector<Vec3> at(m);
  std::vector<double> value(m);
  for (size_t i = 0; i < m; ++i) {
    at[i] = topo.face_centroids[sources.casting[i]];
    value[i] = raw[sources.casting[i]];
  }
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (size_t f = 0; f < sources.source.size(); ++f) {
    const int32_t a = sources.source[f];
    if (a < 0) continue;
    for (int32_t g : topo.face_neighbors[f]) {
      const int32_t b = g < 0 ? -1 : sources.source[g];
      if (b >= 0 && b != a) pairs.emplace_back(a, b);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<size_t> offsets(m + 1, 0);
  double spacing = 0.0;
  for (const auto& [a, b] : pairs) {
    ++offsets[static_cast<size_t>(a) + 1];
    spacing += (at[a] - at[b]).norm();
  }
  if (!pairs.empty()) spacing /= static_cast<double>(pairs.size());
  reach.spacing = spacing;
  for (size_t i = 0; i < m; ++i) offsets[i + 1] += offsets[i];
  return bilateral_smooth(at, value, reach, p, [&](int32_t a, auto&& fn) {
    for (size_t k = offsets[a]; k < offsets[a + 1]; ++k) fn(pairs[k].second);
  });
}

}  // namespace

std::vector<ConeSample> sdf_cone_pattern(const SdfParams& params) {
  if (params.rays < 1) throw std::invalid_argument("sdf_cone_pattern: rays must be >= 1");
  if (params.cone_spacing != SdfParams::ConeSpacing::kUniformAngle &&
      params.cone_spacing != SdfParams::ConeSpacing::kTangentDisk) {
    throw std::invalid_argument("sdf_cone_pattern: unknown cone_spacing");
  }
  const bool tangent = params.cone_spacing == SdfParams::ConeSpacing::kTangentDisk;
  const double half = 0.5 * params.cone_angle_deg * kPi / 180.0;
  const double tan_half = std::tan(half);
  const double golden_angle = kPi * (3.0 - std::sqrt(5.0));
  const double phase = params.cone_phase_deg * kPi / 180.0;
  const double n = static_cast<double>(params.rays);
  const double floor = std::max(params.weight_angle_floor_deg, 0.0) * kPi / 180.0;
  std::vector<ConeSample> out(static_cast<size_t>(params.rays));
  for (int i = 0; i < params.rays; ++i) {
    ConeSample& s = out[static_cast<size_t>(i)];
    const double x = (i + 0.5) / n;
    s.angle = tangent ? std::atan(tan_half * x) : half * x;
    s.azimuth = std::fmod(golden_angle * i + phase, 2.0 * kPi);
    s.weight = params.inverse_angle_weights ? 1.0 / std::max(s.angle, floor) : 1.0;
  }
  return out;
}

std::vector<double> normalize_sdf(const std::vector<double>& raw, double alpha) {
  if (!(alpha > 0.0)) throw std::invalid_argument("normalize_sdf: alpha must be > 0");
  std::vector<double> out(raw.size(), 0.0);
  if (raw.empty()) return out;
  const auto [lo, hi] = std::minmax_element(raw.begin(), raw.end());
  const double range = *hi - *lo;
  if (!(range > 0.0)) return out;
  const double denom = std::log(alpha + 1.0);
  for (size_t i = 0; i < raw.size(); ++i) {
    const double x = std::clamp((raw[i] - *lo) / range, 0.0, 1.0);
    out[i] = std::log(x * alpha + 1.0) / denom;
  }
  return out;
}

SdfResult compute_sdf(const TriMesh& mesh, const Topology& topo, const SdfParams& params,
                      const SdfRayFunction& cast, const std::vector<Vec3>* axes) {
  validate(mesh, topo, params);
  if (axes != nullptr && axes->size() != static_cast<size_t>(mesh.num_faces())) {
    throw std::invalid_argument("compute_sdf: one axis per face needed");
  }
  const int32_t n = mesh.num_faces();
  const std::vector<ConeSample> pattern = sdf_cone_pattern(params);
  const size_t rays = pattern.size();
  const double diagonal = mesh.check().bbox.diagonal();

  std::vector<double> cos_t(rays), sin_t(rays), cos_p(rays), sin_p(rays);
  for (size_t i = 0; i < rays; ++i) {
    cos_t[i] = std::cos(pattern[i].angle);
    sin_t[i] = std::sin(pattern[i].angle);
    cos_p[i] = std::cos(pattern[i].azimuth);
    sin_p[i] = std::sin(pattern[i].azimuth);
  }

  std::vector<int32_t> order;
  if (params.morton_order) {
    order = morton_order(topo);
  } else {
    order.resize(static_cast<size_t>(n));
    std::iota(order.begin(), order.end(), 0);
  }

  RaySources shared;
  const bool sharing = params.max_casting_faces > 0 && n > params.max_casting_faces;
  if (sharing) {
    if (!params.morton_order) order = morton_order(topo);
    shared = shared_ray_sources(topo, order, params.max_casting_faces);
  }
  const std::vector<int32_t>& casting = sharing ? shared.casting : order;

  SdfResult result;
  result.raw.assign(static_cast<size_t>(n), 0.0);
  std::vector<char> has(static_cast<size_t>(n), 0);
  std::vector<char> cast_any(static_cast<size_t>(n), 0);

  parallel_for(casting.size(), 64, [&](size_t begin, size_t end) {
    std::vector<CasterRay> batch(rays);
    std::vector<CasterHit> hits(rays);
    std::vector<std::pair<double, double>> samples;
    std::vector<double> scratch;
    samples.reserve(rays);
    for (size_t k = begin; k < end; ++k) {
      const int32_t f = casting[k];
      if (!(topo.face_normals[f].squaredNorm() > 0.5)) continue;  // zero-area: no cone, no value
      const Vec3& normal = axes != nullptr && (*axes)[f].squaredNorm() > 0.5 ? (*axes)[f]
                                                                             : topo.face_normals[f];
      cast_any[f] = 1;
      const Vec3& c = topo.face_centroids[f];
      const Vec3 axis = -normal;
      // By default the frame is tied to the face itself, so the pattern moves with the mesh
      // under rigid motion.
      Vec3 u = params.cone_frame == SdfParams::ConeFrame::kWorldAxes
                   ? world_axes_base(axis)
               : params.cone_frame == SdfParams::ConeFrame::kFarthestCorner
                   ? farthest_corner(mesh, f, c)
                   : Vec3(mesh.position(mesh.triangle(f)[0]) - c);
      u -= u.dot(axis) * axis;
      if (!(u.squaredNorm() > 0.0)) {
        u = std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
        u -= u.dot(axis) * axis;
      }
      u.normalize();
      const Vec3 v = axis.cross(u);
      for (size_t i = 0; i < rays; ++i) {
        CasterRay& r = batch[i];
        r.origin = c;
        r.direction = cos_t[i] * axis + sin_t[i] * (cos_p[i] * u + sin_p[i] * v);
        r.tfar = diagonal;
        r.skip_face = f;
      }
      cast(batch.data(), rays, hits.data());
      samples.clear();
      for (size_t i = 0; i < rays; ++i) {
        const CasterHit& h = hits[i];
        if (h.face < 0 || !(h.t >= 0.0) || !(h.t <= diagonal)) continue;
        samples.emplace_back(h.t, pattern[i].weight);
      }
      if (samples.empty()) continue;
      result.raw[f] = robust_mean(samples, params, scratch);
      has[f] = 1;
    }
  });

  // Every face takes its casting face's value (a fill below where that has none).
  for (int32_t f = 0; sharing && f < n; ++f) {
    const int32_t s = shared.source[f] < 0 ? -1 : shared.casting[shared.source[f]];
    if (s < 0 || s == f) continue;
    result.raw[f] = result.raw[s];
    has[f] = has[s];
  }
  for (int32_t f = 0; f < n; ++f) {
    if (cast_any[f]) result.rays += static_cast<int64_t>(rays);
    if (!has[f]) ++result.faces_without_hits;
  }
  fill_missing(topo, result.raw, has);
  Reach reach;
  reach.rings = params.smoothing_rings;
  reach.radius = params.smoothing_radius * std::sqrt(topo.total_area);
  if (reach.any() && sharing) {
    const std::vector<double> smoothed = smooth_casting(topo, shared, result.raw, reach, params);
    for (int32_t f = 0; f < n; ++f) {
      if (shared.source[f] >= 0) result.raw[f] = smoothed[shared.source[f]];
    }
  } else if (reach.any()) {
    result.raw = smooth_faces(topo, result.raw, reach, params);
  }
  result.normalized = normalize_sdf(result.raw, params.normalize_alpha);
  return result;
}

SdfResult compute_sdf(const TriMesh& mesh, const Topology& topo, const SdfParams& params,
                      const RayCaster& caster) {
  if (caster.num_faces() != mesh.num_faces()) {
    throw std::invalid_argument("compute_sdf: ray caster was built for another mesh");
  }
  return compute_sdf(mesh, topo, params,
                     SdfRayFunction([&caster](const CasterRay* r, std::size_t n, CasterHit* h) {
                       caster.intersect(r, n, h, Facing::kFirstHitInside);
                     }));
}

RayCasterOptions sdf_caster_options(const SdfParams& params) {
  RayCasterOptions options;
  options.skip_offset = params.self_hit_offset;
  return options;
}

SdfResult compute_sdf(const TriMesh& mesh, const Topology& topo, const SdfParams& params) {
  validate(mesh, topo, params);
  const RayCaster caster(mesh, sdf_caster_options(params));
  return compute_sdf(mesh, topo, params, caster);
}

}  // namespace cefm
