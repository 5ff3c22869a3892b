// EM for a 1-D Gaussian mixture (Bilmes 1997), initialised by quantiles or k-means++ (Arthur
// and Vassilvitskii 2007) followed by Lloyd iterations, deterministic for a given seed.
#include "method/gmm.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace cefm {
namespace {

constexpr double kLogTwoPi = 1.8378770664093454835606594728112;

void check_input(const std::vector<double>& x, int k) {
  if (x.empty()) throw std::invalid_argument("fit_gmm: no values");
  if (k < 1) throw std::invalid_argument("fit_gmm: k must be >= 1, got " + std::to_string(k));
  for (double v : x) {
    if (!std::isfinite(v)) throw std::invalid_argument("fit_gmm: non-finite value");
  }
}

// Uniform double in [0,1) from the top 53 bits of one draw (portable, unlike
// std::uniform_real_distribution whose algorithm the standard leaves open).
double unit_draw(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

// The values EM sees: each point i stands for w[i] values whose mean is x[i] and whose
// spread around x[i] has second moment within[i]. Without binning every value is its own
// point (w = 1, within = 0); with binning a point is one non-empty histogram bin, and the
// M-step, which adds `within`, gives the same sums as the raw values would for
// responsibilities that are constant inside a bin.
struct Samples {
  std::vector<double> x, w, within;
  double total = 0.0;  // sum of w: the number of values
};

Samples make_samples(const std::vector<double>& values, int bins) {
  Samples s;
  const size_t n = values.size();
  s.total = static_cast<double>(n);
  const auto [lo_it, hi_it] = std::minmax_element(values.begin(), values.end());
  const double lo = *lo_it, hi = *hi_it;
  if (bins <= 0 || n <= static_cast<size_t>(bins) || !(hi > lo)) {
    s.x = values;
    s.w.assign(n, 1.0);
    s.within.assign(n, 0.0);
    return s;
  }
  const size_t nb = static_cast<size_t>(bins);
  const double scale = static_cast<double>(nb) / (hi - lo);
  std::vector<size_t> bin(n);
  std::vector<double> count(nb, 0.0), sum(nb, 0.0), sq(nb, 0.0);
  for (size_t i = 0; i < n; ++i) {
    bin[i] = std::min(nb - 1, static_cast<size_t>((values[i] - lo) * scale));
    count[bin[i]] += 1.0;
    sum[bin[i]] += values[i];
  }
  for (size_t b = 0; b < nb; ++b) {
    if (count[b] > 0.0) sum[b] /= count[b];  // now the bin's mean
  }
  for (size_t i = 0; i < n; ++i) {
    const double d = values[i] - sum[bin[i]];
    sq[bin[i]] += d * d;
  }
  for (size_t b = 0; b < nb; ++b) {
    if (count[b] == 0.0) continue;
    s.x.push_back(sum[b]);
    s.w.push_back(count[b]);
    s.within.push_back(sq[b] / count[b]);
  }
  return s;
}

// The k weighted quantiles (j + 1/2) / k of the samples, j = 0..k-1.
std::vector<double> quantile_centres(const Samples& s, int k) {
  std::vector<size_t> order(s.x.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return s.x[a] < s.x[b]; });
  std::vector<double> centres;
  double acc = 0.0;
  size_t i = 0;
  for (int j = 0; j < k; ++j) {
    const double target = (j + 0.5) / k * s.total;
    while (i + 1 < order.size() && acc + s.w[order[i]] < target) acc += s.w[order[i++]];
    centres.push_back(s.x[order[i]]);
  }
  return centres;
}

// Weighted k-means++ seeding (or quantiles), then Lloyd iterations; returns k centres (not
// sorted).
std::vector<double> kmeans_centres(const Samples& s, int k, uint64_t seed, GmmParams::Init init) {
  const std::vector<double>& x = s.x;
  const size_t n = x.size();
  std::mt19937_64 rng(seed);
  // The point where the running weight first exceeds u (the last one if rounding leaves
  // u beyond every sum).
  const auto pick_by = [&](const std::vector<double>& weight, double total) {
    const double u = unit_draw(rng) * total;
    double acc = 0.0;
    for (size_t i = 0; i < n; ++i) {
      acc += weight[i];
      if (acc > u && weight[i] > 0.0) return i;
    }
    return n - 1;
  };
  std::vector<double> centres;
  centres.reserve(static_cast<size_t>(k));
  if (init == GmmParams::Init::kQuantiles) {
    centres = quantile_centres(s, k);
  } else {
    centres.push_back(x[pick_by(s.w, s.total)]);
  }
  std::vector<double> d2(n);
  for (size_t i = 0; i < n; ++i) d2[i] = s.w[i] * (x[i] - centres[0]) * (x[i] - centres[0]);
  while (static_cast<int>(centres.size()) < k) {
    const double total = std::accumulate(d2.begin(), d2.end(), 0.0);
    // Every value already a centre: any point will do.
    const size_t pick = total > 0.0 ? pick_by(d2, total) : static_cast<size_t>(rng() % n);
    const double c = x[pick];
    centres.push_back(c);
    for (size_t i = 0; i < n; ++i) d2[i] = std::min(d2[i], s.w[i] * (x[i] - c) * (x[i] - c));
  }
  // Lloyd iterations: a few dozen suffice in 1-D; stop when no assignment changes.
  std::vector<int> assign(n, -1);
  std::vector<double> sum(static_cast<size_t>(k));
  std::vector<double> count(static_cast<size_t>(k));
  for (int iter = 0; iter < 100; ++iter) {
    bool changed = false;
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0.0);
    for (size_t i = 0; i < n; ++i) {
      int best = 0;
      double best_d = std::abs(x[i] - centres[0]);
      for (int j = 1; j < k; ++j) {
        const double d = std::abs(x[i] - centres[static_cast<size_t>(j)]);
        if (d < best_d) {
          best_d = d;
          best = j;
        }
      }
      if (assign[i] != best) changed = true;
      assign[i] = best;
      sum[static_cast<size_t>(best)] += s.w[i] * x[i];
      count[static_cast<size_t>(best)] += s.w[i];
    }
    for (int j = 0; j < k; ++j) {
      if (count[static_cast<size_t>(j)] > 0.0) {
        centres[static_cast<size_t>(j)] = sum[static_cast<size_t>(j)] / count[static_cast<size_t>(j)];
      }
    }
    if (!changed) break;
  }
  return centres;
}

