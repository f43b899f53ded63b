// gradcheck itself: it must fail on wrong backward closures (down to a 5%
// error in small gradients), name the worst element, catch closures that break
// the accumulation contract, refuse to check nothing, and check plain inputs.
#include <gtest/gtest.h>

#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/autograd/op.hpp>
#include <aerograd/autograd/ops.hpp>
#include <cmath>
#include <span>
#include <stdexcept>
#include <vector>

#include "tape_test_util.hpp"

namespace {
using ag::Mat;
using ag::Parameter;
using ag::Tape;
using ag::Var;
using P = Parameter<double>;

// Ways a hand-written backward closure of y = x^2 can be wrong.
enum class SquareBackward {
  kCorrect,                  // add(0, 2 x g)
  kForgetsFactorTwo,         // add(0, x g)
  kAssignsGradient,          // buffer(0) = 2 x g: overwrites instead of adding
  kAddsIntoUnclaimedBuffer,  // marks x's buffer as written and adds into it without zeroing
  kFivePercentTooLarge,      // add(0, 1.05 * 2 x g)
};

// y = x^2 written with ag::record, as an op outside the library is. The last
// fault cannot be written that way (OpBackward's add and buffer both claim
// the buffer first), only by code holding the tape's internals, so that one
// is recorded through detail::TapeAccess: the NaN trap is there for it.
template <SquareBackward kind>
Var<double> hand_square(Var<double> x) {
  if constexpr (kind == SquareBackward::kAddsIntoUnclaimedBuffer) {
    using A = ag::detail::TapeAccess<double>;
    Tape<double>& t = *x.tape;
    const int o = A::push(t, x.requires_grad());
    A::node(t, o).value = x.value().array().square().matrix();
    if (A::requires_grad(t, o))
      A::node(t, o).backward.set([x = x.id, o](Tape<double>& t) {
        ag::detail::Node<double>& in = A::node(t, x);
        in.has_grad = true;
        in.grad.array() += 2 * A::value(t, x).array() * A::grad(t, o).array();
      });
    return {&t, o};
  } else {
    auto forward = [](auto& fw) { fw.value() = fw.in(0).array().square().matrix(); };
    return ag::record("hand_square", {x}, forward, [](auto& bw) {
      const auto g = bw.grad().array();
      const auto xv = bw.in(0).array();
      if constexpr (kind == SquareBackward::kCorrect)
        bw.add(0, (2 * xv * g).matrix());
      else if constexpr (kind == SquareBackward::kForgetsFactorTwo)
        bw.add(0, (xv * g).matrix());
      else if constexpr (kind == SquareBackward::kFivePercentTooLarge)
        bw.add(0, (1.05 * 2 * xv * g).matrix());
      else
        bw.buffer(0) = (2 * xv * g).matrix();
    });
  }
}

TEST(Gradcheck, PassesOnACorrectHandWrittenOp) {
  ag::Rng rng(201);
  P x("x", ag::test::normal_matrix(rng, 3, 4));
  const auto r =
      ag::gradcheck([&](Tape<double>& t) { return hand_square<SquareBackward::kCorrect>(t.param(x)); }, {&x});
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, 12);
}

TEST(Gradcheck, CatchesAMissingFactorAndNamesTheWorstElement) {
  ag::Rng rng(202);
  P w("w", ag::test::normal_matrix(rng, 2, 3));
  // x is small everywhere except (2,1). With a scalar output the upstream
  // gradient R is one number; at element e numeric = 2 R x_e and analytic =
  // R x_e, so the ratio |R x_e| / (atol + rtol * 2 |R x_e|) grows with |x_e|
  // and (2,1) is the worst element.
  Mat<double> xv = ag::test::uniform_matrix(rng, 3, 4, 0.1, 0.5);
  xv(2, 1) = 3.0;
  P x("x", xv);
  auto f = [&](Tape<double>& t) {
    return ag::add(ag::sum(hand_square<SquareBackward::kCorrect>(t.param(w))),
                   ag::sum(hand_square<SquareBackward::kForgetsFactorTwo>(t.param(x))));
  };
  const auto r = ag::gradcheck(f, {&w, &x});
  EXPECT_FALSE(r.ok) << r.report;
  EXPECT_EQ(r.checked, 6 + 12);
  EXPECT_EQ(r.worst_param, "x");
  EXPECT_EQ(r.worst_row, 2);
  EXPECT_EQ(r.worst_col, 1);
  // The wrong closure returns R x instead of 2 R x: half the numeric value.
  EXPECT_NEAR(r.worst_analytic / r.worst_numeric, 0.5, 1e-6);
  EXPECT_GT(r.worst_ratio, 1.0);
  EXPECT_NE(r.report.find("FAILED"), std::string::npos) << r.report;
  EXPECT_NE(r.report.find("x(2,1)"), std::string::npos) << r.report;
}

