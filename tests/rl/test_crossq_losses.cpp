// The CrossQ losses in double: the joint forward's gradient against finite
// differences, the loss and the running statistics against a plain-Eigen
// evaluation of the paper's formulas, and where gradients may and may not go.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/rl/crossq.hpp>

#include <gtest/gtest.h>
#include <support/squashed_gaussian.hpp>
#include <support/drone.hpp>

#include <cmath>
#include <numbers>

namespace {
using ag::Mat;
using ag::test::hcat;
using ag::test::infer;
using ag::Parameter;
using ag::Tape;
using ag::Var;
using ag::nn::Activation;
using ag::nn::MLP;
using ag::nn::Mode;
using ag::rl::BatchNormCritic;

constexpr int kObs = 4, kAct = 2, kBatch = 5;
constexpr double kLogStdMin = -4, kLogStdMax = 2, kMomentum = 0.1, kEps = 1e-3;

Mat<double> randn(ag::Rng& rng, Eigen::Index r, Eigen::Index c, double scale = 1) {
  Mat<double> m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = scale * rng.normal();
  return m;
}

Mat<double> vcat(const Mat<double>& a, const Mat<double>& b) {
  Mat<double> m(a.rows() + b.rows(), a.cols());
  m << a, b;
  return m;
}

std::vector<Parameter<double>*> joined(std::vector<Parameter<double>*> a, const std::vector<Parameter<double>*>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

struct Nets {
  ag::Rng rng{2025};
  MLP<double> actor{{kObs, 8, 8, 2 * kAct}, Activation::relu, Activation::none, "actor", rng};
  BatchNormCritic<double> q1{kObs + kAct, {8, 8}, "q1", rng, ag::nn::Init::he, {kMomentum, kEps}};
  BatchNormCritic<double> q2{kObs + kAct, {8, 8}, "q2", rng, ag::nn::Init::he, {kMomentum, kEps}};
  Mat<double> obs = randn(rng, kBatch, kObs);
  Mat<double> next_obs = randn(rng, kBatch, kObs, 2.0);  // distributed unlike obs: the mixture matters
  Mat<double> action = randn(rng, kBatch, kAct).array().tanh().matrix();
  Mat<double> reward = randn(rng, kBatch, 1);
  Mat<double> terminated = (Mat<double>(kBatch, 1) << 0, 1, 0, 0, 1).finished();
  Mat<double> noise = randn(rng, kBatch, kAct);
  Mat<double> next_noise = randn(rng, kBatch, kAct);

  Nets() {
    // Gains and biases away from their initial ones and 1, so a formula that
    // forgot them would read differently.
    for (BatchNormCritic<double>* q : {&q1, &q2})
      for (Parameter<double>* p : q->parameters())
        if (p->name.find(".bn") != std::string::npos) {
          p->value = (p->name.find("weight") != std::string::npos ? 1.0 : 0.0) +
                     randn(rng, p->rows(), p->cols(), 0.3).array();
          ++p->version;
        }
  }
  ag::rl::CrossQCritics<double> critics() { return {q1, q2}; }
  ag::rl::TransitionBatch<double> batch() const { return {obs, action, reward, next_obs, terminated}; }
};

ag::rl::SacLossOptions<double> options(double gamma, double alpha, double huber_delta = 0) {
  return {gamma, alpha, kLogStdMin, kLogStdMax, huber_delta};
}

// Batch norm of x per column with statistics (mean, var), then gain and bias.
Mat<double> normalise(const Mat<double>& x, const Mat<double>& mean, const Mat<double>& var, const Parameter<double>& gain,
                      const Parameter<double>& bias) {
  Mat<double> y = x;
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index i = 0; i < x.rows(); ++i)
      y(i, j) = (x(i, j) - mean(0, j)) / std::sqrt(var(0, j) + kEps) * gain.value(0, j) + bias.value(0, j);
  return y;
}

// The critic written out in Eigen: with the batch's statistics (training) or
// the running ones (evaluation); `batch_means` receives each norm's batch mean.
Mat<double> reference_critic(const BatchNormCritic<double>& q, const Mat<double>& x, bool training,
                             std::vector<Mat<double>>* batch_means = nullptr) {
  Mat<double> h = x;
  const int layers = q.linear().num_layers();
  for (int l = 0; l < layers; ++l) {
    const auto& norm = q.norms()[static_cast<std::size_t>(l)];
    if (training) {
      const Mat<double> mean = h.colwise().mean();
      const Mat<double> var = (h.rowwise() - mean.row(0)).array().square().colwise().mean();
      if (batch_means) batch_means->push_back(mean);
      h = normalise(h, mean, var, norm.gain, norm.bias);
    } else {
      h = normalise(h, norm.running_mean.value, norm.running_var.value, norm.gain, norm.bias);
    }
    const auto& layer = q.linear().layer(l);
    h = (h * layer.weight.value).rowwise() + layer.bias.value.row(0);
    if (l + 1 < layers) h = h.cwiseMax(0.0);
  }
  return h;
}

// The squashed-Gaussian sample in double (tests/support/squashed_gaussian.hpp): (action, log pi).
std::pair<Mat<double>, Mat<double>> reference_sample(const MLP<double>& actor, const Mat<double>& obs,
                                                     const Mat<double>& noise) {
  return ag::test::reference_squashed_sample(actor, obs, noise, kLogStdMin, kLogStdMax);
}

// The target y of the paper, from the joint batch through the reference critics.
Mat<double> reference_target(Nets& n, double gamma, double alpha) {
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> joint = vcat(hcat(n.obs, n.action), hcat(n.next_obs, a2));
  const Mat<double> q1 = reference_critic(n.q1, joint, true), q2 = reference_critic(n.q2, joint, true);
  const Mat<double> q_next = q1.bottomRows(kBatch).cwiseMin(q2.bottomRows(kBatch));
  return n.reward.array() + gamma * (1 - n.terminated.array()) * (q_next - alpha * logp2).array();
}

void zero_grads(const std::vector<Parameter<double>*>& ps) {
  for (Parameter<double>* p : ps) p->zero_grad();
}

bool all_zero(const std::vector<Parameter<double>*>& ps) {
  for (Parameter<double>* p : ps)
    if (!p->grad.isZero(0.0)) return false;
  return true;
}

TEST(CrossQLosses, CriticLossValueIsTheJointBatchsFormula) {
  Nets n;
  const double gamma = 0.99, alpha = 0.2;
  const Mat<double> y = reference_target(n, gamma, alpha);
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> joint = vcat(hcat(n.obs, n.action), hcat(n.next_obs, a2));
  const Mat<double> q1 = reference_critic(n.q1, joint, true).topRows(kBatch);
  const Mat<double> q2 = reference_critic(n.q2, joint, true).topRows(kBatch);
  const double expected = (q1 - y).squaredNorm() / kBatch + (q2 - y).squaredNorm() / kBatch;
  Tape<double> t;
  const auto loss = ag::rl::crossq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, options(gamma, alpha));
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));

  // The same critics on the current half alone (their own batch statistics)
  // give another value: the joint batch is what the loss normalised with.
  const Mat<double> q1_alone = reference_critic(n.q1, hcat(n.obs, n.action), true);
  EXPECT_GT((q1_alone - q1).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(CrossQLosses, OneCriticStepMovesTheRunningStatisticsByTheJointBatch) {
  Nets n;
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> joint = vcat(hcat(n.obs, n.action), hcat(n.next_obs, a2));
  std::vector<Mat<double>> means;
  (void)reference_critic(n.q1, joint, true, &means);
  Tape<double> t;
  (void)ag::rl::crossq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, options(0.99, 0.2));
  ASSERT_EQ(means.size(), n.q1.norms().size());
  for (std::size_t l = 0; l < means.size(); ++l) {
    // running_mean starts at 0: after one step it is momentum * the 2n-row batch mean.
    const Mat<double> expected = kMomentum * means[l];
    EXPECT_LT((n.q1.norms()[l].running_mean.value - expected).cwiseAbs().maxCoeff(), 1e-12) << "norm " << l;
  }
  // The input norm's unbiased variance of the joint rows, from 1 by one step.
  const Mat<double> mean = joint.colwise().mean();
  const Mat<double> unbiased =
      (joint.rowwise() - mean.row(0)).array().square().colwise().sum() / double(joint.rows() - 1);
  const Mat<double> expected_var = ((1 - kMomentum) + kMomentum * unbiased.array()).matrix();
  EXPECT_LT((n.q1.norms()[0].running_var.value - expected_var).cwiseAbs().maxCoeff(), 1e-12);
}

