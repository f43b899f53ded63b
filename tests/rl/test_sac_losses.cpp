// The SAC losses in double: gradients against finite differences, the values
// against formulas evaluated here with plain Eigen, and the TD target's
// treatment of truncation against a hand-computed case.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/rl/replay_buffer.hpp>
#include <aerograd/rl/sac.hpp>

#include <gtest/gtest.h>
#include <support/squashed_gaussian.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <numbers>

namespace {
using ag::Mat;
using ag::test::hcat;
using ag::test::infer;
using ag::Parameter;
using ag::Tape;
using ag::nn::Activation;
using ag::nn::MLP;

constexpr int kObs = 4, kAct = 2, kBatch = 5;
constexpr double kLogStdMin = -4, kLogStdMax = 2;

Mat<double> randn(ag::Rng& rng, Eigen::Index r, Eigen::Index c) {
  Mat<double> m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng.normal();
  return m;
}

void zero_grads(MLP<double>& net) {
  for (Parameter<double>* p : net.parameters()) p->zero_grad();
}

bool all_grads_zero(MLP<double>& net) {
  for (Parameter<double>* p : net.parameters())
    if (!p->grad.isZero(0.0)) return false;
  return true;
}

// Small networks of the agent's shapes: actor obs -> 8 -> 8 -> (mean, log sigma),
// critics (obs, action) -> 8 -> 8 -> 1.
struct Nets {
  ag::Rng rng{2024};
  MLP<double> actor{{kObs, 8, 8, 2 * kAct}, Activation::relu, Activation::none, "actor", rng};
  MLP<double> q1{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q1", rng};
  MLP<double> q2{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q2", rng};
  MLP<double> q1t{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q1t", rng};
  MLP<double> q2t{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q2t", rng};
  Mat<double> obs = randn(rng, kBatch, kObs);
  Mat<double> next_obs = randn(rng, kBatch, kObs);
  Mat<double> action = randn(rng, kBatch, kAct).array().tanh().matrix();
  Mat<double> reward = randn(rng, kBatch, 1);
  Mat<double> terminated = (Mat<double>(kBatch, 1) << 0, 1, 0, 0, 1).finished();
  Mat<double> noise = randn(rng, kBatch, kAct);
  Mat<double> next_noise = randn(rng, kBatch, kAct);

  ag::rl::TwinCritics<double> critics() { return {q1, q2, q1t, q2t}; }
  ag::rl::TransitionBatch<double> batch() const { return {obs, action, reward, next_obs, terminated}; }
};

ag::rl::SacLossOptions<double> options(double gamma, double alpha, double log_std_min = kLogStdMin,
                                       double log_std_max = kLogStdMax, double huber_delta = 0) {
  return {gamma, alpha, log_std_min, log_std_max, huber_delta};
}

// The squashed-Gaussian sample in double (tests/support/squashed_gaussian.hpp): (action, log pi).
std::pair<Mat<double>, Mat<double>> reference_sample(const MLP<double>& actor, const Mat<double>& obs,
                                                     const Mat<double>& noise) {
  return ag::test::reference_squashed_sample(actor, obs, noise, kLogStdMin, kLogStdMax);
}

TEST(SacLosses, PreconditionLogStdAwayFromClampEdges) {
  Nets n;
  const Mat<double> out = infer(n.actor, n.obs);
  for (Eigen::Index i = 0; i < kBatch; ++i)
    for (int j = 0; j < kAct; ++j) {
      EXPECT_GT(out(i, kAct + j), kLogStdMin + 0.01);
      EXPECT_LT(out(i, kAct + j), kLogStdMax - 0.01);
    }
}

TEST(SacLosses, ActorLossGradcheckThroughSquashAndFrozenCritics) {
  Nets n;
  auto f = [&](Tape<double>& t) {
    return ag::rl::sac_actor_loss(t, n.actor, n.q1, n.q2, n.obs, n.noise, options(0.99, 0.2));
  };
  const auto r = ag::gradcheck(f, n.actor.parameters());
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, n.actor.num_parameters());

  // The critics join frozen: after a backward their gradients are exactly zero.
  zero_grads(n.q1);
  zero_grads(n.q2);
  zero_grads(n.actor);
  Tape<double> t;
  t.backward(f(t));
  EXPECT_TRUE(all_grads_zero(n.q1));
  EXPECT_TRUE(all_grads_zero(n.q2));
  EXPECT_FALSE(all_grads_zero(n.actor));
}

TEST(SacLosses, ActorLossGradcheckWithLogStdClamped) {
  // A clamp range the raw log sigma mostly falls outside: those entries pass no gradient.
  Nets n;
  auto f = [&](Tape<double>& t) {
    return ag::rl::sac_actor_loss(t, n.actor, n.q1, n.q2, n.obs, n.noise, options(0.99, 0.5, -0.05, 0.05));
  };
  const auto r = ag::gradcheck(f, n.actor.parameters());
  EXPECT_TRUE(r.ok) << r.report;
}

TEST(SacLosses, ActorLossValueMatchesTheFormula) {
  Nets n;
  const double alpha = 0.2;
  const auto [a, logp] = reference_sample(n.actor, n.obs, n.noise);
  const Mat<double> sa = hcat(n.obs, a);
  const Mat<double> q = infer(n.q1, sa).cwiseMin(infer(n.q2, sa));
  const double expected = (alpha * logp - q).mean();
  Tape<double> t;
  Mat<double> log_pi;
  const auto loss =
      ag::rl::sac_actor_loss(t, n.actor, n.q1, n.q2, n.obs, n.noise, options(0.99, alpha), &log_pi);
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
  ASSERT_EQ(log_pi.rows(), kBatch);
  for (Eigen::Index i = 0; i < kBatch; ++i) EXPECT_NEAR(log_pi(i, 0), logp(i, 0), 1e-9);
}

TEST(SacLosses, CriticLossGradcheckAgainstDetachedTarget) {
  Nets n;
  auto f = [&](Tape<double>& t) {
    return ag::rl::sac_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, options(0.99, 0.2));
  };
  std::vector<Parameter<double>*> critics = n.q1.parameters();
  for (Parameter<double>* p : n.q2.parameters()) critics.push_back(p);
  const auto r = ag::gradcheck(f, critics);
  EXPECT_TRUE(r.ok) << r.report;

  // Neither the actor nor the target critics receive gradient.
  for (MLP<double>* net : {&n.actor, &n.q1t, &n.q2t, &n.q1}) zero_grads(*net);
  Tape<double> t;
  t.backward(f(t));
  EXPECT_TRUE(all_grads_zero(n.actor));
  EXPECT_TRUE(all_grads_zero(n.q1t));
  EXPECT_TRUE(all_grads_zero(n.q2t));
  EXPECT_FALSE(all_grads_zero(n.q1));
}

TEST(SacLosses, CriticLossValueMatchesTheFormula) {
  Nets n;
  const double gamma = 0.99, alpha = 0.2;
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> s2a2 = hcat(n.next_obs, a2);
  const Mat<double> q_next = infer(n.q1t, s2a2).cwiseMin(infer(n.q2t, s2a2));
  const Mat<double> y = n.reward.array() + gamma * (1 - n.terminated.array()) * (q_next - alpha * logp2).array();
  const Mat<double> sa = hcat(n.obs, n.action);
  const double expected = (infer(n.q1, sa) - y).squaredNorm() / kBatch + (infer(n.q2, sa) - y).squaredNorm() / kBatch;
  Tape<double> t;
  const auto loss = ag::rl::sac_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, options(gamma, alpha));
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
}

// The Huber variant: per element 0.5 e^2 for |e| <= delta, delta (|e| - delta / 2)
// beyond, averaged, summed over the two critics; delta = the median |e| of Q1
// so both branches occur.
TEST(SacLosses, HuberCriticLossValueMatchesTheFormula) {
  Nets n;
  const double gamma = 0.99, alpha = 0.2;
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> s2a2 = hcat(n.next_obs, a2);
  const Mat<double> q_next = infer(n.q1t, s2a2).cwiseMin(infer(n.q2t, s2a2));
  const Mat<double> y = n.reward.array() + gamma * (1 - n.terminated.array()) * (q_next - alpha * logp2).array();
  const Mat<double> sa = hcat(n.obs, n.action);
  const Mat<double> e1 = infer(n.q1, sa) - y, e2 = infer(n.q2, sa) - y;
  std::vector<double> abs1(e1.data(), e1.data() + e1.size());
  for (double& v : abs1) v = std::abs(v);
  std::sort(abs1.begin(), abs1.end());
  const double delta = abs1[abs1.size() / 2];
  auto huber = [delta](const Mat<double>& e) {
    double total = 0;
    for (Eigen::Index i = 0; i < e.size(); ++i) {
      const double a = std::abs(e(i));
      total += a <= delta ? 0.5 * a * a : delta * (a - 0.5 * delta);
    }
    return total / static_cast<double>(e.size());
  };
  const double expected = huber(e1) + huber(e2);
  Tape<double> t;
  const auto loss = ag::rl::sac_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise,
                                            options(gamma, alpha, kLogStdMin, kLogStdMax, delta));
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
}

TEST(SacLosses, AlphaLossGradcheckAndHandValue) {
  Parameter<double> log_alpha("log_alpha", Mat<double>::Constant(1, 1, std::log(0.5)));
  const Mat<double> log_pi = (Mat<double>(3, 1) << -1, -2, 0.5).finished();
  const double target_entropy = -3;
  auto f = [&](Tape<double>& t) { return ag::rl::sac_alpha_loss(t, log_alpha, log_pi, target_entropy); };
  const auto r = ag::gradcheck(f, {&log_alpha});
  EXPECT_TRUE(r.ok) << r.report;
  // log_pi + target = (-4, -5, -2.5), mean -23/6; loss = -ln(0.5) (-23/6) = ln(2) (-23/6) = -2.657064;
  // d loss / d log alpha = 23/6 > 0: the entropy estimate -log pi (mean 5/6) is above the
  // target -3, so descent shrinks alpha.
  Tape<double> t;
  log_alpha.zero_grad();
  const auto loss = f(t);
  EXPECT_NEAR(loss.item(), std::log(2.0) * (-23.0 / 6.0), 1e-12);
  t.backward(loss);
  EXPECT_NEAR(log_alpha.grad(0, 0), 23.0 / 6.0, 1e-12);
}

// A network whose output is its last bias: all weights zero.
void make_constant(MLP<double>& net, const Mat<double>& output_bias) {
  for (Parameter<double>* p : net.parameters()) {
    p->value.setZero();
    ++p->version;
  }
  net.layer(net.num_layers() - 1).bias.value = output_bias;
}

TEST(SacLosses, TargetBootstrapsThroughTruncationAndStopsAtTerminal) {
  Nets n;
  // Actor: mean 0, log sigma 0; with zero noise u = 0, a = 0 and
  // log pi = sum_j (-0 - 0 - 0.5 log 2 pi) - sum_j log(1 - 0) = -log(2 pi) for 2 dims.
  make_constant(n.actor, Mat<double>::Zero(1, 2 * kAct));
  make_constant(n.q1t, Mat<double>::Constant(1, 1, 2.0));
  make_constant(n.q2t, Mat<double>::Constant(1, 1, 3.0));
  // y = 1 + 0.99 (min(2, 3) + 0.2 log(2 pi)) = 1 + 0.99 (2 + 0.3675754) = 3.3438996 without a terminal.
  const double bootstrapped = 1 + 0.99 * (2 + 0.2 * std::log(2 * std::numbers::pi));
  ASSERT_NEAR(bootstrapped, 3.3438996, 1e-6);

  ag::rl::ReplayBuffer rb(3, kObs, kAct);
  const Eigen::VectorXd s = Eigen::VectorXd::Constant(kObs, 0.3), a = Eigen::VectorXd::Zero(kAct);
  rb.add(s, a, 1.0, s, /*terminated=*/false, /*truncated=*/true);   // slot 0: time limit
  rb.add(s, a, 1.0, s, /*terminated=*/true, /*truncated=*/false);   // slot 1: crash/goal
  rb.add(s, a, 1.0, s, /*terminated=*/false, /*truncated=*/false);  // slot 2: mid-episode
  ag::Rng rng(5);
  ag::rl::Batch b = rb.make_batch(32);
  rb.sample(32, rng, b);
  Tape<double> t;
  const Mat<double> obs = b.obs.cast<double>(), action = b.action.cast<double>(), reward = b.reward.cast<double>(),
                    next_obs = b.next_obs.cast<double>(), terminated = b.terminated.cast<double>();
  const auto y = ag::rl::sac_td_target<double>(t, n.actor, n.critics(), {obs, action, reward, next_obs, terminated},
                                               Mat<double>::Zero(32, kAct), options(0.99, 0.2));
  EXPECT_FALSE(y.requires_grad());
  std::set<int> seen;
  for (Eigen::Index r = 0; r < 32; ++r) {
    const int slot = b.slot[static_cast<std::size_t>(r)];
    seen.insert(slot);
    EXPECT_NEAR(y.value()(r, 0), slot == 1 ? 1.0 : bootstrapped, 1e-9) << "slot " << slot;
  }
  EXPECT_EQ(seen.size(), 3u);
}
}  // namespace

