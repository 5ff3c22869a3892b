// The fast-marching split of paper Sec. 3.2.3: farthest-point samples, the seed pair of
// Eq. 8, local-depth sums along the upwind pathways, vertex and face labels, and the e1 + e3
// smoothing cut (Eq. 1 without e2).
#include "method/split.h"

#include <algorithm>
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

// The region vertex with the largest finite value in `d`, ties to the lower index; -1 when
// none is larger than `floor`.
int32_t argmax_finite(const std::vector<int32_t>& verts, const std::vector<double>& d,
                      double floor) {
  int32_t best = -1;
  double best_d = floor;
  for (int32_t v : verts) {
    const double x = d[static_cast<size_t>(v)];
    if (std::isfinite(x) && x > best_d) {
      best_d = x;
      best = v;
    }
  }
  return best;
}

// S(v) = LD'(v) + S(upwind(v)) over the last run's accept order; +inf where unreached.
void pathway_sums(const FastMarching& fm, const std::vector<double>& ld, bool clamp,
                  std::vector<double>& sums) {
  for (int32_t v : fm.region_vertices()) sums[static_cast<size_t>(v)] = kInf;
  const std::vector<int32_t>& up = fm.upwind();
  for (int32_t v : fm.accepted_order()) {
    const size_t vs = static_cast<size_t>(v);
    const double depth = clamp ? std::max(ld[vs], 0.0) : ld[vs];
    const int32_t u = up[vs];
    sums[vs] = depth + (u < 0 ? 0.0 : sums[static_cast<size_t>(u)]);
  }
}

}  // namespace

