// aerograd_demo: fits y = sin(x1) + x2^2 on 256 points with a {2, 32, 32, 1}
// tanh MLP, recorded on the tape and trained with Adam, printing the loss as
// it falls. A few seconds at most; deterministic for the fixed seed.
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>

#include <cmath>
#include <cstdio>

int main() {
  constexpr int kPoints = 256, kSteps = 2000, kPrintEvery = 200;
  ag::Rng rng(2024);
  ag::Mat<float> x(kPoints, 2), y(kPoints, 1);
  for (int i = 0; i < kPoints; ++i) {
    x(i, 0) = static_cast<float>(rng.uniform(-2.0, 2.0));
    x(i, 1) = static_cast<float>(rng.uniform(-1.0, 1.0));
    y(i, 0) = std::sin(x(i, 0)) + x(i, 1) * x(i, 1);
  }
  ag::nn::MLP<float> net({2, 32, 32, 1}, ag::nn::Activation::tanh, ag::nn::Activation::none, "net", rng,
                         ag::nn::Init::xavier);
  ag::nn::Adam<float> adam(net.parameters(), ag::nn::AdamConfig{.lr = 1e-2});
  ag::Tape<float> tape;

  std::printf("fitting y = sin(x1) + x2^2: %d points, MLP 2-32-32-1 (tanh), Adam lr 0.01\n", kPoints);
  std::printf("%6s  %s\n", "step", "loss");
  float loss_value = 0;
  for (int step = 0; step <= kSteps; ++step) {
    tape.clear();
    const auto loss = ag::mse_loss(net.forward(tape, tape.constant(x)), tape.constant(y));
    loss_value = loss.item();
    if (step % kPrintEvery == 0) std::printf("%6d  %.6f\n", step, static_cast<double>(loss_value));
    if (step == kSteps) break;
    tape.backward(loss);
    adam.step();
    adam.zero_grad();
  }
  std::printf("final loss %.6f after %d steps\n", static_cast<double>(loss_value), kSteps);
  return 0;
}
