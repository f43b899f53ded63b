// Every op of ops.hpp against central finite differences (gradcheck, double),
// with respect to every input, at random points away from kinks; plus the
// forward values of the numerically delicate ops against direct formulas.
#include <gtest/gtest.h>

#include <aerograd/autograd/gemm.hpp>
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/autograd/ops.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "tape_test_util.hpp"

namespace {

// The reference sums use std::exp per element: Eigen's vectorised exp trips a
// false -Wuninitialized in GCC 12's AVX-512 intrinsics.
template <typename Derived>
double sum_exp(const Eigen::MatrixBase<Derived>& m) {
  return m.unaryExpr([](double v) { return std::exp(v); }).sum();
}
using ag::Mat;
using ag::Parameter;
using ag::Tape;
using ag::Var;
using ag::test::normal_matrix;
using ag::test::signed_magnitude_matrix;
using ag::test::uniform_matrix;
using P = Parameter<double>;
using BinaryOp = Var<double> (*)(Var<double>, Var<double>);

// Passes when gradcheck passes and compared every element of every parameter
// (a check that silently compared nothing must not count as a pass).
::testing::AssertionResult gradcheck_passes(const ag::GradcheckFn& f, const std::vector<P*>& params) {
  long total = 0;
  for (const P* p : params) total += static_cast<long>(p->size());
  const ag::GradcheckResult r = ag::gradcheck(f, params);
  if (r.ok && r.checked == total) return ::testing::AssertionSuccess() << r.report;
  return ::testing::AssertionFailure() << r.report << " [compared " << r.checked << " of " << total << "]";
}

// ---------------------------------------------------------------- linear algebra

TEST(OpsGradcheck, Matmul) {
  ag::Rng rng(101);
  P a("a", normal_matrix(rng, 3, 4)), b("b", normal_matrix(rng, 4, 5));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::matmul(t.param(a), t.param(b)); }, {&a, &b}));
}

TEST(OpsGradcheck, Linear) {
  ag::Rng rng(102);
  P x("x", normal_matrix(rng, 3, 4)), w("w", normal_matrix(rng, 4, 5)), b("b", normal_matrix(rng, 1, 5));
  EXPECT_TRUE(
      gradcheck_passes([&](Tape<double>& t) { return ag::linear(t.param(x), t.param(w), t.param(b)); }, {&x, &w, &b}));
}

TEST(OpsGradcheck, LinearRelu) {
  ag::Rng rng(112);
  P x("x", normal_matrix(rng, 5, 4)), w("w", normal_matrix(rng, 4, 6)), b("b", normal_matrix(rng, 1, 6));
  // Away from the kink, and with both sides of it present.
  const Mat<double> pre = (x.value * w.value).rowwise() + b.value.row(0);
  ASSERT_GT(pre.cwiseAbs().minCoeff(), 1e-3);
  ASSERT_GT(pre.maxCoeff(), 0.0);
  ASSERT_LT(pre.minCoeff(), 0.0);
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::linear_relu(t.param(x), t.param(w), t.param(b)); }, {&x, &w, &b}));
  // The same value as the two separate nodes, to the bit.
  Tape<double> t;
  const Mat<double> fused = ag::linear_relu(t.param(x), t.param(w), t.param(b)).value();
  const Mat<double> separate = ag::relu(ag::linear(t.param(x), t.param(w), t.param(b))).value();
  EXPECT_EQ(fused, separate);
}

// The products above run on the GEMM backend's choice too; here that choice
// is checked first: in an xsmm build the forward and both backward products
// run on libxsmm kernels, so that a change of the rule cannot leave the
// gradchecks quietly testing Eigen alone. In an eigen build, on Eigen.
TEST(OpsGradcheck, ProductsOnTheGemmBackendsKernels) {
  using ag::gemm::Op;
  const Eigen::Index n = 12, in = 9, out = 10;
  if (std::string(ag::gemm::backend()) == "xsmm") {
    ASSERT_TRUE(ag::gemm::uses_xsmm<double>(Op::nn, n, out, in));
    ASSERT_TRUE(ag::gemm::uses_xsmm<double>(Op::nt, n, in, out));
    ASSERT_TRUE(ag::gemm::uses_xsmm<double>(Op::tn, in, out, n));
  }
  ag::Rng rng(113);
  P x("x", normal_matrix(rng, n, in)), w("w", normal_matrix(rng, in, out)), b("b", normal_matrix(rng, 1, out));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::matmul(t.param(x), t.param(w)); }, {&x, &w}));
  EXPECT_TRUE(
      gradcheck_passes([&](Tape<double>& t) { return ag::linear(t.param(x), t.param(w), t.param(b)); }, {&x, &w, &b}));
  // linear_relu away from the kink, with both sides of it present.
  const Mat<double> pre = (x.value * w.value).rowwise() + b.value.row(0);
  ASSERT_GT(pre.cwiseAbs().minCoeff(), 1e-3);
  ASSERT_GT(pre.maxCoeff(), 0.0);
  ASSERT_LT(pre.minCoeff(), 0.0);
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::linear_relu(t.param(x), t.param(w), t.param(b)); }, {&x, &w, &b}));
  // Two layers: the second's input gradient reaches the first through the backend.
  P w2("w2", normal_matrix(rng, out, 11)), b2("b2", normal_matrix(rng, 1, 11));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        return ag::linear(ag::tanh(ag::linear(t.param(x), t.param(w), t.param(b))), t.param(w2), t.param(b2));
      },
      {&x, &w, &b, &w2, &b2}));
}

TEST(OpsGradcheck, AddRowwise) {
  ag::Rng rng(103);
  P x("x", normal_matrix(rng, 3, 5)), row("row", normal_matrix(rng, 1, 5));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::add_rowwise(t.param(x), t.param(row)); }, {&x, &row}));
}

// ---------------------------------------------------------------- elementwise binaries

struct NamedBinary {
  const char* name;
  BinaryOp op;
};

TEST(OpsGradcheck, AddSubMulSameShapeAndBroadcastScalarOnEitherSide) {
  const NamedBinary ops[] = {{"add", &ag::add<double>}, {"sub", &ag::sub<double>}, {"mul", &ag::mul<double>}};
  ag::Rng rng(104);
  for (const NamedBinary& nb : ops) {
    SCOPED_TRACE(nb.name);
    P a("a", normal_matrix(rng, 3, 4)), b("b", normal_matrix(rng, 3, 4)), s("s", normal_matrix(rng, 1, 1));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(a), t.param(b)); }, {&a, &b}));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(a), t.param(s)); }, {&a, &s}));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(s), t.param(a)); }, {&s, &a}));
  }
}

