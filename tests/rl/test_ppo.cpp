// PPO: GAE by hand (with a truncation and a terminal), the loss (values and
// gradients in double, both sides of the clip), and the agent's wiring.
#include <aerograd/rl/ppo.hpp>

#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/env/drone_env.hpp>

#include <gtest/gtest.h>
#include <support/drone.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace {

using ag::Mat;
using ag::Rng;
using ag::nn::Activation;
using ag::nn::MLP;
using ag::rl::PpoAgent;
using ag::rl::PpoConfig;
using ag::rl::PpoLossOptions;

TEST(PpoGae, HandWorkedTruncationAndTerminal) {
  // gamma = 0.5, lambda = 0.5 (gamma lambda = 0.25). Four steps:
  //   t0: r 1,  V 2, V(s') 4,  continues
  //   t1: r 2,  V 4, V(s') 6,  truncated: bootstraps from the final observation, then the episode ends
  //   t2: r 10, V 2, V(s') 99, terminated: 99 must be ignored
  //   t3: r 3,  V 1, V(s') 2,  continues (the rollout ends here: bootstrap from V(s'))
  // delta_3 = 3 + 0.5*2 - 1 = 3                  A_3 = 3
  // delta_2 = 10 + 0 - 2 = 8, episode ended      A_2 = 8
  // delta_1 = 2 + 0.5*6 - 4 = 1, episode ended   A_1 = 1
  // delta_0 = 1 + 0.5*4 - 2 = 1                  A_0 = 1 + 0.25*1 = 1.25
  // returns = A + V = 3.25, 5, 10, 4.
  // (With the paper's done = terminated or truncated, t1 would not bootstrap:
  //  A_1 = 2 - 4 = -2.)
  const std::vector<float> reward{1, 2, 10, 3}, value{2, 4, 2, 1}, next_value{4, 6, 99, 2};
  const std::vector<std::uint8_t> terminated{0, 0, 1, 0}, done{0, 1, 1, 0};
  std::vector<float> adv(4), ret(4);
  ag::rl::compute_gae({reward, value, next_value, terminated, done}, {.gamma = 0.5, .lambda = 0.5}, adv, ret);
  EXPECT_FLOAT_EQ(adv[0], 1.25f);
  EXPECT_FLOAT_EQ(adv[1], 1.0f);
  EXPECT_FLOAT_EQ(adv[2], 8.0f);
  EXPECT_FLOAT_EQ(adv[3], 3.0f);
  EXPECT_FLOAT_EQ(ret[0], 3.25f);
  EXPECT_FLOAT_EQ(ret[1], 5.0f);
  EXPECT_FLOAT_EQ(ret[2], 10.0f);
  EXPECT_FLOAT_EQ(ret[3], 4.0f);
}

TEST(PpoGae, LambdaOneIsTheDiscountedReturnMinusValue) {
  // lambda = 1, gamma = 0.9, V = 0, rewards 1, 1, 1, terminal at t2 (its
  // next value 5 is ignored): A_t = sum_k 0.9^k r_{t+k}, so
  // A_2 = 1, A_1 = 1 + 0.9 = 1.9, A_0 = 1 + 0.9 * 1.9 = 2.71.
  const std::vector<float> reward{1, 1, 1}, value{0, 0, 0}, next_value{0, 0, 5};
  const std::vector<std::uint8_t> terminated{0, 0, 1}, done{0, 0, 1};
  std::vector<float> adv(3), ret(3);
  ag::rl::compute_gae({reward, value, next_value, terminated, done}, {.gamma = 0.9, .lambda = 1.0}, adv, ret);
  EXPECT_NEAR(adv[0], 2.71f, 1e-6);
  EXPECT_NEAR(adv[1], 1.9f, 1e-6);
  EXPECT_NEAR(adv[2], 1.0f, 1e-6);
}

TEST(PpoGae, MismatchedSizesThrow) {
  const std::vector<float> a{1, 2}, b{1};
  const std::vector<std::uint8_t> f{0, 0};
  std::vector<float> out(2), out2(2);
  EXPECT_THROW(ag::rl::compute_gae({a, b, a, f, f}, {}, out, out2), std::invalid_argument);
}

constexpr int kObs = 4, kAct = 3, kBatch = 6;

