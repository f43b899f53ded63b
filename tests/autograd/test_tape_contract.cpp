// The tape's contract (tape.hpp): accumulation across backward() calls,
// clear() and re-recording, stale and foreign handles, gradients of nodes a
// pass did not reach, NoGradGuard, detach, frozen parameters, version checks,
// error messages, and a backward pass without recursion.
#include <gtest/gtest.h>

#include <aerograd/autograd/ops.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "tape_test_util.hpp"

namespace {
using ag::Mat;
using ag::NoGradGuard;
using ag::Parameter;
using ag::Tape;
using ag::Var;
using ag::test::normal_matrix;
using P = Parameter<double>;

// The node level is the library's own: an op is written with ag::record
// (autograd/op.hpp), so code outside autograd/ cannot push a node or write a
// gradient by hand. Each concept is false exactly when the call is not
// accessible.
template <class Tp>
concept CanPush = requires(Tp& t) { t.push(false); };
template <class Tp>
concept CanReachANode = requires(Tp& t) { t.node(0); };
template <class Tp>
concept CanAccumulate = requires(Tp& t, const Mat<double>& g) { t.accumulate(0, g); };
template <class Tp>
concept CanTakeAGradBuffer = requires(Tp& t) { t.grad_buffer(0); };
template <class Tp>
concept CanReadByIndex = requires(Tp& t) { t.value(0); };
static_assert(!CanPush<Tape<double>> && !CanReachANode<Tape<double>> && !CanAccumulate<Tape<double>> &&
              !CanTakeAGradBuffer<Tape<double>> && !CanReadByIndex<Tape<double>>);
// The same concepts hold for a type that has the calls in public, so they can be true.
struct OpenTape {
  int push(bool) { return 0; }
  int node(int) { return 0; }
  void accumulate(int, const Mat<double>&) {}
  int grad_buffer(int) { return 0; }
  int value(int) { return 0; }
};
static_assert(CanPush<OpenTape> && CanReachANode<OpenTape> && CanAccumulate<OpenTape> &&
              CanTakeAGradBuffer<OpenTape> && CanReadByIndex<OpenTape>);

// A two-layer MLP's loss; every parameter is read exactly once, so its
// gradient is one contribution and doubling it is exact in floating point.
struct TinyMlp {
  P w1, b1, w2, b2;
  Mat<double> x, y;

  explicit TinyMlp(std::uint64_t seed) {
    ag::Rng rng(seed);
    w1 = P("w1", normal_matrix(rng, 4, 5));
    b1 = P("b1", normal_matrix(rng, 1, 5));
    w2 = P("w2", normal_matrix(rng, 5, 2));
    b2 = P("b2", normal_matrix(rng, 1, 2));
    x = normal_matrix(rng, 3, 4);
    y = normal_matrix(rng, 3, 2);
  }
  std::vector<P*> params() { return {&w1, &b1, &w2, &b2}; }
  void zero_grads() {
    for (P* p : params()) p->zero_grad();
  }
  Var<double> loss(Tape<double>& t, Var<double>* hidden = nullptr) {
    const Var<double> h = ag::tanh(ag::linear(t.constant(x), t.param(w1), t.param(b1)));
    if (hidden) *hidden = h;
    return ag::mse_loss(ag::linear(h, t.param(w2), t.param(b2)), t.constant(y));
  }
};

// Runs `f`, expecting std::invalid_argument whose message contains every one of `parts`.
void expect_invalid_argument_naming(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception thrown";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const std::string& part : parts)
      EXPECT_NE(what.find(part), std::string::npos) << "'" << part << "' not in: " << what;
  }
}

// ---------------------------------------------------------------- accumulation

TEST(TapeContract, BackwardTwiceGivesParametersExactlyTwiceTheGradient) {
  TinyMlp m(301);
  Tape<double> t;
  Var<double> h;
  const Var<double> loss = m.loss(t, &h);
  m.zero_grads();
  t.backward(loss);
  std::vector<Mat<double>> once;
  for (P* p : m.params()) once.push_back(p->grad);
  const Mat<double> hidden_once = h.grad();
  ASSERT_GT(once[0].cwiseAbs().maxCoeff(), 0.0);
  ASSERT_GT(hidden_once.cwiseAbs().maxCoeff(), 0.0);

  t.backward(loss);
  for (std::size_t k = 0; k < once.size(); ++k) {
    const Mat<double> twice = 2 * once[k];
    EXPECT_TRUE(m.params()[k]->grad == twice) << m.params()[k]->name;
  }
  // An intermediate's gradient belongs to one pass: it does not double.
  EXPECT_TRUE(h.grad() == hidden_once);
}