TEST(OpsGradcheck, BroadcastScalarValues) {
  // s = 2 against a = [1 -3]: a+s = [3 -1], s-a = [1 5], a*s = [2 -6].
  Tape<double> t;
  Mat<double> a(1, 2), s(1, 1);
  a << 1, -3;
  s << 2;
  const Var<double> va = t.constant(a), vs = t.constant(s);
  Mat<double> sum_expected(1, 2), diff_expected(1, 2), prod_expected(1, 2);
  sum_expected << 3, -1;
  diff_expected << 1, 5;
  prod_expected << 2, -6;
  EXPECT_EQ(ag::add(va, vs).value(), sum_expected);
  EXPECT_EQ(ag::sub(vs, va).value(), diff_expected);
  EXPECT_EQ(ag::mul(va, vs).value(), prod_expected);
}

TEST(OpsGradcheck, DivOnPositiveDenominators) {
  ag::Rng rng(105);
  P a("a", normal_matrix(rng, 3, 4)), b("b", uniform_matrix(rng, 3, 4, 0.5, 2.0));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::div(t.param(a), t.param(b)); }, {&a, &b}));
}

TEST(OpsGradcheck, DivBroadcastsAScalarOnEitherSide) {
  ag::Rng rng(122);
  P a("a", normal_matrix(rng, 3, 4)), pos("pos", uniform_matrix(rng, 3, 4, 0.5, 2.0)),
      s("s", uniform_matrix(rng, 1, 1, 0.5, 2.0));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::div(t.param(a), t.param(s)); }, {&a, &s}));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::div(t.param(s), t.param(pos)); }, {&s, &pos}));
  Tape<double> t;
  const Mat<double> expected = (s.value(0, 0) / pos.value.array()).matrix();
  EXPECT_EQ(ag::div(t.constant(s.value), t.constant(pos.value)).value(), expected);
}

TEST(OpsGradcheck, AddSubMulDivBroadcastAColumnOnEitherSide) {
  const NamedBinary ops[] = {
      {"add", &ag::add<double>}, {"sub", &ag::sub<double>}, {"mul", &ag::mul<double>}, {"div", &ag::div<double>}};
  ag::Rng rng(123);
  for (const NamedBinary& nb : ops) {
    SCOPED_TRACE(nb.name);
    // Positive values keep div away from its pole whichever side divides.
    P m("m", uniform_matrix(rng, 3, 4, 0.5, 2.0)), c("c", uniform_matrix(rng, 3, 1, 0.5, 2.0));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(m), t.param(c)); }, {&m, &c}));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(c), t.param(m)); }, {&c, &m}));
    // The value is the op against the column repeated in every column.
    Tape<double> t;
    const Mat<double> wide = c.value.replicate(1, 4);
    EXPECT_EQ(nb.op(t.constant(m.value), t.constant(c.value)).value(),
              nb.op(t.constant(m.value), t.constant(wide)).value());
    EXPECT_EQ(nb.op(t.constant(c.value), t.constant(m.value)).value(),
              nb.op(t.constant(wide), t.constant(m.value)).value());
  }
}

TEST(OpsGradcheck, BroadcastColumnGradientIsTheRowSumOfItsShare) {
  // d sum(m + c) / dc_i = number of columns; d sum(m * c) / dc_i = sum_j m_ij.
  ag::Rng rng(124);
  P m("m", normal_matrix(rng, 3, 4)), c("c", normal_matrix(rng, 3, 1));
  Tape<double> t;
  c.zero_grad();
  t.backward(ag::sum(ag::add(t.param(m), t.param(c))));
  EXPECT_TRUE(c.grad == Mat<double>::Constant(3, 1, 4.0)) << c.grad;
  t.clear();
  c.zero_grad();
  t.backward(ag::sum(ag::mul(t.param(c), t.param(m))));
  EXPECT_LT(ag::test::max_abs_diff(c.grad, m.value.rowwise().sum()), 1e-15);
}

TEST(OpsGradcheck, MinimumAndMaximumAtTiesGiveEachSideHalf) {
  // At a tie the one-sided derivatives are 0 and 1; the central difference
  // measures their midpoint, which is the convention, so gradcheck checks it.
  const NamedBinary ops[] = {{"minimum", &ag::minimum<double>}, {"maximum", &ag::maximum<double>}};
  ag::Rng rng(125);
  for (const NamedBinary& nb : ops) {
    SCOPED_TRACE(nb.name);
    const Mat<double> av = normal_matrix(rng, 3, 4);
    Mat<double> bv = av + signed_magnitude_matrix(rng, 3, 4, 0.1, 1.0);
    bv(0, 0) = av(0, 0);
    bv(2, 3) = av(2, 3);
    P a("a", av), b("b", bv);
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(a), t.param(b)); }, {&a, &b}));
    Tape<double> t;
    a.zero_grad();
    b.zero_grad();
    t.backward(ag::sum(nb.op(t.param(a), t.param(b))));
    EXPECT_EQ(a.grad(0, 0), 0.5);
    EXPECT_EQ(b.grad(2, 3), 0.5);
    EXPECT_EQ(a.grad(1, 1) + b.grad(1, 1), 1.0);
  }
}

TEST(OpsGradcheck, MinimumAndMaximumBroadcastAScalarOnEitherSideIncludingTies) {
  const NamedBinary ops[] = {{"minimum", &ag::minimum<double>}, {"maximum", &ag::maximum<double>}};
  ag::Rng rng(126);
  for (const NamedBinary& nb : ops) {
    SCOPED_TRACE(nb.name);
    P s("s", Mat<double>::Constant(1, 1, 0.25));
    Mat<double> av = (s.value(0, 0) + signed_magnitude_matrix(rng, 3, 4, 0.1, 1.0).array()).matrix();
    av(1, 2) = s.value(0, 0);  // one tie with the scalar
    P a("a", av);
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(a), t.param(s)); }, {&a, &s}));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(s), t.param(a)); }, {&s, &a}));
    Tape<double> t;
    const Mat<double> expected =
        nb.op(t.constant(av), t.constant(Mat<double>::Constant(3, 4, s.value(0, 0)))).value();
    EXPECT_EQ(nb.op(t.constant(av), t.constant(s.value)).value(), expected);
  }
}

