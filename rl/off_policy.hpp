#pragma once
// What the continuous off-policy agents (SAC, TD3) share: the shapes their
// losses take (twin critics, a minibatch) and the environment loop, so
// that each agent's file keeps only what makes it that algorithm: its
// networks, losses and update. Per environment step:
//   reset at either end of an episode;
//   once the last decision's hold is over, decide: uniform random actions
//     while the buffer is warming up (if the schedule asks for them), else
//     the agent's exploring action;
//   step the environment and hand the result to the decision assembly, which
//     stores finished transitions in the replay buffer;
//   after each finished decision, once the buffer is warm, update
//     updates_per_step times.
// Actions are the agent's u in [-1, 1]^m; the environment receives them
// rescaled to its box (rl/box_action.hpp).
#include <aerograd/autograd/tape.hpp>
#include <aerograd/gym/env.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/box_action.hpp>
#include <aerograd/rl/decision_assembly.hpp>
#include <aerograd/rl/lagrange.hpp>
#include <aerograd/rl/replay_buffer.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace ag::rl {

// The two critics of SAC and TD3 and their Polyak-averaged targets.
template <class T>
struct TwinCritics {
  nn::MLP<T>& q1;
  nn::MLP<T>& q2;
  nn::MLP<T>& q1_target;
  nn::MLP<T>& q2_target;
};

// A minibatch of transitions, one row per sample. `terminated` is 1 where the
// episode truly ended (no bootstrap) and 0 elsewhere: a time-limit end still
// bootstraps. Multi-step transitions fold their gamma^k into it (the agents'
// update says how).
template <class T>
struct TransitionBatch {
  const Mat<T>& obs;
  const Mat<T>& action;
  const Mat<T>& reward;
  const Mat<T>& next_obs;
  const Mat<T>& terminated;
};

// When an off-policy agent acts at random and when it learns.
struct OffPolicySchedule {
  bool random_warmup_actions = false;  // uniform actions until the buffer holds `warmup` transitions
  long warmup = 0;                     // updates start once the buffer holds this many (at least 1)
  int updates_per_step = 1;            // updates after each finished decision
};

// What the loop reads and advances: the agent's own members (its checkpoint
// saves them), borrowed for one train() call.
struct OffPolicyState {
  DecisionAssembly& assembly;
  ReplayBuffer& buffer;
  std::vector<float>& slot_discount;  // gamma^k per buffer slot; empty for one-step transitions
  Rng& rng;                           // the warm-up actions' draws
  BoxAction& actions;                 // u -> the environment's action
  long& steps_done;
  long& episodes_done;
  EpisodeProgress& episode;
  // A Lagrangian agent's multiplier (rl/lagrange.hpp): each step's
  // info["cost"] then goes into the buffer's cost column and the multiplier's
  // tallies. Null: the cost is never read.
  LagrangeMultiplier* lagrange = nullptr;
};

// Runs `steps` more environment steps of training. `act(obs)` is the agent's
// exploring action u (an Eigen vector of the action size), `update()` one
// gradient update of all its networks; `who` names the agent in errors.
template <class Act, class Update>
void train_off_policy(const char* who, OffPolicyState s, const OffPolicySchedule& schedule, gym::Env& env,
                      long steps, const TrainCallbacks& callbacks, Act&& act, Update&& update) {
  if (steps < 0) throw std::invalid_argument(std::string(who) + "::train: steps = " + std::to_string(steps) + ": must be >= 0");
  for (long k = 0; k < steps; ++k) {
    if (s.episode.over) {
      s.episode.obs = env.reset();
      s.episode.over = false;
      s.episode.return_ = 0;
      s.episode.length = 0;
    }
    if (s.assembly.deciding()) {
      if (schedule.random_warmup_actions && s.buffer.size() < schedule.warmup) {
        Eigen::VectorXd u(s.actions.size());
        for (int j = 0; j < s.actions.size(); ++j) u(j) = s.rng.uniform(-1.0, 1.0);
        s.assembly.begin(s.episode.obs, u);
      } else {
        s.assembly.begin(s.episode.obs, act(s.episode.obs));
      }
    }
    const gym::Step r = env.step(s.actions.to_env(s.assembly.action()));
    const double cost = s.lagrange ? step_cost(env, who) : 0.0;
    const bool decided = s.assembly.record(r, s.buffer, s.slot_discount, cost);
    s.episode.return_ += r.reward;
    ++s.episode.length;
    s.episode.obs = r.obs;
    ++s.steps_done;
    end_episode_if_over(s.episode, r, s.episodes_done, s.steps_done, env, callbacks);
    if (s.lagrange) s.lagrange->record_step(cost, r.terminated || r.truncated);
    if (decided && s.buffer.size() >= std::max<long>(schedule.warmup, 1))
      for (int u = 0; u < schedule.updates_per_step; ++u) update();
  }
}

}  // namespace ag::rl
