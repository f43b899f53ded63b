// Adam and SGD against PyTorch's update formulas worked out by hand, gradient
// clipping, target-network updates, and version bumps.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/nn/optim.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace {

using ag::Mat;
using ag::Parameter;
using ag::nn::Adam;
using ag::nn::AdamConfig;
using ag::nn::SGD;

Parameter<double> row(const char* name, std::initializer_list<double> values) {
  Mat<double> m(1, static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double v : values) m(0, i++) = v;
  return Parameter<double>(name, m);
}

void set_grad(Parameter<double>& p, std::initializer_list<double> values) {
  Eigen::Index i = 0;
  for (double v : values) p.grad(0, i++) = v;
}

TEST(Adam, TwoStepsMatchPyTorchsFormulaWorkedByHand) {
  // lr 0.1, betas (0.9, 0.999), eps 1e-8; p = (1, -2); g1 = (0.5, -1); g2 = (0.1, 0.3).
  // Step 1: m = 0.1 g, v = 0.001 g^2, m_hat = g, v_hat = g^2, so
  //   p -= 0.1 * g / (|g| + 1e-8): p = (0.9 + 2e-9, -1.9 - 1e-9).
  // Step 2, element 0: m = 0.9*0.05 + 0.1*0.1 = 0.055, v = 0.999*0.00025 + 0.001*0.01 = 0.00025975,
  //   m_hat = 0.055/0.19 = 0.28947368, v_hat = 0.00025975/0.001999 = 0.12993997,
  //   sqrt(v_hat) = 0.36047187, p = 0.9 - 0.1*0.28947368/0.36047187 = 0.81969591.
  // Element 1: m = 0.9*(-0.1) + 0.1*0.3 = -0.06, v = 0.999*0.001 + 0.001*0.09 = 0.001089,
  //   m_hat = -0.31578947, v_hat = 0.54477239, sqrt = 0.73809985, p = -1.9 + 0.04278414 = -1.85721514.
  Parameter<double> p = row("p", {1.0, -2.0});
  Adam<double> adam({&p}, AdamConfig{.lr = 0.1, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8});
  set_grad(p, {0.5, -1.0});
  adam.step();
  EXPECT_NEAR(p.value(0, 0), 0.9 + 2e-9, 1e-15);
  EXPECT_NEAR(p.value(0, 1), -1.9 - 1e-9, 1e-15);
  EXPECT_EQ(adam.steps(), 1);
  set_grad(p, {0.1, 0.3});
  adam.step();
  EXPECT_NEAR(p.value(0, 0), 0.81969591, 1e-8);
  EXPECT_NEAR(p.value(0, 1), -1.85721514, 1e-8);
  // The moments live in the parameter: m and v of step 2 from the comment above.
  ASSERT_EQ(p.state.size(), 2u);
  EXPECT_NEAR(p.state[0](0, 0), 0.055, 1e-15);
  EXPECT_NEAR(p.state[1](0, 1), 0.001089, 1e-15);
  EXPECT_EQ(p.version, 2u);
  EXPECT_EQ(adam.steps(), 2);
}

TEST(Adam, EpsIsAddedToSqrtOfVHatNotSqrtOfV) {
  // A tiny gradient separates the two conventions. g = 1e-8 on step 1:
  // m = 1e-9, v = 1e-19, m_hat = 1e-8, v_hat = 1e-16, sqrt(v_hat) = 1e-8, so
  // PyTorch's step is lr * 1e-8 / (1e-8 + 1e-8) = lr / 2. With eps on sqrt(v)
  // instead (lr sqrt(1-b2)/(1-b1) * m / (sqrt(v) + eps)) it would be
  // lr * 0.316 * 1e-9 / (3.16e-10 + 1e-8) = 0.031 lr.
  Parameter<double> p = row("p", {0.0});
  Adam<double> adam({&p}, AdamConfig{.lr = 0.01, .eps = 1e-8});
  set_grad(p, {1e-8});
  adam.step();
  EXPECT_NEAR(p.value(0, 0), -0.005, 1e-12);
}