TEST(OpsGradcheck, MinimumAndMaximumAwayFromTies) {
  const NamedBinary ops[] = {{"minimum", &ag::minimum<double>}, {"maximum", &ag::maximum<double>}};
  ag::Rng rng(106);
  for (const NamedBinary& nb : ops) {
    SCOPED_TRACE(nb.name);
    const Mat<double> av = normal_matrix(rng, 3, 4);
    P a("a", av), b("b", av + signed_magnitude_matrix(rng, 3, 4, 0.1, 1.0));  // |a - b| >= 0.1
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nb.op(t.param(a), t.param(b)); }, {&a, &b}));
  }
}

// ---------------------------------------------------------------- scalar and unary

TEST(OpsGradcheck, ScaleShiftNeg) {
  ag::Rng rng(107);
  P x("x", normal_matrix(rng, 3, 4));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::scale(t.param(x), -1.7); }, {&x}));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::shift(t.param(x), 0.3); }, {&x}));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::neg(t.param(x)); }, {&x}));
}

struct NamedUnary {
  const char* name;
  Var<double> (*op)(Var<double>);
  double lo, hi;  // magnitude range of the test points
  bool positive;  // domain needs x > 0
};

TEST(OpsGradcheck, UnaryElementwise) {
  const NamedUnary ops[] = {
      {"relu", &ag::relu<double>, 0.1, 2.0, false},  // |x| >= 0.1: away from the kink
      {"tanh", &ag::tanh<double>, 0.0, 2.0, false},         {"sigmoid", &ag::sigmoid<double>, 0.0, 3.0, false},
      {"exp", &ag::exp<double>, 0.0, 2.0, false},           {"log", &ag::log<double>, 0.5, 3.0, true},
      {"softplus", &ag::softplus<double>, 0.0, 3.0, false}, {"square", &ag::square<double>, 0.0, 2.0, false},
      {"sqrt", &ag::sqrt<double>, 0.5, 3.0, true},
  };
  ag::Rng rng(108);
  for (const NamedUnary& nu : ops) {
    SCOPED_TRACE(nu.name);
    P x("x", nu.positive ? uniform_matrix(rng, 3, 5, nu.lo, nu.hi) : signed_magnitude_matrix(rng, 3, 5, nu.lo, nu.hi));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nu.op(t.param(x)); }, {&x}));
  }
}

TEST(OpsGradcheck, AbsAwayFromZeroAndAtZero) {
  ag::Rng rng(127);
  P x("x", signed_magnitude_matrix(rng, 3, 5, 0.1, 2.0));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::abs(t.param(x)); }, {&x}));
  // At 0 the convention is gradient 0, the midpoint of -1 and 1, which is
  // also the central difference (|eps| - |-eps|) / (2 eps).
  x.value(0, 0) = 0.0;
  x.value(2, 4) = 0.0;
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::abs(t.param(x)); }, {&x}));
  Tape<double> t;
  x.zero_grad();
  t.backward(ag::sum(ag::abs(t.param(x))));
  EXPECT_EQ(x.grad(0, 0), 0.0);
  EXPECT_EQ(x.grad(1, 1), x.value(1, 1) > 0 ? 1.0 : -1.0);
  EXPECT_TRUE(ag::abs(t.constant(x.value)).value() == x.value.cwiseAbs());
}

TEST(OpsGradcheck, PowWithScalarExponents) {
  ag::Rng rng(128);
  {
    SCOPED_TRACE("integer exponent, both signs of x");
    P x("x", signed_magnitude_matrix(rng, 3, 4, 0.1, 2.0));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::pow(t.param(x), 3.0); }, {&x}));
    Tape<double> t;
    EXPECT_LT(ag::test::max_abs_diff(ag::pow(t.constant(x.value), 3.0).value(), x.value.array().cube().matrix()), 1e-14);
  }
  for (const double p : {0.5, -1.5, 2.5, 1.0}) {
    SCOPED_TRACE(p);
    P x("x", uniform_matrix(rng, 3, 4, 0.3, 2.0));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::pow(t.param(x), p); }, {&x}));
  }
  {
    SCOPED_TRACE("p = 0: constant 1, gradient 0 even at x = 0");
    Mat<double> v = signed_magnitude_matrix(rng, 2, 3, 0.1, 2.0);
    v(1, 1) = 0.0;
    P x("x", v);
    Tape<double> t;
    x.grad.setConstant(7.0);
    const Var<double> y = ag::pow(t.param(x), 0.0);
    EXPECT_TRUE(y.value() == Mat<double>::Ones(2, 3));
    t.backward(ag::sum(y));
    EXPECT_TRUE(x.grad == Mat<double>::Constant(2, 3, 7.0)) << x.grad;
  }
}

TEST(OpsGradcheck, LogsumexpWholeAndPerRow) {
  ag::Rng rng(129);
  P x("x", 2.0 * normal_matrix(rng, 3, 5));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::logsumexp(t.param(x)); }, {&x}));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::row_logsumexp(t.param(x)); }, {&x}));
  Tape<double> t;
  EXPECT_NEAR(ag::logsumexp(t.constant(x.value)).item(), std::log(sum_exp(x.value)), 1e-12);
  const Mat<double> rows = ag::row_logsumexp(t.constant(x.value)).value();
  ASSERT_EQ(rows.rows(), 3);
  ASSERT_EQ(rows.cols(), 1);
  for (Eigen::Index i = 0; i < 3; ++i) EXPECT_NEAR(rows(i), std::log(sum_exp(x.value.row(i))), 1e-12);
  // log_softmax is x minus the row's logsumexp.
  const Mat<double> via_lse = x.value - rows.replicate(1, 5);
  EXPECT_LT(ag::test::max_abs_diff(ag::log_softmax(t.constant(x.value)).value(), via_lse), 1e-12);
}

TEST(OpsGradcheck, LogsumexpOfLargeAndInfiniteInputs) {
  ag::Rng rng(130);
  const Mat<double> small = normal_matrix(rng, 3, 4);
  const Mat<double> large = (small.array() + 1000.0).matrix();  // e^1000 overflows a double
  P x("x", large);
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::row_logsumexp(t.param(x)); }, {&x}));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::logsumexp(t.param(x)); }, {&x}));
  Tape<double> t;
  EXPECT_NEAR(ag::logsumexp(t.constant(large)).item(), 1000.0 + std::log(sum_exp(small)), 1e-10);
  const Mat<double> rows = ag::row_logsumexp(t.constant(large)).value();
  for (Eigen::Index i = 0; i < 3; ++i)
    EXPECT_NEAR(rows(i), 1000.0 + std::log(sum_exp(small.row(i))), 1e-10);
  // A row of -inf (every probability 0) gives -inf; a +inf gives +inf.
  Mat<double> inf_rows(2, 3);
  inf_rows << -INFINITY, -INFINITY, -INFINITY, 1.0, INFINITY, 2.0;
  const Mat<double> y = ag::row_logsumexp(t.constant(inf_rows)).value();
  EXPECT_EQ(y(0), -INFINITY);
  EXPECT_EQ(y(1), INFINITY);
}

