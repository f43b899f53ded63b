// Linear and MLP: forward values against direct Eigen arithmetic, gradients
// against finite differences, frozen recording, and tape-free inference.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/nn/mlp.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace {

using ag::Mat;
using ag::Parameter;
using ag::Rng;
using ag::Tape;
using ag::Var;
using ag::nn::Activation;
using ag::nn::Linear;
using ag::nn::MLP;

Mat<double> gaussian(Eigen::Index r, Eigen::Index c, Rng& rng) {
  Mat<double> m(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) m(i, j) = rng.normal();
  return m;
}

TEST(Activation, ParsesTheFourNamesAndRejectsOthersNamingThem) {
  EXPECT_EQ(ag::nn::parse_activation("none"), Activation::none);
  EXPECT_EQ(ag::nn::parse_activation("relu"), Activation::relu);
  EXPECT_EQ(ag::nn::parse_activation("tanh"), Activation::tanh);
  EXPECT_EQ(ag::nn::parse_activation("sigmoid"), Activation::sigmoid);
  for (Activation a : {Activation::none, Activation::relu, Activation::tanh, Activation::sigmoid})
    EXPECT_EQ(ag::nn::parse_activation(ag::nn::activation_name(a)), a);
  try {
    ag::nn::parse_activation("gelu");
    FAIL() << "gelu accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'gelu'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("none, relu, tanh, sigmoid"), std::string::npos) << msg;
  }
}

TEST(Linear, NamesZeroInitAndRejectsBadSizes) {
  const Linear<float> l(3, 4, "critic.0");
  EXPECT_EQ(l.weight.name, "critic.0.weight");
  EXPECT_EQ(l.bias.name, "critic.0.bias");
  EXPECT_EQ(l.weight.rows(), 3);
  EXPECT_EQ(l.weight.cols(), 4);
  EXPECT_EQ(l.bias.rows(), 1);
  EXPECT_EQ(l.bias.cols(), 4);
  EXPECT_TRUE(l.weight.value.isZero(0));
  EXPECT_TRUE(l.bias.value.isZero(0));
  EXPECT_THROW(Linear<float>(0, 4, "x"), std::invalid_argument);
  EXPECT_THROW(Linear<float>(3, -1, "x"), std::invalid_argument);
}

TEST(Linear, ForwardIsXWPlusBElementByElement) {
  Linear<double> l(2, 3, "l");
  l.weight.value << 1, 2, 3,
                    4, 5, 6;
  l.bias.value << 0.5, -1, 2;
  Tape<double> t;
  Mat<double> x(2, 2);
  x << 1, -1,
       2, 0.5;
  const Mat<double> y = l(t, t.constant(x)).value();
  // Row 0: (1*1 - 1*4 + 0.5, 1*2 - 1*5 - 1, 1*3 - 1*6 + 2) = (-2.5, -4, -1)
  // Row 1: (2*1 + 0.5*4 + 0.5, 2*2 + 0.5*5 - 1, 2*3 + 0.5*6 + 2) = (4.5, 5.5, 11)
  Mat<double> expected(2, 3);
  expected << -2.5, -4, -1,
              4.5, 5.5, 11;
  EXPECT_TRUE(y.isApprox(expected, 1e-15)) << y;
  EXPECT_EQ(t.size(), 4);  // x, W, b, one fused linear node
}

TEST(MLP, ShapesNamesAndParameterCount) {
  Rng rng(1);
  MLP<float> actor({16, 128, 128, 6}, Activation::relu, Activation::tanh, "actor", rng);
  EXPECT_EQ(actor.num_layers(), 3);
  EXPECT_EQ(actor.sizes(), (std::vector<int>{16, 128, 128, 6}));
  // 16*128+128 + 128*128+128 + 128*6+6
  EXPECT_EQ(actor.num_parameters(), 2176 + 16512 + 774);
  const auto ps = actor.parameters();
  ASSERT_EQ(ps.size(), 6u);
  EXPECT_EQ(ps[0]->name, "actor.0.weight");
  EXPECT_EQ(ps[5]->name, "actor.2.bias");
  EXPECT_EQ(ps[2], &actor.layer(1).weight);
  EXPECT_EQ(actor.layer(2).weight.cols(), 6);
  EXPECT_THROW(actor.layer(3), std::invalid_argument);
  EXPECT_THROW(MLP<float>({16}, Activation::relu, Activation::none, "m", rng), std::invalid_argument);
  EXPECT_THROW(MLP<float>({16, 0, 2}, Activation::relu, Activation::none, "m", rng), std::invalid_argument);
}

TEST(MLP, SameSeedSameWeightsDifferentSeedDifferent) {
  Rng a(7), b(7), c(8);
  MLP<float> ma({4, 8, 2}, Activation::relu, Activation::none, "m", a);
  MLP<float> mb({4, 8, 2}, Activation::relu, Activation::none, "m", b);
  MLP<float> mc({4, 8, 2}, Activation::relu, Activation::none, "m", c);
  EXPECT_EQ(ma.layer(0).weight.value, mb.layer(0).weight.value);
  EXPECT_EQ(ma.layer(1).weight.value, mb.layer(1).weight.value);
  EXPECT_NE(ma.layer(0).weight.value, mc.layer(0).weight.value);
}

TEST(MLP, TorchDefaultInitDrawsBiasesOthersLeaveThemZero) {
  Rng a(7), b(7);
  MLP<float> he({16, 32, 3}, Activation::relu, Activation::none, "he", a);
  MLP<float> torch({16, 32, 3}, Activation::relu, Activation::none, "torch", b, ag::nn::Init::torch_default);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(he.layer(i).bias.value.isZero(0)) << i;
    const float bound = 1.0f / std::sqrt(static_cast<float>(torch.layer(i).in()));
    EXPECT_FALSE(torch.layer(i).bias.value.isZero(0)) << i;
    EXPECT_LE(torch.layer(i).bias.value.cwiseAbs().maxCoeff(), bound) << i;
    EXPECT_LE(torch.layer(i).weight.value.cwiseAbs().maxCoeff(), bound) << i;
  }
}