// ---------------------------------------------------------------- clear and re-record

TEST(TapeContract, ClearThenReRecordGivesTheSameValuesAndGradsInTheSameStorage) {
  TinyMlp m(302);
  Tape<double> t;
  Var<double> h;
  const Var<double> loss = m.loss(t, &h);
  m.zero_grads();
  t.backward(loss);
  const double value_once = loss.item();
  std::vector<Mat<double>> grads_once;
  for (P* p : m.params()) grads_once.push_back(p->grad);
  const int recorded = t.size();
  const double* hidden_value_storage = h.value().data();
  const double* hidden_grad_storage = h.grad().data();

  t.clear();
  EXPECT_EQ(t.size(), 0);
  m.zero_grads();
  Var<double> h_again;
  const Var<double> loss_again = m.loss(t, &h_again);
  EXPECT_EQ(t.size(), recorded);
  EXPECT_EQ(h_again.id, h.id);
  t.backward(loss_again);
  EXPECT_EQ(loss_again.item(), value_once);
  for (std::size_t k = 0; k < grads_once.size(); ++k)
    EXPECT_TRUE(m.params()[k]->grad == grads_once[k]) << m.params()[k]->name;
  // Same node, same buffers: the second recording reused the first one's memory.
  EXPECT_EQ(h_again.value().data(), hidden_value_storage);
  EXPECT_EQ(h_again.grad().data(), hidden_grad_storage);
}

// ---------------------------------------------------------------- handles that cannot lie

TEST(TapeContract, VarKeptAcrossClearThrowsSayingSo) {
  TinyMlp m(309);
  Tape<double> t;
  Var<double> h;
  const Var<double> loss = m.loss(t, &h);
  m.zero_grads();
  t.backward(loss);
  t.clear();
  Var<double> h_again;
  const Var<double> loss_again = m.loss(t, &h_again);
  // The same index now holds the new recording's node; the old handle must
  // not read it.
  ASSERT_EQ(h_again.id, h.id);
  expect_invalid_argument_naming([&] { (void)h.value(); }, {"value()", "clear()", "record it again"});
  expect_invalid_argument_naming([&] { (void)h.grad(); }, {"grad()", "clear()"});
  expect_invalid_argument_naming([&] { (void)loss.item(); }, {"clear()"});
  expect_invalid_argument_naming([&] { ag::tanh(h); }, {"tanh", "clear()"});
  expect_invalid_argument_naming([&] { ag::add(h, h_again); }, {"add", "clear()"});
  expect_invalid_argument_naming([&] { t.backward(loss); }, {"backward()", "clear()"});
  // The fresh handles work.
  EXPECT_NO_THROW(t.backward(loss_again));
  EXPECT_EQ(h_again.value().rows(), 3);
}

TEST(TapeContract, VarOnAnotherTapeOrEmptyThrowsSayingSo) {
  Tape<double> a, b;
  const Var<double> x = a.constant(Mat<double>::Ones(2, 2)), y = b.constant(Mat<double>::Ones(2, 2));
  expect_invalid_argument_naming([&] { ag::mul(x, y); }, {"mul", "different tapes"});
  expect_invalid_argument_naming([&] { b.backward(ag::sum(x)); }, {"backward()", "another tape"});
  const Var<double> empty;
  expect_invalid_argument_naming([&] { (void)empty.value(); }, {"value()", "empty"});
  expect_invalid_argument_naming([&] { ag::relu(empty); }, {"relu", "empty"});
}