TEST(Gradcheck, NamesAnUnnamedParameterByPosition) {
  ag::Rng rng(203);
  P named("named", ag::test::normal_matrix(rng, 2, 2)), unnamed("", ag::test::normal_matrix(rng, 2, 2));
  const auto r = ag::gradcheck(
      [&](Tape<double>& t) {
        return ag::concat_cols(hand_square<SquareBackward::kCorrect>(t.param(named)),
                               hand_square<SquareBackward::kForgetsFactorTwo>(t.param(unnamed)));
      },
      {&named, &unnamed});
  EXPECT_FALSE(r.ok) << r.report;
  EXPECT_EQ(r.worst_param, "param#1");
}

TEST(Gradcheck, CatchesAClosureThatOverwritesAParameterGradient) {
  ag::Rng rng(204);
  P x("x", ag::test::normal_matrix(rng, 3, 4));
  auto f = [&](Tape<double>& t) { return hand_square<SquareBackward::kAssignsGradient>(t.param(x)); };
  // From a zeroed gradient one pass gives the right numbers, so a check that
  // starts from zero would pass it; it still breaks accumulation across passes.
  {
    Tape<double> t;
    const Var<double> y = f(t);
    x.zero_grad();
    t.backward(y, Mat<double>::Ones(3, 4));
    EXPECT_LT(ag::test::max_abs_diff(x.grad, 2 * x.value), 1e-15);
  }
  const auto r = ag::gradcheck(f, {&x});
  EXPECT_FALSE(r.ok) << r.report;
  const auto control =
      ag::gradcheck([&](Tape<double>& t) { return hand_square<SquareBackward::kCorrect>(t.param(x)); }, {&x});
  EXPECT_TRUE(control.ok) << control.report;
}

TEST(Gradcheck, CatchesAClosureThatAddsIntoAnUnwrittenIntermediateGradient) {
  ag::Rng rng(205);
  P x("x", ag::test::normal_matrix(rng, 3, 4));
  // The faulty square reads h's gradient buffer before anyone wrote it this
  // pass; gradcheck fills such buffers with NaN, so the result is NaN.
  auto f = [&](Tape<double>& t) { return hand_square<SquareBackward::kAddsIntoUnclaimedBuffer>(ag::tanh(t.param(x))); };
  const auto r = ag::gradcheck(f, {&x});
  EXPECT_FALSE(r.ok) << r.report;
  EXPECT_TRUE(std::isnan(r.worst_analytic)) << r.report;
  const auto control =
      ag::gradcheck([&](Tape<double>& t) { return hand_square<SquareBackward::kCorrect>(ag::tanh(t.param(x))); }, {&x});
  EXPECT_TRUE(control.ok) << control.report;
}

TEST(Gradcheck, LeavesTheAnalyticGradientInTheParameter) {
  ag::Rng rng(206);
  P x("x", ag::test::normal_matrix(rng, 3, 4));
  x.grad.setConstant(5.0);
  // d sum(x^2) / dx = 2x whatever the gradient held before.
  const auto r = ag::gradcheck([&](Tape<double>& t) { return ag::sum(ag::square(t.param(x))); }, {&x});
  ASSERT_TRUE(r.ok) << r.report;
  // The analytic gradient of sum(R * f) with a 1x1 R is R * 2x; R is unknown
  // here, but the ratio grad / (2x) must be one constant.
  const Mat<double> ratio = x.grad.cwiseQuotient(2 * x.value);
  EXPECT_LT((ratio.array() - ratio(0)).abs().maxCoeff(), 1e-12) << ratio;
  EXPECT_GT(std::abs(ratio(0)), 0.0);
}

TEST(Gradcheck, SamplesElementsWhenAsked) {
  ag::Rng rng(207);
  P x("x", ag::test::normal_matrix(rng, 5, 7));
  ag::GradcheckOptions options;
  options.max_elements_per_param = 6;
  const auto r = ag::gradcheck([&](Tape<double>& t) { return ag::tanh(t.param(x)); }, {&x}, options);
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, 6);
}