// The direct computation the MLP must reproduce.
Mat<double> reference_forward(MLP<double>& m, const Mat<double>& x, Activation hidden, Activation output) {
  auto act = [](Activation a, Mat<double> v) -> Mat<double> {
    switch (a) {
      case Activation::none: return v;
      case Activation::relu: return v.cwiseMax(0.0);
      case Activation::tanh: return v.array().tanh().matrix();
      case Activation::sigmoid: return (1.0 / (1.0 + (-v.array()).exp())).matrix();
    }
    return v;
  };
  Mat<double> h = x;
  for (int i = 0; i < m.num_layers(); ++i) {
    Mat<double> z = h * m.layer(i).weight.value;
    for (Eigen::Index r = 0; r < z.rows(); ++r) z.row(r) += m.layer(i).bias.value.row(0);
    h = act(i + 1 < m.num_layers() ? hidden : output, z);
  }
  return h;
}

TEST(MLP, ForwardAndInferEqualDirectEigenForEveryActivation) {
  Rng rng(3);
  const Mat<double> x = gaussian(5, 4, rng);
  for (Activation hidden : {Activation::relu, Activation::tanh, Activation::sigmoid}) {
    for (Activation output : {Activation::none, Activation::tanh, Activation::sigmoid}) {
      MLP<double> m({4, 6, 5, 3}, hidden, output, "m", rng);
      // Non-zero biases, so a dropped bias would show.
      for (int i = 0; i < m.num_layers(); ++i) m.layer(i).bias.value = gaussian(1, m.layer(i).out(), rng);
      const Mat<double> expected = reference_forward(m, x, hidden, output);
      Tape<double> t;
      const Mat<double> y = m.forward(t, t.constant(x)).value();
      EXPECT_TRUE(y.isApprox(expected, 1e-12)) << ag::nn::activation_name(hidden) << "/"
                                               << ag::nn::activation_name(output);
      Tape<double> t2;
      EXPECT_TRUE(m.forward_frozen(t2, t2.constant(x)).value().isApprox(expected, 1e-12));
      Mat<double> inferred;
      m.infer(x, inferred);
      EXPECT_TRUE(inferred.isApprox(expected, 1e-12));
      // One row at a time gives the same rows.
      Mat<double> row_out;
      for (Eigen::Index r = 0; r < x.rows(); ++r) {
        const Mat<double> row = x.row(r);
        m.infer(row, row_out);
        EXPECT_TRUE(row_out.isApprox(expected.row(r), 1e-12));
      }
    }
  }
}

TEST(MLP, InferRejectsWrongInputWidth) {
  Rng rng(3);
  const MLP<float> m({4, 6, 3}, Activation::relu, Activation::none, "m", rng);
  Mat<float> out;
  EXPECT_THROW(m.infer(Mat<float>::Zero(2, 5), out), std::invalid_argument);
}

TEST(MLP, GradientsPassGradcheckInDouble) {
  Rng rng(11);
  MLP<double> m({5, 7, 7, 3}, Activation::tanh, Activation::none, "m", rng, ag::nn::Init::xavier);
  for (int i = 0; i < m.num_layers(); ++i) m.layer(i).bias.value = 0.1 * gaussian(1, m.layer(i).out(), rng);
  const Mat<double> x = gaussian(6, 5, rng);
  const Mat<double> target = gaussian(6, 3, rng);
  const auto result = ag::gradcheck(
      [&](Tape<double>& t) { return ag::mse_loss(m.forward(t, t.constant(x)), t.constant(target)); },
      m.parameters());
  EXPECT_TRUE(result.ok) << result.report;
  EXPECT_EQ(result.checked, m.num_parameters());
}

TEST(MLP, FrozenForwardSendsGradientToTheInputOnly) {
  Rng rng(5);
  MLP<double> m({3, 4, 2}, Activation::tanh, Activation::none, "m", rng);
  Parameter<double> x("x", gaussian(2, 3, rng));
  const Mat<double> target = gaussian(2, 2, rng);

  Tape<double> t;
  t.backward(ag::mse_loss(m.forward(t, t.param(x)), t.constant(target)));
  const Mat<double> x_grad_trainable = x.grad;
  ASSERT_GT(m.layer(0).weight.grad.norm(), 0);
  for (auto* p : m.parameters()) p->zero_grad();
  x.zero_grad();

  Tape<double> t2;
  t2.backward(ag::mse_loss(m.forward_frozen(t2, t2.param(x)), t2.constant(target)));
  for (auto* p : m.parameters()) EXPECT_TRUE(p->grad.isZero(0)) << p->name;
  // The input gradient does not depend on whether the weights were frozen.
  EXPECT_TRUE(x.grad.isApprox(x_grad_trainable, 1e-14));
}

TEST(MLP, CopyIsAnIndependentNetwork) {
  Rng rng(5);
  MLP<float> m({3, 4, 2}, Activation::relu, Activation::none, "m", rng);
  MLP<float> copy = m;
  EXPECT_EQ(copy.layer(0).weight.value, m.layer(0).weight.value);
  copy.layer(0).weight.value(0, 0) += 1;
  EXPECT_NE(copy.layer(0).weight.value, m.layer(0).weight.value);
  EXPECT_EQ(copy.parameters()[0], &copy.layer(0).weight);
}

}  // namespace