TEST(Adam, WeightDecayIsAddedToTheGradient) {
  // g' = g + wd p = -0.2 + 0.5*1 = 0.3 > 0, so step 1 moves p by -lr (sign of g'),
  // where the raw gradient alone would have moved it by +lr.
  Parameter<double> p = row("p", {1.0});
  Adam<double> adam({&p}, AdamConfig{.lr = 0.01, .weight_decay = 0.5});
  set_grad(p, {-0.2});
  adam.step();
  EXPECT_NEAR(p.value(0, 0), 1.0 - 0.01, 1e-9);
  // m = 0.1 g' = 0.03
  EXPECT_NEAR(p.state[0](0, 0), 0.03, 1e-15);
}

TEST(Adam, ResumingFromStateAndStepCountIsBitwiseIdentical) {
  Parameter<double> a = row("p", {0.3, -0.7}), b = a;
  Adam<double> straight({&a}, AdamConfig{.lr = 0.05});
  set_grad(a, {0.2, 0.1});
  straight.step();
  set_grad(a, {-0.4, 0.9});
  straight.step();

  {
    Adam<double> first({&b}, AdamConfig{.lr = 0.05});
    set_grad(b, {0.2, 0.1});
    first.step();
  }
  Adam<double> resumed({&b}, AdamConfig{.lr = 0.05});  // keeps b.state (m, v)
  resumed.set_steps(1);
  set_grad(b, {-0.4, 0.9});
  resumed.step();
  EXPECT_EQ(a.value, b.value);
  EXPECT_THROW(resumed.set_steps(-1), std::invalid_argument);
}

// The update runs in chunks of 1,024 elements; a parameter of 2,500 (two
// whole chunks and a ragged tail) must get the formula in every element, and
// step_and_zero_grad() must equal step() followed by zero_grad() exactly.
TEST(Adam, LargeParameterFollowsTheFormulaInEveryChunkAndStepAndZeroGradMatches) {
  const Eigen::Index n = 2500;
  Mat<double> w0(1, n), g1(1, n), g2(1, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    w0(0, i) = std::sin(0.37 * static_cast<double>(i));
    g1(0, i) = std::cos(0.11 * static_cast<double>(i));
    g2(0, i) = 0.5 - std::sin(0.05 * static_cast<double>(i));
  }
  Parameter<double> a("a", w0), b("b", w0);
  const AdamConfig cfg{.lr = 0.01, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8, .weight_decay = 0.1};
  Adam<double> split({&a}, cfg), fused({&b}, cfg);
  for (const Mat<double>* g : {&g1, &g2}) {
    a.grad = *g;
    split.step();
    split.zero_grad();
    b.grad = *g;
    fused.step_and_zero_grad();
  }
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.state[0], b.state[0]);
  EXPECT_EQ(a.state[1], b.state[1]);
  EXPECT_TRUE(b.grad.isZero(0.0));

  // Two steps of the formula, element by element.
  for (Eigen::Index i = 0; i < n; ++i) {
    double w = w0(0, i), m = 0, v = 0;
    for (int t = 1; t <= 2; ++t) {
      const double g = (t == 1 ? g1(0, i) : g2(0, i)) + 0.1 * w;
      m = 0.9 * m + 0.1 * g;
      v = 0.999 * v + 0.001 * g * g;
      w -= 0.01 / (1 - std::pow(0.9, t)) * m / (std::sqrt(v) / std::sqrt(1 - std::pow(0.999, t)) + 1e-8);
    }
    ASSERT_NEAR(b.value(0, i), w, 1e-13) << "element " << i;
  }
}