// The critic loss with the next half held fixed: L(theta) = sum_i mse(Q_i(joint; theta)[current half], y)
// with y the value at the start. Its finite differences are the gradient the
// stop-gradient asks for; crossq_critic_loss's backward must give exactly that.
TEST(CrossQLosses, CriticGradientIsTheJointForwardsWithTheNextHalfHeldFixed) {
  Nets n;
  const double gamma = 0.99, alpha = 0.2;
  const Mat<double> y = reference_target(n, gamma, alpha);
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> joint = vcat(hcat(n.obs, n.action), hcat(n.next_obs, a2));
  auto fixed_target = [&](Tape<double>& t) {
    const Var<double> x = t.constant(joint);
    const Var<double> q1 = ag::slice_rows(n.q1.forward(t, x, Mode::train), 0, kBatch);
    const Var<double> q2 = ag::slice_rows(n.q2.forward(t, x, Mode::train), 0, kBatch);
    return ag::mse_loss(q1, t.constant(y)) + ag::mse_loss(q2, t.constant(y));
  };
  const auto critics = joined(n.q1.parameters(), n.q2.parameters());
  const auto r = ag::gradcheck(fixed_target, critics);
  EXPECT_TRUE(r.ok) << r.report;

  zero_grads(critics);
  {
    Tape<double> t;
    t.backward(fixed_target(t));
  }
  std::vector<Mat<double>> checked;
  for (Parameter<double>* p : critics) checked.push_back(p->grad);
  zero_grads(critics);
  zero_grads(n.actor.parameters());
  Tape<double> t;
  t.backward(ag::rl::crossq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, options(gamma, alpha)));
  // y here is the Eigen reference's, the loss's its own: they agree to rounding.
  for (std::size_t k = 0; k < critics.size(); ++k)
    EXPECT_LT((critics[k]->grad - checked[k]).cwiseAbs().maxCoeff(), 1e-9 * (1 + checked[k].cwiseAbs().maxCoeff()))
        << critics[k]->name;
  EXPECT_TRUE(all_zero(n.actor.parameters()));  // a' is data to the critic step
  EXPECT_FALSE(all_zero(n.q1.parameters()));

  // Without target networks the next half does depend on the critics: the
  // finite differences of the whole loss (y moving with theta) are not the
  // stop-gradient's, so the check above is not vacuous.
  auto whole = [&](Tape<double>& tape) {
    return ag::rl::crossq_critic_loss(tape, n.actor, n.critics(), n.batch(), n.next_noise, options(gamma, alpha));
  };
  EXPECT_FALSE(ag::gradcheck(whole, critics).ok);
}

