// t-tests, Cohen's d, effect labels and ANOVA on small hand examples whose
// p-values have closed forms (df = 1 is Cauchy, df = 2 has
// P(|T| > t) = 1 - t / sqrt(2 + t²), F(1, d) is t²).
#include <aerograd/stats/hypothesis.hpp>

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

TEST(StudentT, DfTwoExampleHasClosedFormP) {
  // x = {0, 2}: mean 1, var 2; y = {1, 5}: mean 3, var 8.
  // sp² = (2 + 8) / 2 = 5, t = (1 - 3) / sqrt(5 (1/2 + 1/2)) = -2 / sqrt(5),
  // df = 2, p = 1 - |t| / sqrt(2 + t²) = 1 - sqrt(0.8 / 2.8) = 1 - sqrt(2/7) = 0.465478.
  const std::vector<double> x{0, 2}, y{1, 5};
  const auto test = ag::stats::student_t_test(x, y);
  EXPECT_NEAR(test.t, -2.0 / std::sqrt(5.0), 1e-14);
  EXPECT_DOUBLE_EQ(test.df, 2.0);
  EXPECT_NEAR(test.p, 1.0 - std::sqrt(2.0 / 7.0), 1e-12);
}

TEST(StudentT, SwappingSamplesFlipsTheSignOnly) {
  const std::vector<double> x{3.1, 4.7, 2.2, 5.0}, y{1.0, 2.5, 0.3};
  const auto xy = ag::stats::student_t_test(x, y);
  const auto yx = ag::stats::student_t_test(y, x);
  EXPECT_DOUBLE_EQ(xy.t, -yx.t);
  EXPECT_DOUBLE_EQ(xy.p, yx.p);
  EXPECT_GT(xy.t, 0.0);
}

TEST(WelchT, HandExampleStatisticAndDf) {
  // x = {1..5}: mean 3, var 2.5, v1 = 2.5/5 = 1/2; y = {2, 4, 6}: mean 4,
  // var 4, v2 = 4/3. t = -1 / sqrt(11/6) = -0.738549;
  // df = (11/6)² / ((1/2)²/4 + (4/3)²/2) = (121/36) / (137/144) = 484/137 = 3.532847.
  const std::vector<double> x{1, 2, 3, 4, 5}, y{2, 4, 6};
  const auto test = ag::stats::welch_t_test(x, y);
  EXPECT_NEAR(test.t, -1.0 / std::sqrt(11.0 / 6.0), 1e-14);
  EXPECT_NEAR(test.df, 484.0 / 137.0, 1e-12);
  // Pooled df would be 6: Welch must not fall back to it.
  EXPECT_NE(test.df, 6.0);
}

TEST(WelchT, OneConstantSampleGivesDfOneAndACauchyP) {
  // x = {1, 1}: var 0; y = {0, 4}: mean 2, var 8, v2 = 4.
  // df = 4² / (0 + 4²/1) = 1, t = (1 - 2) / 2 = -0.5,
  // p = 1 - 2 atan(0.5) / π = 0.704833 (Cauchy).
  const std::vector<double> x{1, 1}, y{0, 4};
  const auto test = ag::stats::welch_t_test(x, y);
  EXPECT_NEAR(test.t, -0.5, 1e-14);
  EXPECT_NEAR(test.df, 1.0, 1e-14);
  EXPECT_NEAR(test.p, 1.0 - 2.0 * std::atan(0.5) / std::numbers::pi, 1e-12);
}