SplitResult split_part(const TriMesh& mesh, const Topology& topo,
                       const std::vector<int32_t>& part_faces,
                       const std::vector<double>& local_depth, const std::vector<double>& nsdf,
                       const SplitParams& params, FastMarching& scratch) {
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
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());

  SplitResult result;
  result.labels.assign(part_faces.size(), 0);
  result.faces[0] = faces;
  if (faces.empty()) return result;

  scratch.set_update(solver_update(params.geodesic_update));
  scratch.set_region(faces);
  const std::vector<int32_t>& verts = scratch.region_vertices();
  if (verts.size() < 2 || params.samples < 2) return result;

  // 1. Farthest-point sampling; GD(i, j), i < j, from sample j's run.
  const size_t max_samples = static_cast<size_t>(params.samples);
  std::vector<int32_t>& samples = result.samples;
  {
    const int32_t first = argmax_finite(verts, scratch.run({verts.front()}), 0.0);
    if (first < 0) return result;
    samples.push_back(first);
  }
  std::vector<double> nearest(static_cast<size_t>(nv), kInf);  // min over samples' runs
  std::vector<double> gd(max_samples * max_samples, kInf);
  // Each sample's run is also the run step 3 needs if the sample becomes a seed: its pathway
  // sums are kept (per region vertex, in `verts` order) so that no seed is marched twice.
  std::vector<double> sums_scratch(static_cast<size_t>(nv), kInf);
  std::vector<std::vector<double>> sample_sums;
  sample_sums.reserve(max_samples);
  for (size_t i = 0; i < samples.size(); ++i) {
    const std::vector<double>& d = scratch.run({samples[i]});
    for (size_t j = 0; j < i; ++j) {
      gd[j * max_samples + i] = d[static_cast<size_t>(samples[j])];
    }
    pathway_sums(scratch, local_depth, params.clamp_negative_depth, sums_scratch);
    std::vector<double>& kept = sample_sums.emplace_back(verts.size());
    for (size_t k = 0; k < verts.size(); ++k) {
      kept[k] = sums_scratch[static_cast<size_t>(verts[k])];
    }
    if (samples.size() == max_samples) break;
    for (int32_t v : verts) {
      const size_t vs = static_cast<size_t>(v);
      nearest[vs] = std::min(nearest[vs], d[vs]);
    }
    const int32_t next = argmax_finite(verts, nearest, 0.0);
    if (next >= 0) samples.push_back(next);
  }
  const size_t n = samples.size();
  if (n < 2) return result;

  // 2. Seed pair (Eq. 8).
  struct Pair {
    double gd, ratio;
    size_t i, j;
  };
  std::vector<Pair> pairs;
  pairs.reserve(n * (n - 1) / 2);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const double g = gd[i * max_samples + j];
      const double e = (mesh.position(samples[i]) - mesh.position(samples[j])).norm();
      if (std::isfinite(g) && e > 0.0) pairs.push_back({g, g / e, i, j});
    }
  }
  if (pairs.empty()) return result;
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.gd != b.gd) return a.gd > b.gd;
    return std::tie(a.i, a.j) < std::tie(b.i, b.j);
  });
  const size_t top = std::min(pairs.size(), static_cast<size_t>(std::max(1, params.top_pairs)));
  size_t best = 0;
  for (size_t k = 1; k < top; ++k) {
    if (pairs[k].ratio > pairs[best].ratio) best = k;
  }
  result.seeds = {samples[pairs[best].i], samples[pairs[best].j]};
  result.seed_geodesic = pairs[best].gd;
  result.seed_ratio = pairs[best].ratio;

  // 3. Local-depth sums along the upwind pathways of each seed's run.
  std::vector<double> sums[2];
  for (int k = 0; k < 2; ++k) {
    const size_t sample = k == 0 ? pairs[best].i : pairs[best].j;
    sums[k].assign(static_cast<size_t>(nv), kInf);
    for (size_t q = 0; q < verts.size(); ++q) {
      sums[k][static_cast<size_t>(verts[q])] = sample_sums[sample][q];
    }
  }

  // 4. Vertex labels, then face labels by majority; face means of the sums for e1.
  const size_t m = faces.size();
  std::vector<int32_t> initial(m, 0);
  std::vector<double> mean0(m), mean1(m);
  double lo = kInf, hi = -kInf;
  for (size_t i = 0; i < m; ++i) {
    const Tri& t = mesh.triangle(faces[i]);
    int votes = 0;
    double s0 = 0.0, s1 = 0.0;
    for (int32_t v : t) {
      const double a = sums[0][static_cast<size_t>(v)], b = sums[1][static_cast<size_t>(v)];
      votes += b < a ? 1 : 0;
      s0 += a;
      s1 += b;
    }
    initial[i] = votes >= 2 ? 1 : 0;
    mean0[i] = s0 / 3.0;
    mean1[i] = s1 / 3.0;
    for (double s : {mean0[i], mean1[i]}) {
      if (std::isfinite(s)) {
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
    }
  }

  // 5. Smoothing with e1 from the normalised sums and e3 only.
  double shift = 0.0;
  if (std::isfinite(lo) && lo <= 0.0) {
    const double tau = hi > lo ? 1e-6 * (hi - lo) : 1e-12;
    shift = tau - lo;
  }
  std::vector<double> prob(2 * m);
  for (size_t i = 0; i < m; ++i) {
    const double a = mean0[i] + shift, b = mean1[i] + shift;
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
  CutEnergy energy;
  energy.lambda = 0.0;
  energy.use_angle_term = false;
  energy.use_sdf_term = true;
  energy.mu = params.mu;
  energy.eps = params.eps;
  energy.normalize_edge_lengths = params.normalize_edge_lengths;
  const LabelingProblem problem = face_cut_problem(topo, faces, prob, 2, nsdf, energy);
  const std::vector<int32_t> labels = alpha_expansion(problem, initial, params.max_cycles);
  for (size_t i = 0; i < m; ++i) result.changed_by_smoothing += labels[i] != initial[i] ? 1 : 0;

  result.faces[0].clear();
  for (size_t i = 0; i < m; ++i) result.faces[labels[i] != 0 ? 1 : 0].push_back(faces[i]);
  result.split = !result.faces[0].empty() && !result.faces[1].empty();
  if (!result.split) {
    result.faces[0] = faces;
    result.faces[1].clear();
    return result;
  }
  for (size_t k = 0; k < part_faces.size(); ++k) {
    const size_t i = static_cast<size_t>(
        std::lower_bound(faces.begin(), faces.end(), part_faces[k]) - faces.begin());
    result.labels[k] = labels[i];
  }
  return result;
}

}  // namespace cefm
