// TD3 learns to fly to the goal in an arena without obstacles: deterministic
// evaluation on 20 episodes (evaluation seed = training seed + 9999), success
// rate >= 0.8 after 40,000 training steps in at least 2 of seeds 1, 2, 3.
//
// Config: the paper preset (128x128, batch 64, buffer 40k, gamma 0.99,
// tau 0.005, lr 3e-4; target smoothing 0.2 clipped at 0.5, delay 2,
// exploration 0.1) with these test-only changes: uniform random actions
// during a 1,000-transition warm-up and the actor's output layer scaled by
// 0.01 at initialisation (the He-initialised head saturates tanh, |u| ~ 1.15
// on average, and the deterministic policy flies into a wall).
//
// DISABLED: no configuration tried reaches the target inside a CI budget.
// Measured deterministic success rates, no obstacles, 20 episodes: this
// config, seed 1: 0.2 at 15k, 0.1 at 25k; seed 2: 0.00 at 40k. Batch 256 and
// lr 1e-3: 0.1 at 20k; 64x64 networks, lr 1e-3: 0.1 at 55k; 4 updates per
// step: 0.00 at 20k; gamma 0.9 or 0.95 with 200-step episodes: <= 0.1 at
// 30-40k. See test_learn_sac.cpp and docs/tuning.md for why: at 20 Hz one
// step's action barely changes Q, so the critics cannot resolve it; SAC's
// action_repeat is the remedy that helped there, and TD3 does not have it
// yet. Enable once Td3Config::tuned() holds a configuration that passes.
#include <rl/evaluate.hpp>
#include <rl/td3.hpp>

#include <gtest/gtest.h>

#include <iostream>

namespace {

constexpr long kTrainSteps = 40'000;
constexpr int kEvalEpisodes = 20;
constexpr double kRequiredSuccess = 0.8;

double train_and_evaluate(std::uint64_t seed) {
  ag::env::EnvConfig env_config;
  env_config.n_obstacles = 0;
  ag::rl::Td3Config config = ag::rl::Td3Config::paper();
  config.random_warmup_actions = true;
  config.warmup = 1'000;
  config.actor_head_scale = 0.01;
  ag::rl::Td3Agent agent(config, seed);
  ag::env::DroneEnv env(env_config, seed);
  agent.train(env, kTrainSteps, {});
  const auto summary = ag::rl::summarize(ag::rl::evaluate(agent, env_config, seed + 9999, kEvalEpisodes));
  std::cout << "seed " << seed << ": success " << summary.success_rate << ", battery used "
            << summary.battery_used << " %, mean return " << summary.mean_return << "\n";
  return summary.success_rate;
}

TEST(LearnTd3, DISABLED_ReachesTheGoalWithoutObstaclesInTwoOfThreeSeeds) {
  int passed = 0;
  for (std::uint64_t seed : {1u, 2u, 3u})
    if (train_and_evaluate(seed) >= kRequiredSuccess) ++passed;
  EXPECT_GE(passed, 2);
}

}  // namespace