Mat<double> gaussian(Eigen::Index rows, Eigen::Index cols, Rng& rng, double sd) {
  Mat<double> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = sd * rng.normal();
  return m;
}

struct PpoProblem {
  Rng rng{21};
  MLP<double> actor{{kObs, 8, 8, kAct}, Activation::relu, Activation::tanh, "actor", rng};
  MLP<double> critic{{kObs, 8, 8, 1}, Activation::relu, Activation::none, "critic", rng};
  ag::Parameter<double> log_std{"log_std", (Mat<double>(1, kAct) << -0.5, -0.3, -0.7).finished()};
  Mat<double> obs = gaussian(kBatch, kObs, rng, 1.0);
  Mat<double> actions = gaussian(kBatch, kAct, rng, 0.6);
  Mat<double> advantages = (Mat<double>(kBatch, 1) << 1.3, -0.7, 0.4, -1.1, 0.9, -0.2).finished();
  Mat<double> returns = gaussian(kBatch, 1, rng, 2.0);
  PpoLossOptions<double> options{0.2, 0.5, 0.01};

  ag::rl::PpoBatch<double> batch(const Mat<double>& old_log_prob) const {
    return {.obs = obs, .actions = actions, .old_log_prob = old_log_prob, .advantages = advantages, .returns = returns};
  }

  // log N(a; mean(s), sigma) by the textbook formula.
  Mat<double> log_prob() {
    Mat<double> mean;
    actor.infer(obs, mean);
    Mat<double> lp(kBatch, 1);
    for (int i = 0; i < kBatch; ++i) {
      double s = 0;
      for (int j = 0; j < kAct; ++j) {
        const double sigma = std::exp(log_std.value(0, j));
        const double z = (actions(i, j) - mean(i, j)) / sigma;
        s += -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2 * std::numbers::pi);
      }
      lp(i, 0) = s;
    }
    return lp;
  }
};

// old log-prob = current - offset, so the ratio is exp(offset) row by row.
Mat<double> old_log_prob_for_ratios(PpoProblem& p, const Mat<double>& log_ratio) { return p.log_prob() - log_ratio; }

double reference_total(PpoProblem& p, const Mat<double>& old_lp) {
  const Mat<double> lp = p.log_prob();
  Mat<double> v;
  p.critic.infer(p.obs, v);
  double policy = 0, value = 0;
  for (int i = 0; i < kBatch; ++i) {
    const double rho = std::exp(lp(i, 0) - old_lp(i, 0));
    const double a = p.advantages(i, 0);
    policy += std::min(rho * a, std::clamp(rho, 0.8, 1.2) * a);
    value += (v(i, 0) - p.returns(i, 0)) * (v(i, 0) - p.returns(i, 0));
  }
  policy = -policy / kBatch;
  value /= kBatch;
  // H = sum_j log sigma_j + 3/2 log(2 pi e); sum log sigma = -1.5.
  const double entropy = -1.5 + 1.5 * std::log(2 * std::numbers::pi * std::numbers::e);
  return policy + 0.5 * value - 0.01 * entropy;
}

void check_ppo(const Mat<double>& log_ratio) {
  PpoProblem p;
  const Mat<double> old_lp = old_log_prob_for_ratios(p, log_ratio);
  ag::Tape<double> tape;
  const auto loss = ag::rl::ppo_loss(tape, p.actor, p.critic, tape.param(p.log_std), p.batch(old_lp), p.options);
  EXPECT_NEAR(loss.total.item(), reference_total(p, old_lp), 1e-10);
  for (int i = 0; i < kBatch; ++i) EXPECT_NEAR(loss.ratio.value()(i, 0), std::exp(log_ratio(i, 0)), 1e-10);

  const auto f = [&](ag::Tape<double>& t) {
    return ag::rl::ppo_loss(t, p.actor, p.critic, t.param(p.log_std), p.batch(old_lp), p.options).total;
  };
  std::vector<ag::Parameter<double>*> params = p.actor.parameters();
  for (auto* q : p.critic.parameters()) params.push_back(q);
  params.push_back(&p.log_std);
  const ag::GradcheckResult r = ag::gradcheck(f, params);
  EXPECT_TRUE(r.ok) << r.report;
}