TEST(Adam, StepLeavesTheGradientAsItIs) {
  Parameter<double> p = row("p", {0.3, -0.7});
  Adam<double> adam({&p}, AdamConfig{.lr = 0.05});
  set_grad(p, {0.2, 0.1});
  adam.step();
  EXPECT_EQ(p.grad(0, 0), 0.2);
  EXPECT_EQ(p.grad(0, 1), 0.1);
}

TEST(Adam, RejectsBadConfigurationNamingTheField) {
  Parameter<double> p = row("p", {1.0});
  try {
    Adam<double>({&p}, AdamConfig{.lr = -1});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lr"), std::string::npos);
  }
  EXPECT_THROW(Adam<double>({&p}, AdamConfig{.beta1 = 1.0}), std::invalid_argument);
  EXPECT_THROW(Adam<double>({&p}, AdamConfig{.beta2 = -0.1}), std::invalid_argument);
  EXPECT_THROW(Adam<double>({&p}, AdamConfig{.eps = -1}), std::invalid_argument);
  EXPECT_THROW(Adam<double>({&p}, AdamConfig{.weight_decay = -1}), std::invalid_argument);
  EXPECT_THROW(Adam<double>({nullptr}, AdamConfig{}), std::invalid_argument);
}

TEST(Adam, ZeroGradAndTheTapeRefusesAGraphOlderThanTheStep) {
  Parameter<double> p = row("w", {1.0, 2.0});
  Adam<double> adam({&p}, AdamConfig{});
  ag::Tape<double> t;
  const auto loss = ag::sum(ag::square(t.param(p)));
  t.backward(loss);
  EXPECT_EQ(p.grad(0, 1), 4.0);  // d/dw w^2 = 2w
  adam.step();
  adam.zero_grad();
  EXPECT_TRUE(p.grad.isZero(0));
  EXPECT_THROW(t.backward(loss), std::logic_error);
}

TEST(SGD, MomentumMatchesPyTorchWorkedByHand) {
  // lr 0.1, momentum 0.9, g1 = 1, g2 = 0.5:
  //   b1 = g1 = 1,             p = 1 - 0.1*1 = 0.9
  //   b2 = 0.9*1 + 0.5 = 1.4,  p = 0.9 - 0.1*1.4 = 0.76
  Parameter<double> p = row("p", {1.0});
  SGD<double> sgd({&p}, 0.1, 0.9);
  set_grad(p, {1.0});
  sgd.step();
  EXPECT_NEAR(p.value(0, 0), 0.9, 1e-15);
  set_grad(p, {0.5});
  sgd.step();
  EXPECT_NEAR(p.value(0, 0), 0.76, 1e-15);
  EXPECT_EQ(p.version, 2u);
  sgd.zero_grad();
  EXPECT_EQ(p.grad(0, 0), 0.0);
}

TEST(SGD, PlainStepAndBadArguments) {
  // Without momentum: p = 1 - 0.1*1 - 0.1*0.5 = 0.85.
  Parameter<double> p = row("p", {1.0});
  SGD<double> sgd({&p}, 0.1);
  set_grad(p, {1.0});
  sgd.step();
  set_grad(p, {0.5});
  sgd.step();
  EXPECT_NEAR(p.value(0, 0), 0.85, 1e-15);
  EXPECT_THROW(SGD<double>({&p}, 0.0), std::invalid_argument);
  EXPECT_THROW(SGD<double>({&p}, 0.1, 1.0), std::invalid_argument);
}

TEST(ClipGradNorm, ScalesToMaxNormAndReturnsTheNormBefore) {
  // Global norm of (3, 4) and (12) is sqrt(9 + 16 + 144) = 13.
  Parameter<double> a = row("a", {0, 0}), b = row("b", {0});
  set_grad(a, {3, 4});
  set_grad(b, {12});
  EXPECT_NEAR(ag::nn::clip_grad_norm<double>({&a, &b}, 6.5), 13.0, 1e-12);
  // Scale 6.5/13 = 0.5.
  EXPECT_NEAR(a.grad(0, 0), 1.5, 1e-12);
  EXPECT_NEAR(a.grad(0, 1), 2.0, 1e-12);
  EXPECT_NEAR(b.grad(0, 0), 6.0, 1e-12);
  const double after = std::sqrt(a.grad.squaredNorm() + b.grad.squaredNorm());
  EXPECT_NEAR(after, 6.5, 1e-12);
  EXPECT_EQ(a.version, 0u);  // gradients, not values, changed
}

