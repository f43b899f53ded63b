// IQM (scipy's trim_mean with 0.25), percentile bootstrap intervals and the
// probability of improvement.
#include <aerograd/stats/interval_estimates.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

void expect_invalid(const std::function<void()>& call, const std::string& fragment) {
  try {
    call();
    ADD_FAILURE() << "no std::invalid_argument; expected a message containing '" << fragment << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

const std::vector<double> kSac{84.2, 79.1, 85.8, 80.7, 81.3};
const std::vector<double> kPpo{73.8, 68.1, 75.2, 72.4, 68.9};

TEST(TrimMean, CutsFloorOfProportionTimesNFromEachEnd) {
  // 5 values: floor(1.25) = 1 cut each end. Sorted {1, 2, 4, 5, 100}: (2 + 4 + 5) / 3.
  const std::vector<double> five{5, 1, 4, 2, 100};
  EXPECT_NEAR(ag::stats::iqm(five), 11.0 / 3.0, 1e-14);
  // 8 values: floor(2) = 2 cut each end. Sorted {-20, 1, 2, 3, 4, 7, 10, 50}:
  // (2 + 3 + 4 + 7) / 4 = 4.
  const std::vector<double> eight{10, 1, 50, 2, 3, 7, 4, -20};
  EXPECT_NEAR(ag::stats::iqm(eight), 4.0, 1e-14);
  // 3 values: floor(0.75) = 0, the plain mean.
  const std::vector<double> three{1, 2, 9};
  EXPECT_NEAR(ag::stats::iqm(three), 4.0, 1e-14);
  // 10 values, proportion 0.1: one cut each end. {0..9}: mean of 1..8 = 4.5.
  const std::vector<double> ten{9, 0, 8, 1, 7, 2, 6, 3, 5, 4};
  EXPECT_NEAR(ag::stats::trim_mean(ten, 0.1), 4.5, 1e-14);
  EXPECT_NEAR(ag::stats::trim_mean(three, 0.0), 4.0, 1e-14);
  // SAC's seeds: sorted {79.1, 80.7, 81.3, 84.2, 85.8} -> (80.7 + 81.3 + 84.2) / 3 = 82.0666...
  EXPECT_NEAR(ag::stats::iqm(kSac), (80.7 + 81.3 + 84.2) / 3.0, 1e-12);
}

TEST(TrimMean, MultiTaskIqmPoolsAllScores) {
  // Tasks {1, 2, 3} and {10, 20, 30, 40, 50}: pooled sorted
  // {1, 2, 3, 10, 20, 30, 40, 50}, cut 2 each end, middle {3, 10, 20, 30}
  // -> 15.75 (the mean of the per-task IQMs would be (2 + 30) / 2 = 16).
  EXPECT_NEAR(ag::stats::iqm(std::vector<std::vector<double>>{{1, 2, 3}, {10, 20, 30, 40, 50}}), 15.75, 1e-12);
}

TEST(Percentile, LinearInterpolationLikeNumpy) {
  const std::vector<double> sorted{1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(ag::stats::percentile_of_sorted(sorted, 0.25), 2.0);  // position 1
  EXPECT_NEAR(ag::stats::percentile_of_sorted(sorted, 0.1), 1.4, 1e-14);  // position 0.4
  EXPECT_DOUBLE_EQ(ag::stats::percentile_of_sorted(sorted, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(ag::stats::percentile_of_sorted(sorted, 1.0), 5.0);
}

TEST(IqmBootstrap, SameSeedSameIntervalContainingThePoint) {
  ag::stats::BootstrapOptions options;
  options.resamples = 5000;
  options.seed = 7;
  const auto a = ag::stats::iqm_bootstrap_ci(kSac, options);
  const auto b = ag::stats::iqm_bootstrap_ci(kSac, options);
  EXPECT_EQ(a.lower, b.lower);
  EXPECT_EQ(a.upper, b.upper);
  EXPECT_DOUBLE_EQ(a.point, ag::stats::iqm(kSac));
  EXPECT_LE(a.lower, a.point);
  EXPECT_GE(a.upper, a.point);
  EXPECT_LT(a.lower, a.upper);
  // Every resample's IQM lies within the data's range.
  EXPECT_GE(a.lower, 79.1);
  EXPECT_LE(a.upper, 85.8);
}

// With few runs the bootstrap distribution is a handful of atoms, so two
// seeds can give the very same percentiles. Ten distinct runs and several
// seeds make a seed that is ignored (all intervals equal) detectable.
const std::vector<double> kTenX{0.12, 0.47, 0.33, 0.91, 0.58, 0.76, 0.05, 0.64, 0.29, 0.83};
const std::vector<double> kTenY{0.41, 0.18, 0.66, 0.52, 0.07, 0.35, 0.79, 0.24, 0.60, 0.45};

TEST(IqmBootstrap, OtherSeedsGiveOtherIntervals) {
  ag::stats::BootstrapOptions options;
  options.resamples = 1000;
  options.seed = 1;
  const auto first = ag::stats::iqm_bootstrap_ci(kTenX, options);
  int differing = 0;
  for (std::uint64_t seed = 2; seed <= 5; ++seed) {
    options.seed = seed;
    const auto other = ag::stats::iqm_bootstrap_ci(kTenX, options);
    differing += (other.lower != first.lower || other.upper != first.upper) ? 1 : 0;
    EXPECT_DOUBLE_EQ(other.point, first.point);
  }
  EXPECT_GE(differing, 1);
}

TEST(ProbabilityOfImprovementBootstrap, OtherSeedsGiveOtherIntervals) {
  ag::stats::BootstrapOptions options;
  options.resamples = 1000;
  options.seed = 1;
  const auto first = ag::stats::probability_of_improvement_ci(kTenX, kTenY, options);
  int differing = 0;
  for (std::uint64_t seed = 2; seed <= 5; ++seed) {
    options.seed = seed;
    const auto other = ag::stats::probability_of_improvement_ci(kTenX, kTenY, options);
    differing += (other.lower != first.lower || other.upper != first.upper) ? 1 : 0;
  }
  EXPECT_GE(differing, 1);
}

TEST(IqmBootstrap, ResampleDistributionOfTwoRuns) {
  // Runs {0, 1}: with 2 values the IQM is the mean. A resample is {0,0} -> 0
  // with probability 1/4, mixed -> 0.5 with 1/2, {1,1} -> 1 with 1/4. So the
  // 2.5% and 97.5% percentiles are 0 and 1, and the 30% and 70% percentiles
  // (confidence 0.4) are both 0.5; with 20000 resamples the sampling error of
  // the 1/4 masses (about 0.003) is far from the 0.05 margins.
  const std::vector<double> runs{0.0, 1.0};
  ag::stats::BootstrapOptions options;
  options.resamples = 20000;
  options.seed = 3;
  const auto wide = ag::stats::iqm_bootstrap_ci(runs, options);
  EXPECT_DOUBLE_EQ(wide.lower, 0.0);
  EXPECT_DOUBLE_EQ(wide.upper, 1.0);
  options.confidence = 0.4;
  const auto narrow = ag::stats::iqm_bootstrap_ci(runs, options);
  EXPECT_DOUBLE_EQ(narrow.lower, 0.5);
  EXPECT_DOUBLE_EQ(narrow.upper, 0.5);
}

TEST(IqmBootstrap, StratifiedResamplingStaysWithinEachTask) {
  // Task A: five runs of 0; task B: five runs of 10. Resampling within each
  // task always gives five 0s and five 10s, whose IQM (cut 2 each end of 10)
  // is mean{0, 0, 0, 10, 10, 10} = 5: the interval collapses to the point.
  // Resampling across tasks would mix the counts and spread the interval.
  const std::vector<std::vector<double>> tasks{{0, 0, 0, 0, 0}, {10, 10, 10, 10, 10}};
  ag::stats::BootstrapOptions options;
  options.resamples = 2000;
  const auto ci = ag::stats::iqm_bootstrap_ci(tasks, options);
  EXPECT_DOUBLE_EQ(ci.point, 5.0);
  EXPECT_DOUBLE_EQ(ci.lower, 5.0);
  EXPECT_DOUBLE_EQ(ci.upper, 5.0);
}

TEST(ProbabilityOfImprovement, CountsWinsAndHalfTies) {
  // x = {1, 2, 3}, y = {2}: 1 < 2, 2 = 2 (0.5), 3 > 2 -> 1.5 / 3 = 0.5.
  const std::vector<double> x{1, 2, 3}, y{2};
  EXPECT_DOUBLE_EQ(ag::stats::probability_of_improvement(x, y), 0.5);
  // x = {3, 4}, y = {1, 2, 3}: 3 beats 1, 2 and ties 3 (2.5); 4 beats all (3)
  // -> 5.5 / 6.
  const std::vector<double> a{3, 4}, b{1, 2, 3};
  EXPECT_NEAR(ag::stats::probability_of_improvement(a, b), 5.5 / 6.0, 1e-15);
  // P(X > Y) + P(Y > X) = 1.
  EXPECT_NEAR(ag::stats::probability_of_improvement(b, a), 0.5 / 6.0, 1e-15);
  // All ties -> 1/2.
  const std::vector<double> same{4, 4};
  EXPECT_DOUBLE_EQ(ag::stats::probability_of_improvement(same, same), 0.5);
  // SAC's worst seed (79.1) beats PPO's best (75.2): 1.
  EXPECT_DOUBLE_EQ(ag::stats::probability_of_improvement(kSac, kPpo), 1.0);
}

TEST(ProbabilityOfImprovement, MultiTaskIsTheMeanOverTasks) {
  // Task 1: 0.5 (example above); task 2: 5.5 / 6 -> mean (0.5 + 11/12) / 2 = 17/24.
  const std::vector<std::vector<double>> x{{1, 2, 3}, {3, 4}}, y{{2}, {1, 2, 3}};
  EXPECT_NEAR(ag::stats::probability_of_improvement(x, y), 17.0 / 24.0, 1e-15);
}

TEST(ProbabilityOfImprovementBootstrap, DeterministicAndBounded) {
  ag::stats::BootstrapOptions options;
  options.resamples = 5000;
  options.seed = 11;
  const std::vector<double> x{0.3, 0.9, 0.5, 0.7, 0.2}, y{0.4, 0.1, 0.6, 0.35, 0.25};
  const auto a = ag::stats::probability_of_improvement_ci(x, y, options);
  const auto b = ag::stats::probability_of_improvement_ci(x, y, options);
  EXPECT_EQ(a.lower, b.lower);
  EXPECT_EQ(a.upper, b.upper);
  // Point: x beats y in 0.3:{0.1,0.25} 2, 0.9:5, 0.5:{0.4,0.1,0.35,0.25} 4,
  // 0.7:5, 0.2:{0.1} 1 -> 17 / 25.
  EXPECT_NEAR(a.point, 17.0 / 25.0, 1e-15);
  EXPECT_LE(a.lower, a.point);
  EXPECT_GE(a.upper, a.point);
  EXPECT_GE(a.lower, 0.0);
  EXPECT_LE(a.upper, 1.0);
  // Fully separated samples: every resample gives 1.
  const auto separated = ag::stats::probability_of_improvement_ci(kSac, kPpo, options);
  EXPECT_DOUBLE_EQ(separated.lower, 1.0);
  EXPECT_DOUBLE_EQ(separated.upper, 1.0);
}

TEST(IntervalEstimatesBadInput, SizesLevelsAndNan) {
  const std::vector<double> one{1.0}, empty;
  const std::vector<double> with_nan{1.0, std::nan("")};
  ag::stats::BootstrapOptions bad_confidence;
  bad_confidence.confidence = 1.0;
  ag::stats::BootstrapOptions no_resamples;
  no_resamples.resamples = 0;
  expect_invalid([&] { ag::stats::iqm(empty); }, "0 values");
  expect_invalid([&] { ag::stats::iqm(with_nan); }, "NaN");
  expect_invalid([&] { ag::stats::trim_mean(kSac, 0.5); }, "proportion_to_cut = 0.5");
  expect_invalid([&] { ag::stats::trim_mean(kSac, -0.1); }, "[0, 0.5)");
  expect_invalid([&] { ag::stats::iqm_bootstrap_ci(one); }, "1 value");
  expect_invalid([&] { ag::stats::iqm_bootstrap_ci(kSac, bad_confidence); }, "confidence = 1");
  expect_invalid([&] { ag::stats::iqm_bootstrap_ci(kSac, no_resamples); }, "resamples = 0");
  expect_invalid([&] { ag::stats::iqm_bootstrap_ci(std::vector<std::vector<double>>{}); }, "no tasks");
  expect_invalid([&] { ag::stats::iqm_bootstrap_ci(std::vector<std::vector<double>>{kSac, one}); },
                 "runs task 1 has 1 value");
  expect_invalid([&] { ag::stats::probability_of_improvement(empty, kSac); }, "x has 0 values");
  expect_invalid([&] { ag::stats::probability_of_improvement(kSac, with_nan); }, "y holds NaN");
  expect_invalid([&] { ag::stats::probability_of_improvement_ci(kSac, one); }, "y task 0 has 1 value");
  expect_invalid(
      [&] {
        ag::stats::probability_of_improvement(std::vector<std::vector<double>>{kSac, kSac},
                                              std::vector<std::vector<double>>{kPpo});
      },
      "same tasks");
  expect_invalid([&] { ag::stats::percentile_of_sorted(kSac, 1.5); }, "q = 1.5");
}

}  // namespace
