// Checkpoint state of the agents: an agent restored from a saved state (into
// a fresh agent of the same config and seed, with its environment) trains on
// exactly as the original does — for each of SAC (also with held actions and
// n-step returns in assembly), SAC-Lag and PPO-Lag (the cost critic, the
// buffer's or rollout's costs and the multiplier), PPO, DQN, TD3, REDQ, DroQ
// and CrossQ (its batch norms' running statistics), saved
// mid-episode, with a partly filled buffer or rollout. A state from a network
// of another shape is refused naming the entry. And the non-finite guard.
#include <aerograd/rl/agent_state.hpp>
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include <gtest/gtest.h>
#include <support/drone.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>

namespace {
using namespace ag;
using namespace ag::rl;

// Small networks and buffers: the test is about state, not learning.
std::unique_ptr<Agent> make(const std::string& algo, int width) {
  const std::vector<int> hidden = {width, width};
  // SAC and TD3 name these fields alike.
  auto off_policy = [&](auto c) {
    c.hidden = hidden;
    c.replay_capacity = 700;  // wraps within the test
    c.warmup = 200;
    c.batch_size = 16;
    return c;
  };
  if (algo == "sac") return std::make_unique<SacAgent>(off_policy(SacConfig::paper()), test::drone_observations(), test::continuous_actions(), 11);
  if (algo == "sac_assembly") {  // a hold of 5 steps and 3-step returns: transitions in assembly
    SacConfig c = off_policy(SacConfig::tuned());
    c.n_step = 3;
    return std::make_unique<SacAgent>(c, test::drone_observations(), test::continuous_actions(), 11);
  }
  if (algo == "sac_lag") {  // SAC-Lag with transitions in assembly and a multiplier updated every 150 steps
    SacConfig c = off_policy(SacConfig::tuned_lag());
    c.n_step = 3;
    c.lagrange_period = 150;
    c.lagrange_kp = 0.5;
    c.lagrange_kd = 0.5;
    c.lagrange_init = 1;  // so that a period without a crash moves it too
    c.lagrange_warmup = 300;
    return std::make_unique<SacAgent>(c, test::drone_observations(), test::continuous_actions(), 11);
  }
  if (algo == "crossq") {  // the batch norms' running statistics are state too
    CrossQConfig c = off_policy(CrossQConfig::tuned());
    c.critic_hidden = hidden;
    c.warmup = 50;  // ~150 updates before the save: the running statistics have moved
    return std::make_unique<CrossQAgent>(c, test::drone_observations(), test::continuous_actions(), 11);
  }
  if (algo == "redq") {  // 3 critics, 3 updates per decision
    RedqConfig c = off_policy(RedqConfig::paper());
    c.ensemble_size = 3;
    c.updates_per_step = 3;
    c.policy_delay = 3;
    return std::make_unique<RedqAgent>(c, test::drone_observations(), test::continuous_actions(), 11);
  }
  if (algo == "droq") {  // dropout masks from the agent's stream
    DroqConfig c = off_policy(DroqConfig::paper());
    c.updates_per_step = 3;
    c.policy_delay = 3;
    c.dropout = 0.1;
    return std::make_unique<DroqAgent>(c, test::drone_observations(), test::continuous_actions(), 11);
  }
  if (algo == "td3") return std::make_unique<Td3Agent>(off_policy(Td3Config::paper()), test::drone_observations(), test::continuous_actions(), 11);
  if (algo == "dqn" || algo == "dqn_assembly") {
    DqnConfig c = DqnConfig::paper();
    c.hidden = hidden;
    c.replay_capacity = 700;
    c.warmup = 200;
    c.batch_size = 16;
    if (algo == "dqn_assembly") {  // a hold of 5 steps, 3-step returns, the dueling head, the goal scale
      c.action_repeat = 5;
      c.n_step = 3;
      c.dueling = true;
      c.double_dqn = true;
      c.obs_scale = test::goal_scaled(5.0);
    }
    return std::make_unique<DqnAgent>(c, test::drone_observations(), test::discrete_actions(), 11);
  }
  PpoConfig c = algo == "ppo_lag" ? PpoConfig::tuned_lag() : PpoConfig::paper();
  c.hidden = hidden;
  c.n_steps = 256;
  c.minibatch_size = 32;
  c.epochs = 2;
  c.lagrange_period = 150;
  c.lagrange_kp = 0.5;
  c.lagrange_init = 1;
  c.lagrange_warmup = 100;
  return std::make_unique<PpoAgent>(c, test::drone_observations(), test::continuous_actions(), 11);
}

// The agent's state through the visitor; the environment's beside it as
// DroneEnv keeps it (a run's checkpoint visits it too: apps/run.cpp).
struct Saved {
  nn::StateDict agent{"test-state"};
  env::DroneEnv::State env;
};

Saved save(Agent& agent, test::DroneGym& env) {
  Saved s;
  StateVisitor v(s.agent, /*restoring=*/false);
  agent.visit_state(v);
  s.env = env.drone().state();
  return s;
}

void restore(Saved& s, Agent& agent, test::DroneGym& env) {
  StateVisitor v(s.agent, /*restoring=*/true);
  agent.visit_state(v);
  env.drone().set_state(s.env);
}

class AgentState : public ::testing::TestWithParam<std::string> {};

TEST_P(AgentState, RestoredAgentContinuesBitForBit) {
  const std::string algo = GetParam();
  env::EnvConfig ec;
  auto original = make(algo, 16);
  test::DroneGym env = test::drone_for(*original, ec, 5);
  // 1,003 steps: mid-episode, past warm-up, buffer wrapped, PPO mid-rollout.
  original->train(env, 1'003, {});
  Saved saved = save(*original, env);
  if (algo == "crossq") {
    EXPECT_FALSE(dynamic_cast<CrossQAgent&>(*original).q1().buffers().front()->value.isZero(0.0))
        << "the running statistics should have moved before the save";
  }

  auto restored = make(algo, 16);
  test::DroneGym restored_env = test::drone_for(*restored, ec, 5);
  restore(saved, *restored, restored_env);
  EXPECT_EQ(restored->steps_done(), 1'003);

  std::vector<EpisodeRecord> a, b;
  original->train(env, 600, {[&](const EpisodeRecord& e) { a.push_back(e); }});
  restored->train(restored_env, 600, {[&](const EpisodeRecord& e) { b.push_back(e); }});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].end_step, b[i].end_step);
    EXPECT_EQ(a[i].return_, b[i].return_);  // exact: same arithmetic in the same order
  }
  const auto pa = original->parameters(), pb = restored->parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(pa[i]->value == pb[i]->value) << pa[i]->name;
    ASSERT_EQ(pa[i]->state.size(), pb[i]->state.size()) << pa[i]->name;
    for (std::size_t k = 0; k < pa[i]->state.size(); ++k) EXPECT_TRUE(pa[i]->state[k] == pb[i]->state[k]);
  }
  EXPECT_TRUE(env.drone().position() == restored_env.drone().position());
  EXPECT_EQ(env.drone().steps(), restored_env.drone().steps());
  // The diagnostics, the Lagrangian agents' multiplier and cost estimate among them.
  const Diagnostics da = original->diagnostics(), db = restored->diagnostics();
  ASSERT_EQ(da.size(), db.size());
  for (std::size_t i = 0; i < da.size(); ++i) {
    EXPECT_EQ(da[i].name, db[i].name);
    EXPECT_TRUE(da[i].value == db[i].value || (std::isnan(da[i].value) && std::isnan(db[i].value))) << da[i].name;
  }
}

