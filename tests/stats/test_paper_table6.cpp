// The paper's Table 5 per-seed success rates must reproduce its Table 6.
//
// Reference values worked out by hand from the formulas (docs/statistics.md):
//   means: SAC 82.22, PPO 71.68, DQN 57.84; grand mean 70.58
//   squared deviations from each mean:
//     SAC: 1.98² + 3.12² + 3.58² + 1.52² + 0.92² = 29.628
//     PPO: 2.12² + 3.58² + 3.52² + 0.72² + 2.78² = 37.948
//     DQN: 2.26² + 3.54² + 2.96² + 0.64² + 1.04² = 27.892
//   Student (pooled): sp² = (SS1 + SS2) / 8, t = Δ / sqrt(sp² (1/5 + 1/5)), d = Δ / sp
//     SAC-PPO: sp² = 8.447, t = 10.54 / sqrt(3.3788) = 5.73402, d = 10.54 / 2.906372 = 3.62651
//     SAC-DQN: sp² = 7.190, t = 24.38 / sqrt(2.876)  = 14.37604, d = 24.38 / 2.681417 = 9.09221
//     PPO-DQN: sp² = 8.230, t = 13.84 / sqrt(3.292)  = 7.62793,  d = 13.84 / 2.868798 = 4.82432
//   ANOVA: SSB = 5 (11.64² + 1.10² + 12.74²) = 1495.036, SSW = 95.468,
//     F = (1495.036 / 2) / (95.468 / 12) = 93.9604
#include <aerograd/stats/descriptive.hpp>
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/pairwise.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

const std::vector<double> kSac{84.2, 79.1, 85.8, 80.7, 81.3};
const std::vector<double> kPpo{73.8, 68.1, 75.2, 72.4, 68.9};
const std::vector<double> kDqn{60.1, 54.3, 60.8, 57.2, 56.8};

// Two-sided Student-t tail for even df = 8 in closed form (Abramowitz &
// Stegun 26.7.3): P(|T| < t) = sin θ (1 + c²/2 + 1·3 c⁴/(2·4) + 1·3·5 c⁶/(2·4·6)),
// θ = atan(t / sqrt(8)), c = cos θ. Independent of Boost's incomplete beta.
double two_sided_p_df8(double t) {
  const double theta = std::atan(std::fabs(t) / std::sqrt(8.0));
  const double c2 = std::cos(theta) * std::cos(theta);
  const double series = 1.0 + c2 / 2.0 + 3.0 * c2 * c2 / 8.0 + 15.0 * c2 * c2 * c2 / 48.0;
  return 1.0 - std::sin(theta) * series;
}

TEST(PaperTable5, MeansAndSampleSdsRoundToTheTable) {
  // Table 5: 82.2 ± 2.7, 71.7 ± 3.1, 57.8 ± 2.6 (one decimal, so within 0.05).
  // Sample sds: sqrt(29.628/4) = 2.7216, sqrt(37.948/4) = 3.0801, sqrt(27.892/4) = 2.6406.
  EXPECT_NEAR(ag::stats::mean(kSac), 82.2, 0.05);
  EXPECT_NEAR(ag::stats::mean(kPpo), 71.7, 0.05);
  EXPECT_NEAR(ag::stats::mean(kDqn), 57.8, 0.05);
  EXPECT_NEAR(ag::stats::sample_sd(kSac), 2.7, 0.05);
  EXPECT_NEAR(ag::stats::sample_sd(kPpo), 3.1, 0.05);
  EXPECT_NEAR(ag::stats::sample_sd(kDqn), 2.6, 0.05);
  EXPECT_NEAR(ag::stats::sample_sd(kSac), std::sqrt(29.628 / 4.0), 1e-9);
}

TEST(PaperTable6, StudentTStatisticsToThreeDecimals) {
  const auto sac_ppo = ag::stats::student_t_test(kSac, kPpo);
  const auto sac_dqn = ag::stats::student_t_test(kSac, kDqn);
  const auto ppo_dqn = ag::stats::student_t_test(kPpo, kDqn);
  EXPECT_NEAR(sac_ppo.t, 5.734, 5e-4);
  EXPECT_NEAR(sac_dqn.t, 14.376, 5e-4);
  EXPECT_NEAR(ppo_dqn.t, 7.628, 5e-4);
  // Against the hand values above, to their printed precision.
  EXPECT_NEAR(sac_ppo.t, 10.54 / std::sqrt(8.447 * 0.4), 1e-9);
  EXPECT_NEAR(sac_dqn.t, 24.38 / std::sqrt(7.19 * 0.4), 1e-9);
  EXPECT_NEAR(ppo_dqn.t, 13.84 / std::sqrt(8.23 * 0.4), 1e-9);
  EXPECT_DOUBLE_EQ(sac_ppo.df, 8.0);
}

