// The REDQ losses in double: gradients against finite differences, values
// against the formulas evaluated with each member as a plain MLP, the
// subset's minimum, and the agent's subsets and update schedule.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/rl/redq.hpp>

#include <gtest/gtest.h>
#include <support/squashed_gaussian.hpp>
#include <support/drone.hpp>

#include <cmath>
#include <numbers>
#include <set>

namespace {
using ag::Mat;
using ag::test::hcat;
using ag::test::infer;
using ag::Parameter;
using ag::Tape;
using ag::nn::Activation;
using ag::nn::MLP;
using ag::nn::MLPEnsemble;

constexpr int kObs = 4, kAct = 2, kBatch = 5, kMembers = 4;
constexpr double kLogStdMin = -4, kLogStdMax = 2;

Mat<double> randn(ag::Rng& rng, Eigen::Index r, Eigen::Index c) {
  Mat<double> m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng.normal();
  return m;
}

struct Nets {
  ag::Rng rng{2026};
  MLP<double> actor{{kObs, 8, 8, 2 * kAct}, Activation::relu, Activation::none, "actor", rng};
  MLPEnsemble<double> q{kMembers, {kObs + kAct, 8, 8, 1}, "q", rng};
  MLPEnsemble<double> q_target{kMembers, {kObs + kAct, 8, 8, 1}, "q_target", rng};  // other weights than q
  Mat<double> obs = randn(rng, kBatch, kObs);
  Mat<double> next_obs = randn(rng, kBatch, kObs);
  Mat<double> action = randn(rng, kBatch, kAct).array().tanh().matrix();
  Mat<double> reward = randn(rng, kBatch, 1);
  Mat<double> terminated = (Mat<double>(kBatch, 1) << 0, 1, 0, 0, 1).finished();
  Mat<double> noise = randn(rng, kBatch, kAct);
  Mat<double> next_noise = randn(rng, kBatch, kAct);

  ag::rl::RedqCritics<double> critics() { return {q, q_target}; }
  ag::rl::TransitionBatch<double> batch() const { return {obs, action, reward, next_obs, terminated}; }
};

ag::rl::SacLossOptions<double> options(double gamma, double alpha, double huber_delta = 0) {
  return {gamma, alpha, kLogStdMin, kLogStdMax, huber_delta};
}

// The squashed-Gaussian sample in double (tests/support/squashed_gaussian.hpp): (action, log pi).
std::pair<Mat<double>, Mat<double>> reference_sample(const MLP<double>& actor, const Mat<double>& obs,
                                                     const Mat<double>& noise) {
  return ag::test::reference_squashed_sample(actor, obs, noise, kLogStdMin, kLogStdMax);
}

// y from the members of the subset, each evaluated as its own MLP.
Mat<double> reference_target(Nets& n, const std::vector<int>& subset, double gamma, double alpha) {
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> s2a2 = hcat(n.next_obs, a2);
  Mat<double> q_min = infer(n.q_target.member(subset.front()), s2a2);
  for (std::size_t k = 1; k < subset.size(); ++k) q_min = q_min.cwiseMin(infer(n.q_target.member(subset[k]), s2a2));
  return n.reward.array() + gamma * (1 - n.terminated.array()) * (q_min - alpha * logp2).array();
}

void zero_grads(const std::vector<Parameter<double>*>& ps) {
  for (Parameter<double>* p : ps) p->zero_grad();
}
bool all_zero(const std::vector<Parameter<double>*>& ps) {
  for (Parameter<double>* p : ps)
    if (!p->grad.isZero(0.0)) return false;
  return true;
}

TEST(RedqLosses, TargetIsTheMinimumOverTheSubsetOnly) {
  Nets n;
  for (const std::vector<int>& subset : std::vector<std::vector<int>>{{1, 3}, {2}, {0, 1, 2, 3}, {3, 0}}) {
    Tape<double> t;
    const auto y = ag::rl::redq_td_target(t, n.actor, n.critics(), n.batch(), n.next_noise, subset, options(0.99, 0.2));
    const Mat<double> expected = reference_target(n, subset, 0.99, 0.2);
    EXPECT_LT((y.value() - expected).cwiseAbs().maxCoeff(), 1e-9) << "subset of " << subset.size();
  }
  // Two different subsets give different targets here (the members differ).
  Tape<double> t;
  const Mat<double> a =
      ag::rl::redq_td_target(t, n.actor, n.critics(), n.batch(), n.next_noise, {0, 1}, options(0.99, 0.2)).value();
  const Mat<double> b =
      ag::rl::redq_td_target(t, n.actor, n.critics(), n.batch(), n.next_noise, {2, 3}, options(0.99, 0.2)).value();
  EXPECT_GT((a - b).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(ag::rl::redq_td_target(t, n.actor, n.critics(), n.batch(), n.next_noise, {0, kMembers},
                                      options(0.99, 0.2)),
               std::invalid_argument);
  EXPECT_THROW(ag::rl::redq_td_target(t, n.actor, n.critics(), n.batch(), n.next_noise, {}, options(0.99, 0.2)),
               std::invalid_argument);
}

TEST(RedqLosses, CriticLossIsTheSumOfEveryMembersSquaredError) {
  Nets n;
  const std::vector<int> subset = {3, 1};
  const Mat<double> y = reference_target(n, subset, 0.99, 0.2);
  const Mat<double> sa = hcat(n.obs, n.action);
  double expected = 0;
  for (int i = 0; i < kMembers; ++i) expected += (infer(n.q.member(i), sa) - y).squaredNorm() / kBatch;
  Tape<double> t;
  const auto loss =
      ag::rl::redq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, subset, options(0.99, 0.2));
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
}

TEST(RedqLosses, CriticLossGradcheckAndNoGradientToTargetsOrActor) {
  Nets n;
  for (const double huber : {0.0, 0.3}) {
    auto f = [&](Tape<double>& t) {
      return ag::rl::redq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, {0, 2}, options(0.99, 0.2, huber));
    };
    const auto r = ag::gradcheck(f, n.q.parameters());
    EXPECT_TRUE(r.ok) << "huber " << huber << ": " << r.report;
    zero_grads(n.q.parameters());
    zero_grads(n.q_target.parameters());
    zero_grads(n.actor.parameters());
    Tape<double> t;
    t.backward(f(t));
    EXPECT_TRUE(all_zero(n.q_target.parameters()));
    EXPECT_TRUE(all_zero(n.actor.parameters()));
    EXPECT_FALSE(all_zero(n.q.parameters()));
  }
}

