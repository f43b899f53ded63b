// clear() keeps every node's buffers, so once a training step's graph has
// been recorded once, recording it again and running backward allocates
// nothing. The count comes from support/malloc_counter.hpp; builds where it
// cannot count (sanitizers replace malloc themselves) skip the test.
#include <gtest/gtest.h>

#include <aerograd/autograd/ops.hpp>
#include <cstddef>
#include <cstdlib>
#include <vector>

#include "tape_test_util.hpp"

#include <support/malloc_counter.hpp>

namespace {
using ag::Mat;
using ag::Parameter;
using ag::Tape;
using ag::Var;
using ag::test::normal_matrix;
using P = Parameter<float>;

// One training step's graph, touching the ops a DQN/SAC update records.
struct Step {
  P w1, b1, w2, b2, log_std;
  Mat<float> obs, noise, target;
  std::vector<int> actions;

  Step() {
    ag::Rng rng(501);
    w1 = P("w1", normal_matrix(rng, 6, 32).cast<float>());
    b1 = P("b1", normal_matrix(rng, 1, 32).cast<float>());
    w2 = P("w2", normal_matrix(rng, 32, 4).cast<float>());
    b2 = P("b2", normal_matrix(rng, 1, 4).cast<float>());
    log_std = P("log_std", Mat<float>::Constant(1, 2, -0.5f));
    obs = normal_matrix(rng, 16, 6).cast<float>();
    noise = normal_matrix(rng, 16, 2).cast<float>();
    target = normal_matrix(rng, 16, 1).cast<float>();
    actions.assign(16, 0);
    for (std::size_t i = 0; i < actions.size(); ++i) actions[i] = static_cast<int>(i % 4);
  }

  void run(Tape<float>& t) {
    t.clear();
    for (P* p : {&w1, &b1, &w2, &b2, &log_std}) p->zero_grad();
    const Var<float> h = ag::relu(ag::linear(t.constant(obs), t.param(w1), t.param(b1)));
    const Var<float> out = ag::linear(h, t.param(w2), t.param(b2));
    const Var<float> q = ag::gather_rows<float>(ag::log_softmax(out), actions);
    const Var<float> mu = ag::tanh(ag::slice_cols(out, 0, 2));
    const Var<float> u = ag::add(mu, ag::mul(t.constant(noise), ag::sigmoid(ag::slice_cols(out, 2, 2))));
    const Var<float> log_pi = ag::sub(ag::gaussian_log_prob(u, mu, t.param(log_std)), ag::tanh_log_det_jacobian(u));
    const Var<float> both = ag::concat_cols(ag::minimum(q, log_pi), ag::clamp(q, -3.0f, 3.0f));
    const Var<float> loss = ag::add(ag::huber_loss(q, t.constant(target), 1.0f),
                                    ag::add(ag::mean(both), ag::mse_loss(log_pi, t.constant(target))));
    t.backward(loss);
  }
};

TEST(TapeAlloc, SteadyStateStepAllocatesNothing) {
  if (!AG_COUNT_MALLOC) GTEST_SKIP() << "malloc cannot be counted in this build";
  // The counter sees allocations at all: a fresh matrix is one malloc.
  const long before_control = ag::test::mallocs();
  {
    Mat<float> fresh(20, 20);
    fresh.setZero();
    ASSERT_EQ(fresh.sum(), 0.0f);
  }
  ASSERT_GT(ag::test::mallocs(), before_control);

  Step step;
  Tape<float> t;
  step.run(t);  // first step: every node allocates its buffers
  const long after_first = ag::test::mallocs();
  for (int k = 0; k < 5; ++k) step.run(t);
  EXPECT_EQ(ag::test::mallocs() - after_first, 0) << "allocations in 5 steady-state steps";
}

TEST(TapeAlloc, FirstRecordingDoesAllocate) {
  if (!AG_COUNT_MALLOC) GTEST_SKIP() << "malloc cannot be counted in this build";
  Step step;
  Tape<float> t;
  const long before = ag::test::mallocs();
  step.run(t);
  EXPECT_GT(ag::test::mallocs() - before, 20);  // at least one buffer per node
}

}  // namespace
