// Initialisers: sample statistics against the stated distributions, with
// tolerances from the sample size; orthogonality; determinism.
#include <aerograd/nn/init.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace {

using ag::Mat;
using ag::Parameter;
using ag::Rng;
using ag::nn::init_he;
using ag::nn::init_orthogonal;
using ag::nn::init_torch_default;
using ag::nn::init_xavier;

struct Moments {
  double mean, var;
};

template <class T>
Moments moments(const Mat<T>& m) {
  const Eigen::MatrixXd d = m.template cast<double>();
  const double mean = d.mean();
  const double var = (d.array() - mean).square().sum() / static_cast<double>(d.size() - 1);
  return {mean, var};
}

TEST(InitHe, MeanZeroVarianceTwoOverFanIn) {
  Rng rng(1);
  Parameter<float> w("w", Mat<float>::Zero(256, 512));  // fan_in 256
  init_he(w, rng);
  const double n = static_cast<double>(w.size());
  const double var = 2.0 / 256.0;
  const Moments m = moments(w.value);
  // 5 standard errors: sd(mean) = sigma/sqrt(n); sd(sample variance) of a
  // normal = sigma^2 sqrt(2/n).
  EXPECT_NEAR(m.mean, 0.0, 5 * std::sqrt(var / n));
  EXPECT_NEAR(m.var, var, 5 * var * std::sqrt(2.0 / n));
  EXPECT_EQ(w.version, 1u);
}

TEST(InitXavier, UniformWithinBoundAndVarianceTwoOverFanSum) {
  Rng rng(2);
  Parameter<double> w("w", Mat<double>::Zero(300, 200));
  init_xavier(w, rng);
  const double a = std::sqrt(6.0 / 500.0);
  const double n = static_cast<double>(w.size());
  EXPECT_LE(w.value.cwiseAbs().maxCoeff(), a);
  // Var U(-a, a) = a^2/3 = 2/(fan_in + fan_out). Var(X^2) = a^4/5 - a^4/9 = 4a^4/45.
  const double var = a * a / 3.0;
  const Moments m = moments(w.value);
  EXPECT_NEAR(m.mean, 0.0, 5 * std::sqrt(var / n));
  EXPECT_NEAR(m.var, var, 5 * std::sqrt(4.0 * a * a * a * a / 45.0 / n));
  // Nearly all the range is used: the largest |w| is within 1% of a.
  EXPECT_GT(w.value.cwiseAbs().maxCoeff(), 0.99 * a);
  EXPECT_EQ(w.version, 1u);
}

TEST(InitOrthogonal, TallGivesOrthogonalColumnsTimesGain) {
  Rng rng(3);
  Parameter<double> w("w", Mat<double>::Zero(9, 4));
  init_orthogonal(w, rng, 2.0);
  EXPECT_TRUE((w.value.transpose() * w.value).isApprox(4.0 * Mat<double>::Identity(4, 4), 1e-12));
  EXPECT_EQ(w.version, 1u);
}

TEST(InitOrthogonal, WideGivesOrthogonalRowsTimesGain) {
  Rng rng(4);
  Parameter<double> w("w", Mat<double>::Zero(3, 10));
  init_orthogonal(w, rng, 0.5);
  EXPECT_TRUE((w.value * w.value.transpose()).isApprox(0.25 * Mat<double>::Identity(3, 3), 1e-12));
}

TEST(InitOrthogonal, SquareFloatIsOrthogonal) {
  Rng rng(5);
  Parameter<float> w("w", Mat<float>::Zero(128, 128));
  init_orthogonal(w, rng, 1.0f);
  const Mat<float> g = w.value.transpose() * w.value;
  EXPECT_LT((g - Mat<float>::Identity(128, 128)).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(InitOrthogonal, SignCorrectionMakesTheFirstColumnTheNormalisedFirstDraw) {
  // With R's diagonal made positive, Q's first column is the first Gaussian
  // column divided by its norm (Gram-Schmidt of the first column). The draw
  // order is column by column of the tall (rows >= cols) matrix.
  Rng rng(6), replay(6);
  Parameter<double> w("w", Mat<double>::Zero(7, 3));
  init_orthogonal(w, rng, 3.0);
  Eigen::VectorXd a0(7);
  for (int i = 0; i < 7; ++i) a0(i) = replay.normal();
  EXPECT_TRUE(w.value.col(0).isApprox(3.0 * a0.normalized(), 1e-12));
}

TEST(InitTorchDefault, WeightAndBiasUniformWithinOneOverSqrtFanIn) {
  Rng rng(3);
  Parameter<double> w("w", Mat<double>::Zero(400, 300)), b("b", Mat<double>::Zero(1, 300));  // fan_in 400
  init_torch_default(w, b, rng);
  const double a = 1.0 / std::sqrt(400.0);  // 0.05
  for (const Parameter<double>* p : {&w, &b}) {
    const double n = static_cast<double>(p->size());
    EXPECT_LE(p->value.cwiseAbs().maxCoeff(), a) << p->name;
    // Var U(-a, a) = a^2/3; Var(X^2) = 4a^4/45.
    const Moments m = moments(p->value);
    EXPECT_NEAR(m.mean, 0.0, 5 * std::sqrt(a * a / 3.0 / n)) << p->name;
    EXPECT_NEAR(m.var, a * a / 3.0, 5 * std::sqrt(4.0 * a * a * a * a / 45.0 / n)) << p->name;
    EXPECT_EQ(p->version, 1u) << p->name;
  }
  EXPECT_GT(w.value.cwiseAbs().maxCoeff(), 0.99 * a);
  EXPECT_GT(b.value.cwiseAbs().maxCoeff(), 0.9 * a);  // 300 draws
  // The bias follows the weight in the stream: drawing the weight alone
  // again from the same seed gives the same weight.
  Rng again(3);
  Parameter<double> w2("w2", Mat<double>::Zero(400, 300)), b2("b2", Mat<double>::Zero(1, 300));
  init_torch_default(w2, b2, again);
  EXPECT_EQ(w.value, w2.value);
  EXPECT_EQ(b.value, b2.value);
}

TEST(Init, SameSeedSameValues) {
  for (int kind = 0; kind < 3; ++kind) {
    Rng r1(9), r2(9);
    Parameter<float> a("a", Mat<float>::Zero(6, 5)), b("b", Mat<float>::Zero(6, 5));
    if (kind == 0) { init_he(a, r1); init_he(b, r2); }
    if (kind == 1) { init_xavier(a, r1); init_xavier(b, r2); }
    if (kind == 2) { init_orthogonal(a, r1, 1.0f); init_orthogonal(b, r2, 1.0f); }
    EXPECT_EQ(a.value, b.value) << kind;
    EXPECT_FALSE(a.value.isZero(0)) << kind;
  }
}

TEST(Init, EmptyParameterThrows) {
  Rng rng(1);
  Parameter<float> w("empty", Mat<float>::Zero(0, 3));
  EXPECT_THROW(init_he(w, rng), std::invalid_argument);
  EXPECT_THROW(init_xavier(w, rng), std::invalid_argument);
  EXPECT_THROW(init_orthogonal(w, rng, 1.0f), std::invalid_argument);
  Parameter<float> b("b", Mat<float>::Zero(1, 3)), empty_bias("empty_bias", Mat<float>::Zero(1, 0));
  Parameter<float> w3("w3", Mat<float>::Zero(2, 3));
  EXPECT_THROW(init_torch_default(w, b, rng), std::invalid_argument);
  EXPECT_THROW(init_torch_default(w3, empty_bias, rng), std::invalid_argument);
}

}  // namespace
