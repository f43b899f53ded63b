// autograd/op.hpp from a user's side: ops written outside the library with
// ag::record, gradchecked, and the rules record applies for them (liveness
// of the inputs, accumulation, no closure without a gradient).
#include <gtest/gtest.h>

#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/autograd/op.hpp>
#include <aerograd/autograd/ops.hpp>
#include <stdexcept>
#include <string>

#include "tape_test_util.hpp"

namespace {
using ag::Mat;
using ag::Tape;
using ag::Var;
using P = ag::Parameter<double>;

// y = x^3: the forward and, beside it, the backward.
template <class T>
Var<T> cube(Var<T> x) {
  return ag::record(
      "cube", {x}, [](auto& fw) { fw.value() = fw.in(0).array().cube().matrix(); },
      [](auto& bw) { bw.add(0, (3 * bw.in(0).array().square() * bw.grad().array()).matrix()); });
}

// a * x + b x with a captured scalar: two shares for x would be added here
// by one closure; `add` must accumulate them, not keep the last.
template <class T>
Var<T> affine_mix(Var<T> x, Var<T> w, T a) {
  return ag::record(
      "affine_mix", {x, w}, [a](auto& fw) { fw.value() = a * fw.in(0) + fw.in(0).cwiseProduct(fw.in(1)); },
      [a](auto& bw) {
        bw.add(0, a * bw.grad());
        bw.add(0, bw.grad().cwiseProduct(bw.in(1)));
        bw.add(1, bw.grad().cwiseProduct(bw.in(0)));
      });
}

// A wrong derivative (2x^2 instead of 3x^2), so that the checks below are
// seen to be able to fail.
template <class T>
Var<T> wrong_cube(Var<T> x) {
  return ag::record(
      "wrong_cube", {x}, [](auto& fw) { fw.value() = fw.in(0).array().cube().matrix(); },
      [](auto& bw) { bw.add(0, (2 * bw.in(0).array().square() * bw.grad().array()).matrix()); });
}

TEST(OpWriter, OpsWrittenWithRecordPassGradcheck) {
  ag::Rng rng(401);
  P x("x", ag::test::normal_matrix(rng, 3, 4)), w("w", ag::test::normal_matrix(rng, 3, 4));
  const auto r = ag::gradcheck([&](Tape<double>& t) { return cube(t.param(x)); }, {&x});
  EXPECT_TRUE(r.ok) << r.report;
  const auto mix = ag::gradcheck([&](Tape<double>& t) { return affine_mix(t.param(x), t.param(w), 0.7); }, {&x, &w});
  EXPECT_TRUE(mix.ok) << mix.report;
  // Composed with library ops, on plain input matrices.
  const auto composed = ag::gradcheck(
      [](Tape<double>&, std::span<const Var<double>> in) { return ag::mean(cube(ag::tanh(in[0]))); }, {x.value});
  EXPECT_TRUE(composed.ok) << composed.report;
  const auto wrong = ag::gradcheck([&](Tape<double>& t) { return wrong_cube(t.param(x)); }, {&x});
  EXPECT_FALSE(wrong.ok) << wrong.report;
}

TEST(OpWriter, RecordChecksItsInputs) {
  Tape<double> a, b;
  const Var<double> x = a.constant(Mat<double>::Ones(2, 2)), y = b.constant(Mat<double>::Ones(2, 2));
  try {
    affine_mix(x, y, 1.0);
    ADD_FAILURE() << "inputs on two tapes accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("affine_mix"), std::string::npos) << e.what();
  }
  a.clear();
  EXPECT_THROW(cube(x), std::invalid_argument);
  EXPECT_THROW(cube(Var<double>{}), std::invalid_argument);
}

TEST(OpWriter, NoClosureWithoutAGradient) {
  ag::Rng rng(402);
  P x("x", ag::test::normal_matrix(rng, 2, 3));
  Tape<double> t;
  const Var<double> from_constant = cube(t.constant(x.value));
  EXPECT_FALSE(from_constant.requires_grad());
  {
    ag::NoGradGuard<double> guard(t);
    EXPECT_FALSE(cube(t.param(x)).requires_grad());
  }
  const Var<double> live = cube(t.param(x));
  EXPECT_TRUE(live.requires_grad());
  EXPECT_TRUE(live.value() == from_constant.value());
}

}  // namespace