// E-step: responsibilities (#x by k) and the weighted log-likelihood of x under gmm.
// Components of weight 0 get responsibility 0. `w` may be empty (every weight 1).
double expectation(const Gmm& gmm, const std::vector<double>& x, const std::vector<double>& w,
                   std::vector<double>& resp) {
  const size_t k = gmm.means.size();
  resp.resize(x.size() * k);
  std::vector<double> log_norm(k), inv_var(k);
  for (size_t j = 0; j < k; ++j) {
    log_norm[j] = gmm.weights[j] > 0.0
                      ? std::log(gmm.weights[j]) - 0.5 * (kLogTwoPi + std::log(gmm.variances[j]))
                      : -std::numeric_limits<double>::infinity();
    inv_var[j] = 0.5 / gmm.variances[j];
  }
  double ll = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    double* r = resp.data() + i * k;
    double top = -std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < k; ++j) {
      if (gmm.weights[j] > 0.0) {
        const double d = x[i] - gmm.means[j];
        r[j] = log_norm[j] - d * d * inv_var[j];
        top = std::max(top, r[j]);
      }
    }
    double s = 0.0;
    for (size_t j = 0; j < k; ++j) {
      if (gmm.weights[j] > 0.0) {
        // The largest term is exp(0) = 1 exactly: no call for it.
        const double e = r[j] - top;
        r[j] = e == 0.0 ? 1.0 : std::exp(e);
        s += r[j];
      } else {
        r[j] = 0.0;
      }
    }
    const double inv_s = 1.0 / s;
    for (size_t j = 0; j < k; ++j) r[j] *= inv_s;
    ll += (w.empty() ? 1.0 : w[i]) * (top + std::log(s));
  }
  return ll;
}

