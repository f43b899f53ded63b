#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/autograd/ops.hpp>
#include <aerograd/random/rng.hpp>

#include <gtest/gtest.h>

namespace {
using ag::Mat;

TEST(TapeSmoke, TwoLayerMlpGradcheck) {
  ag::Rng rng(5);
  auto randn = [&](int r, int c) {
    Mat<double> m(r, c);
    for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng.normal();
    return m;
  };
  ag::Parameter<double> w1("w1", randn(4, 5)), b1("b1", randn(1, 5)), w2("w2", randn(5, 2)), b2("b2", randn(1, 2));
  const Mat<double> x = randn(3, 4), y = randn(3, 2);
  auto f = [&](ag::Tape<double>& t) {
    auto h = ag::tanh(ag::linear(t.constant(x), t.param(w1), t.param(b1)));
    return ag::mse_loss(ag::linear(h, t.param(w2), t.param(b2)), t.constant(y));
  };
  const auto r = ag::gradcheck(f, {&w1, &b1, &w2, &b2});
  EXPECT_TRUE(r.ok) << r.report;
}
}  // namespace
