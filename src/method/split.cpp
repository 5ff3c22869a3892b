// The fast-marching split of paper Sec. 3.2.3: farthest-point samples, the seed pair of
// Eq. 8, local-depth sums along the upwind pathways, vertex and face labels, and the e1 + e3
// smoothing cut (Eq. 1 without e2).
#include "method/split.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "geometry/graph_cut.h"
#include "method/cut_energy.h"

namespace cefm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The solver's local update for the user-facing SplitParams::geodesic_update.
FastMarching::Update solver_update(SplitParams::GeodesicUpdate update) {
  switch (update) {
    case SplitParams::GeodesicUpdate::kPointSource: return FastMarching::Update::kPointSource;
    case SplitParams::GeodesicUpdate::kPlaneWave: break;
  }
  return FastMarching::Update::kPlaneWave;
}

// The region vertex with the largest finite value, ties to the lower index; -1 when none is
// larger than `floor`. `d` is indexed by mesh vertex, or by region index when `local`.
int32_t argmax_finite(const std::vector<int32_t>& verts, const std::vector<double>& d, double floor,
                      bool local = false) {
  int32_t best = -1;
  double best_d = floor;
  for (size_t k = 0; k < verts.size(); ++k) {
    const int32_t v = verts[k];
    const double x = d[local ? k : static_cast<size_t>(v)];
    if (std::isfinite(x) && x > best_d) {
      best_d = x;
      best = v;
    }
  }
  return best;
}

// S(v) = LD'(v) + S(upwind(v)) over the last run's accept order, per region vertex (in
// region_vertices() order); +inf where unreached.
void pathway_sums(const FastMarching& fm, const std::vector<double>& ld, bool clamp, double* sums) {
  std::fill(sums, sums + fm.region_vertices().size(), kInf);
  const std::vector<int32_t>& up = fm.upwind();
  for (int32_t v : fm.accepted_order()) {
    const size_t vs = static_cast<size_t>(v);
    const double depth = clamp ? std::max(ld[vs], 0.0) : ld[vs];
    const int32_t u = up[vs];
    sums[fm.region_index(v)] = depth + (u < 0 ? 0.0 : sums[fm.region_index(u)]);
  }
}

// The part's faces sorted and without duplicates, after checking the inputs against the mesh.
std::vector<int32_t> checked_part_faces(const TriMesh& mesh, const std::vector<int32_t>& part_faces,
                                        const std::vector<double>& local_depth,
                                        const std::vector<double>& nsdf,
                                        const FastMarching& scratch) {
  const int32_t nv = mesh.num_vertices();
  const int32_t nf = mesh.num_faces();
  if (local_depth.size() != static_cast<size_t>(nv)) {
    throw std::invalid_argument("split_part: local_depth must have one value per vertex");
  }
  if (nsdf.size() != static_cast<size_t>(nf)) {
    throw std::invalid_argument("split_part: nsdf must have one value per face");
  }
  if (&scratch.mesh() != &mesh) {
    throw std::invalid_argument("split_part: the fast-marching scratch belongs to another mesh");
  }
  std::vector<int32_t> faces = part_faces;
  for (int32_t f : faces) {
    if (f < 0 || f >= nf) throw std::invalid_argument("split_part: face index out of range");
  }
  if (!std::is_sorted(faces.begin(), faces.end())) std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  return faces;
}

// Step 1's output: the samples in the order chosen, GD(i, j) for i < j at gd[i * stride + j]
// (stride = params.samples), and each sample's pathway sums per region vertex (in
// region_vertices() order), sample i's at sums[i * region ...].
struct Sampling {
  std::vector<int32_t> samples;
  size_t stride = 0;
  std::vector<double> gd;
  size_t region = 0;
  std::vector<double> sums;
  const double* sums_of(size_t i) const { return sums.data() + i * region; }
};

