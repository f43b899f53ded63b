// Both instantiations of the tape: the same losses recorded with Tape<float>
// and Tape<double> from the same starting values agree to float precision.
#include <gtest/gtest.h>

#include <aerograd/autograd/ops.hpp>
#include <string>
#include <vector>

#include "tape_test_util.hpp"

namespace {
using ag::Mat;
using ag::Parameter;
using ag::Tape;
using ag::Var;
using ag::test::normal_matrix;

// Starting values, drawn once in double and cast for the float run.
struct Inputs {
  std::vector<std::string> names;
  std::vector<Mat<double>> params;
  Mat<double> x, y;
};

template <class T>
struct Outcome {
  double loss = 0;
  std::vector<Mat<double>> grads;
};

// A small MLP's loss: tanh hidden layer, ReLU hidden layer, MSE.
template <class T>
Var<T> mlp_loss(Tape<T>& t, std::vector<Parameter<T>>& p, const Mat<T>& x, const Mat<T>& y) {
  Var<T> h = ag::tanh(ag::linear(t.constant(x), t.param(p[0]), t.param(p[1])));
  h = ag::relu(ag::linear(h, t.param(p[2]), t.param(p[3])));
  return ag::mse_loss(ag::linear(h, t.param(p[4]), t.param(p[5])), t.constant(y));
}

// A policy-style loss touching the probability ops: a squashed Gaussian's
// log-probability, a categorical log-probability, and a Huber term.
template <class T>
Var<T> policy_loss(Tape<T>& t, std::vector<Parameter<T>>& p, const Mat<T>& x, const Mat<T>& y) {
  const Var<T> h = ag::softplus(ag::linear(t.constant(x), t.param(p[0]), t.param(p[1])));
  const Var<T> heads = ag::linear(h, t.param(p[2]), t.param(p[3]));  // (n, 4): mean | log_std
  const Var<T> mu = ag::slice_cols(heads, 0, 2);
  const Var<T> log_std = ag::clamp(ag::slice_cols(heads, 2, 2), T(-5), T(2));
  const Var<T> u = ag::add(mu, ag::mul(ag::exp(log_std), t.constant(y)));
  const Var<T> log_pi = ag::sub(ag::gaussian_log_prob(u, mu, log_std), ag::tanh_log_det_jacobian(u));
  static const std::vector<int> actions = {1, 0, 2, 1, 3};
  const Var<T> logits = ag::linear(h, t.param(p[4]), t.param(p[5]));  // (n, 4)
  const Var<T> chosen = ag::gather_rows<T>(ag::log_softmax(logits), actions);
  const Var<T> q = ag::sigmoid(ag::row_sum(ag::square(ag::tanh(u))));
  return ag::add(ag::mean(ag::add(log_pi, chosen)), ag::huber_loss(q, ag::scale(chosen, T(-0.1)), T(0.5)));
}

template <class T, class Loss>
Outcome<T> run(const Inputs& in, Loss loss_fn) {
  std::vector<Parameter<T>> p;
  for (std::size_t k = 0; k < in.params.size(); ++k) p.emplace_back(in.names[k], in.params[k].cast<T>());
  const Mat<T> x = in.x.cast<T>(), y = in.y.cast<T>();
  Tape<T> t;
  const Var<T> loss = loss_fn(t, p, x, y);
  t.backward(loss);
  Outcome<T> out;
  out.loss = static_cast<double>(loss.item());
  for (const Parameter<T>& q : p) out.grads.push_back(q.grad.template cast<double>());
  return out;
}

void expect_float_matches_double(const Outcome<float>& f, const Outcome<double>& d, const Inputs& in) {
  const double rel = 1e-5;
  EXPECT_NEAR(f.loss, d.loss, rel * std::abs(d.loss)) << "loss";
  for (std::size_t k = 0; k < d.grads.size(); ++k) {
    const double scale = d.grads[k].cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0) << in.names[k];
    EXPECT_LE(ag::test::max_abs_diff(f.grads[k], d.grads[k]), rel * scale) << in.names[k];
  }
}

TEST(TapePrecision, FloatAndDoubleAgreeOnAnMlpLoss) {
  ag::Rng rng(401);
  Inputs in;
  in.names = {"w1", "b1", "w2", "b2", "w3", "b3"};
  const int sizes[] = {3, 7, 6, 2};
  for (int l = 0; l < 3; ++l) {
    in.params.push_back(normal_matrix(rng, sizes[l], sizes[l + 1]) * 0.6);
    in.params.push_back(normal_matrix(rng, 1, sizes[l + 1]) * 0.3);
  }
  in.x = normal_matrix(rng, 5, 3);
  in.y = normal_matrix(rng, 5, 2);
  auto loss_f = [](Tape<float>& t, std::vector<Parameter<float>>& p, const Mat<float>& x, const Mat<float>& y) {
    return mlp_loss(t, p, x, y);
  };
  auto loss_d = [](Tape<double>& t, std::vector<Parameter<double>>& p, const Mat<double>& x, const Mat<double>& y) {
    return mlp_loss(t, p, x, y);
  };
  expect_float_matches_double(run<float>(in, loss_f), run<double>(in, loss_d), in);
}

TEST(TapePrecision, FloatAndDoubleAgreeOnAPolicyLoss) {
  ag::Rng rng(402);
  Inputs in;
  in.names = {"w1", "b1", "w_heads", "b_heads", "w_logits", "b_logits"};
  in.params = {normal_matrix(rng, 3, 6) * 0.5, normal_matrix(rng, 1, 6) * 0.2, normal_matrix(rng, 6, 4) * 0.4,
               normal_matrix(rng, 1, 4) * 0.2, normal_matrix(rng, 6, 4) * 0.5, normal_matrix(rng, 1, 4) * 0.2};
  in.x = normal_matrix(rng, 5, 3);
  in.y = normal_matrix(rng, 5, 2);  // the reparameterisation noise
  auto loss_f = [](Tape<float>& t, std::vector<Parameter<float>>& p, const Mat<float>& x, const Mat<float>& y) {
    return policy_loss(t, p, x, y);
  };
  auto loss_d = [](Tape<double>& t, std::vector<Parameter<double>>& p, const Mat<double>& x, const Mat<double>& y) {
    return policy_loss(t, p, x, y);
  };
  expect_float_matches_double(run<float>(in, loss_f), run<double>(in, loss_d), in);
}

}  // namespace