// ---- SAC-Lag: the cost critic and the penalised actor loss

// A cost critic and its target, of the reward critics' shape; the batch's
// costs in {0, 1} like the drone's.
struct CostNets : Nets {
  MLP<double> qc{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "qc", rng};
  MLP<double> qct{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "qct", rng};
  Mat<double> cost = (Mat<double>(kBatch, 1) << 0, 1, 0, 0, 1).finished();
  ag::rl::TransitionBatch<double> cost_batch() const { return {obs, action, cost, next_obs, terminated}; }
};

TEST(SacLagLosses, CostCriticLossGradcheckAgainstDetachedTarget) {
  CostNets n;
  auto f = [&](Tape<double>& t) {
    return ag::rl::sac_cost_critic_loss(t, n.actor, n.qc, n.qct, n.cost_batch(), n.next_noise, options(0.99, 0.2));
  };
  const auto r = ag::gradcheck(f, n.qc.parameters());
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, n.qc.num_parameters());
  // Neither the actor nor the target receives gradient.
  for (MLP<double>* net : {&n.actor, &n.qct, &n.qc}) zero_grads(*net);
  Tape<double> t;
  t.backward(f(t));
  EXPECT_TRUE(all_grads_zero(n.actor));
  EXPECT_TRUE(all_grads_zero(n.qct));
  EXPECT_FALSE(all_grads_zero(n.qc));
}