TEST(WelchT, FromSummaryStatisticsEqualsTheTestOnTheValues) {
  // The hand example above as mean, sample sd and n: x mean 3, sd sqrt(2.5), n 5; y mean 4, sd 2, n 3.
  const auto s = ag::stats::welch_t_test_from_summary(3.0, std::sqrt(2.5), 5, 4.0, 2.0, 3);
  const auto v = ag::stats::welch_t_test(std::vector<double>{1, 2, 3, 4, 5}, std::vector<double>{2, 4, 6});
  EXPECT_NEAR(s.t, -1.0 / std::sqrt(11.0 / 6.0), 1e-14);
  EXPECT_NEAR(s.df, 484.0 / 137.0, 1e-12);
  EXPECT_NEAR(s.p, v.p, 1e-14);
  // One side without spread: df = n - 1 of the other, as with the values.
  const auto c = ag::stats::welch_t_test_from_summary(1.0, 0.0, 2, 2.0, std::sqrt(8.0), 2);
  EXPECT_NEAR(c.df, 1.0, 1e-14);
  EXPECT_NEAR(c.p, 1.0 - 2.0 * std::atan(0.5) / std::numbers::pi, 1e-12);
}

TEST(UpperTP, IsHalfTheTwoSidedPInTheDirectionOfTAndItsComplementAgainst) {
  // Cauchy (df = 1): P(T >= 1) = 1/2 - atan(1)/π = 1/4.
  EXPECT_NEAR(ag::stats::upper_t_p(1.0, 1.0), 0.25, 1e-15);
  EXPECT_NEAR(ag::stats::upper_t_p(-1.0, 1.0), 0.75, 1e-15);
  EXPECT_NEAR(ag::stats::upper_t_p(2.5, 7.0), ag::stats::two_sided_t_p(2.5, 7.0) / 2, 1e-15);
  EXPECT_DOUBLE_EQ(ag::stats::upper_t_p(0.0, 4.0), 0.5);
  // Far tail: 1/(π t) for large t with df = 1, not rounded to zero.
  EXPECT_NEAR(ag::stats::upper_t_p(1e8, 1.0), std::atan(1e-8) / std::numbers::pi, 1e-22);
  EXPECT_EQ(ag::stats::upper_t_p(std::numeric_limits<double>::infinity(), 3.0), 0.0);
  EXPECT_EQ(ag::stats::upper_t_p(-std::numeric_limits<double>::infinity(), 3.0), 1.0);
}

TEST(TwoSidedP, FarTailKeepsPrecision) {
  // Cauchy tail: P(|T| > t) = 1 - 2 atan(t)/π = 2 atan(1/t)/π ≈ 2/(π t) for large t.
  const double t = 1e8;
  EXPECT_NEAR(ag::stats::two_sided_t_p(t, 1.0), 2.0 * std::atan(1.0 / t) / std::numbers::pi, 1e-20);
  EXPECT_GT(ag::stats::two_sided_t_p(40.0, 8.0), 0.0);
}

TEST(CohensD, UsesThePooledSampleSd) {
  // x = {0, 2}, y = {1, 5}: sp = sqrt(5), d = -2 / sqrt(5).
  const std::vector<double> x{0, 2}, y{1, 5};
  EXPECT_NEAR(ag::stats::pooled_sd(x, y), std::sqrt(5.0), 1e-14);
  EXPECT_NEAR(ag::stats::cohens_d(x, y), -2.0 / std::sqrt(5.0), 1e-14);
  // Unequal n: x = {1..5} (SS 10), y = {2, 4, 6} (SS 8): sp² = 18 / 6 = 3,
  // d = (3 - 4) / sqrt(3).
  const std::vector<double> a{1, 2, 3, 4, 5}, b{2, 4, 6};
  EXPECT_NEAR(ag::stats::cohens_d(a, b), -1.0 / std::sqrt(3.0), 1e-14);
}

TEST(EffectSize, LabelBoundaries) {
  using ag::stats::EffectSize;
  using ag::stats::effect_size_category;
  EXPECT_EQ(effect_size_category(0.0), EffectSize::negligible);
  EXPECT_EQ(effect_size_category(0.19), EffectSize::negligible);
  EXPECT_EQ(effect_size_category(0.2), EffectSize::small);
  EXPECT_EQ(effect_size_category(-0.49), EffectSize::small);
  EXPECT_EQ(effect_size_category(0.5), EffectSize::medium);
  EXPECT_EQ(effect_size_category(-0.79), EffectSize::medium);
  EXPECT_EQ(effect_size_category(0.8), EffectSize::large);
  EXPECT_EQ(effect_size_category(-3.6), EffectSize::large);
  EXPECT_EQ(ag::stats::to_string(EffectSize::large), "large");
  EXPECT_EQ(ag::stats::to_string(EffectSize::negligible), "negligible");
}