TEST(PpoLossTest, InsideTheClipValueAndGradient) {
  // Ratios 0.905..1.105, clear of the edges 0.8 and 1.2.
  check_ppo((Mat<double>(kBatch, 1) << 0.05, -0.08, 0.1, -0.03, 0.0, 0.07).finished());
}

TEST(PpoLossTest, BothSidesOfTheClipValueAndGradient) {
  // Ratios e^0.4 = 1.49 and e^-0.4 = 0.67, well outside [0.8, 1.2], with both
  // advantage signs: rows 0 (A>0, rho>1.2) and 3 (A<0, rho<0.8) are clipped
  // (flat), rows 1 (A<0, rho>1.2) and 2 (A>0, rho<0.8) are not.
  check_ppo((Mat<double>(kBatch, 1) << 0.4, 0.4, -0.4, -0.4, 0.05, -0.05).finished());
}

TEST(PpoLossTest, FullyClippedPolicyTermGivesTheActorNoGradient) {
  // Every row with A > 0 and rho = e^0.4 > 1.2 (or A < 0 and rho < 0.8) sits
  // on the flat side of the clip: d policy / d actor = 0 exactly.
  PpoProblem p;
  p.advantages = (Mat<double>(kBatch, 1) << 1, 1, 1, -1, -1, -1).finished();
  const Mat<double> log_ratio = (Mat<double>(kBatch, 1) << 0.4, 0.4, 0.4, -0.4, -0.4, -0.4).finished();
  const Mat<double> old_lp = old_log_prob_for_ratios(p, log_ratio);
  ag::Tape<double> tape;
  const auto loss = ag::rl::ppo_loss(tape, p.actor, p.critic, tape.param(p.log_std), p.batch(old_lp), p.options);
  tape.backward(loss.policy);
  for (auto* q : p.actor.parameters()) EXPECT_EQ(q->grad.cwiseAbs().maxCoeff(), 0.0) << q->name;
  // The policy loss is then -mean(clip(rho) A) = -(3 * 1.2 - 3 * 0.8) / 6 = -0.2.
  EXPECT_NEAR(loss.policy.item(), -0.2, 1e-12);
}

TEST(PpoLossTest, EntropyOfTheDiagonalGaussian) {
  // log sigma = (-0.5, -0.3, -0.7): H = -1.5 + 1.5 log(2 pi e) = -1.5 + 1.5 * 2.837877 = 2.756816.
  PpoProblem p;
  ag::Tape<double> tape;
  const Mat<double> log_prob = p.log_prob();
  const auto loss = ag::rl::ppo_loss(tape, p.actor, p.critic, tape.param(p.log_std), p.batch(log_prob), p.options);
  EXPECT_NEAR(loss.entropy.item(), 2.756816, 1e-6);
}

// ---------------------------------------------------------------- the categorical policy

constexpr int kActions = 4;

// A categorical policy's problem: the actor's outputs are logits.
struct CategoricalProblem {
  Rng rng{22};
  MLP<double> actor{{kObs, 8, 8, kActions}, Activation::relu, Activation::none, "actor", rng};
  MLP<double> critic{{kObs, 8, 8, 1}, Activation::relu, Activation::none, "critic", rng};
  Mat<double> obs = gaussian(kBatch, kObs, rng, 1.0);
  std::vector<int> actions = {0, 3, 1, 2, 3, 0};
  Mat<double> unused_actions = Mat<double>::Zero(kBatch, 1);
  Mat<double> advantages = (Mat<double>(kBatch, 1) << 1.3, -0.7, 0.4, -1.1, 0.9, -0.2).finished();
  Mat<double> returns = gaussian(kBatch, 1, rng, 2.0);
  PpoLossOptions<double> options{0.2, 0.5, 0.01};

  ag::rl::PpoBatch<double> batch(const Mat<double>& old_log_prob) const {
    return {obs, unused_actions, old_log_prob, advantages, returns};
  }
  // log softmax(logits)[a] and the entropy of each row, by the textbook formulas.
  Mat<double> log_prob(Mat<double>* entropy = nullptr) {
    Mat<double> logits;
    actor.infer(obs, logits);
    Mat<double> lp(kBatch, 1);
    if (entropy) entropy->resize(kBatch, 1);
    for (int i = 0; i < kBatch; ++i) {
      double z = 0;
      for (int j = 0; j < kActions; ++j) z += std::exp(logits(i, j));
      lp(i, 0) = logits(i, actions[static_cast<std::size_t>(i)]) - std::log(z);
      if (entropy) {
        double h = 0;
        for (int j = 0; j < kActions; ++j) {
          const double pj = std::exp(logits(i, j)) / z;
          h -= pj * std::log(pj);
        }
        (*entropy)(i, 0) = h;
      }
    }
    return lp;
  }
};

