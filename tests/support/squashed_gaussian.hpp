#pragma once
// Double-precision references for the off-policy agents' loss tests: a
// network's output, two blocks of columns side by side, and the
// squashed-Gaussian policy sample of SAC, REDQ, DroQ and CrossQ written out
// element by element with the naive log(1 - tanh^2), fine in double away
// from saturation.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/nn/mlp.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace ag::test {

inline Mat<double> infer(const nn::MLP<double>& net, const Mat<double>& x) {
  Mat<double> out;
  net.infer(x, out);
  return out;
}

inline Mat<double> hcat(const Mat<double>& a, const Mat<double>& b) {
  Mat<double> m(a.rows(), a.cols() + b.cols());
  m << a, b;
  return m;
}

// (action, log pi) of u = mean + exp(clamp(log sigma)) noise, action = tanh(u),
// for an actor whose output is (mean, log sigma) per column of noise.
inline std::pair<Mat<double>, Mat<double>> reference_squashed_sample(const nn::MLP<double>& actor,
                                                                     const Mat<double>& obs, const Mat<double>& noise,
                                                                     double log_std_min, double log_std_max) {
  const Mat<double> out = infer(actor, obs);
  const Eigen::Index act = noise.cols();
  Mat<double> a(obs.rows(), act), logp(obs.rows(), 1);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    double lp = 0;
    for (Eigen::Index j = 0; j < act; ++j) {
      const double ls = std::clamp(out(i, act + j), log_std_min, log_std_max);
      const double u = out(i, j) + std::exp(ls) * noise(i, j);
      a(i, j) = std::tanh(u);
      lp += -0.5 * noise(i, j) * noise(i, j) - ls - 0.5 * std::log(2 * std::numbers::pi) -
            std::log(1 - std::tanh(u) * std::tanh(u));
    }
    logp(i, 0) = lp;
  }
  return {a, logp};
}

}  // namespace ag::test
