// SAC and CrossQ learn Pendulum-v1 (gym/pendulum.hpp): the mean return of the
// last 10 training episodes reaches -250 within 15,000 steps on every seed
// (tests/support/classic.hpp; docs/classic-tasks.md has the seeds tried and
// the benchmark beside RL Zoo's).
#include <aerograd/gym/pendulum.hpp>
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/sac.hpp>
#include <support/classic.hpp>

#include <gtest/gtest.h>

namespace {

// RL Zoo's SAC on Pendulum-v1 (learning rate 1e-3, batch 256, automatic
// temperature towards -|A| = -1, updates from the start), with 64 x 64
// networks instead of 256 x 256 to stay within the test's time.
ag::rl::SacConfig pendulum_sac() {
  ag::rl::SacConfig c;
  c.hidden = {64, 64};
  c.replay_capacity = 100'000;
  c.batch_size = 256;
  c.warmup = 100;
  c.actor_lr = 1e-3;
  c.critic_lr = 1e-3;
  c.alpha_lr = 1e-3;
  c.auto_alpha = true;
  c.alpha = 1.0;
  c.target_entropy = -1;
  return c;
}

TEST(LearnPendulum, SacReachesMinus250OverTheLastTenEpisodesWithin15kSteps) {
  constexpr long kBudget = 15'000;
  constexpr double kTarget = -250;
  for (const std::uint64_t seed : ag::test::learning_seeds()) {
    ag::gym::Pendulum env(seed), eval_env(seed + 9999);
    ag::rl::SacAgent agent(pendulum_sac(), env.observation_space(), env.action_space(), seed);
    const auto outcome = ag::test::train_to_mean_return("sac pendulum", agent, env, eval_env, seed, kBudget, kTarget);
    EXPECT_GE(outcome.steps, 0) << "seed " << seed << ": best mean " << outcome.best_mean;
  }
}

}  // namespace

namespace {

// CrossQ on the same task: its paper preset (learning rate 1e-3, Adam beta1
// 0.5, batch 256, policy delay 3, batch-normalised critics and no target
// networks, the learned temperature) with the task's fields of the SAC test
// above (warm-up 100, target entropy -1, replay 100,000) and networks narrowed
// to stay within the test's time: actor 64 x 64, critics 256 x 256 (the
// paper's 256 x 256 and 2048 x 2048).
ag::rl::CrossQConfig pendulum_crossq() {
  ag::rl::CrossQConfig c = ag::rl::CrossQConfig::paper();
  c.hidden = {64, 64};
  c.critic_hidden = {256, 256};
  c.replay_capacity = 100'000;
  c.warmup = 100;
  c.target_entropy = -1;
  return c;
}

TEST(LearnPendulum, CrossQReachesMinus250OverTheLastTenEpisodesWithin15kSteps) {
  constexpr long kBudget = 15'000;
  constexpr double kTarget = -250;
  for (const std::uint64_t seed : ag::test::learning_seeds()) {
    ag::gym::Pendulum env(seed), eval_env(seed + 9999);
    ag::rl::CrossQAgent agent(pendulum_crossq(), env.observation_space(), env.action_space(), seed);
    const auto outcome =
        ag::test::train_to_mean_return("crossq pendulum", agent, env, eval_env, seed, kBudget, kTarget);
    EXPECT_GE(outcome.steps, 0) << "seed " << seed << ": best mean " << outcome.best_mean;
  }
}

}  // namespace