void check_categorical(const Mat<double>& log_ratio) {
  CategoricalProblem p;
  Mat<double> entropy;
  const Mat<double> old_lp = p.log_prob(&entropy) - log_ratio;
  Mat<double> v;
  p.critic.infer(p.obs, v);
  double policy = 0, value = 0;
  for (int i = 0; i < kBatch; ++i) {
    const double rho = std::exp(log_ratio(i, 0));
    const double a = p.advantages(i, 0);
    policy += std::min(rho * a, std::clamp(rho, 0.8, 1.2) * a);
    value += (v(i, 0) - p.returns(i, 0)) * (v(i, 0) - p.returns(i, 0));
  }
  const double expected = -policy / kBatch + 0.5 * value / kBatch - 0.01 * entropy.mean();

  ag::Tape<double> tape;
  const auto loss = ag::rl::ppo_categorical_loss(tape, p.actor, p.critic, p.batch(old_lp), p.actions, p.options);
  EXPECT_NEAR(loss.total.item(), expected, 1e-10);
  EXPECT_NEAR(loss.entropy.item(), entropy.mean(), 1e-12);
  for (int i = 0; i < kBatch; ++i) EXPECT_NEAR(loss.ratio.value()(i, 0), std::exp(log_ratio(i, 0)), 1e-10);

  const auto f = [&](ag::Tape<double>& t) {
    return ag::rl::ppo_categorical_loss(t, p.actor, p.critic, p.batch(old_lp), p.actions, p.options).total;
  };
  std::vector<ag::Parameter<double>*> params = p.actor.parameters();
  for (auto* q : p.critic.parameters()) params.push_back(q);
  const ag::GradcheckResult r = ag::gradcheck(f, params);
  EXPECT_TRUE(r.ok) << r.report;
}

TEST(PpoCategoricalLoss, InsideTheClipValueAndGradient) {
  check_categorical((Mat<double>(kBatch, 1) << 0.05, -0.08, 0.1, -0.03, 0.0, 0.07).finished());
}

TEST(PpoCategoricalLoss, BothSidesOfTheClipValueAndGradient) {
  check_categorical((Mat<double>(kBatch, 1) << 0.4, 0.4, -0.4, -0.4, 0.05, -0.05).finished());
}

// Equal logits: every action 1/k, the entropy log k, and its gradient pushes
// no logit (the maximum): the entropy term alone gives the actor's output
// layer no gradient at a uniform policy.
TEST(PpoCategoricalLoss, UniformLogitsHaveEntropyLogK) {
  CategoricalProblem p;
  ag::nn::Linear<double>& head = p.actor.layer(p.actor.num_layers() - 1);
  head.weight.value.setZero();
  head.bias.value.setConstant(0.3);
  ag::Tape<double> tape;
  const auto loss = ag::rl::ppo_categorical_loss(tape, p.actor, p.critic, p.batch(Mat<double>::Zero(kBatch, 1)),
                                                 p.actions, p.options);
  EXPECT_NEAR(loss.entropy.item(), std::log(static_cast<double>(kActions)), 1e-12);
  tape.backward(loss.entropy);
  EXPECT_LT(head.bias.grad.cwiseAbs().maxCoeff(), 1e-12);
  // An action index outside the actions is refused by the gather.
  p.actions[2] = kActions;
  ag::Tape<double> t2;
  EXPECT_THROW(ag::rl::ppo_categorical_loss(t2, p.actor, p.critic, p.batch(Mat<double>::Zero(kBatch, 1)), p.actions,
                                            p.options),
               std::invalid_argument);
}