TEST(PaperTable6, StudentPValuesMatchTheClosedFormAndAreBelowOneInAThousand) {
  for (const auto& [x, y] : {std::pair{kSac, kPpo}, std::pair{kSac, kDqn}, std::pair{kPpo, kDqn}}) {
    const auto test = ag::stats::student_t_test(x, y);
    EXPECT_LT(test.p, 0.001);
    EXPECT_NEAR(test.p, two_sided_p_df8(test.t), 1e-12 + 1e-9 * test.p);
  }
  // SAC vs PPO, the weakest of the three: the closed form at t = 5.73402
  // gives 4.3693e-4.
  EXPECT_NEAR(ag::stats::student_t_test(kSac, kPpo).p, 4.3693e-4, 0.0001e-4);
}

TEST(PaperTable6, CohensDWithPooledSampleSd) {
  EXPECT_NEAR(ag::stats::cohens_d(kSac, kPpo), 3.627, 5e-4);
  EXPECT_NEAR(ag::stats::cohens_d(kSac, kDqn), 9.092, 5e-4);
  EXPECT_NEAR(ag::stats::cohens_d(kPpo, kDqn), 4.824, 5e-4);
  EXPECT_NEAR(ag::stats::cohens_d(kSac, kPpo), 10.54 / std::sqrt(8.447), 1e-9);
  EXPECT_EQ(ag::stats::effect_size_category(ag::stats::cohens_d(kSac, kPpo)), ag::stats::EffectSize::large);
}

TEST(PaperTable6, OneWayAnova) {
  const auto anova = ag::stats::one_way_anova({kSac, kPpo, kDqn});
  EXPECT_NEAR(anova.f, 93.96, 5e-3);
  EXPECT_NEAR(anova.ss_between, 1495.036, 1e-9);
  EXPECT_NEAR(anova.ss_within, 95.468, 1e-9);
  EXPECT_DOUBLE_EQ(anova.df_between, 2.0);
  EXPECT_DOUBLE_EQ(anova.df_within, 12.0);
  // F(2, d2) has the closed-form tail P(F > f) = (1 + 2 f / d2)^(-d2 / 2).
  EXPECT_NEAR(anova.p, std::pow(1.0 + 2.0 * anova.f / 12.0, -6.0), 1e-15);
  EXPECT_LT(anova.p, 0.001);
}

TEST(PaperTable6, WelchGivesTheSameTButFewerDegreesOfFreedom) {
  // Equal n makes the Welch and pooled standard errors identical; the df
  // differ: v1 = 29.628/20 = 1.4814, v2 = 37.948/20 = 1.8974,
  // df = (v1 + v2)² / ((v1² + v2²) / 4) = 11.41629 / 1.448668 = 7.88054.
  const auto welch = ag::stats::welch_t_test(kSac, kPpo);
  EXPECT_NEAR(welch.t, ag::stats::student_t_test(kSac, kPpo).t, 1e-12);
  EXPECT_NEAR(welch.df, 3.3788 * 3.3788 / ((1.4814 * 1.4814 + 1.8974 * 1.8974) / 4.0), 1e-9);
  EXPECT_NEAR(welch.df, 7.8805, 1e-4);
}

TEST(PaperTable6, PairwiseTableOfTheThreeLearnedAgents) {
  const auto table = ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", kPpo}, {"DQN", kDqn}});
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.comparisons, 3u);
  // Differences of the hand-computed means: 82.22 - 71.68 = 10.54,
  // 82.22 - 57.84 = 24.38, 71.68 - 57.84 = 13.84.
  const double expected_delta[] = {10.54, 24.38, 13.84};
  const double expected_t[] = {5.734, 14.376, 7.628};
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_NEAR(table.rows[r].mean_difference, expected_delta[r], 1e-9);
    EXPECT_NEAR(table.rows[r].student.t, expected_t[r], 5e-4);
    EXPECT_TRUE(table.rows[r].significant_bonferroni);
    EXPECT_TRUE(table.rows[r].significant_holm);
    EXPECT_LT(table.rows[r].p_bonferroni, 0.05);
  }
  EXPECT_EQ(table.rows[0].first, "SAC");
  EXPECT_EQ(table.rows[0].second, "PPO");
  EXPECT_EQ(table.rows[2].first, "PPO");
  EXPECT_EQ(table.rows[2].second, "DQN");
}

TEST(PaperTable6, DeltaColumnIsTheDifferenceOfRoundedMeans) {
  // Table 6 prints Δ = 10.5, 24.4, 13.9 pp. The raw differences 10.54 and
  // 24.38 round to the first two, but 13.84 rounds to 13.8: the printed
  // 13.9 is 71.7 - 57.8, the difference of the one-decimal means.
  const auto round1 = [](double v) { return std::round(v * 10.0) / 10.0; };
  const double ppo = ag::stats::mean(kPpo);
  const double dqn = ag::stats::mean(kDqn);
  EXPECT_NEAR(round1(ppo - dqn), 13.8, 1e-9);
  EXPECT_NEAR(round1(ppo) - round1(dqn), 13.9, 1e-9);
  EXPECT_NEAR(round1(ag::stats::mean(kSac) - ppo), 10.5, 1e-9);
  EXPECT_NEAR(round1(ag::stats::mean(kSac) - dqn), 24.4, 1e-9);
}

}  // namespace