TEST(Gradcheck, CatchesAFivePercentErrorUnderTheMeanOf512Elements) {
  ag::Rng rng(208);
  // Under mean() each element's gradient is R f'(x) / 512 for the one random
  // upstream number R. The absolute floor atol = 1e-5 hides a 5% error in any
  // gradient below atol / (0.05 - rtol) ~ 2e-4, i.e. wherever |R f'| < 0.1;
  // here |f'| = |2x| <= 0.04, so the absolute criterion alone passes the wrong
  // op for any |R| < 2.5.
  P x("x", ag::test::signed_magnitude_matrix(rng, 32, 16, 0.002, 0.02));
  ASSERT_EQ(x.size(), 512);
  auto wrong = [&](Tape<double>& t) { return ag::mean(hand_square<SquareBackward::kFivePercentTooLarge>(t.param(x))); };
  ag::GradcheckOptions absolute_only;
  absolute_only.relative = false;
  const auto missed = ag::gradcheck(wrong, {&x}, absolute_only);
  ASSERT_TRUE(missed.ok) << "the absolute criterion already catches it here: " << missed.report;

  const auto r = ag::gradcheck(wrong, {&x});
  EXPECT_FALSE(r.ok) << r.report;
  EXPECT_EQ(r.checked, 512);
  EXPECT_NEAR(r.worst_analytic / r.worst_numeric, 1.05, 1e-4) << r.report;
  EXPECT_NE(r.report.find("noise"), std::string::npos) << r.report;
  // The right op passes the same check, so the floor is not below the noise.
  const auto control = ag::gradcheck(
      [&](Tape<double>& t) { return ag::mean(hand_square<SquareBackward::kCorrect>(t.param(x))); }, {&x});
  EXPECT_TRUE(control.ok) << control.report;
}

TEST(Gradcheck, AnEmptyParameterListIsAnError) {
  auto f = [](Tape<double>& t) { return t.constant(Mat<double>::Ones(2, 2)); };
  try {
    ag::gradcheck(f, {});
    ADD_FAILURE() << "an empty parameter list passed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  P none("none", Mat<double>(0, 3));
  EXPECT_THROW(ag::gradcheck([&](Tape<double>& t) { return t.param(none); }, {&none}), std::invalid_argument);
  EXPECT_THROW(ag::gradcheck(f, {nullptr}), std::invalid_argument);
  EXPECT_THROW(ag::gradcheck([](Tape<double>& t, std::span<const Var<double>>) { return t.constant(Mat<double>::Ones(1, 1)); },
                             std::vector<Mat<double>>{}),
               std::invalid_argument);
}

TEST(Gradcheck, ChecksPlainInputMatrices) {
  ag::Rng rng(209);
  const Mat<double> a = ag::test::normal_matrix(rng, 3, 4), b = ag::test::normal_matrix(rng, 4, 2);
  const auto r = ag::gradcheck(
      [](Tape<double>&, std::span<const Var<double>> in) { return ag::tanh(ag::matmul(in[0], in[1])); }, {a, b});
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, 12 + 8);
  // The inputs are checked, not just passed through: a wrong op on the third fails, named by position.
  const auto wrong = ag::gradcheck(
      [](Tape<double>&, std::span<const Var<double>> in) {
        return ag::concat_cols(ag::matmul(in[0], in[1]), hand_square<SquareBackward::kForgetsFactorTwo>(in[2]));
      },
      {a, b, ag::test::normal_matrix(rng, 3, 2)});
  EXPECT_FALSE(wrong.ok) << wrong.report;
  EXPECT_EQ(wrong.worst_param, "input#2");
}

TEST(Gradcheck, RejectsBadOptions) {
  P x("x", Mat<double>::Ones(1, 1));
  auto f = [&](Tape<double>& t) { return t.param(x); };
  ag::GradcheckOptions bad_eps;
  bad_eps.eps = 0;
  EXPECT_THROW(ag::gradcheck(f, {&x}, bad_eps), std::invalid_argument);
  ag::GradcheckOptions bad_rtol;
  bad_rtol.rtol = -1;
  EXPECT_THROW(ag::gradcheck(f, {&x}, bad_rtol), std::invalid_argument);
  ag::GradcheckOptions bad_noise;
  bad_noise.noise_multiple = -1;
  EXPECT_THROW(ag::gradcheck(f, {&x}, bad_noise), std::invalid_argument);
}

}  // namespace
