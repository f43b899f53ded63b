// The tape, the MLP and Adam together learn a small regression:
// y = sin(x1) + x2^2 on 256 points, {2, 32, 32, 1} tanh, full batch, Adam lr 1e-2.
// Stated target: MSE < 0.01 after 500 steps, from an initial MSE above 0.1,
// and below 5% of var(y) (the MSE of the best constant prediction).
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace {

TEST(LearnRegression, MlpFitsSinPlusSquareBelowOneHundredth) {
  constexpr int kPoints = 256, kSteps = 500;
  ag::Rng rng(77);
  ag::Mat<float> x(kPoints, 2), y(kPoints, 1);
  for (int i = 0; i < kPoints; ++i) {
    x(i, 0) = static_cast<float>(rng.uniform(-2.0, 2.0));
    x(i, 1) = static_cast<float>(rng.uniform(-1.0, 1.0));
    y(i, 0) = std::sin(x(i, 0)) + x(i, 1) * x(i, 1);
  }
  const double var_y = (y.array() - y.mean()).square().mean();

  ag::nn::MLP<float> net({2, 32, 32, 1}, ag::nn::Activation::tanh, ag::nn::Activation::none, "net", rng,
                         ag::nn::Init::xavier);
  ag::nn::Adam<float> adam(net.parameters(), ag::nn::AdamConfig{.lr = 1e-2});
  ag::Tape<float> tape;
  auto loss_now = [&] {
    tape.clear();
    return ag::mse_loss(net.forward(tape, tape.constant(x)), tape.constant(y));
  };
  const float initial = loss_now().item();
  for (int step = 0; step < kSteps; ++step) {
    const auto loss = loss_now();
    tape.backward(loss);
    adam.step();
    adam.zero_grad();
  }
  const float final_loss = loss_now().item();
  EXPECT_GT(initial, 0.1f);
  EXPECT_LT(final_loss, 0.01f) << "initial " << initial;
  EXPECT_LT(final_loss, 0.05 * var_y);
}

TEST(LearnRegression, SameSeedSameFinalWeightsBitwise) {
  auto train = [] {
    ag::Rng rng(5);
    ag::Mat<float> x(32, 2), y(32, 1);
    for (int i = 0; i < 32; ++i) {
      x(i, 0) = static_cast<float>(rng.uniform(-2.0, 2.0));
      x(i, 1) = static_cast<float>(rng.uniform(-1.0, 1.0));
      y(i, 0) = std::sin(x(i, 0)) + x(i, 1) * x(i, 1);
    }
    ag::nn::MLP<float> net({2, 16, 1}, ag::nn::Activation::tanh, ag::nn::Activation::none, "net", rng);
    ag::nn::Adam<float> adam(net.parameters(), ag::nn::AdamConfig{.lr = 1e-2});
    ag::Tape<float> tape;
    for (int step = 0; step < 50; ++step) {
      tape.clear();
      tape.backward(ag::mse_loss(net.forward(tape, tape.constant(x)), tape.constant(y)));
      adam.step();
      adam.zero_grad();
    }
    return net.layer(0).weight.value;
  };
  const ag::Mat<float> a = train(), b = train();
  EXPECT_EQ(a, b);
}

}  // namespace