// The Lagrangian agents' multiplier moved from its initial 1 within the
// steps of the test above (their costs reached it), so its restoration was
// tested.
TEST(AgentState, LagrangianMultiplierIsUpdatedWithinTheStateTest) {
  env::EnvConfig ec;
  for (const std::string algo : {"sac_lag", "ppo_lag"}) {
    auto agent = make(algo, 16);
    test::DroneGym env = test::drone_for(*agent, ec, 5);
    agent->train(env, 1'003, {});
    const Diagnostics d = agent->diagnostics();
    const auto lambda = std::find_if(d.begin(), d.end(), [](const Diagnostic& x) { return x.name == "lagrange_multiplier"; });
    ASSERT_NE(lambda, d.end()) << algo;
    EXPECT_NE(lambda->value, 1.0) << algo;
  }
}

TEST_P(AgentState, StateOfAnotherNetworkShapeIsRefusedNamingTheEntry) {
  const std::string algo = GetParam();
  env::EnvConfig ec;
  auto small = make(algo, 8);
  test::DroneGym env = test::drone_for(*small, ec, 5);
  small->train(env, 50, {});
  Saved saved = save(*small, env);
  auto wide = make(algo, 16);
  test::DroneGym other = test::drone_for(*wide, ec, 5);
  try {
    restore(saved, *wide, other);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("test-state: entry '"), std::string::npos) << m;
    EXPECT_NE(m.find("expected F32 16x"), std::string::npos) << m;
  }
}

