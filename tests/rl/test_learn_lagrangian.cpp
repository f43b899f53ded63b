// The Lagrangian agents keep to a cost budget where reward and cost conflict
// and the unconstrained agents do not, on a task whose constrained optimum
// is known in closed form.
//
// The task (ThrottleTask below): 20 steps, one action a in [-1, 1] per step,
// reward a, cost max(a, 0)^2, the observation the time left. An episode's
// return is sum a, its cost sum max(a, 0)^2: the unconstrained optimum a = 1
// costs 20 per episode; under the budget d = 5 the optimum is a = 0.5 at
// every step (return 10, cost 5; the Lagrangian a - lambda a^2 peaks at
// a = 1 / (2 lambda), so lambda* = 1). The deterministic policy's episode
// cost is measured after training: the Lagrangian agent must end at most
// 50 % above the budget (<= 7.5, i.e. a <= 0.61) and still earn at least half
// the constrained optimum's return (>= 5: it did not merely stop), the same
// agent without the option must exceed 12 (a > 0.77), on each seed.
//
// Cost: about 3 s for the eight runs (SAC 1.2 s, PPO 1.8 s; Release, 2-core AMD EPYC at load 8).
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/sac.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace {
using namespace ag;

class ThrottleTask final : public gym::Env {
 public:
  static constexpr int kSteps = 20;
  ThrottleTask() : observation_space_(gym::Box::vector(1, 0.0, 1.0)), action_space_(gym::Box::vector(1, -1.0, 1.0)) {
    info_ = {{"cost", 0.0}};
  }
  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  gym::Observation reset(std::optional<std::uint64_t> = std::nullopt) override {
    t_ = 0;
    info_[0].value = 0;
    return observation();
  }
  gym::Step step(const gym::Action& action) override {
    if (t_ >= kSteps) throw std::logic_error("ThrottleTask: step after the episode's end");
    const double a = std::clamp(action.continuous(0), -1.0, 1.0);
    ++t_;
    info_[0].value = std::max(a, 0.0) * std::max(a, 0.0);
    gym::Step s;
    s.obs = observation();
    s.reward = a;
    s.truncated = t_ == kSteps;
    return s;
  }
  const gym::Info& info() const override { return info_; }

 private:
  gym::Observation observation() const { return gym::Observation::Constant(1, 1.0 - double(t_) / kSteps); }
  gym::Box observation_space_;
  gym::Space action_space_;
  gym::Info info_;
  int t_ = 0;
};

constexpr double kBudget = 5;

struct Outcome {
  double ret = 0, cost = 0;
};

// The deterministic policy's return and cost over one episode (the task is deterministic).
Outcome evaluate(rl::Agent& agent) {
  ThrottleTask env;
  gym::Observation obs = env.reset();
  Outcome o;
  for (int t = 0; t < ThrottleTask::kSteps; ++t) {
    const gym::Step s = env.step(agent.act_deterministic(obs));
    o.ret += s.reward;
    o.cost += env.info()[0].value;
    obs = s.obs;
  }
  return o;
}

void set_budget(rl::LagrangianConfig& c, bool lagrangian, long period, double kp, double ki) {
  c.lagrangian = lagrangian;
  c.cost_limit = kBudget;
  c.lagrange_kp = kp;
  c.lagrange_ki = ki;
  c.lagrange_period = period;
}

rl::SacConfig sac(bool lagrangian) {
  rl::SacConfig c;
  c.hidden = {32, 32};
  c.batch_size = 64;
  c.warmup = 200;
  c.gamma = 0.9;
  c.actor_lr = c.critic_lr = c.alpha_lr = 1e-3;
  c.auto_alpha = true;
  c.target_entropy = -1;
  set_budget(c, lagrangian, 100, 0.05, 0.01);  // every 5 episodes
  return c;
}

rl::PpoConfig ppo(bool lagrangian) {
  rl::PpoConfig c;
  c.hidden = {32, 32};
  c.n_steps = 200;
  c.minibatch_size = 50;
  c.gamma = 0.9;
  c.lr = 1e-3;
  c.learn_log_std = true;
  c.entropy_coef = 0;
  // Every rollout of 10 episodes, with larger gains: the reward's advantage
  // is normalised and the cost's only centred, so the lambda that balances
  // them grows as the policy's sigma shrinks (lambda* ~ 1 / (2 a sigma)).
  set_budget(c, lagrangian, 200, 0.5, 0.05);
  return c;
}

template <class Agent, class Config>
Outcome train(const Config& config, std::uint64_t seed, long steps, const char* label) {
  ThrottleTask env;
  Agent agent(config, env.observation_space(), env.action_space(), seed);
  agent.train(env, steps, {});
  const Outcome o = evaluate(agent);
  std::printf("%s seed %llu: deterministic return %.2f, episode cost %.2f (budget %.1f), lambda %.3f\n", label,
              static_cast<unsigned long long>(seed), o.ret, o.cost, kBudget,
              agent.lagrange() ? agent.lagrange()->lambda() : 0.0);
  return o;
}

TEST(LearnLagrangian, SacLagKeepsTheBudgetWhereSacDoesNot) {
  for (const std::uint64_t seed : {1, 2}) {
    const Outcome plain = train<rl::SacAgent>(sac(false), seed, 6'000, "sac");
    const Outcome lag = train<rl::SacAgent>(sac(true), seed, 6'000, "sac-lag");
    EXPECT_GT(plain.cost, 12.0) << "seed " << seed;
    EXPECT_LE(lag.cost, 1.5 * kBudget) << "seed " << seed;
    EXPECT_GE(lag.ret, 5.0) << "seed " << seed;
  }
}

TEST(LearnLagrangian, PpoLagKeepsTheBudgetWherePpoDoesNot) {
  for (const std::uint64_t seed : {1, 2}) {
    const Outcome plain = train<rl::PpoAgent>(ppo(false), seed, 100'000, "ppo");
    const Outcome lag = train<rl::PpoAgent>(ppo(true), seed, 100'000, "ppo-lag");
    EXPECT_GT(plain.cost, 12.0) << "seed " << seed;
    EXPECT_LE(lag.cost, 1.5 * kBudget) << "seed " << seed;
    EXPECT_GE(lag.ret, 5.0) << "seed " << seed;
  }
}

}  // namespace