// M-step: new weights, means and (floored) variances from the responsibilities.
void maximization(const Samples& s, const std::vector<double>& resp, double floor, Gmm& gmm) {
  const size_t k = gmm.means.size();
  const std::vector<double>& x = s.x;
  for (size_t j = 0; j < k; ++j) {
    double nk = 0.0;
    double sx = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double wr = s.w[i] * resp[i * k + j];
      nk += wr;
      sx += wr * x[i];
    }
    if (!(nk > 0.0)) {  // a component nothing belongs to keeps its place with weight 0
      gmm.weights[j] = 0.0;
      continue;
    }
    const double mean = sx / nk;
    double sv = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double d = x[i] - mean;
      sv += s.w[i] * resp[i * k + j] * (d * d + s.within[i]);
    }
    gmm.weights[j] = nk / s.total;
    gmm.means[j] = mean;
    gmm.variances[j] = std::max(sv / nk, floor);
  }
}

void sort_by_mean(Gmm& gmm) {
  const size_t k = gmm.means.size();
  std::vector<size_t> order(k);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (gmm.means[a] != gmm.means[b]) return gmm.means[a] < gmm.means[b];
    return gmm.variances[a] < gmm.variances[b];
  });
  Gmm sorted = gmm;
  for (size_t j = 0; j < k; ++j) {
    sorted.weights[j] = gmm.weights[order[j]];
    sorted.means[j] = gmm.means[order[j]];
    sorted.variances[j] = gmm.variances[order[j]];
  }
  gmm = std::move(sorted);
}

Gmm fit_samples(const Samples& s, int k, const GmmParams& params) {
  const std::vector<double>& x = s.x;
  const size_t n = x.size();
  const size_t kk = static_cast<size_t>(k);
  Gmm gmm;
  gmm.means = kmeans_centres(s, k, params.seed, params.init);
  gmm.weights.assign(kk, 0.0);
  gmm.variances.assign(kk, 0.0);
  // Initial weights and variances from the nearest-centre assignment.
  std::vector<double> count(kk, 0.0), sq(kk, 0.0);
  for (size_t i = 0; i < n; ++i) {
    size_t best = 0;
    for (size_t j = 1; j < kk; ++j) {
      if (std::abs(x[i] - gmm.means[j]) < std::abs(x[i] - gmm.means[best])) best = j;
    }
    count[best] += s.w[i];
    sq[best] += s.w[i] * ((x[i] - gmm.means[best]) * (x[i] - gmm.means[best]) + s.within[i]);
  }
  double overall_var = 0.0;
  {
    double mean = 0.0;
    for (size_t i = 0; i < n; ++i) mean += s.w[i] * x[i];
    mean /= s.total;
    for (size_t i = 0; i < n; ++i) overall_var += s.w[i] * ((x[i] - mean) * (x[i] - mean) + s.within[i]);
    overall_var /= s.total;
  }
  for (size_t j = 0; j < kk; ++j) {
    gmm.weights[j] = count[j] / s.total;
    gmm.variances[j] =
        std::max(count[j] > 0.0 ? sq[j] / count[j] : overall_var, params.variance_floor);
  }

  std::vector<double> resp;
  double ll = expectation(gmm, x, s.w, resp);
  gmm.iterations = 0;
  for (int it = 0; it < params.max_iterations; ++it) {
    maximization(s, resp, params.variance_floor, gmm);
    const double next = expectation(gmm, x, s.w, resp);
    gmm.iterations = it + 1;
    // Relative change (absolute when |L| < 1, so a likelihood near 0 cannot stall the test).
    const bool converged = std::abs(next - ll) <= params.tolerance * std::max(std::abs(ll), 1.0);
    ll = next;
    if (converged) break;
  }
  gmm.log_likelihood = ll;
  sort_by_mean(gmm);
  return gmm;
}

