// The DroQ losses in double: gradients against finite differences (with the
// dropout masks fixed by a seeded stream), values against the formulas with
// dropout off, and the critic's layer order and masks.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/rl/droq.hpp>

#include <gtest/gtest.h>
#include <support/squashed_gaussian.hpp>
#include <support/drone.hpp>

#include <cmath>
#include <numbers>

namespace {
using ag::Mat;
using ag::test::hcat;
using ag::Parameter;
using ag::Tape;
using ag::nn::Activation;
using ag::nn::MLP;
using ag::nn::Mode;
using ag::rl::DropoutCritic;

constexpr int kObs = 4, kAct = 2, kBatch = 5;
constexpr double kLogStdMin = -4, kLogStdMax = 2;

Mat<double> randn(ag::Rng& rng, Eigen::Index r, Eigen::Index c) {
  Mat<double> m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng.normal();
  return m;
}

std::vector<Parameter<double>*> joined(std::vector<Parameter<double>*> a, const std::vector<Parameter<double>*>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

struct Nets {
  explicit Nets(double p)
      : q1(kObs + kAct, {8, 8}, "q1", rng, ag::nn::Init::he, p),
        q2(kObs + kAct, {8, 8}, "q2", rng, ag::nn::Init::he, p),
        q1t(kObs + kAct, {8, 8}, "q1t", rng, ag::nn::Init::he, p),
        q2t(kObs + kAct, {8, 8}, "q2t", rng, ag::nn::Init::he, p) {
    // Layer-norm gains and biases away from 1 and 0.
    for (DropoutCritic<double>* q : {&q1, &q2, &q1t, &q2t})
      for (Parameter<double>* par : q->parameters())
        if (par->name.find(".ln") != std::string::npos) {
          par->value.array() += 0.3 * randn(rng, par->rows(), par->cols()).array();
          ++par->version;
        }
  }
  ag::Rng rng{2027};
  MLP<double> actor{{kObs, 8, 8, 2 * kAct}, Activation::relu, Activation::none, "actor", rng};
  DropoutCritic<double> q1, q2, q1t, q2t;
  Mat<double> obs = randn(rng, kBatch, kObs);
  Mat<double> next_obs = randn(rng, kBatch, kObs);
  Mat<double> action = randn(rng, kBatch, kAct).array().tanh().matrix();
  Mat<double> reward = randn(rng, kBatch, 1);
  Mat<double> terminated = (Mat<double>(kBatch, 1) << 0, 1, 0, 0, 1).finished();
  Mat<double> noise = randn(rng, kBatch, kAct);
  Mat<double> next_noise = randn(rng, kBatch, kAct);

  ag::rl::DroqCritics<double> critics() { return {q1, q2, q1t, q2t}; }
  ag::rl::TransitionBatch<double> batch() const { return {obs, action, reward, next_obs, terminated}; }
};

ag::rl::SacLossOptions<double> options(double gamma, double alpha) { return {gamma, alpha, kLogStdMin, kLogStdMax, 0}; }

// The critic without dropout, in Eigen: Linear -> LayerNorm -> ReLU per hidden layer, Linear.
Mat<double> reference_critic(DropoutCritic<double>& q, const Mat<double>& x) {
  const auto ps = q.parameters();  // l0.w, l0.b, l1.w, l1.b, l2.w, l2.b, ln0.g, ln0.b, ln1.g, ln1.b
  Mat<double> h = x;
  for (int l = 0; l < 3; ++l) {
    h = (h * ps[2 * l]->value).rowwise() + ps[2 * l + 1]->value.row(0);
    if (l == 2) break;
    const Parameter<double>& gain = *ps[6 + 2 * l];
    const Parameter<double>& bias = *ps[7 + 2 * l];
    for (Eigen::Index i = 0; i < h.rows(); ++i) {
      const double mean = h.row(i).mean();
      const double var = (h.row(i).array() - mean).square().mean();
      for (Eigen::Index j = 0; j < h.cols(); ++j)
        h(i, j) = std::max(0.0, (h(i, j) - mean) / std::sqrt(var + 1e-5) * gain.value(0, j) + bias.value(0, j));
    }
  }
  return h;
}

// The squashed-Gaussian sample in double (tests/support/squashed_gaussian.hpp): (action, log pi).
std::pair<Mat<double>, Mat<double>> reference_sample(const MLP<double>& actor, const Mat<double>& obs,
                                                     const Mat<double>& noise) {
  return ag::test::reference_squashed_sample(actor, obs, noise, kLogStdMin, kLogStdMax);
}

TEST(DroqLosses, WithoutDropoutTheLossesAreTheFormulas) {
  Nets n(0.0);
  ag::Rng masks(1);
  const auto [a2, logp2] = reference_sample(n.actor, n.next_obs, n.next_noise);
  const Mat<double> s2a2 = hcat(n.next_obs, a2);
  const Mat<double> q_next = reference_critic(n.q1t, s2a2).cwiseMin(reference_critic(n.q2t, s2a2));
  const Mat<double> y = n.reward.array() + 0.99 * (1 - n.terminated.array()) * (q_next - 0.2 * logp2).array();
  const Mat<double> sa = hcat(n.obs, n.action);
  const double expected =
      (reference_critic(n.q1, sa) - y).squaredNorm() / kBatch + (reference_critic(n.q2, sa) - y).squaredNorm() / kBatch;
  Tape<double> t;
  const auto loss = ag::rl::droq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, masks, options(0.99, 0.2));
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));

  const auto [a, logp] = reference_sample(n.actor, n.obs, n.noise);
  const Mat<double> sa_pi = hcat(n.obs, a);
  const double actor_expected =
      (0.2 * logp - 0.5 * (reference_critic(n.q1, sa_pi) + reference_critic(n.q2, sa_pi))).mean();
  Tape<double> ta;
  const auto actor_loss = ag::rl::droq_actor_loss(ta, n.actor, n.q1, n.q2, n.obs, n.noise, masks, options(0.99, 0.2));
  EXPECT_NEAR(actor_loss.item(), actor_expected, 1e-9 * (1 + std::abs(actor_expected)));
}