TEST(OpsGradcheck, RowMaxAwayFromTies) {
  ag::Rng rng(131);
  // Each row's values at least 0.1 apart: columns j are j * 0.3 plus noise below 0.1, shuffled per row.
  Mat<double> v(4, 5);
  for (Eigen::Index i = 0; i < 4; ++i)
    for (Eigen::Index j = 0; j < 5; ++j) v(i, (j + 2 * i) % 5) = 0.3 * static_cast<double>(j) + rng.uniform(0.0, 0.1);
  P x("x", v);
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::row_max(t.param(x)); }, {&x}));
  Tape<double> t;
  EXPECT_TRUE(ag::row_max(t.constant(v)).value() == v.rowwise().maxCoeff());
}

TEST(OpsGradcheck, RowMaxSplitsTheGradientAmongTies) {
  Mat<double> v(3, 4);
  v << 1.0, 2.0, 2.0, -1.0,   // two-way tie
       0.5, 0.5, 0.5, 0.1,    // three-way tie
       3.0, -2.0, 0.0, 1.0;   // no tie
  P x("x", v);
  Tape<double> t;
  x.zero_grad();
  t.backward(ag::row_max(t.param(x)), Mat<double>::Ones(3, 1));
  Mat<double> expected(3, 4);
  expected << 0, 0.5, 0.5, 0, 1.0 / 3, 1.0 / 3, 1.0 / 3, 0, 1, 0, 0, 0;
  EXPECT_LT(ag::test::max_abs_diff(x.grad, expected), 1e-15) << x.grad;
  // A two-way tie's half is the central difference, so gradcheck checks it
  // directly (the three-way row is left out: there the central difference of
  // one element is 1/2 while its share is 1/3).
  P two("two", v.topRows(1));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& tp) { return ag::row_max(tp.param(two)); }, {&two}));
  // Moving all three tied values together moves the max one for one: the
  // shares sum to the derivative along that direction.
  P offset("offset", Mat<double>::Zero(1, 1));
  const Mat<double> tied = v.middleRows(1, 1);
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& tp) { return ag::row_max(ag::add(tp.constant(tied), tp.param(offset))); }, {&offset}));
}

TEST(OpsGradcheck, SoftplusAtLargeMagnitudes) {
  Mat<double> v(1, 4);
  v << -30, 30, -1000, 1000;
  {
    P x("x", v.leftCols(2));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::softplus(t.param(x)); }, {&x}));
  }
  Tape<double> t;
  const Mat<double> y = ag::softplus(t.constant(v)).value();
  ASSERT_TRUE(y.allFinite()) << y;
  // Series softplus(x) = e^x - e^{2x}/2 + O(e^{3x}) for x -> -inf, and
  // softplus(x) = x + softplus(-x); the tail e^-30 ~ 9.4e-14 must survive.
  const double tail = std::exp(-30.0) - std::exp(-60.0) / 2;
  EXPECT_NEAR(y(0), tail, 1e-28);
  EXPECT_NEAR(y(1), 30.0 + tail, 1e-14);
  // softplus(-1000) = e^-1000 underflows to 0; softplus(1000) = 1000 + e^-1000 rounds to 1000.
  EXPECT_GE(y(2), 0.0);
  EXPECT_LT(y(2), 1e-300);
  EXPECT_EQ(y(3), 1000.0);
}

TEST(OpsGradcheck, ClampAwayFromItsEdges) {
  const double lo = -0.5, hi = 0.75;
  ag::Rng rng(109);
  // Each point in one of three bands at least 0.1 from an edge: below lo,
  // between, above hi.
  Mat<double> v(3, 5);
  int below = 0, inside = 0, above = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const int band = static_cast<int>(i % 3);
    v(i) = band == 0   ? rng.uniform(-1.5, lo - 0.1)
           : band == 1 ? rng.uniform(lo + 0.1, hi - 0.1)
                       : rng.uniform(hi + 0.1, 1.5);
    below += v(i) < lo;
    inside += v(i) > lo && v(i) < hi;
    above += v(i) > hi;
  }
  ASSERT_GT(below, 0);
  ASSERT_GT(inside, 0);
  ASSERT_GT(above, 0);
  P x("x", v);
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::clamp(t.param(x), lo, hi); }, {&x}));
}

// ---------------------------------------------------------------- reductions

TEST(OpsGradcheck, Reductions) {
  const NamedUnary ops[] = {
      {"sum", &ag::sum<double>, 0, 0, false},         {"mean", &ag::mean<double>, 0, 0, false},
      {"row_sum", &ag::row_sum<double>, 0, 0, false}, {"row_mean", &ag::row_mean<double>, 0, 0, false},
      {"col_sum", &ag::col_sum<double>, 0, 0, false}, {"col_mean", &ag::col_mean<double>, 0, 0, false},
  };
  ag::Rng rng(110);
  for (const NamedUnary& nu : ops) {
    SCOPED_TRACE(nu.name);
    P x("x", normal_matrix(rng, 3, 5));
    EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return nu.op(t.param(x)); }, {&x}));
  }
}

// ---------------------------------------------------------------- structure

TEST(OpsGradcheck, ConcatCols) {
  ag::Rng rng(111);
  P a("a", normal_matrix(rng, 3, 2)), b("b", normal_matrix(rng, 3, 5));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::concat_cols(t.param(a), t.param(b)); }, {&a, &b}));
}

TEST(OpsGradcheck, ConcatRowsAndSlicesOfRows) {
  ag::Rng rng(114);
  P a("a", normal_matrix(rng, 2, 3)), b("b", normal_matrix(rng, 4, 3));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::concat_rows(t.param(a), t.param(b)); }, {&a, &b}));
  // Rows [0,4) and [3,6) of [a; b] overlap in row 3 (b's second row).
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        const Var<double> ab = ag::concat_rows(t.param(a), t.param(b));
        return ag::concat_rows(ag::square(ag::slice_rows(ab, 0, 4)), ag::tanh(ag::slice_rows(ab, 3, 3)));
      },
      {&a, &b}));
}