TEST(TapeContract, GradOfANodeTheLastPassDidNotReachIsZero) {
  ag::Rng rng(310);
  P x("x", normal_matrix(rng, 3, 4));
  Tape<double> t;
  const Var<double> xv = t.param(x);
  const Var<double> h1 = ag::tanh(xv), h2 = ag::sigmoid(xv);
  const Var<double> c = t.constant(normal_matrix(rng, 3, 4));
  const Var<double> first = ag::sum(ag::mul(h1, c));
  const Var<double> second = ag::sum(h2);
  const Var<double> later = ag::sum(ag::square(first));  // after both roots
  const Mat<double> zero34 = Mat<double>::Zero(3, 4), zero11 = Mat<double>::Zero(1, 1);

  // Nothing has run backward yet.
  EXPECT_TRUE(h1.grad() == zero34);
  t.backward(later);
  const Mat<double> h1_from_later = h1.grad();
  ASSERT_GT(h1_from_later.cwiseAbs().maxCoeff(), 0.0);
  ASSERT_GT(first.grad().cwiseAbs().maxCoeff(), 0.0);
  // A pass from `second` reaches h2 but not h1 and `first` (another branch)
  // nor `later` (after its root); their buffers still hold the first pass.
  t.backward(second);
  EXPECT_TRUE(h1.grad() == zero34) << h1.grad();
  EXPECT_TRUE(first.grad() == zero11) << first.grad();
  EXPECT_TRUE(later.grad() == zero11) << later.grad();
  EXPECT_GT(h2.grad().cwiseAbs().maxCoeff(), 0.0);
  // A constant never receives a gradient: zeros of its shape.
  EXPECT_TRUE(c.grad() == zero34);
  // A node recorded after the pass was not reached by it either.
  const Var<double> fresh = ag::exp(h1);
  EXPECT_TRUE(fresh.grad() == zero34);
  // Reading a zero does not disturb the next pass: backward(later) again
  // gives h1 the same gradient as the first time.
  t.backward(later);
  EXPECT_TRUE(h1.grad() == h1_from_later);
}

// ---------------------------------------------------------------- NoGradGuard, detach, frozen

TEST(TapeContract, NoGradGuardRecordsValuesOnlyAndRestoresThePreviousState) {
  ag::Rng rng(303);
  P w("w", normal_matrix(rng, 4, 2));
  const Mat<double> x = normal_matrix(rng, 3, 4);
  w.grad.setConstant(3.0);
  const Mat<double> sentinel = w.grad;

  Tape<double> t;
  ASSERT_TRUE(t.grad_enabled());
  double guarded_value = 0;
  {
    NoGradGuard<double> guard(t);
    EXPECT_FALSE(t.grad_enabled());
    const Var<double> y = ag::sum(ag::tanh(ag::matmul(t.constant(x), t.param(w))));
    EXPECT_FALSE(y.requires_grad());
    EXPECT_FALSE(static_cast<bool>(ag::detail::TapeAccess<double>::node(t, y.id).backward));
    guarded_value = y.item();
    t.backward(y);
  }
  EXPECT_TRUE(w.grad == sentinel);
  EXPECT_TRUE(t.grad_enabled());
  // The value is the same as with gradients on: sum(tanh(x w)).
  EXPECT_NEAR(guarded_value, (x * w.value).array().tanh().sum(), 1e-12);

  {
    NoGradGuard<double> outer(t);
    {
      NoGradGuard<double> inner(t);
      EXPECT_FALSE(t.grad_enabled());
    }
    EXPECT_FALSE(t.grad_enabled());  // the inner guard restores "off", not "on"
  }
  EXPECT_TRUE(t.grad_enabled());

  // After the guard, recording is live again: d sum(x w) / dw(k, j) = sum_i x(i, k).
  const Var<double> z = ag::sum(ag::matmul(t.constant(x), t.param(w)));
  t.backward(z);
  const Mat<double> expected = sentinel + x.colwise().sum().transpose().replicate(1, 2);
  EXPECT_LT(ag::test::max_abs_diff(w.grad, expected), 1e-14);
}

TEST(TapeContract, DetachBlocksTheGradient) {
  ag::Rng rng(304);
  P w("w", normal_matrix(rng, 4, 3));
  const Mat<double> x = normal_matrix(rng, 3, 4);

  // loss = sum(h) + sum(detach(h)^2): only the first term reaches w.
  Tape<double> t;
  const Var<double> h = ag::tanh(ag::matmul(t.constant(x), t.param(w)));
  const Var<double> d = ag::detach(h);
  EXPECT_FALSE(d.requires_grad());
  EXPECT_TRUE(d.value() == h.value());
  const Var<double> loss = ag::add(ag::sum(h), ag::sum(ag::square(d)));
  w.zero_grad();
  t.backward(loss);
  const Mat<double> with_detach = w.grad;
  const Mat<double> hv = (x * w.value).array().tanh().matrix();
  EXPECT_NEAR(loss.item(), hv.sum() + hv.squaredNorm(), 1e-12);

  // Reference: d sum(tanh(x w)) / dw = x^T (1 - h^2).
  const Mat<double> expected = x.transpose() * (1 - hv.array().square()).matrix();
  EXPECT_LT(ag::test::max_abs_diff(with_detach, expected), 1e-12);

  // Without detach the square term contributes x^T (2 h (1 - h^2)) as well.
  Tape<double> t2;
  const Var<double> h2 = ag::tanh(ag::matmul(t2.constant(x), t2.param(w)));
  w.zero_grad();
  t2.backward(ag::add(ag::sum(h2), ag::sum(ag::square(h2))));
  EXPECT_GT(ag::test::max_abs_diff(w.grad, with_detach), 1e-3);
}