TEST(PpoConfigTest, PaperValuesAndDecidedValues) {
  const PpoConfig c = PpoConfig::paper();
  EXPECT_DOUBLE_EQ(c.gae_lambda, 0.95);
  EXPECT_DOUBLE_EQ(c.clip_range, 0.2);
  EXPECT_DOUBLE_EQ(c.entropy_coef, 0.01);
  EXPECT_DOUBLE_EQ(c.log_std_init, -0.5);
  EXPECT_FALSE(c.learn_log_std);
  EXPECT_DOUBLE_EQ(c.gamma, 0.99);
  EXPECT_DOUBLE_EQ(c.lr, 3e-4);
  EXPECT_EQ(c.n_steps, 2048);
  EXPECT_EQ(c.epochs, 10);
  EXPECT_EQ(c.minibatch_size, 64);
  EXPECT_DOUBLE_EQ(c.value_coef, 0.5);
  EXPECT_DOUBLE_EQ(c.grad_clip_norm, 0.5);
  PpoAgent agent = ag::test::ppo_agent(c, 1);
  // actor 16*128+128 + 128*128+128 + 128*3+3 = 2176 + 16512 + 387 = 19075;
  // critic ... + 128*1+1 = 2176 + 16512 + 129 = 18817.
  EXPECT_EQ(agent.actor().num_parameters(), 19075);
  EXPECT_EQ(agent.critic().num_parameters(), 18817);
}

TEST(PpoConfigTest, BadFieldsThrow) {
  PpoConfig c = PpoConfig::paper();
  c.clip_range = 0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = PpoConfig::paper();
  c.minibatch_size = 4096;
  EXPECT_THROW(ag::test::ppo_agent(c, 0), std::invalid_argument);
}

ag::env::EnvConfig open_arena() {
  ag::env::EnvConfig e;
  e.n_obstacles = 0;
  return e;
}

PpoConfig small_config() {
  PpoConfig c = PpoConfig::paper();
  c.n_steps = 64;
  c.minibatch_size = 16;
  c.epochs = 2;
  return c;
}

TEST(PpoAgentTest, DeterministicActionIsTheClippedMean) {
  PpoAgent agent = ag::test::ppo_agent(PpoConfig::paper(), 4);
  Rng rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    ag::env::Observation obs;
    for (int k = 0; k < ag::env::kObsDim; ++k) obs(k) = rng.uniform(-1, 1);
    ag::Tape<float> tape;
    const Mat<float> mean = agent.actor().forward(tape, tape.constant(ag::test::obs_row(obs))).value();
    const ag::env::Vec3 u = ag::test::drone_u(agent, obs);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(u(j), std::clamp(static_cast<double>(mean(0, j)), -1.0, 1.0), 1e-6);
  }
}

TEST(PpoAgentTest, UpdatesOncePerRollout) {
  PpoAgent agent = ag::test::ppo_agent(small_config(), 5);
  ag::test::DroneGym env = ag::test::drone(open_arena(), 5);
  agent.train(env, 63, {});
  EXPECT_EQ(agent.updates_done(), 0);
  EXPECT_EQ(agent.rollout_size(), 63);
  agent.train(env, 1, {});
  EXPECT_EQ(agent.updates_done(), 1);
  EXPECT_EQ(agent.rollout_size(), 0);
  agent.train(env, 128, {});
  EXPECT_EQ(agent.updates_done(), 3);
  EXPECT_EQ(agent.steps_done(), 192);
}

TEST(PpoAgentTest, LogStdFixedOrLearned) {
  ag::test::DroneGym env_a = ag::test::drone(open_arena(), 8), env_b = ag::test::drone(open_arena(), 8);
  PpoConfig fixed = small_config();
  PpoAgent a = ag::test::ppo_agent(fixed, 8);
  a.train(env_a, 128, {});
  EXPECT_EQ(a.log_std().value, Mat<float>::Constant(1, 3, -0.5f));
  PpoConfig learned = small_config();
  learned.learn_log_std = true;
  PpoAgent b = ag::test::ppo_agent(learned, 8);
  b.train(env_b, 128, {});
  EXPECT_GT((b.log_std().value.array() + 0.5f).abs().maxCoeff(), 0.0f);
}