TEST(OpsGradcheck, RowOpsMoveTheValuesWhereTheySay) {
  Mat<double> a(1, 2), b(2, 2);
  a << 1, 2;
  b << 3, 4, 5, 6;
  Tape<double> t;
  const Var<double> ab = ag::concat_rows(t.constant(a), t.constant(b));
  ASSERT_EQ(ab.rows(), 3);
  EXPECT_EQ(ab.value()(0, 1), 2);
  EXPECT_EQ(ab.value()(2, 0), 5);
  const Var<double> tail = ag::slice_rows(ab, 1, 2);
  EXPECT_EQ(tail.value(), b);
  EXPECT_THROW(ag::slice_rows(ab, 2, 2), std::invalid_argument);
  EXPECT_THROW(ag::concat_rows(t.constant(a), t.constant(Mat<double>::Zero(1, 3))), std::invalid_argument);
}

TEST(OpsGradcheck, TwoOverlappingSlicesOfAParameter) {
  ag::Rng rng(112);
  P x("x", normal_matrix(rng, 3, 5));
  // Columns [0,3) and [2,5) overlap in column 2, which collects both shares.
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        const Var<double> xv = t.param(x);
        return ag::concat_cols(ag::square(ag::slice_cols(xv, 0, 3)), ag::tanh(ag::slice_cols(xv, 2, 3)));
      },
      {&x}));
}

TEST(OpsGradcheck, SlicesOfAnIntermediateMixedWithWholeUses) {
  ag::Rng rng(113);
  P x("x", normal_matrix(rng, 3, 5));
  // Backward visits later nodes first. In `slices_last` the two slices
  // scatter into h's buffer before the whole use adds its share; in
  // `slices_first` the whole use writes first and the slices add on top.
  auto slices_last = [&](Tape<double>& t) {
    const Var<double> h = ag::tanh(t.param(x));
    const Var<double> whole = ag::square(h);
    const Var<double> s1 = ag::slice_cols(h, 0, 3), s2 = ag::slice_cols(h, 2, 3);
    return ag::concat_cols(ag::concat_cols(s1, ag::exp(s2)), whole);
  };
  auto slices_first = [&](Tape<double>& t) {
    const Var<double> h = ag::tanh(t.param(x));
    const Var<double> s1 = ag::slice_cols(h, 0, 3), s2 = ag::slice_cols(h, 2, 3);
    const Var<double> whole = ag::square(h);
    return ag::concat_cols(whole, ag::concat_cols(ag::exp(s1), s2));
  };
  EXPECT_TRUE(gradcheck_passes(slices_last, {&x}));
  EXPECT_TRUE(gradcheck_passes(slices_first, {&x}));
}

TEST(OpsGradcheck, GatherRowsTwiceFromOneInput) {
  ag::Rng rng(114);
  P x("x", normal_matrix(rng, 3, 4));
  const std::vector<int> first = {2, 0, 3}, second = {2, 1, 0};  // row 0 picks column 2 twice
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        const Var<double> h = ag::sigmoid(t.param(x));
        return ag::concat_cols(ag::gather_rows(h, first), ag::square(ag::gather_rows(h, second)));
      },
      {&x}));
  Tape<double> t;
  const Mat<double> g = ag::gather_rows(t.constant(x.value), first).value();
  ASSERT_EQ(g.rows(), 3);
  ASSERT_EQ(g.cols(), 1);
  EXPECT_EQ(g(0), x.value(0, 2));
  EXPECT_EQ(g(1), x.value(1, 0));
  EXPECT_EQ(g(2), x.value(2, 3));
}

// ---------------------------------------------------------------- probability and losses

TEST(OpsGradcheck, LogSoftmax) {
  ag::Rng rng(115);
  P x("x", 2.0 * normal_matrix(rng, 3, 5));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::log_softmax(t.param(x)); }, {&x}));

  Tape<double> t;
  const Mat<double> y = ag::log_softmax(t.constant(x.value)).value();
  for (Eigen::Index i = 0; i < 3; ++i) {
    const double log_z = std::log(sum_exp(x.value.row(i)));  // direct, no max shift
    for (Eigen::Index j = 0; j < 5; ++j) EXPECT_NEAR(y(i, j), x.value(i, j) - log_z, 1e-12) << i << "," << j;
  }
}

TEST(OpsGradcheck, LogSoftmaxOfLargeInputsStaysFinite) {
  ag::Rng rng(116);
  const Mat<double> small = normal_matrix(rng, 3, 4);
  const Mat<double> large = (small.array() + 1000.0).matrix();  // e^1000 overflows a double
  Tape<double> t;
  const Mat<double> y = ag::log_softmax(t.constant(large)).value();
  ASSERT_TRUE(y.allFinite()) << y;
  // log_softmax(x + c) = log_softmax(x): compare with the direct formula on the unshifted values.
  for (Eigen::Index i = 0; i < 3; ++i) {
    const double log_z = std::log(sum_exp(small.row(i)));
    for (Eigen::Index j = 0; j < 4; ++j) EXPECT_NEAR(y(i, j), small(i, j) - log_z, 1e-10);
  }
}

TEST(OpsGradcheck, MseLoss) {
  ag::Rng rng(117);
  P pred("pred", normal_matrix(rng, 3, 4)), target("target", normal_matrix(rng, 3, 4));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::mse_loss(t.param(pred), t.param(target)); },
                               {&pred, &target}));
  // pred - target = [1 -2; 0 3]: mean of squares = (1 + 4 + 0 + 9) / 4 = 3.5.
  Tape<double> t;
  Mat<double> p(2, 2), q(2, 2);
  p << 1, 0, 2, 3;
  q << 0, 2, 2, 0;
  EXPECT_DOUBLE_EQ(ag::mse_loss(t.constant(p), t.constant(q)).item(), 3.5);
}

TEST(OpsGradcheck, HuberLossOnBothSidesOfDelta) {
  const double delta = 1.0;
  ag::Rng rng(118);
  const Mat<double> target_value = normal_matrix(rng, 3, 5);
  Mat<double> residual(3, 5);
  int quadratic = 0, linear_part = 0;
  for (Eigen::Index i = 0; i < residual.size(); ++i) {
    const double magnitude = i % 2 == 0 ? rng.uniform(0.2, 0.8) : rng.uniform(1.3, 2.5);  // away from |r| = delta
    residual(i) = rng.uniform() < 0.5 ? -magnitude : magnitude;
    (magnitude < delta ? quadratic : linear_part) += 1;
  }
  ASSERT_GT(quadratic, 0);
  ASSERT_GT(linear_part, 0);
  P pred("pred", target_value + residual), target("target", target_value);
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::huber_loss(t.param(pred), t.param(target), delta); },
                               {&pred, &target}));
  // r = [0.5, -3] with delta 1: 0.5 * 0.25 = 0.125 and 1 * (3 - 0.5) = 2.5; mean 1.3125.
  Tape<double> t;
  Mat<double> p(1, 2), q(1, 2);
  p << 0.5, -3;
  q << 0, 0;
  EXPECT_DOUBLE_EQ(ag::huber_loss(t.constant(p), t.constant(q), 1.0).item(), 1.3125);
}

