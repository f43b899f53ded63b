// The TD3 losses in double (gradients against finite differences, values
// against formulas evaluated with plain Eigen, truncation by hand) and the
// float agent's delayed updates, determinism and allocation-free steady state.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/rl/replay_buffer.hpp>
#include <aerograd/rl/td3.hpp>

#include <gtest/gtest.h>
#include <support/squashed_gaussian.hpp>
#include <support/drone.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <set>

#include <support/malloc_counter.hpp>

namespace {
using ag::Mat;
using ag::test::hcat;
using ag::test::infer;
using ag::Parameter;
using ag::Tape;
using ag::nn::Activation;
using ag::nn::MLP;

constexpr int kObs = 4, kAct = 2, kBatch = 5;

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

struct Nets {
  ag::Rng rng{77};
  MLP<double> actor{{kObs, 8, 8, kAct}, Activation::relu, Activation::tanh, "actor", rng};
  MLP<double> actor_t{{kObs, 8, 8, kAct}, Activation::relu, Activation::tanh, "actor_t", rng};
  MLP<double> q1{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q1", rng};
  MLP<double> q2{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q2", rng};
  MLP<double> q1t{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q1t", rng};
  MLP<double> q2t{{kObs + kAct, 8, 8, 1}, Activation::relu, Activation::none, "q2t", rng};
  Mat<double> obs = randn(rng, kBatch, kObs);
  Mat<double> next_obs = randn(rng, kBatch, kObs);
  Mat<double> action = randn(rng, kBatch, kAct).array().tanh().matrix();
  Mat<double> reward = randn(rng, kBatch, 1);
  Mat<double> terminated = (Mat<double>(kBatch, 1) << 1, 0, 0, 1, 0).finished();
  Mat<double> smoothing = (0.2 * randn(rng, kBatch, kAct)).cwiseMax(-0.5).cwiseMin(0.5);

  ag::rl::TwinCritics<double> critics() { return {q1, q2, q1t, q2t}; }
  ag::rl::TransitionBatch<double> batch() const { return {obs, action, reward, next_obs, terminated}; }
};

TEST(Td3Losses, CriticLossGradcheckAndNoGradientToTargets) {
  Nets n;
  auto f = [&](Tape<double>& t) {
    return ag::rl::td3_critic_loss(t, n.actor_t, n.critics(), n.batch(), n.smoothing, {0.99});
  };
  std::vector<Parameter<double>*> critics = n.q1.parameters();
  for (Parameter<double>* p : n.q2.parameters()) critics.push_back(p);
  const auto r = ag::gradcheck(f, critics);
  EXPECT_TRUE(r.ok) << r.report;
  for (MLP<double>* net : {&n.actor_t, &n.q1t, &n.q2t}) zero_grads(*net);
  Tape<double> t;
  t.backward(f(t));
  EXPECT_TRUE(all_grads_zero(n.actor_t));
  EXPECT_TRUE(all_grads_zero(n.q1t));
  EXPECT_TRUE(all_grads_zero(n.q2t));
}

TEST(Td3Losses, CriticLossValueMatchesTheFormula) {
  Nets n;
  const double gamma = 0.99;
  const Mat<double> a2 = (infer(n.actor_t, n.next_obs) + n.smoothing).cwiseMax(-1.0).cwiseMin(1.0);
  const Mat<double> s2a2 = hcat(n.next_obs, a2);
  const Mat<double> q_next = infer(n.q1t, s2a2).cwiseMin(infer(n.q2t, s2a2));
  const Mat<double> y = n.reward.array() + gamma * (1 - n.terminated.array()) * q_next.array();
  const Mat<double> sa = hcat(n.obs, n.action);
  const double expected = (infer(n.q1, sa) - y).squaredNorm() / kBatch + (infer(n.q2, sa) - y).squaredNorm() / kBatch;
  Tape<double> t;
  const auto loss = ag::rl::td3_critic_loss(t, n.actor_t, n.critics(), n.batch(), n.smoothing, {gamma});
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
}

// The Huber variant: per element 0.5 e^2 for |e| <= delta, delta (|e| - delta / 2)
// beyond, averaged, summed over the two critics; delta = the median |e| of Q1
// so both branches occur.
TEST(Td3Losses, HuberCriticLossValueMatchesTheFormula) {
  Nets n;
  const double gamma = 0.99;
  const Mat<double> a2 = (infer(n.actor_t, n.next_obs) + n.smoothing).cwiseMax(-1.0).cwiseMin(1.0);
  const Mat<double> s2a2 = hcat(n.next_obs, a2);
  const Mat<double> q_next = infer(n.q1t, s2a2).cwiseMin(infer(n.q2t, s2a2));
  const Mat<double> y = n.reward.array() + gamma * (1 - n.terminated.array()) * q_next.array();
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
  const auto loss = ag::rl::td3_critic_loss(t, n.actor_t, n.critics(), n.batch(), n.smoothing, {gamma, delta});
  EXPECT_NEAR(loss.item(), expected, 1e-9 * (1 + std::abs(expected)));
  auto f = [&](Tape<double>& tape) {
    return ag::rl::td3_critic_loss(tape, n.actor_t, n.critics(), n.batch(), n.smoothing, {gamma, delta});
  };
  std::vector<Parameter<double>*> critics = n.q1.parameters();
  for (Parameter<double>* p : n.q2.parameters()) critics.push_back(p);
  const auto r = ag::gradcheck(f, critics);
  EXPECT_TRUE(r.ok) << r.report;
}

TEST(Td3Losses, ActorLossGradcheckThroughFrozenCritic) {
  Nets n;
  auto f = [&](Tape<double>& t) { return ag::rl::td3_actor_loss(t, n.actor, n.q1, n.obs); };
  const auto r = ag::gradcheck(f, n.actor.parameters());
  EXPECT_TRUE(r.ok) << r.report;
  zero_grads(n.q1);
  zero_grads(n.actor);
  Tape<double> t;
  const auto loss = f(t);
  // -mean Q1(s, mu(s)) evaluated here.
  EXPECT_NEAR(loss.item(), -infer(n.q1, hcat(n.obs, infer(n.actor, n.obs))).mean(), 1e-12);
  t.backward(loss);
  EXPECT_TRUE(all_grads_zero(n.q1));
  EXPECT_FALSE(all_grads_zero(n.actor));
}

void make_constant(MLP<double>& net, const Mat<double>& output_bias) {
  for (Parameter<double>* p : net.parameters()) {
    p->value.setZero();
    ++p->version;
  }
  net.layer(net.num_layers() - 1).bias.value = output_bias;
}

TEST(Td3Losses, TargetBootstrapsThroughTruncationAndStopsAtTerminal) {
  Nets n;
  make_constant(n.actor_t, Mat<double>::Zero(1, kAct));
  make_constant(n.q1t, Mat<double>::Constant(1, 1, 4.0));
  make_constant(n.q2t, Mat<double>::Constant(1, 1, 2.5));
  // y = 2 + 0.9 min(4, 2.5) = 4.25 unless terminal (then 2).
  ag::rl::ReplayBuffer rb(3, kObs, kAct);
  const Eigen::VectorXd s = Eigen::VectorXd::Constant(kObs, -0.2), a = Eigen::VectorXd::Zero(kAct);
  rb.add(s, a, 2.0, s, /*terminated=*/false, /*truncated=*/true);
  rb.add(s, a, 2.0, s, /*terminated=*/true, /*truncated=*/false);
  rb.add(s, a, 2.0, s, /*terminated=*/false, /*truncated=*/false);
  ag::Rng rng(9);
  ag::rl::Batch b = rb.make_batch(32);
  rb.sample(32, rng, b);
  Tape<double> t;
  const Mat<double> obs = b.obs.cast<double>(), action = b.action.cast<double>(), reward = b.reward.cast<double>(),
                    next_obs = b.next_obs.cast<double>(), terminated = b.terminated.cast<double>();
  const auto y = ag::rl::td3_td_target<double>(t, n.actor_t, n.critics(), {obs, action, reward, next_obs, terminated},
                                               Mat<double>::Constant(32, kAct, 0.3), {0.9});
  std::set<int> seen;
  for (Eigen::Index r = 0; r < 32; ++r) {
    const int slot = b.slot[static_cast<std::size_t>(r)];
    seen.insert(slot);
    EXPECT_NEAR(y.value()(r, 0), slot == 1 ? 2.0 : 4.25, 1e-12) << "slot " << slot;
  }
  EXPECT_EQ(seen.size(), 3u);
}

// ---- the float agent

ag::rl::Td3Config small_config() {
  ag::rl::Td3Config c = ag::rl::Td3Config::paper();
  c.hidden = {32, 32};
  c.warmup = 100;
  c.replay_capacity = 1000;
  return c;
}

void fill_buffer(ag::rl::Td3Agent& agent, int n) {
  ag::Rng rng(31);
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 16, 1> s, s2;
    for (int i = 0; i < 16; ++i) {
      s(i) = rng.uniform(-1, 1);
      s2(i) = rng.uniform(-1, 1);
    }
    const Eigen::Vector3d a(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    agent.buffer().add(s, a, rng.normal(), s2, k % 13 == 0, k % 17 == 0);
  }
}

std::vector<Mat<float>> snapshot(const std::vector<ag::Parameter<float>*>& ps) {
  std::vector<Mat<float>> out;
  for (const auto* p : ps) out.push_back(p->value);
  return out;
}

TEST(Td3Agent, ActorAndTargetsStepOnlyEveryPolicyDelayUpdates) {
  ag::rl::Td3Agent agent = ag::test::td3_agent(small_config(), 1);
  fill_buffer(agent, 200);
  // parameters() order: actor, actor target, critics, critic targets.
  const auto p0 = snapshot(agent.parameters());
  agent.update();  // critic only
  const auto p1 = snapshot(agent.parameters());
  agent.update();  // critic, actor, targets
  const auto p2 = snapshot(agent.parameters());
  const std::size_t actor_n = agent.actor().parameters().size();
  for (std::size_t i = 0; i < 2 * actor_n; ++i) {
    EXPECT_EQ(p0[i], p1[i]) << "actor/target moved on a critic-only update, tensor " << i;
    EXPECT_NE(p1[i], p2[i]) << "actor/target did not move on the delayed update, tensor " << i;
  }
  const std::size_t critic_begin = 2 * actor_n, target_begin = critic_begin + 2 * actor_n;
  EXPECT_NE(p0[critic_begin], p1[critic_begin]);  // the critic steps every update
  EXPECT_EQ(p0[target_begin], p1[target_begin]);  // critic targets wait for the delay
  EXPECT_NE(p1[target_begin], p2[target_begin]);
}

TEST(Td3Agent, SameSeedGivesBitwiseIdenticalTraining) {
  auto run = [](std::uint64_t seed) {
    ag::rl::Td3Agent agent = ag::test::td3_agent(small_config(), seed);
    ag::env::EnvConfig e;
    e.n_obstacles = 0;
    ag::test::DroneGym env = ag::test::drone(e, 3);
    agent.train(env, 250, {});
    EXPECT_EQ(agent.updates_done(), 151);
    return snapshot(agent.parameters());
  };
  const auto a = run(5), b = run(5), c = run(6);
  bool any_diff = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]) << i;
    any_diff = any_diff || a[i] != c[i];
  }
  EXPECT_TRUE(any_diff);
}

TEST(Td3Agent, ExplorationStaysInRangeAndDeterministicIsTheActorOutput) {
  ag::rl::Td3Agent agent = ag::test::td3_agent(small_config(), 2);
  ag::env::EnvConfig e;
  ag::env::DroneEnv env(e, 2);
  const auto obs = env.reset().obs;
  Mat<float> row = obs.cast<float>().transpose(), out;
  agent.actor().infer(row, out);
  const ag::env::Vec3 d = ag::test::drone_u(agent, obs);
  for (int j = 0; j < 3; ++j) EXPECT_FLOAT_EQ(static_cast<float>(d(j)), out(0, j));
  double spread = 0;
  for (int k = 0; k < 500; ++k) {
    const ag::env::Vec3 a = agent.act(obs);
    EXPECT_LE(a.cwiseAbs().maxCoeff(), 1.0);
    spread += (a - d).squaredNorm();
  }
  // Unclipped, E|a - mu|^2 = 3 sigma^2 = 0.03; clipping only shrinks it.
  EXPECT_GT(spread / 500, 0.0);
  EXPECT_LT(spread / 500, 0.04);
}

TEST(Td3Agent, SteadyStateUpdateAllocatesNothing) {
#if AG_COUNT_MALLOC
  ag::rl::Td3Agent agent = ag::test::td3_agent(ag::rl::Td3Config::paper(), 3);
  fill_buffer(agent, 300);
  for (int k = 0; k < 4; ++k) agent.update();
  const long before = ag::test::mallocs();
  for (int k = 0; k < 20; ++k) agent.update();
  EXPECT_EQ(ag::test::mallocs() - before, 0);
#else
  GTEST_SKIP() << "malloc is interposed by the sanitizer";
#endif
}

TEST(Td3Agent, BadConfigThrows) {
  ag::rl::Td3Config c = ag::rl::Td3Config::paper();
  c.policy_delay = 0;
  EXPECT_THROW(ag::test::td3_agent(c, 0), std::invalid_argument);
  c = ag::rl::Td3Config::paper();
  c.target_noise_clip = -1;
  EXPECT_THROW(ag::test::td3_agent(c, 0), std::invalid_argument);
}

// The transition-assembly fields: off in the paper preset, and a bad value
// is refused naming the field and the allowed range.
TEST(Td3Agent, AssemblyFieldsDefaultOffAndAreValidated) {
  const ag::rl::Td3Config p = ag::rl::Td3Config::paper();
  EXPECT_EQ(p.action_repeat, 1);
  EXPECT_EQ(p.n_step, 1);
  EXPECT_DOUBLE_EQ(p.critic_huber_delta, 0);
  auto message = [](ag::rl::Td3Config c) -> std::string {
    try {
      c.validate();
      ag::test::td3_agent(c, 0);  // the observation scale's size is the observation space's
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no error";
  };
  ag::rl::Td3Config c = p;
  c.action_repeat = 0;
  EXPECT_EQ(message(c), "Td3Config.action_repeat = 0: must be >= 1 (1 = a decision every step)");
  c = p;
  c.n_step = -2;
  EXPECT_EQ(message(c), "Td3Config.n_step = -2: must be >= 1 (1 = one-step targets)");
  c = p;
  c.critic_huber_delta = -0.5;
  EXPECT_EQ(message(c), "Td3Config.critic_huber_delta = -0.500000: must be >= 0 (0 = squared error) and finite");
  c.critic_huber_delta = std::numeric_limits<double>::infinity();
  EXPECT_NE(message(c).find("Td3Config.critic_huber_delta = inf"), std::string::npos) << message(c);
  c = p;
  EXPECT_TRUE(c.obs_scale.empty());
  c.obs_scale.assign(15, 1.0);
  EXPECT_EQ(message(c),
            "Td3Config.obs_scale = 15 values: must be empty or hold one factor per observation component (16)");
  c.obs_scale.assign(16, 1.0);
  EXPECT_EQ(message(c), "no error");
  c.obs_scale[3] = 0;
  EXPECT_EQ(message(c), "Td3Config.obs_scale[3] = 0.000000: must be > 0 and finite");
  c.obs_scale[3] = std::nan("");
  EXPECT_NE(message(c).find("Td3Config.obs_scale[3] = "), std::string::npos) << message(c);
}

// obs_scale multiplies what the networks see, and nothing else: an agent
// with power-of-two factors (exact in float) acts on obs as an unscaled twin
// (same seed) acts on obs * s, and after updates from a buffer of raw
// transitions it holds bitwise the twin's parameters when the twin's buffer
// holds the same transitions with obs and next_obs pre-multiplied by s.
TEST(Td3Agent, ObsScaleActsLikeScalingTheObservationsTheNetworksSee) {
  ag::rl::Td3Config scaled = small_config();
  scaled.actor_head_scale = 0.5;  // keep tanh out of saturation so the actions differ visibly
  ag::rl::Td3Config plain = scaled;
  Eigen::Matrix<double, 16, 1> s;
  for (int j = 0; j < 16; ++j) s(j) = std::ldexp(1.0, j % 5 - 2);  // 1/4 ... 4
  scaled.obs_scale.assign(s.data(), s.data() + 16);
  ag::rl::Td3Agent a = ag::test::td3_agent(scaled, 12), b = ag::test::td3_agent(plain, 12),
                   raw = ag::test::td3_agent(plain, 12);

  Eigen::Matrix<double, 16, 1> obs;
  for (int j = 0; j < 16; ++j) obs(j) = std::sin(1.0 + j);
  const Eigen::Matrix<double, 16, 1> obs_s = obs.cwiseProduct(s);
  EXPECT_EQ(ag::test::drone_u(a, obs), ag::test::drone_u(b, obs_s));
  EXPECT_GT((ag::test::drone_u(a, obs) - ag::test::drone_u(raw, obs)).cwiseAbs().maxCoeff(), 1e-4);

  ag::Rng rng(31);
  for (int k = 0; k < 200; ++k) {
    Eigen::Matrix<double, 16, 1> o, o2;
    for (int i = 0; i < 16; ++i) {
      o(i) = rng.uniform(-1, 1);
      o2(i) = rng.uniform(-1, 1);
    }
    const Eigen::Vector3d act(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double r = rng.normal();
    a.buffer().add(o, act, r, o2, k % 13 == 0, k % 17 == 0);
    raw.buffer().add(o, act, r, o2, k % 13 == 0, k % 17 == 0);
    b.buffer().add(o.cwiseProduct(s), act, r, o2.cwiseProduct(s), k % 13 == 0, k % 17 == 0);
  }
  for (int k = 0; k < 4; ++k) {
    a.update();
    b.update();
    raw.update();
  }
  const auto pa = snapshot(a.parameters()), pb = snapshot(b.parameters()), praw = snapshot(raw.parameters());
  bool any_diff = false;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i], pb[i]) << "tensor " << i;
    any_diff = any_diff || pa[i] != praw[i];
  }
  EXPECT_TRUE(any_diff) << "the scale changed nothing: the comparison above could not fail";
}
}  // namespace