// Step 1: farthest-point sampling on the solver's region. Each sample's run gives its column
// of GD and its pathway sums, which step 3 reuses, so that no seed is marched twice.
Sampling farthest_point_samples(FastMarching& fm, const std::vector<double>& local_depth,
                                const SplitParams& params) {
  const std::vector<int32_t>& verts = fm.region_vertices();
  const size_t m = verts.size();
  Sampling out;
  const size_t max_samples = static_cast<size_t>(params.samples);
  out.stride = max_samples;
  out.region = m;
  std::vector<int32_t>& samples = out.samples;
  const int32_t first = argmax_finite(verts, fm.run({verts.front()}), 0.0);
  if (first < 0) return out;
  samples.push_back(first);
  std::vector<double> nearest(m, kInf);  // min over samples' runs, per region vertex
  out.gd.assign(max_samples * max_samples, kInf);
  out.sums.reserve(max_samples * m);
  for (size_t i = 0; i < samples.size(); ++i) {
    const std::vector<double>& d = fm.run({samples[i]});
    for (size_t j = 0; j < i; ++j) {
      out.gd[j * max_samples + i] = d[static_cast<size_t>(samples[j])];
    }
    out.sums.resize((i + 1) * m);
    pathway_sums(fm, local_depth, params.clamp_negative_depth, out.sums.data() + i * m);
    if (samples.size() == max_samples) break;
    for (size_t k = 0; k < m; ++k) {
      nearest[k] = std::min(nearest[k], d[static_cast<size_t>(verts[k])]);
    }
    const int32_t next = argmax_finite(verts, nearest, 0.0, /*local=*/true);
    if (next >= 0) samples.push_back(next);
  }
  return out;
}

// Step 2's output: the seed pair as indices into the samples, its GD and r = GD / ED.
struct SeedPair {
  bool found = false;  // some pair has a finite GD and a nonzero ED
  size_t i = 0, j = 0;
  double gd = 0.0, ratio = 0.0;
};

// Step 2 (Eq. 8): among the `top_pairs` sample pairs of largest GD (ties by (i, j)), the one
// of largest r = GD / ED (ties to the earlier pair).
SeedPair choose_seed_pair(const TriMesh& mesh, const Sampling& sampling, int top_pairs) {
  const std::vector<int32_t>& samples = sampling.samples;
  const size_t n = samples.size();
  struct Pair {
    double gd, ratio;
    size_t i, j;
  };
  std::vector<Pair> pairs;
  pairs.reserve(n * (n - 1) / 2);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const double g = sampling.gd[i * sampling.stride + j];
      const double e = (mesh.position(samples[i]) - mesh.position(samples[j])).norm();
      if (std::isfinite(g) && e > 0.0) pairs.push_back({g, g / e, i, j});
    }
  }
  if (pairs.empty()) return SeedPair{};
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.gd != b.gd) return a.gd > b.gd;
    return std::tie(a.i, a.j) < std::tie(b.i, b.j);
  });
  const size_t top = std::min(pairs.size(), static_cast<size_t>(std::max(1, top_pairs)));
  size_t best = 0;
  for (size_t k = 1; k < top; ++k) {
    if (pairs[k].ratio > pairs[best].ratio) best = k;
  }
  return SeedPair{true, pairs[best].i, pairs[best].j, pairs[best].gd, pairs[best].ratio};
}

// Step 4's output, per part face (ascending): the majority of its vertex labels, the mean of
// each seed's sums over its corners, and the range of the finite means.
struct FaceSums {
  std::vector<int32_t> initial;
  std::vector<double> mean[2];
  double lo = kInf, hi = -kInf;
};

// Steps 3 and 4: each seed's local-depth sums along its upwind pathways, from the run it had
// as a sample (`sums`, per region vertex; +inf off the region); a vertex takes the seed with
// the smaller sum (ties to seed 0), a face the majority of its three vertices.
FaceSums face_labels(const TriMesh& mesh, const FastMarching& fm, const std::vector<int32_t>& faces,
                     const std::array<const double*, 2>& sums) {
  const size_t m = faces.size();
  FaceSums out;
  out.initial.assign(m, 0);
  out.mean[0].resize(m);
  out.mean[1].resize(m);
  for (size_t i = 0; i < m; ++i) {
    const Tri& t = mesh.triangle(faces[i]);
    int votes = 0;
    double s0 = 0.0, s1 = 0.0;
    for (int32_t v : t) {
      const int32_t q = fm.region_index(v);
      const double a = q < 0 ? kInf : sums[0][q], b = q < 0 ? kInf : sums[1][q];
      votes += b < a ? 1 : 0;
      s0 += a;
      s1 += b;
    }
    out.initial[i] = votes >= 2 ? 1 : 0;
    out.mean[0][i] = s0 / 3.0;
    out.mean[1][i] = s1 / 3.0;
    for (double s : {out.mean[0][i], out.mean[1][i]}) {
      if (std::isfinite(s)) {
        out.lo = std::min(out.lo, s);
        out.hi = std::max(out.hi, s);
      }
    }
  }
  return out;
}