TEST(RedqLosses, ActorLossGradcheckOnTheEnsemblesMean) {
  Nets n;
  auto f = [&](Tape<double>& t) { return ag::rl::redq_actor_loss(t, n.actor, n.q, n.obs, n.noise, options(0.99, 0.2)); };
  const auto r = ag::gradcheck(f, n.actor.parameters());
  EXPECT_TRUE(r.ok) << r.report;

  const auto [a, logp] = reference_sample(n.actor, n.obs, n.noise);
  const Mat<double> sa = hcat(n.obs, a);
  Mat<double> q_mean = Mat<double>::Zero(kBatch, 1);
  for (int i = 0; i < kMembers; ++i) q_mean += infer(n.q.member(i), sa) / kMembers;
  const double expected = (0.2 * logp - q_mean).mean();
  zero_grads(n.q.parameters());
  Tape<double> t;
  const auto loss = f(t);
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
  t.backward(loss);
  EXPECT_TRUE(all_zero(n.q.parameters()));  // the ensemble is frozen in the actor's loss
}

// ---------------------------------------------------------------- the agent

ag::rl::RedqConfig small_config() {
  ag::rl::RedqConfig c = ag::rl::RedqConfig::paper();
  c.hidden = {16, 16};
  c.ensemble_size = 5;
  c.target_subset = 2;
  c.updates_per_step = 4;
  c.policy_delay = 4;
  c.warmup = 100;
  c.batch_size = 16;
  c.replay_capacity = 1000;
  return c;
}

TEST(RedqAgent, SubsetsAreDistinctMembersAndVaryAcrossUpdates) {
  ag::rl::RedqAgent agent(small_config(), ag::test::drone_observations(), ag::test::continuous_actions(), 3);
  ag::test::DroneGym env = ag::test::drone_for(agent, {}, 3);
  agent.train(env, 150, {});
  std::set<std::vector<int>> seen;
  std::vector<int> count(5, 0);
  for (int k = 0; k < 400; ++k) {
    agent.update();
    const std::vector<int>& s = agent.last_subset();
    ASSERT_EQ(s.size(), 2u);
    EXPECT_NE(s[0], s[1]);
    for (int i : s) {
      ASSERT_GE(i, 0);
      ASSERT_LT(i, 5);
      ++count[static_cast<std::size_t>(i)];
    }
    seen.insert({std::min(s[0], s[1]), std::max(s[0], s[1])});
  }
  EXPECT_EQ(seen.size(), 10u);  // all C(5, 2) pairs within 400 draws
  for (int c : count) EXPECT_GT(c, 80);  // each member in about 2/5 of them (160)
}

TEST(RedqAgent, ActorStepsOnlyEveryPolicyDelayUpdatesAndTargetsEveryUpdate) {
  ag::rl::RedqAgent agent(small_config(), ag::test::drone_observations(), ag::test::continuous_actions(), 4);
  ag::test::DroneGym env = ag::test::drone_for(agent, {}, 4);
  agent.train(env, 120, {});
  const long start = agent.updates_done();
  for (int k = 0; k < 8; ++k) {
    const Mat<float> actor_before = agent.actor().parameters().front()->value;
    const Mat<float> target_before = agent.q_target().parameters().front()->value;
    agent.update();
    const bool actor_moved = agent.actor().parameters().front()->value != actor_before;
    EXPECT_EQ(actor_moved, agent.updates_done() % 4 == 0) << "update " << agent.updates_done();
    EXPECT_NE(agent.q_target().parameters().front()->value, target_before);
  }
  EXPECT_EQ(agent.updates_done(), start + 8);
}

TEST(RedqAgent, SameSeedGivesBitwiseIdenticalTraining) {
  auto run = [](std::uint64_t seed) {
    ag::rl::RedqAgent agent(small_config(), ag::test::drone_observations(), ag::test::continuous_actions(), seed);
    ag::test::DroneGym env = ag::test::drone_for(agent, {}, seed);
    agent.train(env, 300, {});
    return agent.q().parameters().back()->value;
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

TEST(RedqAgent, BadConfigThrowsNamingTheField) {
  ag::rl::RedqConfig c = small_config();
  c.target_subset = 6;
  try {
    ag::rl::RedqAgent agent(c, ag::test::drone_observations(), ag::test::continuous_actions(), 1);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("target_subset = 6"), std::string::npos) << e.what();
  }
  c = small_config();
  c.ensemble_size = 0;
  EXPECT_THROW(ag::rl::RedqAgent(c, ag::test::drone_observations(), ag::test::continuous_actions(), 1),
               std::invalid_argument);
}

}  // namespace