// sum_j log N(x_ij; mu_ij, sigma_ij^2) written out from the density.
Mat<double> gaussian_log_prob_closed_form(const Mat<double>& x, const Mat<double>& mu, const Mat<double>& log_std) {
  Mat<double> out = Mat<double>::Zero(x.rows(), 1);
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const double sigma = std::exp(log_std(log_std.rows() == 1 ? 0 : i, j));
      const double d = x(i, j) - mu(i, j);
      out(i) += std::log(std::exp(-d * d / (2 * sigma * sigma)) / (sigma * std::sqrt(2 * std::numbers::pi)));
    }
  return out;
}

TEST(OpsGradcheck, GaussianLogProbWithFullLogStd) {
  ag::Rng rng(119);
  P x("x", normal_matrix(rng, 3, 4)), mu("mean", normal_matrix(rng, 3, 4)),
      log_std("log_std", uniform_matrix(rng, 3, 4, -1.0, 0.5));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::gaussian_log_prob(t.param(x), t.param(mu), t.param(log_std)); },
      {&x, &mu, &log_std}));
  Tape<double> t;
  const Mat<double> y =
      ag::gaussian_log_prob(t.constant(x.value), t.constant(mu.value), t.constant(log_std.value)).value();
  EXPECT_LT(ag::test::max_abs_diff(y, gaussian_log_prob_closed_form(x.value, mu.value, log_std.value)), 1e-12);
}

TEST(OpsGradcheck, GaussianLogProbWithBroadcastLogStdRow) {
  ag::Rng rng(120);
  P x("x", normal_matrix(rng, 3, 4)), mu("mean", normal_matrix(rng, 3, 4)),
      log_std("log_std", uniform_matrix(rng, 1, 4, -1.0, 0.5));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::gaussian_log_prob(t.param(x), t.param(mu), t.param(log_std)); },
      {&x, &mu, &log_std}));
  Tape<double> t;
  const Mat<double> y =
      ag::gaussian_log_prob(t.constant(x.value), t.constant(mu.value), t.constant(log_std.value)).value();
  ASSERT_EQ(y.rows(), 3);
  ASSERT_EQ(y.cols(), 1);
  EXPECT_LT(ag::test::max_abs_diff(y, gaussian_log_prob_closed_form(x.value, mu.value, log_std.value)), 1e-12);
}

TEST(OpsGradcheck, TanhLogDetJacobian) {
  ag::Rng rng(121);
  P u("u", 1.5 * normal_matrix(rng, 3, 4));
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& t) { return ag::tanh_log_det_jacobian(t.param(u)); }, {&u}));

  Tape<double> t;
  const Mat<double> y = ag::tanh_log_det_jacobian(t.constant(u.value)).value();
  for (Eigen::Index i = 0; i < 3; ++i) {
    double naive = 0;
    for (Eigen::Index j = 0; j < 4; ++j) naive += std::log(1 - std::tanh(u.value(i, j)) * std::tanh(u.value(i, j)));
    EXPECT_NEAR(y(i), naive, 1e-10) << "row " << i;
  }
}

TEST(OpsGradcheck, TanhLogDetJacobianStaysFiniteWhereTheNaiveFormFails) {
  Mat<double> u(1, 2);
  u << 20, -20;
  // tanh(20) rounds to exactly 1 in double, so the naive log(1 - tanh^2) is -inf.
  ASSERT_EQ(std::log(1 - std::tanh(20.0) * std::tanh(20.0)), -INFINITY);
  Tape<double> t;
  const double y = ag::tanh_log_det_jacobian(t.constant(u)).item();
  ASSERT_TRUE(std::isfinite(y)) << y;
  // 1 - tanh^2 = sech^2, so log(1 - tanh(u)^2) = -2 log cosh(u); cosh(20) ~ 2.4e8 is exact enough.
  EXPECT_NEAR(y, -4 * std::log(std::cosh(20.0)), 1e-12);
  P p("u", u);
  EXPECT_TRUE(gradcheck_passes([&](Tape<double>& tp) { return ag::tanh_log_det_jacobian(tp.param(p)); }, {&p}));
}

// ---------------------------------------------------------------- operators

TEST(OpsGradcheck, OperatorsAreTheNamedElementwiseOps) {
  ag::Rng rng(132);
  P a("a", normal_matrix(rng, 3, 4)), b("b", uniform_matrix(rng, 3, 4, 0.5, 2.0)), c("c", normal_matrix(rng, 3, 1));
  Tape<double> t;
  const Var<double> va = t.param(a), vb = t.param(b), vc = t.param(c);
  EXPECT_TRUE((va + vb).value() == ag::add(va, vb).value());
  EXPECT_TRUE((va - vb).value() == ag::sub(va, vb).value());
  EXPECT_TRUE((va * vb).value() == ag::mul(va, vb).value());  // elementwise, not matmul
  EXPECT_TRUE((va / vb).value() == ag::div(va, vb).value());
  EXPECT_TRUE((va * vc).value() == ag::mul(va, vc).value());  // with the ops' broadcasting
  EXPECT_TRUE((-va).value() == ag::neg(va).value());
  EXPECT_TRUE((2.0 * va).value() == ag::scale(va, 2.0).value());
  EXPECT_TRUE((va * 2.0).value() == ag::scale(va, 2.0).value());
  EXPECT_TRUE((va / 4.0).value() == ag::scale(va, 0.25).value());
  EXPECT_TRUE((va + 1.5).value() == ag::shift(va, 1.5).value());
  EXPECT_TRUE((1.5 + va).value() == ag::shift(va, 1.5).value());
  EXPECT_TRUE((va - 1.5).value() == ag::shift(va, -1.5).value());
  const Mat<double> one_minus = (1.5 - a.value.array()).matrix();
  EXPECT_LT(ag::test::max_abs_diff((1.5 - va).value(), one_minus), 1e-15);
  // And their gradients, in one formula that uses each.
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& tp) {
        const Var<double> x = tp.param(a), y = tp.param(b), z = tp.param(c);
        return (x * y - x / y + z) * 0.5 + (1.0 - y) / 3.0 - (2.0 * x + 1.0) * z;
      },
      {&a, &b, &c}));
}

}  // namespace