// y_c = c + gamma (1 - terminated) Qc'(s', a'), no entropy term, whatever alpha.
TEST(SacLagLosses, CostCriticLossValueMatchesTheFormula) {
  CostNets n;
  const double gamma = 0.97;
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> y = n.cost.array() + gamma * (1 - n.terminated.array()) * infer(n.qct, hcat(n.next_obs, a2)).array();
  const double expected = (infer(n.qc, hcat(n.obs, n.action)) - y).squaredNorm() / kBatch;
  for (const double alpha : {0.0, 0.7}) {
    Tape<double> t;
    const auto loss =
        ag::rl::sac_cost_critic_loss(t, n.actor, n.qc, n.qct, n.cost_batch(), n.next_noise, options(gamma, alpha));
    EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected))) << alpha;
  }
}

TEST(SacLagLosses, LagrangianActorLossGradcheckThroughSquashAndFrozenCritics) {
  CostNets n;
  auto f = [&](Tape<double>& t) {
    return ag::rl::sac_lagrangian_actor_loss(t, n.actor, n.q1, n.q2, n.qc, n.obs, n.noise, options(0.99, 0.2), 3.0);
  };
  const auto r = ag::gradcheck(f, n.actor.parameters());
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, n.actor.num_parameters());
  for (MLP<double>* net : {&n.q1, &n.q2, &n.qc, &n.actor}) zero_grads(*net);
  Tape<double> t;
  t.backward(f(t));
  EXPECT_TRUE(all_grads_zero(n.q1));
  EXPECT_TRUE(all_grads_zero(n.q2));
  EXPECT_TRUE(all_grads_zero(n.qc));
  EXPECT_FALSE(all_grads_zero(n.actor));
}