TEST(TapeContract, FrozenParameterIsReadButItsGradientIsNeverWritten) {
  ag::Rng rng(305);
  P x("x", normal_matrix(rng, 3, 4)), w("w", normal_matrix(rng, 4, 2));
  w.grad.setConstant(7.0);
  const Mat<double> sentinel = w.grad;
  Tape<double> t;
  const Var<double> wf = t.frozen(w);
  EXPECT_FALSE(wf.requires_grad());
  EXPECT_EQ(wf.value().data(), w.value.data());  // read in place, not copied
  const Var<double> loss = ag::sum(ag::matmul(t.param(x), wf));
  x.zero_grad();
  t.backward(loss);
  EXPECT_TRUE(w.grad == sentinel);
  // d sum(x w) / dx(i, k) = sum_j w(k, j).
  const Mat<double> expected = w.value.rowwise().sum().transpose().replicate(3, 1);
  EXPECT_LT(ag::test::max_abs_diff(x.grad, expected), 1e-14);
}

// ---------------------------------------------------------------- version checks

TEST(TapeContract, ParameterChangedAfterRecordingMakesBackwardThrow) {
  TinyMlp m(306);
  Tape<double> t;
  const Var<double> loss = m.loss(t);
  m.zero_grads();
  ++m.w2.version;  // what an optimiser step does
  try {
    t.backward(loss);
    ADD_FAILURE() << "backward accepted a changed parameter";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("'w2'"), std::string::npos) << e.what();
  }
  // The check runs before any gradient is written.
  for (P* p : m.params()) EXPECT_EQ(p->grad.cwiseAbs().maxCoeff(), 0.0) << p->name;

  // Recording again reads the new version.
  t.clear();
  const Var<double> again = m.loss(t);
  EXPECT_NO_THROW(t.backward(again));
}

TEST(TapeContract, FrozenParameterChangedAfterRecordingMakesBackwardThrow) {
  ag::Rng rng(307);
  P x("x", normal_matrix(rng, 3, 4)), critic("critic", normal_matrix(rng, 4, 1));
  Tape<double> t;
  // x's gradient is x-independent here but reads critic's value: a changed
  // critic would silently give the gradient of a network that was never evaluated.
  const Var<double> loss = ag::sum(ag::matmul(t.param(x), t.frozen(critic)));
  ++critic.version;
  EXPECT_THROW(t.backward(loss), std::logic_error);
}

// ---------------------------------------------------------------- errors

TEST(TapeContract, NonScalarRootNeedsASeed) {
  ag::Rng rng(308);
  P x("x", normal_matrix(rng, 3, 4));
  Tape<double> t;
  const Var<double> y = ag::tanh(t.param(x));
  expect_invalid_argument_naming([&] { t.backward(y); }, {"3x4", "seed"});
  expect_invalid_argument_naming([&] { t.backward(y, Mat<double>::Ones(4, 3)); }, {"4x3", "3x4"});
  x.zero_grad();
  t.backward(y, Mat<double>::Ones(3, 4));
  const Mat<double> expected = (1 - x.value.array().tanh().square()).matrix();
  EXPECT_LT(ag::test::max_abs_diff(x.grad, expected), 1e-15);
}

TEST(TapeContract, RootFromAnotherTapeIsRejected) {
  Tape<double> a, b;
  const Var<double> y = ag::sum(a.constant(Mat<double>::Ones(2, 2)));
  EXPECT_THROW(b.backward(y), std::invalid_argument);
}

