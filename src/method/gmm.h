// Gaussian mixture fitted by expectation-maximisation to 1-D values (paper Sec. 3.1, the
// normalised SDF of every face; EM as in Bilmes 1997).
//
// Input: n finite values (normally in [0,1]) and the number of components k. Output: k
// weights, means and variances, sorted by mean so that label i is always the i-th lowest
// Gaussian; posteriors are n x k, row-major, each row summing to 1. Initial centres are the
// k quantiles of the values, or k-means++ with the seed of GmmParams (std::mt19937_64, whose
// output the C++ standard fixes), then Lloyd; results are identical on every platform. Variances never fall below
// GmmParams::variance_floor, so equal values give finite, equal posteriors (never NaN).
// Above GmmParams::histogram_bins values, EM runs on a histogram of them (each bin's count,
// mean and spread), so its cost stops growing with n; posteriors are always per value.
#pragma once

#include <cefm/params.h>

#include <vector>

namespace cefm {

struct Gmm {
  std::vector<double> weights;    // k, sum to 1
  std::vector<double> means;      // k, ascending
  std::vector<double> variances;  // k, each >= GmmParams::variance_floor
  double log_likelihood = 0.0;    // sum over values of log p(x)
  int iterations = 0;             // EM iterations run
};

// Fits k components. Throws std::invalid_argument if x is empty, k < 1 or a value is not
// finite.
Gmm fit_gmm(const std::vector<double>& x, int k, const GmmParams& params);

// Posterior P(component j | x_i), row-major #x by k.
std::vector<double> gmm_posteriors(const Gmm& gmm, const std::vector<double>& x);

// The k in [auto_min_clusters, auto_max_clusters] with the lowest Bayesian information
// criterion -2 log L + (3k - 1) log n (Schwarz 1978); ties go to the smaller k. Used when
// GmmParams::clusters == 0.
int choose_clusters_bic(const std::vector<double>& x, const GmmParams& params);

// GmmParams::clusters, or choose_clusters_bic when it is 0.
int resolve_clusters(const std::vector<double>& x, const GmmParams& params);

// fit_gmm with k = resolve_clusters(x, params), without fitting the chosen k twice; the
// mixture's size is the k used.
Gmm fit_gmm_resolved(const std::vector<double>& x, const GmmParams& params);

}  // namespace cefm