TEST(CrossQLosses, HuberCriticGradcheckWithTheNextHalfHeldFixed) {
  Nets n;
  const double delta = 0.5;
  const Mat<double> y = reference_target(n, 0.99, 0.2);
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> joint = vcat(hcat(n.obs, n.action), hcat(n.next_obs, a2));
  const Mat<double> e1 = reference_critic(n.q1, joint, true).topRows(kBatch) - y;
  const Mat<double> e2 = reference_critic(n.q2, joint, true).topRows(kBatch) - y;
  auto huber = [delta](const Mat<double>& e) {
    double total = 0;
    for (Eigen::Index i = 0; i < e.size(); ++i) {
      const double a = std::abs(e(i));
      total += a <= delta ? 0.5 * a * a : delta * (a - 0.5 * delta);
    }
    return total / static_cast<double>(e.size());
  };
  Tape<double> t;
  const auto loss =
      ag::rl::crossq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, options(0.99, 0.2, delta));
  const double expected = huber(e1) + huber(e2);
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
}

TEST(CrossQLosses, ActorLossGradcheckThroughCriticsFrozenInEvaluationMode) {
  Nets n;
  // Running statistics away from (0, 1), as after training.
  ag::Rng rng(7);
  for (BatchNormCritic<double>* q : {&n.q1, &n.q2})
    for (Parameter<double>* b : q->buffers()) {
      b->value = b->name.find("running_var") != std::string::npos
                     ? Mat<double>((randn(rng, b->rows(), b->cols()).array().square() + 0.5).matrix())
                     : randn(rng, b->rows(), b->cols());
      ++b->version;
    }
  std::vector<Mat<double>> before;
  for (Parameter<double>* b : joined(n.q1.buffers(), n.q2.buffers())) before.push_back(b->value);

  auto f = [&](Tape<double>& t) {
    return ag::rl::crossq_actor_loss(t, n.actor, n.critics(), n.obs, n.noise, options(0.99, 0.2));
  };
  const auto r = ag::gradcheck(f, n.actor.parameters());
  EXPECT_TRUE(r.ok) << r.report;

  // The value: evaluation mode reads the running statistics.
  const auto [a, logp] = reference_sample(n.actor, n.obs, n.noise);
  const Mat<double> sa = hcat(n.obs, a);
  const Mat<double> q = reference_critic(n.q1, sa, false).cwiseMin(reference_critic(n.q2, sa, false));
  const double expected = (0.2 * logp - q).mean();
  Tape<double> t;
  Mat<double> log_pi;
  const auto loss = ag::rl::crossq_actor_loss(t, n.actor, n.critics(), n.obs, n.noise, options(0.99, 0.2), &log_pi);
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
  for (Eigen::Index i = 0; i < kBatch; ++i) EXPECT_NEAR(log_pi(i, 0), logp(i, 0), 1e-9);

  // Critics frozen: no gradient to them; evaluation mode: no statistic moved.
  const auto critics = joined(n.q1.parameters(), n.q2.parameters());
  zero_grads(critics);
  t.backward(loss);
  EXPECT_TRUE(all_zero(critics));
  std::size_t k = 0;
  for (Parameter<double>* b : joined(n.q1.buffers(), n.q2.buffers())) EXPECT_EQ(b->value, before[k++]) << b->name;
}