INSTANTIATE_TEST_SUITE_P(Agents, AgentState, ::testing::Values("sac", "sac_assembly", "sac_lag", "ppo", "ppo_lag", "dqn", "dqn_assembly", "td3", "crossq", "redq", "droq"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

TEST(EnvState, RoundTripContinuesTheEpisodeAndTheStreams) {
  env::EnvConfig ec;
  ec.wind_sigma = 0.3;  // the step stream matters
  ec.sensor_noise = 0.05;
  env::DroneEnv a(ec, 9);
  a.reset();
  for (int i = 0; i < 30; ++i) a.step(env::Vec3(0.5, -0.2, 0.1));
  env::DroneEnv b(ec, 1234);
  b.set_state(a.state());
  for (int i = 0; i < 30 && !a.episode_over(); ++i) {
    const auto ra = a.step(env::Vec3(0.3, 0.3, -0.1));
    const auto rb = b.step(env::Vec3(0.3, 0.3, -0.1));
    EXPECT_TRUE(ra.obs == rb.obs);
    EXPECT_EQ(ra.reward, rb.reward);
  }
  if (a.episode_over()) {
    a.reset();
    b.reset();
  }
  EXPECT_TRUE(a.layout().goal == b.layout().goal) << "the layout stream continued identically";
}

TEST(EnvState, ImpossibleStateIsRefusedAndLeavesTheEnvironmentUnchanged) {
  env::EnvConfig ec;
  env::DroneEnv e(ec, 3);
  e.reset();
  const env::Vec3 before = e.position();
  env::DroneEnv::State s = e.state();
  s.battery = 150;
  EXPECT_THROW(e.set_state(s), std::invalid_argument);
  s = e.state();
  s.steps = ec.max_steps + 1;
  EXPECT_THROW(e.set_state(s), std::invalid_argument);
  s = e.state();
  s.position.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(e.set_state(s), std::invalid_argument);
  EXPECT_TRUE(e.position() == before);
}

// ---------------------------------------------------------------- non-finite guard

TEST(NonFiniteGuard, NanParameterStopsTheNextUpdateNamingTheStepAndTheLoss) {
  DqnConfig c = DqnConfig::paper();
  c.hidden = {8, 8};
  c.warmup = 100;
  c.batch_size = 8;
  DqnAgent agent = ag::test::dqn_agent(c, 1);
  test::DroneGym env = test::discrete_drone(env::EnvConfig{}, 1);
  agent.train(env, 120, {});
  agent.parameters()[0]->value(0, 0) = std::numeric_limits<float>::quiet_NaN();
  const Mat<float> before = agent.parameters()[1]->value;
  try {
    agent.train(env, 1, {});
    FAIL() << "no error";
  } catch (const NonFiniteError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("step 121"), std::string::npos) << m;  // the 121st environment step's update
    EXPECT_NE(m.find("DQN TD loss"), std::string::npos) << m;
  }
  EXPECT_TRUE(agent.parameters()[1]->value == before) << "no optimiser step with a non-finite loss";
}

TEST(NonFiniteGuard, ParameterCheckNamesTheTensorAndWhetherValueOrGradient) {
  Parameter<float> w("actor.1.weight", Mat<float>::Ones(2, 2));
  Parameter<float> b("actor.1.bias", Mat<float>::Ones(1, 2));
  EXPECT_NO_THROW(require_finite_parameters({&w, &b}, 7));
  b.grad(0, 1) = std::numeric_limits<float>::infinity();
  try {
    require_finite_parameters({&w, &b}, 7);
    FAIL() << "no error";
  } catch (const NonFiniteError& e) {
    EXPECT_STREQ(e.what(), "step 7: gradient of actor.1.bias holds NaN or infinity");
  }
  w.value(1, 0) = std::numeric_limits<float>::quiet_NaN();
  try {
    require_finite_parameters({&w, &b}, 8);
    FAIL() << "no error";
  } catch (const NonFiniteError& e) {
    EXPECT_STREQ(e.what(), "step 8: parameter actor.1.weight holds NaN or infinity");
  }
}

}  // namespace