TEST(TapeContract, ShapeMismatchesNameBothShapes) {
  Tape<double> t;
  const Var<double> a23 = t.constant(Mat<double>::Ones(2, 3)), b45 = t.constant(Mat<double>::Ones(4, 5)),
                    c32 = t.constant(Mat<double>::Ones(3, 2)), s11 = t.constant(Mat<double>::Ones(1, 1)),
                    r14 = t.constant(Mat<double>::Ones(1, 4));
  expect_invalid_argument_naming([&] { ag::matmul(a23, b45); }, {"matmul", "2x3", "4x5"});
  expect_invalid_argument_naming([&] { ag::add(a23, c32); }, {"add", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::sub(a23, c32); }, {"sub", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::mul(a23, c32); }, {"mul", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::div(a23, c32); }, {"div", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::minimum(a23, c32); }, {"minimum", "2x3", "3x2"});
  // A column broadcasts against a matrix with as many rows, and only for add/sub/mul/div.
  const Var<double> c21 = t.constant(Mat<double>::Ones(2, 1)), c31 = t.constant(Mat<double>::Ones(3, 1)),
                    r13 = t.constant(Mat<double>::Ones(1, 3));
  EXPECT_NO_THROW(ag::div(a23, s11));
  EXPECT_NO_THROW(ag::add(c21, a23));
  expect_invalid_argument_naming([&] { ag::add(a23, c31); }, {"add", "2x3", "3x1", "column"});
  expect_invalid_argument_naming([&] { ag::mul(c21, r13); }, {"mul", "2x1", "1x3"});
  expect_invalid_argument_naming([&] { ag::maximum(a23, c21); }, {"maximum", "2x3", "2x1"});
  expect_invalid_argument_naming([&] { ag::logsumexp(t.constant(Mat<double>(2, 0))); }, {"logsumexp", "2x0", "empty"});
  expect_invalid_argument_naming([&] { ag::row_max(t.constant(Mat<double>(2, 0))); }, {"row_max", "2x0", "empty"});
  expect_invalid_argument_naming([&] { ag::add_rowwise(a23, r14); }, {"add_rowwise", "2x3", "1x4"});
  expect_invalid_argument_naming([&] { ag::linear(a23, c32, r14); }, {"linear", "3x2", "1x4"});
  expect_invalid_argument_naming([&] { ag::concat_cols(a23, c32); }, {"concat_cols", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::mse_loss(a23, c32); }, {"mse_loss", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::huber_loss(a23, c32, 1.0); }, {"huber_loss", "2x3", "3x2"});
  expect_invalid_argument_naming([&] { ag::gaussian_log_prob(a23, a23, r14); }, {"gaussian_log_prob", "2x3", "1x4"});
}

TEST(TapeContract, BadArgumentsNameTheBadValue) {
  Tape<double> t;
  const Var<double> x = t.constant(Mat<double>::Zero(3, 4));
  const std::vector<int> out_of_range = {0, 7, 1}, negative = {0, 1, -1}, too_few = {0, 1};
  expect_invalid_argument_naming([&] { ag::gather_rows<double>(x, out_of_range); }, {"index[1] = 7", "[0, 4)"});
  expect_invalid_argument_naming([&] { ag::gather_rows<double>(x, negative); }, {"index[2] = -1"});
  expect_invalid_argument_naming([&] { ag::gather_rows<double>(x, too_few); }, {"2 indices", "3x4"});
  expect_invalid_argument_naming([&] { ag::slice_cols(x, 3, 2); }, {"[3, 5)", "3x4"});
  expect_invalid_argument_naming([&] { ag::clamp(x, 1.0, -1.0); }, {"lo = 1", "hi = -1"});
  expect_invalid_argument_naming([&] { ag::huber_loss(x, x, 0.0); }, {"delta = 0"});
  expect_invalid_argument_naming([&] { (void)x.item(); }, {"3x4", "1x1"});
}

// ---------------------------------------------------------------- no recursion

TEST(TapeContract, LongChainRunsBackwardIteratively) {
  P x("x", Mat<double>::Constant(1, 1, 0.3));
  Tape<double> t;
  const double a = 1 + 1e-5;
  const int pairs = 50000;
  Var<double> y = t.param(x);
  for (int i = 0; i < pairs; ++i) y = ag::shift(ag::scale(y, a), 1e-6);
  ASSERT_EQ(t.size(), 2 * pairs + 1);
  x.zero_grad();
  t.backward(y);
  // dy/dx = a^pairs (the shifts do not change the slope).
  const double expected = std::exp(pairs * std::log1p(1e-5));
  EXPECT_NEAR(x.grad(0, 0), expected, 1e-9 * expected);
}

}  // namespace