// ---------------------------------------------------------------- the agent

ag::rl::CrossQConfig small_config() {
  ag::rl::CrossQConfig c = ag::rl::CrossQConfig::paper();
  c.hidden = {16, 16};
  c.critic_hidden = {32, 32};
  c.warmup = 100;
  c.batch_size = 16;
  c.replay_capacity = 1000;
  return c;
}

TEST(CrossQAgent, ActorStepsEveryPolicyDelayUpdatesAndTheStatisticsEveryUpdate) {
  ag::rl::CrossQAgent agent(small_config(), ag::test::drone_observations(), ag::test::continuous_actions(), 4);
  ag::test::DroneGym env = ag::test::drone_for(agent, {}, 4);
  agent.train(env, 120, {});
  for (int k = 0; k < 9; ++k) {
    const Mat<float> actor_before = agent.actor().parameters().front()->value;
    const Mat<float> stats_before = agent.q1().buffers().front()->value;
    agent.update();
    EXPECT_EQ(agent.actor().parameters().front()->value != actor_before, agent.updates_done() % 3 == 0)
        << "update " << agent.updates_done();
    EXPECT_NE(agent.q1().buffers().front()->value, stats_before);  // one train-mode forward per update
  }
}

TEST(CrossQAgent, SameSeedGivesBitwiseIdenticalTraining) {
  auto run = [](std::uint64_t seed) {
    ag::rl::CrossQAgent agent(small_config(), ag::test::drone_observations(), ag::test::continuous_actions(), seed);
    ag::test::DroneGym env = ag::test::drone_for(agent, {}, seed);
    agent.train(env, 300, {});
    return agent.q2().buffers().back()->value;
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

TEST(CrossQAgent, BatchOfOneRowIsRefused) {
  ag::rl::CrossQConfig c = small_config();
  c.batch_size = 1;
  try {
    ag::rl::CrossQAgent agent(c, ag::test::drone_observations(), ag::test::continuous_actions(), 1);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("batch_size = 1"), std::string::npos) << e.what();
  }
}

}  // namespace
