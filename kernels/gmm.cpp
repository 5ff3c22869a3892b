// EM for a 1-D Gaussian mixture (Bilmes 1997), k-means++ initialisation (Arthur and
// Vassilvitskii 2007) followed by Lloyd iterations, deterministic for a given seed.
#include "kernels/gmm.h"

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

// k-means++ seeding, then Lloyd iterations; returns k centres (not sorted).
std::vector<double> kmeans_centres(const std::vector<double>& x, int k, uint64_t seed) {
  const size_t n = x.size();
  std::mt19937_64 rng(seed);
  std::vector<double> centres;
  centres.reserve(static_cast<size_t>(k));
  centres.push_back(x[static_cast<size_t>(rng() % n)]);
  std::vector<double> d2(n);
  for (size_t i = 0; i < n; ++i) d2[i] = (x[i] - centres[0]) * (x[i] - centres[0]);
  while (static_cast<int>(centres.size()) < k) {
    const double total = std::accumulate(d2.begin(), d2.end(), 0.0);
    size_t pick = 0;
    if (total > 0.0) {
      const double u = unit_draw(rng) * total;
      double acc = 0.0;
      pick = n - 1;
      for (size_t i = 0; i < n; ++i) {
        acc += d2[i];
        if (acc > u && d2[i] > 0.0) {
          pick = i;
          break;
        }
      }
    } else {
      pick = static_cast<size_t>(rng() % n);  // every value is already a centre
    }
    const double c = x[pick];
    centres.push_back(c);
    for (size_t i = 0; i < n; ++i) d2[i] = std::min(d2[i], (x[i] - c) * (x[i] - c));
  }
  // Lloyd iterations: a few dozen suffice in 1-D; stop when no assignment changes.
  std::vector<int> assign(n, -1);
  std::vector<double> sum(static_cast<size_t>(k));
  std::vector<size_t> count(static_cast<size_t>(k));
  for (int iter = 0; iter < 100; ++iter) {
    bool changed = false;
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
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
      sum[static_cast<size_t>(best)] += x[i];
      ++count[static_cast<size_t>(best)];
    }
    for (int j = 0; j < k; ++j) {
      if (count[static_cast<size_t>(j)] > 0) {
        centres[static_cast<size_t>(j)] =
            sum[static_cast<size_t>(j)] / static_cast<double>(count[static_cast<size_t>(j)]);
      }
    }
    if (!changed) break;
  }
  return centres;
}

// E-step: responsibilities (n x k) and the log-likelihood of x under gmm. Components of
// weight 0 get responsibility 0.
double expectation(const Gmm& gmm, const std::vector<double>& x, std::vector<double>& resp) {
  const size_t k = gmm.means.size();
  resp.resize(x.size() * k);
  std::vector<double> log_norm(k);
  for (size_t j = 0; j < k; ++j) {
    log_norm[j] = gmm.weights[j] > 0.0
                      ? std::log(gmm.weights[j]) - 0.5 * (kLogTwoPi + std::log(gmm.variances[j]))
                      : -std::numeric_limits<double>::infinity();
  }
  double ll = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    double* r = resp.data() + i * k;
    double top = -std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < k; ++j) {
      if (gmm.weights[j] > 0.0) {
        const double d = x[i] - gmm.means[j];
        r[j] = log_norm[j] - 0.5 * d * d / gmm.variances[j];
        top = std::max(top, r[j]);
      }
    }
    double s = 0.0;
    for (size_t j = 0; j < k; ++j) {
      if (gmm.weights[j] > 0.0) {
        r[j] = std::exp(r[j] - top);
        s += r[j];
      } else {
        r[j] = 0.0;
      }
    }
    for (size_t j = 0; j < k; ++j) r[j] /= s;
    ll += top + std::log(s);
  }
  return ll;
}

// M-step: new weights, means and (floored) variances from the responsibilities.
void maximization(const std::vector<double>& x, const std::vector<double>& resp, double floor,
                  Gmm& gmm) {
  const size_t k = gmm.means.size();
  const double n = static_cast<double>(x.size());
  for (size_t j = 0; j < k; ++j) {
    double nk = 0.0;
    double sx = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      nk += resp[i * k + j];
      sx += resp[i * k + j] * x[i];
    }
    if (!(nk > 0.0)) {  // a component nothing belongs to keeps its place with weight 0
      gmm.weights[j] = 0.0;
      continue;
    }
    const double mean = sx / nk;
    double sv = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double d = x[i] - mean;
      sv += resp[i * k + j] * d * d;
    }
    gmm.weights[j] = nk / n;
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

}  // namespace

Gmm fit_gmm(const std::vector<double>& x, int k, const GmmParams& params) {
  check_input(x, k);
  if (!(params.variance_floor > 0.0)) {
    throw std::invalid_argument("fit_gmm: variance_floor must be > 0");
  }
  const size_t n = x.size();
  const size_t kk = static_cast<size_t>(k);
  Gmm gmm;
  gmm.means = kmeans_centres(x, k, params.seed);
  gmm.weights.assign(kk, 0.0);
  gmm.variances.assign(kk, 0.0);
  // Initial weights and variances from the nearest-centre assignment.
  std::vector<double> count(kk, 0.0), sq(kk, 0.0);
  for (size_t i = 0; i < n; ++i) {
    size_t best = 0;
    for (size_t j = 1; j < kk; ++j) {
      if (std::abs(x[i] - gmm.means[j]) < std::abs(x[i] - gmm.means[best])) best = j;
    }
    count[best] += 1.0;
    sq[best] += (x[i] - gmm.means[best]) * (x[i] - gmm.means[best]);
  }
  double overall_var = 0.0;
  {
    const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
    for (double v : x) overall_var += (v - mean) * (v - mean);
    overall_var /= static_cast<double>(n);
  }
  for (size_t j = 0; j < kk; ++j) {
    gmm.weights[j] = count[j] / static_cast<double>(n);
    gmm.variances[j] =
        std::max(count[j] > 0.0 ? sq[j] / count[j] : overall_var, params.variance_floor);
  }

  std::vector<double> resp;
  double ll = expectation(gmm, x, resp);
  gmm.iterations = 0;
  for (int it = 0; it < params.max_iterations; ++it) {
    maximization(x, resp, params.variance_floor, gmm);
    const double next = expectation(gmm, x, resp);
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
  expectation(gmm, x, resp);
  return resp;
}

int choose_clusters_bic(const std::vector<double>& x, const GmmParams& params) {
  if (params.auto_min_clusters < 1 || params.auto_max_clusters < params.auto_min_clusters) {
    throw std::invalid_argument("choose_clusters_bic: need 1 <= auto_min <= auto_max");
  }
  check_input(x, params.auto_min_clusters);
  const double log_n = std::log(static_cast<double>(x.size()));
  int best_k = params.auto_min_clusters;
  double best_bic = std::numeric_limits<double>::infinity();
  for (int k = params.auto_min_clusters; k <= params.auto_max_clusters; ++k) {
    const Gmm gmm = fit_gmm(x, k, params);
    const double bic = -2.0 * gmm.log_likelihood + (3.0 * k - 1.0) * log_n;
    if (bic < best_bic) {
      best_bic = bic;
      best_k = k;
    }
  }
  return best_k;
}

int resolve_clusters(const std::vector<double>& x, const GmmParams& params) {
  if (params.clusters > 0) return params.clusters;
  if (params.clusters < 0) throw std::invalid_argument("GmmParams::clusters must be >= 0");
  return choose_clusters_bic(x, params);
}

}  // namespace cefm