// The unary probabilities of e1, (P(f|0), P(f|1)) per face: P(f|0) = S1 / (S0 + S1) on the
// face means shifted to be positive; an infinite side has probability 0.
std::vector<double> side_probabilities(const FaceSums& fs) {
  double shift = 0.0;
  if (std::isfinite(fs.lo) && fs.lo <= 0.0) {
    const double tau = fs.hi > fs.lo ? 1e-6 * (fs.hi - fs.lo) : 1e-12;
    shift = tau - fs.lo;
  }
  const size_t m = fs.initial.size();
  std::vector<double> prob(2 * m);
  for (size_t i = 0; i < m; ++i) {
    const double a = fs.mean[0][i] + shift, b = fs.mean[1][i] + shift;
    double p0;
    if (std::isinf(a) && std::isinf(b)) {
      p0 = 0.5;
    } else if (std::isinf(a)) {
      p0 = 0.0;
    } else if (std::isinf(b)) {
      p0 = 1.0;
    } else {
      p0 = b / (a + b);
    }
    prob[2 * i] = p0;
    prob[2 * i + 1] = 1.0 - p0;
  }
  return prob;
}

// Step 5: alpha-expansion from the initial face labels with unary e1 and pairwise e3 only
// (Eq. 1 without e2).
std::vector<int32_t> smooth_labels(const Topology& topo, const std::vector<int32_t>& faces,
                                   const FaceSums& fs, const std::vector<double>& nsdf,
                                   const SplitParams& params) {
  CutEnergy energy;
  energy.lambda = 0.0;
  energy.use_angle_term = false;
  energy.use_sdf_term = true;
  energy.mu = params.mu;
  energy.eps = params.eps;
  energy.normalize_edge_lengths = params.normalize_edge_lengths;
  const LabelingProblem problem =
      face_cut_problem(topo, faces, side_probabilities(fs), 2, nsdf, energy);
  return alpha_expansion(problem, fs.initial, params.max_cycles);
}

// The two sides of the part (faces ascending) and the labels in part_faces' order from the
// smoothed labels of the sorted faces; both sides back in side 0 when one is empty.
void assign_sides(const std::vector<int32_t>& part_faces, const std::vector<int32_t>& faces,
                  const std::vector<int32_t>& initial, const std::vector<int32_t>& labels,
                  SplitResult& result) {
  const size_t m = faces.size();
  for (size_t i = 0; i < m; ++i) result.changed_by_smoothing += labels[i] != initial[i] ? 1 : 0;
  result.faces[0].clear();
  for (size_t i = 0; i < m; ++i) result.faces[labels[i] != 0 ? 1 : 0].push_back(faces[i]);
  result.split = !result.faces[0].empty() && !result.faces[1].empty();
  if (!result.split) {
    result.faces[0] = faces;
    result.faces[1].clear();
    return;
  }
  for (size_t k = 0; k < part_faces.size(); ++k) {
    const size_t i = static_cast<size_t>(
        std::lower_bound(faces.begin(), faces.end(), part_faces[k]) - faces.begin());
    result.labels[k] = labels[i];
  }
}

}  // namespace

// The five steps of split.h in order; each early return leaves the part whole.
SplitResult split_part(const TriMesh& mesh, const Topology& topo,
                       const std::vector<int32_t>& part_faces,
                       const std::vector<double>& local_depth, const std::vector<double>& nsdf,
                       const SplitParams& params, FastMarching& scratch) {
  const std::vector<int32_t> faces =
      checked_part_faces(mesh, part_faces, local_depth, nsdf, scratch);
  SplitResult result;
  result.labels.assign(part_faces.size(), 0);
  result.faces[0] = faces;
  if (faces.empty()) return result;

  scratch.set_update(solver_update(params.geodesic_update));
  scratch.set_region(faces);
  const std::vector<int32_t>& verts = scratch.region_vertices();
  if (verts.size() < 2 || params.samples < 2) return result;

  const Sampling sampling = farthest_point_samples(scratch, local_depth, params);
  result.samples = sampling.samples;
  if (sampling.samples.size() < 2) return result;
  const SeedPair seeds = choose_seed_pair(mesh, sampling, params.top_pairs);
  if (!seeds.found) return result;
  result.seeds = {sampling.samples[seeds.i], sampling.samples[seeds.j]};
  result.seed_geodesic = seeds.gd;
  result.seed_ratio = seeds.ratio;

  const FaceSums fs =
      face_labels(mesh, scratch, faces, {sampling.sums_of(seeds.i), sampling.sums_of(seeds.j)});
  const std::vector<int32_t> labels = smooth_labels(topo, faces, fs, nsdf, params);
  assign_sides(part_faces, faces, fs.initial, labels, result);
  return result;
}

}  // namespace cefm