TEST(ClipGradNorm, BelowTheLimitNothingChanges) {
  Parameter<double> a = row("a", {0, 0});
  set_grad(a, {3, 4});
  EXPECT_NEAR(ag::nn::clip_grad_norm<double>({&a}, 5.5), 5.0, 1e-12);
  EXPECT_EQ(a.grad(0, 0), 3.0);
  EXPECT_EQ(a.grad(0, 1), 4.0);
  EXPECT_THROW(ag::nn::clip_grad_norm<double>({&a}, 0.0), std::invalid_argument);
  set_grad(a, {std::numeric_limits<double>::infinity(), 1});
  EXPECT_TRUE(std::isinf(ag::nn::clip_grad_norm<double>({&a}, 1.0)));
  EXPECT_EQ(a.grad(0, 1), 1.0);
}

// The sum of squares runs in blocks of eight with the rest one by one: every
// element must count once, whatever the size. Element i holds i + 1, so the
// squares sum to n(n + 1)(2n + 1)/6, exact in double at these sizes, and a
// skipped or doubled element (say the last of a block, or of the tail) is off by at least 1.
TEST(ClipGradNorm, CountsEveryElementOnceWhateverTheSize) {
  for (const long n : {1L, 7L, 8L, 9L, 15L, 16L, 17L, 1000L, 16387L}) {
    Parameter<float> p("p", Mat<float>::Zero(1, n)), q("q", Mat<float>::Zero(n, 1));
    for (long i = 0; i < n; ++i) {
      p.grad(0, i) = static_cast<float>(i + 1);
      q.grad(i, 0) = static_cast<float>(-(i + 1));
    }
    const double sum = static_cast<double>(n) * static_cast<double>(n + 1) * static_cast<double>(2 * n + 1) / 6.0;
    const float norm = ag::nn::clip_grad_norm<float>({&p, &q}, std::numeric_limits<float>::max());
    EXPECT_EQ(norm, static_cast<float>(std::sqrt(2 * sum))) << "n = " << n;
    EXPECT_EQ(p.grad(0, n - 1), static_cast<float>(n)) << "nothing scaled below the limit";
  }
}

TEST(TargetUpdates, PolyakAndHard) {
  // target = 0.25*source + 0.75*target: 0.25*3 + 0.75*1 = 1.5; 0.25*(-4) + 0.75*2 = 0.5.
  Parameter<double> target = row("t", {1, 2}), source = row("s", {3, -4});
  ag::nn::polyak_update<double>({&target}, {&source}, 0.25);
  EXPECT_NEAR(target.value(0, 0), 1.5, 1e-15);
  EXPECT_NEAR(target.value(0, 1), 0.5, 1e-15);
  EXPECT_EQ(target.version, 1u);
  EXPECT_EQ(source.version, 0u);
  ag::nn::hard_update<double>({&target}, {&source});
  EXPECT_EQ(target.value, source.value);
  EXPECT_EQ(target.version, 2u);

  Parameter<double> wrong = row("w", {1, 2, 3});
  EXPECT_THROW(ag::nn::polyak_update<double>({&wrong}, {&source}, 0.5), std::invalid_argument);
  EXPECT_THROW(ag::nn::hard_update<double>({&target, &wrong}, {&source}), std::invalid_argument);
  EXPECT_THROW(ag::nn::polyak_update<double>({&target}, {&source}, 1.5), std::invalid_argument);
}

}  // namespace
