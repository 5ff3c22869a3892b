// EM for 1-D Gaussian mixtures: recovery of seeded synthetic mixtures, determinism,
// degenerate input, BIC choice of k.
#include "method/gmm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace cefm {
namespace {

struct Component {
  double weight, mean, sd;
};

// Seeded samples by Box-Muller on std::mt19937_64 (both portable), component by weight.
std::vector<double> sample_mixture(const std::vector<Component>& comps, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto unit = [&rng] { return (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0; };
  std::vector<double> x;
  x.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    double u = unit(), acc = 0.0;
    size_t c = 0;
    for (; c + 1 < comps.size(); ++c) {
      acc += comps[c].weight;
      if (u < acc) break;
    }
    const double z = std::sqrt(-2.0 * std::log(unit())) * std::cos(6.283185307179586 * unit());
    x.push_back(comps[c].mean + comps[c].sd * z);
  }
  return x;
}

void expect_recovers(const std::vector<Component>& truth, const Gmm& gmm) {
  ASSERT_EQ(gmm.means.size(), truth.size());
  for (size_t j = 0; j < truth.size(); ++j) {
    EXPECT_NEAR(gmm.means[j], truth[j].mean, 0.01) << "component " << j;
    EXPECT_NEAR(std::sqrt(gmm.variances[j]), truth[j].sd, 0.15 * truth[j].sd) << "component " << j;
    EXPECT_NEAR(gmm.weights[j], truth[j].weight, 0.03) << "component " << j;
  }
}

TEST(Gmm, RecoversTwoComponents) {
  const std::vector<Component> truth = {{0.4, 0.2, 0.05}, {0.6, 0.7, 0.08}};
  const auto x = sample_mixture(truth, 5000, 11);
  const Gmm gmm = fit_gmm(x, 2, GmmParams{});
  expect_recovers(truth, gmm);
  EXPECT_GT(gmm.iterations, 0);
  EXPECT_TRUE(std::isfinite(gmm.log_likelihood));
}

TEST(Gmm, RecoversThreeComponents) {
  const std::vector<Component> truth = {{0.3, 0.15, 0.03}, {0.3, 0.5, 0.05}, {0.4, 0.85, 0.04}};
  const auto x = sample_mixture(truth, 6000, 23);
  const Gmm gmm = fit_gmm(x, 3, GmmParams{});
  expect_recovers(truth, gmm);
}

TEST(Gmm, ComponentsSortedByMeanAndWeightsSumToOne) {
  const std::vector<Component> truth = {{0.5, 0.8, 0.05}, {0.2, 0.1, 0.05}, {0.3, 0.45, 0.05}};
  const auto x = sample_mixture(truth, 3000, 5);
  const Gmm gmm = fit_gmm(x, 3, GmmParams{});
  double sum = 0.0;
  for (size_t j = 0; j < 3; ++j) {
    sum += gmm.weights[j];
    if (j > 0) {
      EXPECT_LT(gmm.means[j - 1], gmm.means[j]);
    }
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

TEST(Gmm, DeterministicForASeed) {
  const auto x = sample_mixture({{0.5, 0.3, 0.1}, {0.5, 0.6, 0.1}}, 2000, 99);
  const Gmm a = fit_gmm(x, 3, GmmParams{});
  const Gmm b = fit_gmm(x, 3, GmmParams{});
  EXPECT_EQ(a.means, b.means);
  EXPECT_EQ(a.variances, b.variances);
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(a.log_likelihood, b.log_likelihood);
  EXPECT_EQ(a.iterations, b.iterations);
}

TEST(Gmm, PosteriorsAreRowsOfProbabilities) {
  const std::vector<Component> truth = {{0.5, 0.25, 0.05}, {0.5, 0.75, 0.05}};
  const auto x = sample_mixture(truth, 1000, 3);
  const Gmm gmm = fit_gmm(x, 2, GmmParams{});
  const auto post = gmm_posteriors(gmm, x);
  ASSERT_EQ(post.size(), x.size() * 2);
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(post[2 * i] + post[2 * i + 1], 1.0, 1e-12);
    EXPECT_GE(post[2 * i], 0.0);
  }
  // A value at the low mean belongs to component 0, one at the high mean to component 1.
  const auto probe = gmm_posteriors(gmm, {0.25, 0.75});
  EXPECT_GT(probe[0], 0.99);
  EXPECT_GT(probe[3], 0.99);
}

TEST(Gmm, EqualValuesGiveNoNaN) {
  const std::vector<double> x(500, 0.5);
  GmmParams params;
  const Gmm gmm = fit_gmm(x, 3, params);
  EXPECT_TRUE(std::isfinite(gmm.log_likelihood));
  for (size_t j = 0; j < 3; ++j) {
    EXPECT_TRUE(std::isfinite(gmm.means[j]));
    EXPECT_TRUE(std::isfinite(gmm.weights[j]));
    EXPECT_GE(gmm.variances[j], params.variance_floor);
  }
  const auto post = gmm_posteriors(gmm, x);
  for (size_t i = 0; i < x.size(); ++i) {
    double s = 0.0;
    for (size_t j = 0; j < 3; ++j) {
      ASSERT_TRUE(std::isfinite(post[i * 3 + j]));
      s += post[i * 3 + j];
    }
    EXPECT_NEAR(s, 1.0, 1e-12);
  }
  EXPECT_EQ(choose_clusters_bic(x, params), params.auto_min_clusters);
}

TEST(Gmm, SingleValueAndMoreComponentsThanValues) {
  const Gmm one = fit_gmm({0.3}, 2, GmmParams{});
  EXPECT_TRUE(std::isfinite(one.log_likelihood));
  const Gmm few = fit_gmm({0.1, 0.9}, 4, GmmParams{});
  EXPECT_TRUE(std::isfinite(few.log_likelihood));
  for (double w : few.weights) EXPECT_TRUE(std::isfinite(w));
}

TEST(Gmm, BicChoosesTheTrueCount) {
  GmmParams params;
  params.clusters = 0;
  const auto two = sample_mixture({{0.5, 0.2, 0.04}, {0.5, 0.7, 0.05}}, 4000, 7);
  EXPECT_EQ(choose_clusters_bic(two, params), 2);
  EXPECT_EQ(resolve_clusters(two, params), 2);
  const auto three =
      sample_mixture({{0.3, 0.15, 0.03}, {0.3, 0.5, 0.04}, {0.4, 0.85, 0.03}}, 4000, 8);
  EXPECT_EQ(choose_clusters_bic(three, params), 3);
  params.clusters = 2;
  EXPECT_EQ(resolve_clusters(three, params), 2);
}

TEST(Gmm, HistogramFitMatchesTheExactFit) {
  // 20,000 values, far more than the 512 bins: the histogram fit must land on the same
  // mixture as EM on every value, with both initialisations.
  const std::vector<Component> truth = {{0.3, 0.2, 0.04}, {0.45, 0.55, 0.06}, {0.25, 0.85, 0.03}};
  const auto x = sample_mixture(truth, 20000, 11);
  for (const auto init : {GmmParams::Init::kQuantiles, GmmParams::Init::kKmeansPlusPlus}) {
    GmmParams exact, binned;
    exact.init = binned.init = init;
    exact.histogram_bins = 0;
    binned.histogram_bins = 512;
    const Gmm a = fit_gmm(x, 3, exact);
    const Gmm b = fit_gmm(x, 3, binned);
    expect_recovers(truth, a);
    expect_recovers(truth, b);
    for (size_t j = 0; j < 3; ++j) {
      EXPECT_NEAR(a.means[j], b.means[j], 1e-3);
      EXPECT_NEAR(std::sqrt(a.variances[j]), std::sqrt(b.variances[j]), 1e-3);
      EXPECT_NEAR(a.weights[j], b.weights[j], 2e-3);
    }
    // The bins' spread is kept, so the likelihood is that of the values, up to the
    // responsibilities being constant inside a bin.
    EXPECT_NEAR(a.log_likelihood, b.log_likelihood, 1e-3 * std::abs(a.log_likelihood));
  }
}

TEST(Gmm, ResolvedFitIsTheFitOfTheChosenCount) {
  GmmParams params;
  params.clusters = 0;
  const auto three =
      sample_mixture({{0.3, 0.15, 0.03}, {0.3, 0.5, 0.04}, {0.4, 0.85, 0.03}}, 4000, 8);
  const Gmm chosen = fit_gmm_resolved(three, params);
  const Gmm direct = fit_gmm(three, resolve_clusters(three, params), params);
  ASSERT_EQ(chosen.means.size(), 3u);
  EXPECT_EQ(chosen.means, direct.means);
  EXPECT_EQ(chosen.variances, direct.variances);
  EXPECT_EQ(chosen.weights, direct.weights);
  params.clusters = 2;
  EXPECT_EQ(fit_gmm_resolved(three, params).means.size(), 2u);
}

TEST(Gmm, RejectsBrokenInput) {
  EXPECT_THROW(fit_gmm({}, 2, GmmParams{}), std::invalid_argument);
  EXPECT_THROW(fit_gmm({0.1, 0.2}, 0, GmmParams{}), std::invalid_argument);
  EXPECT_THROW(fit_gmm({0.1, std::nan("")}, 2, GmmParams{}), std::invalid_argument);
  GmmParams negative_bins;
  negative_bins.histogram_bins = -1;
  EXPECT_THROW(fit_gmm({0.1, 0.2}, 2, negative_bins), std::invalid_argument);
  GmmParams negative_k;
  negative_k.clusters = -1;
  EXPECT_THROW(fit_gmm_resolved({0.1, 0.2}, negative_k), std::invalid_argument);
}

}  // namespace
}  // namespace cefm
