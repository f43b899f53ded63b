// DQN learns to fly to the goal in the open arena (n_obstacles = 0).
//
// Config: the paper's network, replay, batch, warm-up, target interval, gamma
// and lr, with three non-paper choices (the paper's MSE without clipping
// oscillated without reaching 10% success in 40,000 steps on seeds 1-3):
// Huber loss (delta 1), gradient-norm clip 10, and epsilon decaying linearly
// over the first 30% of the 30,000-step budget.
//
// Criterion: deterministic evaluation on DroneEnv(config, seed + 9999), 20
// consecutive resets, every 5,000 steps; a seed passes when any evaluation
// within the budget reaches 50% success. At least 2 of 3 seeds must pass.
// Measured (best evaluation, step): seed 1: 80% (25,000); seed 2: 60% (25,000);
// seed 3: 80% (20,000). The binary stops each seed at its first pass and
// used 16 s of CPU (74 s wall on the loaded shared machine).
#include <rl/dqn.hpp>
#include <support/learning.hpp>

#include <gtest/gtest.h>

#include <algorithm>

namespace {

TEST(LearnDqn, ReachesHalfSuccessInTheOpenArenaWithin30kSteps) {
  constexpr long kBudget = 30'000, kEvalEvery = 5'000;
  constexpr int kEvalEpisodes = 20;
  constexpr double kTarget = 0.5;
  ag::env::EnvConfig arena;
  arena.n_obstacles = 0;

  int passed = 0;
  for (const std::uint64_t seed : {1ull, 2ull, 3ull}) {
    ag::rl::DqnConfig c = ag::rl::DqnConfig::paper();
    c.loss = ag::rl::TdLossKind::huber;
    c.grad_clip_norm = 10;
    c.epsilon_schedule = ag::rl::EpsilonSchedule::linear;
    c.total_steps = kBudget;
    c.exploration_fraction = 0.3;
    ag::rl::DqnAgent agent(c, seed);
    const auto outcome =
        ag::test::train_until_success("dqn", agent, arena, seed, kBudget, kEvalEvery, kEvalEpisodes, kTarget);
    if (outcome.best_success >= kTarget) ++passed;
  }
  EXPECT_GE(passed, 2);
}

}  // namespace