// ---------------------------------------------------------------- normalisation and dropout

namespace {
// The normalisations written element by element, as their definitions read:
// (x - mean) / sqrt(var + eps) * gain + bias, the biased variance, over a
// row (layer_norm) or with the given column statistics (batch_norm_*).
Mat<double> layer_norm_by_definition(const Mat<double>& x, const Mat<double>& gain, const Mat<double>& bias,
                                     double eps) {
  Mat<double> y(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    double mean = 0, var = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j) mean += x(i, j);
    mean /= double(x.cols());
    for (Eigen::Index j = 0; j < x.cols(); ++j) var += (x(i, j) - mean) * (x(i, j) - mean);
    var /= double(x.cols());
    for (Eigen::Index j = 0; j < x.cols(); ++j) y(i, j) = (x(i, j) - mean) / std::sqrt(var + eps) * gain(0, j) + bias(0, j);
  }
  return y;
}

void column_moments(const Mat<double>& x, Mat<double>& mean, Mat<double>& var) {
  mean.setZero(1, x.cols());
  var.setZero(1, x.cols());
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    for (Eigen::Index i = 0; i < x.rows(); ++i) mean(0, j) += x(i, j);
    mean(0, j) /= double(x.rows());
    for (Eigen::Index i = 0; i < x.rows(); ++i) var(0, j) += (x(i, j) - mean(0, j)) * (x(i, j) - mean(0, j));
    var(0, j) /= double(x.rows());
  }
}

Mat<double> batch_norm_by_definition(const Mat<double>& x, const Mat<double>& gain, const Mat<double>& bias,
                                     const Mat<double>& mean, const Mat<double>& var, double eps) {
  Mat<double> y(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < x.cols(); ++j)
      y(i, j) = (x(i, j) - mean(0, j)) / std::sqrt(var(0, j) + eps) * gain(0, j) + bias(0, j);
  return y;
}

Mat<double> offset_normal_matrix(ag::Rng& rng, Eigen::Index rows, Eigen::Index cols) {
  // Not centred and not of unit variance, so that normalising changes something.
  Mat<double> m = normal_matrix(rng, rows, cols);
  return ((m.array() * 2.5) + 0.7).matrix();
}
}  // namespace

TEST(OpsGradcheck, LayerNorm) {
  ag::Rng rng(131);
  P x("x", offset_normal_matrix(rng, 5, 7)), gain("gain", normal_matrix(rng, 1, 7)), bias("bias", normal_matrix(rng, 1, 7));
  for (double eps : {1e-5, 0.5}) {
    SCOPED_TRACE(eps);
    EXPECT_TRUE(gradcheck_passes(
        [&](Tape<double>& t) { return ag::layer_norm(t.param(x), t.param(gain), t.param(bias), eps); },
        {&x, &gain, &bias}));
    Tape<double> t;
    const Mat<double> y = ag::layer_norm(t.constant(x.value), t.constant(gain.value), t.constant(bias.value), eps).value();
    EXPECT_LT(ag::test::max_abs_diff(y, layer_norm_by_definition(x.value, gain.value, bias.value, eps)), 1e-13);
  }
  // Each input alone (the others constants): the backward's shortcuts.
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::layer_norm(t.param(x), t.constant(gain.value), t.constant(bias.value), 1e-5); },
      {&x}));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::layer_norm(t.constant(x.value), t.param(gain), t.param(bias), 1e-5); },
      {&gain, &bias}));
}

TEST(OpsGradcheck, LayerNormRefusesBadShapesAndEps) {
  Tape<double> t;
  const Var<double> x = t.constant(Mat<double>::Ones(3, 4)), row = t.constant(Mat<double>::Ones(1, 4));
  const Var<double> short_row = t.constant(Mat<double>::Ones(1, 3));
  EXPECT_THROW(ag::layer_norm(x, short_row, row, 1e-5), std::invalid_argument);
  EXPECT_THROW(ag::layer_norm(x, row, short_row, 1e-5), std::invalid_argument);
  EXPECT_THROW(ag::layer_norm(x, row, row, 0.0), std::invalid_argument);
  EXPECT_THROW(ag::layer_norm(x, row, row, std::nan("")), std::invalid_argument);
}

TEST(OpsGradcheck, BatchNormTrain) {
  ag::Rng rng(132);
  P x("x", offset_normal_matrix(rng, 6, 4)), gain("gain", normal_matrix(rng, 1, 4)), bias("bias", normal_matrix(rng, 1, 4));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        return ag::batch_norm_train(t.param(x), t.param(gain), t.param(bias), 1e-5, nullptr, nullptr);
      },
      {&x, &gain, &bias}));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        return ag::batch_norm_train(t.param(x), t.constant(gain.value), t.constant(bias.value), 1e-5, nullptr, nullptr);
      },
      {&x}));
  // The value and the statistics it hands out: the batch's mean and biased variance.
  Mat<double> mean, var, mean_expected, var_expected;
  column_moments(x.value, mean_expected, var_expected);
  Tape<double> t;
  const Mat<double> y =
      ag::batch_norm_train(t.param(x), t.param(gain), t.param(bias), 1e-5, &mean, &var).value();
  EXPECT_LT(ag::test::max_abs_diff(mean, mean_expected), 1e-14);
  EXPECT_LT(ag::test::max_abs_diff(var, var_expected), 1e-13);
  EXPECT_LT(ag::test::max_abs_diff(
                y, batch_norm_by_definition(x.value, gain.value, bias.value, mean_expected, var_expected, 1e-5)),
            1e-13);
  // Statistics of one row are not statistics: refused, as PyTorch refuses them in training.
  const Var<double> row = t.constant(x.value.topRows(1));
  EXPECT_THROW(ag::batch_norm_train(row, t.param(gain), t.param(bias), 1e-5, nullptr, nullptr), std::invalid_argument);
}

