// Every preset of every agent, written in one place: `paper` (the paper's
// Table 4 as written, and the defaults of each Config), `tuned` (the drone
// study's, chosen on other seeds and frozen: docs/tuning.md) and, for SAC and
// PPO, `tuned-lag` (tuned with the Lagrangian cost budget). The test
// AlgorithmConfig.EveryPresetIsTheFrozenOne compares all of them with
// tests/apps/data/frozen_presets.json.
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include <vector>

namespace ag::rl {

namespace {

// The drone's observation (docs/env-contract.md) with the goal vector and
// the goal distance (components 0-2 and 7 of 16) times `factor`, everything
// else as it is. Near the goal the raw goal vector reads ~0.1, too small for
// the networks to tell its direction (docs/tuning.md).
std::vector<double> goal_vector_scaled(double factor) {
  std::vector<double> f(16, 1.0);
  for (const int j : {0, 1, 2, 7}) f[static_cast<std::size_t>(j)] = factor;
  return f;
}

// What SAC's and TD3's tuned presets share, the open-arena setting of
// docs/tuning.md: the 5-step decision interval lets the critics resolve the
// action's effect; the reward scale, Huber loss and norm clip keep the
// +-100..300 terminal targets from dominating their fit; batch 256 with 2
// updates per decision, a uniform warm-up and a small actor head; and the
// goal vector and distance x 5 (so 1 m from the goal reads ~0.58 instead of
// ~0.12), which lets both networks tell the goal's direction near the goal,
// where they otherwise stall.
void tune_off_policy(OffPolicyConfig& c) {
  c.random_warmup_actions = true;
  c.warmup = 1'000;
  c.actor_head_scale = 0.01;
  c.reward_scale = 0.1;
  c.action_repeat = 5;
  c.updates_per_step = 2;
  c.batch_size = 256;
  c.grad_clip_norm = 1;
  c.critic_huber_delta = 1;
  c.obs_scale = goal_vector_scaled(5.0);
}

}  // namespace

// ---------------------------------------------------------------- SAC

SacConfig SacConfig::paper() { return SacConfig{}; }

SacConfig SacConfig::tuned() {
  // Best evaluations 100 / 100 / 100% on the open arena's seeds 1-3 within
  // 80k steps (>= 80% first at 50k / 55k / 35k), with the learned temperature.
  SacConfig c = paper();
  tune_off_policy(c);
  c.auto_alpha = true;
  return c;
}

SacConfig SacConfig::tuned_lag() {
  // SAC-Lag (rl/lagrange.hpp): the tuned preset under a budget of 0.01
  // crashes or out-of-bounds exits per training episode, the plain
  // Lagrangian (Ki = 0.2, Kp = Kd = 0) updated every 2,000 steps after a
  // 50,000-step warm-up. Chosen on the selection seeds 42 and 123 among four
  // settings (docs/tuning.md, "The Lagrangian presets"): a larger Ki drives
  // lambda up while the policy still crashes in training and the policy
  // collapses on seed 42.
  SacConfig c = tuned();
  c.lagrangian = true;
  c.cost_limit = 0.01;
  c.lagrange_kp = 0;
  c.lagrange_ki = 0.2;
  c.lagrange_kd = 0;
  c.lagrange_period = 2'000;
  c.lagrange_warmup = 50'000;
  return c;
}

// ---------------------------------------------------------------- TD3

Td3Config Td3Config::paper() { return Td3Config{}; }

Td3Config Td3Config::tuned() {
  // The shared recipe with 5-decision returns and broader exploration
  // (test_learn_td3: >= 80% success on seeds 1, 2, 3 at 15k, 50k, 15k steps;
  // without the goal-vector scale seed 2 never learns).
  Td3Config c = paper();
  tune_off_policy(c);
  c.n_step = 5;
  c.exploration_sigma = 0.3;
  return c;
}

// ---------------------------------------------------------------- CrossQ

CrossQConfig CrossQConfig::paper() {
  // Bhatt et al. 2024 (their Table of hyperparameters, as SB3-contrib's
  // CrossQ defaults): learning rate 1e-3 for every network, Adam beta1 0.5,
  // batch 256, policy delay 3, update-to-data 1, the learned temperature,
  // no target networks, actor 256 x 256, critics 2048 x 2048, batch-norm
  // momentum 0.01 (Flax 0.99) and eps 1e-3. The task's own fields (replay
  // capacity, warm-up, gamma) are the paper preset's.
  CrossQConfig c;
  c.hidden = {256, 256};
  c.critic_hidden = {2048, 2048};
  c.actor_lr = c.critic_lr = c.alpha_lr = 1e-3;
  c.batch_size = 256;
  c.auto_alpha = true;
  c.alpha = 1.0;  // SB3's initial temperature with "auto"
  c.policy_delay = 3;
  c.adam_beta1 = 0.5;
  return c;
}

CrossQConfig CrossQConfig::tuned() {
  // The drone recipe SAC's tuned preset uses (tune_off_policy: 2 updates per
  // decision among it) on the paper's CrossQ, with SAC's actor width and
  // 256-wide critics. Chosen on selection seeds 42 and 123 at 50,000 steps
  // (docs/tuning.md, "REDQ and CrossQ"): final success 92.5 / 2.5 %, against
  // 22.5 / 5.0 % at 1 update per decision and 0 / 0 % with learning rates 3e-4.
  CrossQConfig c = paper();
  tune_off_policy(c);
  c.hidden = {128, 128};
  c.critic_hidden = {256, 256};
  c.alpha = 0.2;
  return c;
}

// ---------------------------------------------------------------- REDQ

RedqConfig RedqConfig::paper() {
  // Chen et al. 2021 (their hyperparameter table and the authors' code):
  // N = 10 critics, M = 2 in the target's minimum, update-to-data G = 20,
  // the actor once per G critic updates on the mean of all N, learning rate
  // 3e-4, batch 256, 256 x 256 networks, tau 0.005, the learned temperature
  // (target entropy -|A|). The task's own fields (replay capacity, warm-up,
  // gamma) are the paper preset's.
  RedqConfig c;
  c.ensemble_size = 10;
  c.target_subset = 2;
  c.updates_per_step = 20;
  c.policy_delay = 20;
  c.hidden = {256, 256};
  c.batch_size = 256;
  c.auto_alpha = true;
  return c;
}

RedqConfig RedqConfig::tuned() {
  // The drone recipe SAC's tuned preset uses, with SAC's width, N = 10 and
  // M = 2, and the update-to-data ratio the study's budget affords: 10
  // updates per decision, the actor once per decision (docs/tuning.md, "REDQ
  // and CrossQ": the cost per run; on selection seeds 42 and 123 at 50,000
  // steps, final success 92.5 / 90.0 %; the one setting tried).
  RedqConfig c = paper();
  tune_off_policy(c);
  c.hidden = {128, 128};
  c.updates_per_step = 10;
  c.policy_delay = 10;
  return c;
}

// ---------------------------------------------------------------- DroQ

DroqConfig DroqConfig::paper() {
  // Hiraoka et al. 2022 (their hyperparameter table): 2 critics with dropout
  // 0.01 and layer normalisation, update-to-data 20 with the actor once per
  // 20 critic updates (the REDQ code it is built on), 256 x 256 networks,
  // batch 256, learning rates 3e-4, tau 0.005, the learned temperature. The
  // task's own fields (replay capacity, warm-up, gamma) are the paper preset's.
  DroqConfig c;
  c.dropout = 0.01;
  c.updates_per_step = 20;
  c.policy_delay = 20;
  c.hidden = {256, 256};
  c.batch_size = 256;
  c.auto_alpha = true;
  return c;
}

DroqConfig DroqConfig::tuned() {
  // The drone recipe with REDQ tuned's update-to-data 10 and SAC's width. Not
  // chosen on any seed and not run in a study (docs/tuning.md).
  DroqConfig c = paper();
  tune_off_policy(c);
  c.hidden = {128, 128};
  c.updates_per_step = 10;
  c.policy_delay = 10;
  return c;
}

// ---------------------------------------------------------------- DQN

DqnConfig DqnConfig::paper() { return DqnConfig{}; }

DqnConfig DqnConfig::tuned() {
  // docs/tuning.md, one step at a time on the 8-obstacle arena, seeds 1-3,
  // 200,000 steps: the open-arena setting (Huber loss, norm clip 10, linear
  // epsilon over 30%) flies out of bounds (0%); the goal-vector scale makes
  // it learn (44%: 60, 0, 72.5) but Q then runs away and the policy
  // collapses; a target network copied every 2,000 steps instead of 400
  // keeps it (89%), and 5-step returns on top give 95.8% (97.5, 92.5, 97.5)
  // at 19.4% battery. The action hold and the reward scale that helped SAC
  // made DQN worse here (7%, 0%).
  DqnConfig c = paper();
  c.loss = TdLossKind::huber;
  c.huber_delta = 1;
  c.grad_clip_norm = 10;
  c.epsilon_schedule = EpsilonSchedule::linear;
  c.exploration_fraction = 0.3;
  c.obs_scale = goal_vector_scaled(5.0);
  c.target_update_interval = 2'000;
  c.n_step = 5;
  return c;
}

// ---------------------------------------------------------------- PPO

PpoConfig PpoConfig::paper() { return PpoConfig{}; }

PpoConfig PpoConfig::tuned() {
  // What made PPO learn the open arena (tests/rl/test_learn_ppo.cpp) where the
  // paper preset stayed under 10%: rewards scaled by 0.01 (value errors of
  // order 1e4 otherwise swamp the shared 0.5 norm clip), a learnable log sigma
  // and orthogonal initialisation. docs/tuning.md has the comparison with the
  // paper preset on the 8-obstacle arena.
  PpoConfig c = paper();
  c.reward_scale = 0.01;
  c.learn_log_std = true;
  c.init = nn::Init::orthogonal;
  return c;
}

PpoConfig PpoConfig::tuned_lag() {
  // PPO-Lag: the tuned preset under the same budget, the plain Lagrangian
  // (Ki = 1) updated once per rollout (2,048 steps) from the first; the one
  // setting measured on the selection seeds 42 and 123 (docs/tuning.md, "The
  // Lagrangian presets").
  PpoConfig c = tuned();
  c.lagrangian = true;
  c.cost_limit = 0.01;
  c.lagrange_kp = 0;
  c.lagrange_ki = 1;
  c.lagrange_kd = 0;
  c.lagrange_period = 2'048;
  return c;
}

}  // namespace ag::rl