// mean(alpha log pi - min(Q1, Q2) + lambda Qc) / (1 + lambda); lambda = 0 is
// the unconstrained loss.
TEST(SacLagLosses, LagrangianActorLossValueMatchesTheFormula) {
  CostNets n;
  const double alpha = 0.2;
  const auto [a, logp] = reference_sample(n.actor, n.obs, n.noise);
  const Mat<double> sa = hcat(n.obs, a);
  const Mat<double> q = infer(n.q1, sa).cwiseMin(infer(n.q2, sa));
  const Mat<double> qc = infer(n.qc, sa);
  for (const double lambda : {0.0, 0.5, 40.0}) {
    const double expected = (alpha * logp - q + lambda * qc).mean() / (1 + lambda);
    Tape<double> t;
    const auto loss =
        ag::rl::sac_lagrangian_actor_loss(t, n.actor, n.q1, n.q2, n.qc, n.obs, n.noise, options(0.99, alpha), lambda);
    EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected))) << lambda;
  }
  Tape<double> t0, t1;
  EXPECT_NEAR(ag::rl::sac_lagrangian_actor_loss(t0, n.actor, n.q1, n.q2, n.qc, n.obs, n.noise, options(0.99, alpha), 0.0)
                  .item(),
              ag::rl::sac_actor_loss(t1, n.actor, n.q1, n.q2, n.obs, n.noise, options(0.99, alpha)).item(), 1e-12);
  Tape<double> bad;
  EXPECT_THROW(ag::rl::sac_lagrangian_actor_loss(bad, n.actor, n.q1, n.q2, n.qc, n.obs, n.noise, options(0.99, alpha),
                                                 -1.0),
               std::invalid_argument);
}
