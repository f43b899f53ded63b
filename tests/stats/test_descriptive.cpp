// Descriptive statistics against hand-computed values.
#include <aerograd/stats/descriptive.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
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

// {2, 4, 4, 4, 5, 5, 7, 9}: mean 5, squared deviations 9+1+1+1+0+0+4+16 = 32,
// sample variance 32/7, sd sqrt(32/7) = 2.13809, se = sd / sqrt(8).
const std::vector<double> kEight{2, 4, 4, 4, 5, 5, 7, 9};

TEST(Descriptive, MeanSdAndStandardError) {
  EXPECT_DOUBLE_EQ(ag::stats::mean(kEight), 5.0);
  EXPECT_NEAR(ag::stats::sample_variance(kEight), 32.0 / 7.0, 1e-14);
  EXPECT_NEAR(ag::stats::sample_sd(kEight), std::sqrt(32.0 / 7.0), 1e-14);
  EXPECT_NEAR(ag::stats::standard_error(kEight), std::sqrt(32.0 / 7.0 / 8.0), 1e-14);
}

TEST(Descriptive, SampleVarianceDoesNotCancelOnALargeOffset) {
  // {1e9 + 1, 1e9 + 2, 1e9 + 3}: variance 1 exactly; the one-pass shortcut
  // sum(x²)/n - mean² loses it.
  const std::vector<double> shifted{1e9 + 1, 1e9 + 2, 1e9 + 3};
  EXPECT_NEAR(ag::stats::sample_variance(shifted), 1.0, 1e-12);
}

TEST(Descriptive, StudentTQuantileMatchesTablesAndClosedForms) {
  // Printed tables: t_{0.975, 4} = 2.776445.
  EXPECT_NEAR(ag::stats::t_quantile(0.975, 4.0), 2.776445, 1e-6);
  // df = 4 has the closed-form CDF (Abramowitz & Stegun 26.7.3):
  // P(|T| < t) = sin θ (1 + cos²θ / 2), θ = atan(t / 2); at the 0.975
  // quantile that two-sided mass is 0.95.
  const double t = ag::stats::t_quantile(0.975, 4.0);
  const double theta = std::atan(t / 2.0);
  EXPECT_NEAR(std::sin(theta) * (1.0 + std::cos(theta) * std::cos(theta) / 2.0), 0.95, 1e-12);
  // df = 1 is the Cauchy distribution: quantile tan(π (p - 1/2)) = 12.7062.
  EXPECT_NEAR(ag::stats::t_quantile(0.975, 1.0), std::tan(std::numbers::pi * 0.475), 1e-9);
  EXPECT_NEAR(ag::stats::t_quantile(0.025, 4.0), -2.776445, 1e-6);
  EXPECT_NEAR(ag::stats::t_quantile(0.5, 7.3), 0.0, 1e-14);
}

TEST(Descriptive, ConfidenceIntervalOfTheMean) {
  // SAC's five seeds: mean 82.22, SS = 29.628, se = sqrt(29.628 / 4 / 5) =
  // 1.217128; 95% half width = 2.776445 * 1.217128 = 3.379288.
  const std::vector<double> sac{84.2, 79.1, 85.8, 80.7, 81.3};
  const auto ci = ag::stats::mean_confidence_interval(sac);
  EXPECT_NEAR(ci.mean, 82.22, 1e-12);
  const double half = 2.776445 * std::sqrt(29.628 / 20.0);
  EXPECT_NEAR(ci.upper, 82.22 + half, 1e-5);
  EXPECT_NEAR(ci.lower, 82.22 - half, 1e-5);
  EXPECT_DOUBLE_EQ(ci.confidence, 0.95);

  const auto summary = ag::stats::summarize(sac, 0.95);
  EXPECT_EQ(summary.n, 5u);
  EXPECT_NEAR(summary.sd, std::sqrt(29.628 / 4.0), 1e-12);
  EXPECT_NEAR(summary.standard_error, std::sqrt(29.628 / 20.0), 1e-12);
  EXPECT_DOUBLE_EQ(summary.interval.upper, ci.upper);
}

TEST(Descriptive, WiderConfidenceGivesAWiderInterval) {
  const auto ci90 = ag::stats::mean_confidence_interval(kEight, 0.90);
  const auto ci99 = ag::stats::mean_confidence_interval(kEight, 0.99);
  EXPECT_LT(ci99.lower, ci90.lower);
  EXPECT_GT(ci99.upper, ci90.upper);
}

TEST(DescriptiveBadInput, EmptyTooShortNanAndBadLevels) {
  const std::vector<double> empty;
  const std::vector<double> one{3.0};
  const std::vector<double> with_nan{1.0, std::numeric_limits<double>::quiet_NaN(), 2.0};
  const std::vector<double> with_inf{1.0, std::numeric_limits<double>::infinity()};
  expect_invalid([&] { ag::stats::mean(empty); }, "0 values");
  expect_invalid([&] { ag::stats::sample_sd(one); }, "1 value");
  expect_invalid([&] { ag::stats::sample_variance(one); }, "at least 2");
  expect_invalid([&] { ag::stats::standard_error(one); }, "at least 2");
  expect_invalid([&] { ag::stats::mean(with_nan); }, "NaN at index 1");
  expect_invalid([&] { ag::stats::sample_sd(with_inf); }, "infinite");
  expect_invalid([&] { ag::stats::mean_confidence_interval(kEight, 1.0); }, "confidence");
  expect_invalid([&] { ag::stats::mean_confidence_interval(kEight, 0.0); }, "(0, 1)");
  expect_invalid([&] { ag::stats::mean_confidence_interval(kEight, std::nan("")); }, "confidence");
  expect_invalid([&] { ag::stats::t_quantile(0.975, 0.0); }, "df");
  expect_invalid([&] { ag::stats::t_quantile(1.5, 3.0); }, "probability");
}

}  // namespace
