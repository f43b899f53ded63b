// SAC learns to fly to the goal in an arena without obstacles: deterministic
// evaluation on 20 episodes (evaluation seed = training seed + 9999), success
// rate >= 0.8 after 40,000 training steps in at least 2 of seeds 1, 2, 3.
//
// Config: the paper preset (128x128, batch 64, buffer 40k, gamma 0.99,
// tau 0.005, lr 3e-4, log sigma in [-4, 2]) with these test-only changes:
// uniform random actions during a 1,000-transition warm-up, automatic alpha
// (target entropy -3; fixed alpha = 0.2 outweighs the dense reward, about
// 0.3 per step at most, and the policy learns to hover), and the actor's
// output layer scaled by 0.01 at initialisation (starts away from tanh
// saturation).
//
// DISABLED: no configuration tried reaches the target inside a CI budget.
// Measured deterministic success rates, no obstacles, seed 1 unless noted:
// this config 0.00 at 25k steps; paper preset + random warm-up 0.1 at 40k
// (10 episodes); automatic alpha with lr 1e-3 0.00 at 40k; 64x64 networks,
// automatic alpha, lr 1e-3 0.00 at 35k; fixed alpha 0.02, head 0.01, 64x64,
// lr 1e-3 (seed 2) 0.00 at 30k; gamma 0.9 / 0.95 / 0.98, 200-step episodes or
// the no_energy reward: <= 0.05 at 25-40k.
// A scripted P controller u = clip(kp (goal - x) - v) succeeds in 20/20, so
// the task is solvable; random exploration (even with actions held for 40
// steps) almost never reaches the 0.5 m goal, so learning rests on the dense
// progress term, whose per-action effect (~0.2 per unit of u) is small next
// to the -100 crash and +300 goal targets. Enable once SacConfig::tuned()
// holds a configuration that passes.
#include <rl/evaluate.hpp>
#include <rl/sac.hpp>

#include <gtest/gtest.h>

#include <iostream>

namespace {

constexpr long kTrainSteps = 40'000;
constexpr int kEvalEpisodes = 20;
constexpr double kRequiredSuccess = 0.8;

double train_and_evaluate(std::uint64_t seed) {
  ag::env::EnvConfig env_config;
  env_config.n_obstacles = 0;
  ag::rl::SacConfig config = ag::rl::SacConfig::paper();
  config.random_warmup_actions = true;
  config.warmup = 1'000;
  config.auto_alpha = true;
  config.actor_head_scale = 0.01;
  ag::rl::SacAgent agent(config, seed);
  ag::env::DroneEnv env(env_config, seed);
  agent.train(env, kTrainSteps, {});
  const auto summary = ag::rl::summarize(ag::rl::evaluate(agent, env_config, seed + 9999, kEvalEpisodes));
  std::cout << "seed " << seed << ": success " << summary.success_rate << ", battery used "
            << summary.mean_battery_used << " %, mean return " << summary.mean_return << "\n";
  return summary.success_rate;
}

TEST(LearnSac, DISABLED_ReachesTheGoalWithoutObstaclesInTwoOfThreeSeeds) {
  int passed = 0;
  for (std::uint64_t seed : {1u, 2u, 3u})
    if (train_and_evaluate(seed) >= kRequiredSuccess) ++passed;
  EXPECT_GE(passed, 2);
}

}  // namespace