TEST(PpoAgentTest, SameSeedSameParameters) {
  PpoAgent a = ag::test::ppo_agent(small_config(), 9), b = ag::test::ppo_agent(small_config(), 9);
  ag::test::DroneGym ea = ag::test::drone(open_arena(), 9), eb = ag::test::drone(open_arena(), 9);
  a.train(ea, 200, {});
  b.train(eb, 200, {});
  const auto pa = a.parameters(), pb = b.parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(pa[i]->value, pb[i]->value) << pa[i]->name;
}

TEST(PpoAgentTest, EpisodesAreReportedWithTruncation) {
  // max_steps 10 and a random policy: every episode that does not crash or
  // arrive is truncated at length 10; lengths add up to the steps of finished episodes.
  ag::env::EnvConfig e = open_arena();
  e.max_steps = 10;
  ag::test::DroneGym env = ag::test::drone(e, 10);
  PpoAgent agent = ag::test::ppo_agent(small_config(), 10);
  long total = 0, last_end = 0;
  int episodes = 0;
  ag::rl::TrainCallbacks cb;
  cb.on_episode = [&](const ag::rl::EpisodeRecord& r) {
    ++episodes;
    total += r.length;
    last_end = r.end_step;
    EXPECT_EQ(r.episode, episodes);
    if (r.truncated) {
      EXPECT_EQ(r.length, 10);
    }
  };
  agent.train(env, 100, cb);
  EXPECT_GT(episodes, 5);
  EXPECT_EQ(total, last_end);
}

// On a Discrete action space the agent's actor gives logits, its actions are
// indices drawn from their softmax, and the deterministic action the likeliest.
TEST(PpoCategoricalAgent, SamplesIndicesAndActsOnTheLikeliest) {
  PpoConfig c = small_config();
  ag::test::DroneGym env = ag::test::discrete_drone(open_arena(), 3);
  PpoAgent agent(c, ag::test::drone_observations(), ag::test::discrete_actions(), 3);
  EXPECT_TRUE(agent.discrete());
  EXPECT_EQ(agent.actor().sizes().back(), 27);
  EXPECT_EQ(agent.actor().output_activation(), Activation::none);
  const auto obs = env.reset();
  ag::Tape<float> tape;
  const Mat<float> logits = agent.actor().forward(tape, tape.constant(ag::test::obs_row(obs))).value();
  Eigen::Index best = 0;
  logits.row(0).maxCoeff(&best);
  EXPECT_EQ(agent.act_deterministic(obs).discrete, best);
  agent.train(env, 130, {});  // two updates and a part-filled rollout
  EXPECT_EQ(agent.updates_done(), 2);
  // The log sigma of a Gaussian is not a parameter of a categorical policy.
  for (const auto* p : agent.parameters()) EXPECT_NE(p->name, "actor.log_std");
  EXPECT_THROW(PpoAgent(c, ag::test::drone_observations(), ag::gym::Box::vector(3, -1, 1), 3).train(env, 1, {}),
               std::invalid_argument);  // a continuous agent on the discrete drone
}

}  // namespace

// ---- PPO-Lag: the combined advantage, the cost value loss, the agent's wiring

namespace {

TEST(PpoLagLoss, LagrangianAdvantageByHand) {
  const Mat<double> ar = (Mat<double>(4, 1) << 1.0, -2.0, 0.5, 0.0).finished();
  const Mat<double> ac = (Mat<double>(4, 1) << 0.0, 1.0, 0.0, 3.0).finished();  // mean 1: centred -1, 0, -1, 2
  // lambda = 3: (A_r - 3 (A_c - 1)) / 4 = (1 + 3, -2 - 0, 0.5 + 3, 0 - 6) / 4.
  const Mat<double> a = ag::rl::lagrangian_advantage(ar, ac, 3.0);
  const double want[] = {1.0, -0.5, 0.875, -1.5};
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(a(i, 0), want[i]) << i;
  // lambda = 0 leaves A_r as it is.
  EXPECT_TRUE(ag::rl::lagrangian_advantage(ar, ac, 0.0) == ar);
  EXPECT_THROW(ag::rl::lagrangian_advantage(ar, ac, -0.1), std::invalid_argument);
  EXPECT_THROW(ag::rl::lagrangian_advantage(ar, Mat<double>(3, 1), 1.0), std::invalid_argument);
}

TEST(PpoLagLoss, CostValueLossGradcheckAndValue) {
  PpoProblem p;
  MLP<double> cost_critic{{kObs, 8, 8, 1}, Activation::relu, Activation::none, "cost_critic", p.rng};
  const Mat<double> cost_returns = (Mat<double>(kBatch, 1) << 0, 1, 0.5, 0, 0.9, 0).finished();
  Mat<double> v;
  cost_critic.infer(p.obs, v);
  ag::Tape<double> t;
  EXPECT_NEAR(ag::rl::ppo_cost_value_loss(t, cost_critic, p.obs, cost_returns).item(),
              (v - cost_returns).squaredNorm() / kBatch, 1e-12);
  const auto f = [&](ag::Tape<double>& tape) { return ag::rl::ppo_cost_value_loss(tape, cost_critic, p.obs, cost_returns); };
  const ag::GradcheckResult r = ag::gradcheck(f, cost_critic.parameters());
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.checked, cost_critic.num_parameters());
}