TEST(Anova, TwoGroupsIsTheSquaredStudentT) {
  // With k = 2, F = t² and both p-values are the same tail.
  const std::vector<double> x{3.1, 4.7, 2.2, 5.0}, y{1.0, 2.5, 0.3};
  const auto anova = ag::stats::one_way_anova({x, y});
  const auto t = ag::stats::student_t_test(x, y);
  EXPECT_NEAR(anova.f, t.t * t.t, 1e-12);
  EXPECT_NEAR(anova.p, t.p, 1e-12);
  EXPECT_DOUBLE_EQ(anova.df_between, 1.0);
  EXPECT_DOUBLE_EQ(anova.df_within, 5.0);
}

TEST(Anova, HandExampleWithThreeGroups) {
  // {1, 2, 3}, {4, 5, 6}, {7, 8, 9}: means 2, 5, 8, grand mean 5;
  // SSB = 3 (9 + 0 + 9) = 54, SSW = 3 * 2 = 6, F = (54/2) / (6/6) = 27,
  // p = (1 + 2 * 27 / 6)^(-3) = 10^-3 (closed form for F(2, d2)).
  const auto anova = ag::stats::one_way_anova({{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
  EXPECT_NEAR(anova.ss_between, 54.0, 1e-12);
  EXPECT_NEAR(anova.ss_within, 6.0, 1e-12);
  EXPECT_NEAR(anova.f, 27.0, 1e-12);
  EXPECT_NEAR(anova.p, 1e-3, 1e-15);
}

TEST(HypothesisBadInput, TooFewValuesZeroVarianceNanAndGroups) {
  const std::vector<double> one{1.0}, two{1.0, 2.0}, flat{2.0, 2.0, 2.0}, flat2{5.0, 5.0};
  const std::vector<double> with_nan{1.0, std::nan(""), 3.0};
  expect_invalid([&] { ag::stats::student_t_test(one, two); }, "first sample has 1 value");
  expect_invalid([&] { ag::stats::welch_t_test(two, one); }, "second sample has 1 value");
  expect_invalid([&] { ag::stats::student_t_test(flat, flat2); }, "pooled variance is zero");
  expect_invalid([&] { ag::stats::welch_t_test(flat, flat2); }, "zero");
  expect_invalid([&] { ag::stats::cohens_d(flat, flat2); }, "zero");
  expect_invalid([&] { ag::stats::student_t_test(with_nan, two); }, "NaN");
  expect_invalid([&] { ag::stats::effect_size_category(std::nan("")); }, "NaN");
  expect_invalid([&] { ag::stats::two_sided_t_p(1.0, 0.0); }, "df");
  expect_invalid([&] { ag::stats::upper_t_p(std::nan(""), 3.0); }, "NaN");
  expect_invalid([&] { ag::stats::welch_t_test_from_summary(1, 1, 1, 2, 1, 5); }, "first sample has mean 1, sd 1, n 1");
  expect_invalid([&] { ag::stats::welch_t_test_from_summary(1, 1, 5, 2, -1, 5); }, "second sample");
  expect_invalid([&] { ag::stats::welch_t_test_from_summary(1, 0, 5, 2, 0, 5); }, "zero");
  expect_invalid([&] { ag::stats::one_way_anova({two}); }, "at least 2");
  expect_invalid([&] { ag::stats::one_way_anova({two, {}}); }, "group 1 has 0 values");
  expect_invalid([&] { ag::stats::one_way_anova({{1.0}, {2.0}}); }, "degrees of freedom");
  expect_invalid([&] { ag::stats::one_way_anova({flat, flat2}); }, "within-group sum of squares is zero");
  expect_invalid([&] { ag::stats::one_way_anova({two, with_nan}); }, "group 1 holds NaN");
}

}  // namespace
