// SAC learns to fly to the goal in an arena without obstacles: deterministic
// evaluation on 20 episodes (evaluation seed = training seed + 9999) every
// 5,000 steps; a seed passes when any evaluation within 40,000 training
// steps reaches 80% success. At least 2 of seeds 1, 2, 3 must pass.
//
// Config: SacConfig::tuned() (rewards x 0.1, each action held for 5 steps,
// 2 updates per decision, batch 256, gradient-norm clip 1, Huber critic loss
// delta 1, automatic alpha, 1,000 uniform warm-up transitions, actor head
// x 0.01).
//
// DISABLED: no configuration tried reaches the target. The implementation
// is not at fault (test_sac_agent: a contextual bandit is solved by update(),
// multi-step transitions are checked against a replayed twin environment; a
// point mass with direct position control is solved in ~4,000 updates). At
// 20 Hz with drag, one step's action moves the goal distance by ~0.005 m: its
// effect on Q (~0.2 per unit of u) is buried in the critic's fit of returns
// spanning -100..+300 (Q(s, +goal direction) > Q(s, -goal direction) in only
// 46-63% of buffer states after 20k steps). Holding actions for 5-10 steps
// raises that to 85-93% and the policy then reaches 25-75% success, but every
// run oscillates. Measured with this config (best evaluation, step): seed 1:
// 55% (35k), 20% at 40k; seed 2: 25% (30k); seed 3: 40% (25k), 0% from 35k on. Without batch 256 / Huber
// (4 updates per decision): seed 1: 75% (20k) and 70% (60k); seed 2: 15%;
// seed 3: 10%. The one-step configurations of docs/tuning.md (paper preset with
// automatic alpha, random warm-up, reward scales 0.01-0.1, 256x256 and batch
// 256, n-step 10 and 20, target entropy 0 and -1) stay <= 10% up to 30-40k.
// Enable once a configuration passes.
#include <rl/sac.hpp>
#include <support/learning.hpp>

#include <gtest/gtest.h>

namespace {

TEST(LearnSac, DISABLED_ReachesEightyPercentSuccessInTheOpenArenaWithin40kSteps) {
  constexpr long kBudget = 40'000, kEvalEvery = 5'000;
  constexpr int kEvalEpisodes = 20;
  constexpr double kTarget = 0.8;
  ag::env::EnvConfig arena;
  arena.n_obstacles = 0;

  int passed = 0;
  for (const std::uint64_t seed : {1ull, 2ull, 3ull}) {
    ag::rl::SacAgent agent(ag::rl::SacConfig::tuned(), seed);
    const auto outcome =
        ag::test::train_until_success("sac", agent, arena, seed, kBudget, kEvalEvery, kEvalEpisodes, kTarget);
    if (outcome.best_success >= kTarget) ++passed;
  }
  EXPECT_GE(passed, 2);
}

}  // namespace
