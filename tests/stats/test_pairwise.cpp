// The pairwise table: every pair of groups, corrections over the whole family.
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/pairwise.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
const std::vector<double> kDqn{60.1, 54.3, 60.8, 57.2, 56.8};
// Illustrative per-seed values for the A*+P baseline (the paper gives only
// 43.5 ± 5.2): these have mean 43.5.
const std::vector<double> kAstar{48.1, 37.9, 44.6, 49.0, 37.9};

TEST(Pairwise, FourAgentsMakeSixComparisonsAndTheFamilyIsSix) {
  const auto table =
      ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", kPpo}, {"DQN", kDqn}, {"A*+P", kAstar}});
  ASSERT_EQ(table.rows.size(), 6u);
  EXPECT_EQ(table.comparisons, 6u);
  const std::vector<std::pair<std::string, std::string>> expected_pairs{
      {"SAC", "PPO"}, {"SAC", "DQN"}, {"SAC", "A*+P"}, {"PPO", "DQN"}, {"PPO", "A*+P"}, {"DQN", "A*+P"}};
  for (std::size_t r = 0; r < 6; ++r) {
    const auto& row = table.rows[r];
    EXPECT_EQ(row.first, expected_pairs[r].first);
    EXPECT_EQ(row.second, expected_pairs[r].second);
    // Bonferroni over six, not three.
    EXPECT_DOUBLE_EQ(row.p_bonferroni, std::min(1.0, 6.0 * row.student.p));
    EXPECT_LE(row.p_holm, row.p_bonferroni);
    EXPECT_GE(row.p_holm, row.student.p);
    EXPECT_EQ(row.significant_bonferroni, row.p_bonferroni <= 0.05);
    EXPECT_EQ(row.effect, ag::stats::effect_size_category(row.cohens_d));
  }
  // Row 2 = SAC vs A*+P: mean difference 82.22 - 43.5 = 38.72.
  EXPECT_NEAR(table.rows[2].mean_difference, 38.72, 1e-9);
}

TEST(Pairwise, RowsCarryBothTestsAndD) {
  const auto table = ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", kPpo}});
  ASSERT_EQ(table.rows.size(), 1u);
  const auto& row = table.rows[0];
  // Hand values (see test_paper_table6.cpp): t = 5.73402, d = 3.62651;
  // Welch df = 7.88054; a family of one leaves p unadjusted.
  EXPECT_NEAR(row.student.t, 10.54 / std::sqrt(8.447 * 0.4), 1e-9);
  EXPECT_NEAR(row.welch.df, 7.88054, 1e-5);
  EXPECT_NEAR(row.cohens_d, 10.54 / std::sqrt(8.447), 1e-9);
  EXPECT_DOUBLE_EQ(row.p_bonferroni, row.student.p);
  EXPECT_DOUBLE_EQ(row.p_holm, row.student.p);
}

TEST(Pairwise, WelchCanBeTheCorrectedTest) {
  const auto table = ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", kPpo}, {"DQN", kDqn}}, 0.05,
                                                     ag::stats::CorrectedTest::welch);
  EXPECT_EQ(table.corrected_test, ag::stats::CorrectedTest::welch);
  for (const auto& row : table.rows) {
    EXPECT_DOUBLE_EQ(row.p_bonferroni, std::min(1.0, 3.0 * row.welch.p));
    // Fewer df, same t: Welch's p is larger here.
    EXPECT_GT(row.welch.p, row.student.p);
  }
}

TEST(Pairwise, StricterAlphaChangesOnlyTheDecisions) {
  const std::vector<ag::stats::NamedGroup> groups{{"SAC", kSac}, {"PPO", kPpo}, {"DQN", kDqn}};
  const auto loose = ag::stats::pairwise_comparisons(groups, 0.05);
  const auto strict = ag::stats::pairwise_comparisons(groups, 1e-6);
  // SAC vs PPO: p ≈ 4.37e-4, Bonferroni ≈ 1.3e-3: significant at 0.05, not at 1e-6.
  EXPECT_TRUE(loose.rows[0].significant_bonferroni);
  EXPECT_FALSE(strict.rows[0].significant_bonferroni);
  EXPECT_DOUBLE_EQ(loose.rows[0].p_bonferroni, strict.rows[0].p_bonferroni);
}

TEST(PairwiseBadInput, GroupsNamesAndAlpha) {
  const std::vector<double> flat{1.0, 1.0, 1.0}, flat2{2.0, 2.0};
  expect_invalid([] { ag::stats::pairwise_comparisons({{"SAC", kSac}}); }, "at least 2");
  expect_invalid([] { ag::stats::pairwise_comparisons({{"SAC", kSac}, {"SAC", kPpo}}); }, "'SAC' appears twice");
  expect_invalid([] { ag::stats::pairwise_comparisons({{"SAC", kSac}, {"", kPpo}}); }, "empty name");
  expect_invalid([] { ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", {70.0}}}); },
                 "group 'PPO' has 1 value");
  expect_invalid([] { ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", {70.0, std::nan("")}}}); },
                 "group 'PPO' holds NaN");
  expect_invalid([&] { ag::stats::pairwise_comparisons({{"A", flat}, {"B", flat2}}); },
                 "'A' and 'B' both have zero variance");
  expect_invalid([] { ag::stats::pairwise_comparisons({{"SAC", kSac}, {"PPO", kPpo}}, 1.5); }, "alpha = 1.5");
}

}  // namespace