TEST(DroqLosses, GradchecksWithTheMasksFixedAndGradientsOnlyWhereTheyBelong) {
  Nets n(0.2);  // dropout large enough that masks differ from all-ones
  auto critic = [&](Tape<double>& t) {
    ag::Rng masks(5);  // the same masks on every evaluation
    return ag::rl::droq_critic_loss(t, n.actor, n.critics(), n.batch(), n.next_noise, masks, options(0.99, 0.2));
  };
  const auto online = joined(n.q1.parameters(), n.q2.parameters());
  const auto r = ag::gradcheck(critic, online);
  EXPECT_TRUE(r.ok) << r.report;
  for (Parameter<double>* p : joined(joined(online, n.q1t.parameters()), joined(n.q2t.parameters(), n.actor.parameters())))
    p->zero_grad();
  {
    Tape<double> t;
    t.backward(critic(t));
  }
  for (Parameter<double>* p : joined(joined(n.q1t.parameters(), n.q2t.parameters()), n.actor.parameters()))
    EXPECT_TRUE(p->grad.isZero(0.0)) << p->name;

  auto actor = [&](Tape<double>& t) {
    ag::Rng masks(6);
    return ag::rl::droq_actor_loss(t, n.actor, n.q1, n.q2, n.obs, n.noise, masks, options(0.99, 0.2));
  };
  const auto ra = ag::gradcheck(actor, n.actor.parameters());
  EXPECT_TRUE(ra.ok) << ra.report;
  for (Parameter<double>* p : online) p->zero_grad();
  Tape<double> t;
  t.backward(actor(t));
  for (Parameter<double>* p : online) EXPECT_TRUE(p->grad.isZero(0.0)) << p->name;

  // Dropout is on in training mode: other masks, another loss; evaluation mode draws nothing.
  Tape<double> t1, t2;
  ag::Rng m1(5), m2(7);
  EXPECT_NE(ag::rl::droq_critic_loss(t1, n.actor, n.critics(), n.batch(), n.next_noise, m1, options(0.99, 0.2)).item(),
            ag::rl::droq_critic_loss(t2, n.actor, n.critics(), n.batch(), n.next_noise, m2, options(0.99, 0.2)).item());
  ag::Rng untouched(9);
  const ag::Rng before = untouched;
  Tape<double> te;
  (void)n.q1.forward(te, te.constant(hcat(n.obs, n.action)), Mode::eval, untouched);
  EXPECT_TRUE(untouched == before);
}

TEST(DroqAgent, SameSeedGivesBitwiseIdenticalTraining) {
  auto run = [](std::uint64_t seed) {
    ag::rl::DroqConfig c = ag::rl::DroqConfig::paper();
    c.hidden = {16, 16};
    c.updates_per_step = 3;
    c.policy_delay = 3;
    c.warmup = 100;
    c.batch_size = 16;
    c.replay_capacity = 1000;
    ag::rl::DroqAgent agent(c, ag::test::drone_observations(), ag::test::continuous_actions(), seed);
    ag::test::DroneGym env = ag::test::drone_for(agent, {}, seed);
    agent.train(env, 300, {});
    return agent.q1().parameters().back()->value;
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

}  // namespace