void check_params(const GmmParams& params) {
  if (!(params.variance_floor > 0.0)) {
    throw std::invalid_argument("fit_gmm: variance_floor must be > 0");
  }
  if (params.histogram_bins < 0) throw std::invalid_argument("fit_gmm: histogram_bins < 0");
}

// The fit with the lowest BIC over [auto_min_clusters, auto_max_clusters].
Gmm fit_best_bic(const Samples& s, const GmmParams& params) {
  if (params.auto_min_clusters < 1 || params.auto_max_clusters < params.auto_min_clusters) {
    throw std::invalid_argument("choose_clusters_bic: need 1 <= auto_min <= auto_max");
  }
  const double log_n = std::log(s.total);
  // The candidate fits are independent: they run in parallel, and are compared in order of k.
  const int first = params.auto_min_clusters;
  std::vector<Gmm> fits(static_cast<size_t>(params.auto_max_clusters - first + 1));
  parallel_for(fits.size(), 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      fits[i] = fit_samples(s, first + static_cast<int>(i), params);
    }
  });
  Gmm best;
  double best_bic = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < fits.size(); ++i) {
    const int k = first + static_cast<int>(i);
    const double bic = -2.0 * fits[i].log_likelihood + (3.0 * k - 1.0) * log_n;
    if (bic < best_bic || best.means.empty()) {
      best_bic = bic;
      best = std::move(fits[i]);
    }
  }
  return best;
}

}  // namespace

Gmm fit_gmm(const std::vector<double>& x, int k, const GmmParams& params) {
  check_input(x, k);
  check_params(params);
  return fit_samples(make_samples(x, params.histogram_bins), k, params);
}

std::vector<double> gmm_posteriors(const Gmm& gmm, const std::vector<double>& x) {
  const size_t k = gmm.means.size();
  if (k == 0 || gmm.weights.size() != k || gmm.variances.size() != k) {
    throw std::invalid_argument("gmm_posteriors: malformed mixture");
  }
  for (size_t j = 0; j < k; ++j) {
    if (!(gmm.variances[j] > 0.0) || !(gmm.weights[j] >= 0.0)) {
      throw std::invalid_argument("gmm_posteriors: variances must be > 0, weights >= 0");
    }
  }
  if (!(std::accumulate(gmm.weights.begin(), gmm.weights.end(), 0.0) > 0.0)) {
    throw std::invalid_argument("gmm_posteriors: all weights are 0");
  }
  for (double v : x) {
    if (!std::isfinite(v)) throw std::invalid_argument("gmm_posteriors: non-finite value");
  }
  std::vector<double> resp;
  expectation(gmm, x, {}, resp);
  return resp;
}

int choose_clusters_bic(const std::vector<double>& x, const GmmParams& params) {
  check_input(x, std::max(params.auto_min_clusters, 1));
  check_params(params);
  return static_cast<int>(fit_best_bic(make_samples(x, params.histogram_bins), params).means.size());
}

int resolve_clusters(const std::vector<double>& x, const GmmParams& params) {
  if (params.clusters > 0) return params.clusters;
  if (params.clusters < 0) throw std::invalid_argument("GmmParams::clusters must be >= 0");
  return choose_clusters_bic(x, params);
}

Gmm fit_gmm_resolved(const std::vector<double>& x, const GmmParams& params) {
  if (params.clusters < 0) throw std::invalid_argument("GmmParams::clusters must be >= 0");
  check_input(x, std::max(params.clusters, std::max(params.auto_min_clusters, 1)));
  check_params(params);
  const Samples s = make_samples(x, params.histogram_bins);
  return params.clusters > 0 ? fit_samples(s, params.clusters, params) : fit_best_bic(s, params);
}

}  // namespace cefm
