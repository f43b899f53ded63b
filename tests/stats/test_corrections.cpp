// Bonferroni and Holm against hand-worked examples.
#include <aerograd/stats/corrections.hpp>

#include <gtest/gtest.h>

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

// m = 4, p = {0.01, 0.04, 0.03, 0.005}.
// Bonferroni: 4p = {0.04, 0.16, 0.12, 0.02}.
// Holm, ascending: 0.005 * 4 = 0.02; 0.01 * 3 = 0.03; 0.03 * 2 = 0.06;
// 0.04 * 1 = 0.04 -> running max 0.06. Back in input order:
// {0.03, 0.06, 0.06, 0.02}. At alpha = 0.05 both reject the 1st and 4th only;
// at alpha = 0.035 Holm still rejects the 1st (0.03), Bonferroni does not (0.04).
const std::vector<double> kP{0.01, 0.04, 0.03, 0.005};

TEST(Bonferroni, MultipliesByTheFamilySize) {
  const auto result = ag::stats::bonferroni(kP, 0.05);
  const std::vector<double> expected{0.04, 0.16, 0.12, 0.02};
  ASSERT_EQ(result.adjusted_p.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(result.adjusted_p[i], expected[i], 1e-15);
  EXPECT_EQ(result.reject, (std::vector<bool>{true, false, false, true}));
  EXPECT_DOUBLE_EQ(result.alpha, 0.05);
}

TEST(Bonferroni, CapsAtOne) {
  // {0.3, 0.6} * 2 = {0.6, 1.2 -> 1}.
  const std::vector<double> p{0.3, 0.6};
  const auto result = ag::stats::bonferroni(p, 0.05);
  EXPECT_NEAR(result.adjusted_p[0], 0.6, 1e-15);
  EXPECT_DOUBLE_EQ(result.adjusted_p[1], 1.0);
  EXPECT_EQ(result.reject, (std::vector<bool>{false, false}));
}

TEST(Holm, StepDownWithRunningMaximum) {
  const auto result = ag::stats::holm(kP, 0.05);
  const std::vector<double> expected{0.03, 0.06, 0.06, 0.02};
  ASSERT_EQ(result.adjusted_p.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(result.adjusted_p[i], expected[i], 1e-15);
  EXPECT_EQ(result.reject, (std::vector<bool>{true, false, false, true}));
}

TEST(Holm, RejectsWhereBonferroniDoesNot) {
  EXPECT_EQ(ag::stats::holm(kP, 0.035).reject, (std::vector<bool>{true, false, false, true}));
  EXPECT_EQ(ag::stats::bonferroni(kP, 0.035).reject, (std::vector<bool>{false, false, false, true}));
}

TEST(Holm, CapsAtOneAndKeepsMonotone) {
  // {0.5, 0.6, 0.7}: 3 * 0.5 = 1.5 -> 1; 2 * 0.6 = 1.2 -> 1; 0.7 -> max(1, 0.7) = 1.
  const std::vector<double> p{0.7, 0.5, 0.6};
  const auto result = ag::stats::holm(p, 0.05);
  for (double adjusted : result.adjusted_p) EXPECT_DOUBLE_EQ(adjusted, 1.0);
}

TEST(Holm, TiedPValuesGetTheSameAdjustment) {
  // {0.02, 0.02}: 2 * 0.02 = 0.04, then max(0.04, 0.02) = 0.04.
  const std::vector<double> p{0.02, 0.02};
  const auto result = ag::stats::holm(p, 0.05);
  EXPECT_NEAR(result.adjusted_p[0], 0.04, 1e-15);
  EXPECT_NEAR(result.adjusted_p[1], 0.04, 1e-15);
}

TEST(Corrections, EmptyListGivesEmptyResult) {
  const std::vector<double> none;
  EXPECT_TRUE(ag::stats::bonferroni(none, 0.05).adjusted_p.empty());
  EXPECT_TRUE(ag::stats::holm(none, 0.05).reject.empty());
}

TEST(CorrectionsBadInput, AlphaAndPValueRange) {
  expect_invalid([] { ag::stats::bonferroni(kP, 0.0); }, "alpha = 0");
  expect_invalid([] { ag::stats::holm(kP, 1.0); }, "alpha = 1");
  expect_invalid([] { ag::stats::holm(kP, -0.05); }, "(0, 1)");
  expect_invalid([] { ag::stats::bonferroni(kP, std::nan("")); }, "alpha");
  const std::vector<double> negative{0.01, -0.1};
  const std::vector<double> above_one{1.2};
  const std::vector<double> with_nan{std::nan("")};
  expect_invalid([&] { ag::stats::bonferroni(negative, 0.05); }, "index 1 is outside [0, 1]");
  expect_invalid([&] { ag::stats::holm(above_one, 0.05); }, "1.2");
  expect_invalid([&] { ag::stats::holm(with_nan, 0.05); }, "outside [0, 1]");
}

}  // namespace