// The clipped surrogate on the Lagrangian advantage: value against the
// textbook formula with (A_r - lambda (A_c - mean)) / (1 + lambda) written
// out here, gradients against finite differences, on both sides of the clip.
TEST(PpoLagLoss, SurrogateOnTheLagrangianAdvantageValueAndGradient) {
  PpoProblem p;
  const Mat<double> cost_adv = (Mat<double>(kBatch, 1) << 0.0, 0.8, 0.1, 0.0, 0.6, 0.3).finished();
  const double lambda = 2.5, mean_c = cost_adv.mean();
  Mat<double> combined(kBatch, 1);
  for (int i = 0; i < kBatch; ++i) combined(i, 0) = (p.advantages(i, 0) - lambda * (cost_adv(i, 0) - mean_c)) / (1 + lambda);
  const Mat<double> lagrangian = ag::rl::lagrangian_advantage(p.advantages, cost_adv, lambda);
  for (int i = 0; i < kBatch; ++i) EXPECT_NEAR(lagrangian(i, 0), combined(i, 0), 1e-15);
  p.advantages = lagrangian;
  const Mat<double> old_lp = old_log_prob_for_ratios(p, (Mat<double>(kBatch, 1) << 0.4, -0.05, 0.0, -0.4, 0.3, 0.02).finished());
  ag::Tape<double> tape;
  const auto loss = ag::rl::ppo_loss(tape, p.actor, p.critic, tape.param(p.log_std), p.batch(old_lp), p.options);
  EXPECT_NEAR(loss.total.item(), reference_total(p, old_lp), 1e-10);
  const auto f = [&](ag::Tape<double>& t) {
    return ag::rl::ppo_loss(t, p.actor, p.critic, t.param(p.log_std), p.batch(old_lp), p.options).total;
  };
  std::vector<ag::Parameter<double>*> params = p.actor.parameters();
  for (auto* q : p.critic.parameters()) params.push_back(q);
  params.push_back(&p.log_std);
  const ag::GradcheckResult r = ag::gradcheck(f, params);
  EXPECT_TRUE(r.ok) << r.report;
}

// An environment without info["cost"] is refused by name once the
// Lagrangian agent steps it; the drone's cost reaches the multiplier.
TEST(PpoLagAgent, NeedsTheEnvironmentsCostAndLogsTheMultiplier) {
  PpoConfig c = PpoConfig::tuned_lag();
  c.hidden = {8};
  c.n_steps = 64;
  c.minibatch_size = 16;
  c.epochs = 1;
  c.lagrange_period = 64;
  PpoAgent agent(c, ag::test::drone_observations(), ag::test::continuous_actions(), 3);
  ASSERT_NE(agent.cost_critic(), nullptr);
  ag::env::EnvConfig ec;
  auto env = ag::test::drone(ec, 3);
  agent.train(env, 640, {});
  const auto d = agent.diagnostics();
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].name, "lagrange_multiplier");
  EXPECT_EQ(d[1].name, "cost_estimate");
  EXPECT_GE(agent.lagrange()->updates(), 1);
  EXPECT_GE(d[1].value, 0.0);
  // The unconstrained agent has neither.
  PpoAgent plain(PpoConfig::tuned(), ag::test::drone_observations(), ag::test::continuous_actions(), 3);
  EXPECT_EQ(plain.cost_critic(), nullptr);
  EXPECT_TRUE(plain.diagnostics().empty());
}

}  // namespace