TEST(OpsGradcheck, BatchNormEvalWithRespectToEveryInput) {
  ag::Rng rng(133);
  P x("x", offset_normal_matrix(rng, 5, 4)), gain("gain", normal_matrix(rng, 1, 4)), bias("bias", normal_matrix(rng, 1, 4)),
      mean("mean", normal_matrix(rng, 1, 4)), var("var", uniform_matrix(rng, 1, 4, 0.5, 2.0));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) {
        return ag::batch_norm_eval(t.param(x), t.param(gain), t.param(bias), t.param(mean), t.param(var), 1e-5);
      },
      {&x, &gain, &bias, &mean, &var}));
  Tape<double> t;
  const Mat<double> y = ag::batch_norm_eval(t.constant(x.value), t.constant(gain.value), t.constant(bias.value),
                                            t.constant(mean.value), t.constant(var.value), 1e-5)
                            .value();
  EXPECT_LT(ag::test::max_abs_diff(y, batch_norm_by_definition(x.value, gain.value, bias.value, mean.value, var.value, 1e-5)),
            1e-13);
  EXPECT_THROW(ag::batch_norm_eval(t.constant(x.value), t.constant(gain.value), t.constant(bias.value),
                                   t.constant(x.value), t.constant(var.value), 1e-5),
               std::invalid_argument);
}

TEST(OpsGradcheck, Dropout) {
  ag::Rng data(134);
  P x("x", normal_matrix(data, 8, 9));
  // The same generator state inside f: every evaluation draws the same mask.
  for (double p : {0.0, 0.3, 0.9}) {
    SCOPED_TRACE(p);
    EXPECT_TRUE(gradcheck_passes(
        [&](Tape<double>& t) {
          ag::Rng rng(7);
          return ag::dropout(t.param(x), p, rng);
        },
        {&x}));
  }
}

TEST(OpsGradcheck, DropoutKeepsOneMinusPScaledAndIsDeterministic) {
  ag::Rng data(135);
  const Mat<double> x = uniform_matrix(data, 100, 200, 0.5, 1.5);  // never 0: a 0 output means dropped
  const double p = 0.3;
  Tape<double> t;
  ag::Rng rng(11), again(11);
  const Mat<double> y = ag::dropout(t.constant(x), p, rng).value();
  EXPECT_EQ(ag::dropout(t.constant(x), p, again).value(), y);  // same stream, same mask
  EXPECT_EQ(rng, again);
  EXPECT_NE(ag::dropout(t.constant(x), p, rng).value(), y);    // the stream moved on
  long kept = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (y(i) == 0) continue;
    ++kept;
    EXPECT_EQ(y(i), x(i) * (1.0 / (1.0 - p))) << i;
  }
  // 20,000 Bernoulli(0.7) draws: sd 0.0032 of the fraction; 5 sd either side.
  EXPECT_NEAR(double(kept) / double(x.size()), 1 - p, 5 * std::sqrt(p * (1 - p) / double(x.size())));
  // The element order is column-major, one uniform each, kept when >= p.
  ag::Rng replay(11);
  for (Eigen::Index i = 0; i < x.size(); ++i) ASSERT_EQ(y(i) != 0, replay.uniform() >= p) << i;
  // p = 0 keeps everything as it is, p = 1 nothing (no 0 * inf).
  ag::Rng r2(12);
  EXPECT_EQ(ag::dropout(t.constant(x), 0.0, r2).value(), x);
  EXPECT_TRUE(ag::dropout(t.constant(x), 1.0, r2).value().isZero(0));
  EXPECT_THROW(ag::dropout(t.constant(x), -0.1, r2), std::invalid_argument);
  EXPECT_THROW(ag::dropout(t.constant(x), 1.5, r2), std::invalid_argument);
}

// ---------------------------------------------------------------- groups of layers side by side

TEST(OpsGradcheck, GroupedLinearAndGroupedLinearRelu) {
  ag::Rng rng(141);
  const Eigen::Index groups = 3, n = 6, k = 4, m = 5;
  P x("x", normal_matrix(rng, n, groups * k)), w("w", normal_matrix(rng, k, groups * m)),
      b("b", normal_matrix(rng, 1, groups * m));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t) { return ag::grouped_linear(t.param(x), t.param(w), t.param(b), groups); }, {&x, &w, &b}));
  // Away from the kink, with both sides of it in every block.
  Tape<double> t;
  const Mat<double> pre = ag::grouped_linear(t.constant(x.value), t.constant(w.value), t.constant(b.value), groups).value();
  ASSERT_GT(pre.cwiseAbs().minCoeff(), 1e-3);
  for (Eigen::Index i = 0; i < groups; ++i) {
    ASSERT_GT(pre.middleCols(i * m, m).maxCoeff(), 0.0);
    ASSERT_LT(pre.middleCols(i * m, m).minCoeff(), 0.0);
  }
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t2) { return ag::grouped_linear_relu(t2.param(x), t2.param(w), t2.param(b), groups); },
      {&x, &w, &b}));
  // A shared input: the first layer of an ensemble as one wide linear, then groups.
  P w2("w2", normal_matrix(rng, m, groups * 2)), b2("b2", normal_matrix(rng, 1, groups * 2));
  EXPECT_TRUE(gradcheck_passes(
      [&](Tape<double>& t2) {
        return ag::grouped_linear(ag::tanh(ag::grouped_linear(t2.param(x), t2.param(w), t2.param(b), groups)),
                                  t2.param(w2), t2.param(b2), groups);
      },
      {&x, &w, &b, &w2, &b2}));
}

TEST(OpsGradcheck, GroupedLinearBlocksAreTheLinearsOfTheBlocksToTheBit) {
  ag::Rng rng(142);
  const Eigen::Index groups = 4, n = 64, k = 32, m = 16;  // wide enough for the backend's kernels
  const Mat<double> x = normal_matrix(rng, n, groups * k), w = normal_matrix(rng, k, groups * m),
                    b = normal_matrix(rng, 1, groups * m);
  Tape<double> t;
  const Mat<double> y = ag::grouped_linear_relu(t.constant(x), t.constant(w), t.constant(b), groups).value();
  for (Eigen::Index i = 0; i < groups; ++i) {
    const Mat<double> xi = x.middleCols(i * k, k), wi = w.middleCols(i * m, m), bi = b.middleCols(i * m, m);
    EXPECT_EQ(Mat<double>(y.middleCols(i * m, m)), ag::linear_relu(t.constant(xi), t.constant(wi), t.constant(bi)).value())
        << i;
  }
  EXPECT_THROW(ag::grouped_linear(t.constant(x), t.constant(w), t.constant(b), 3), std::invalid_argument);
  EXPECT_THROW(ag::grouped_linear(t.constant(x), t.constant(w), t.constant(b), 0), std::invalid_argument);
}
