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
#include <aerograd/autograd/tape.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/decision_assembly.hpp>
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
  long& steps_done;
  long& episodes_done;
  double& episode_return;  // of the episode in progress
};

// The episode log's record of the episode that `last` ended.
inline EpisodeRecord episode_record(const env::StepResult& last, long episode, long end_step, double return_) {
  EpisodeRecord rec;
  rec.episode = episode;
  rec.end_step = end_step;
  rec.return_ = return_;
  rec.length = last.info.step;
  rec.success = last.info.success;
  rec.crash = last.info.crash;
  rec.out_of_bounds = last.info.out_of_bounds;
  rec.depleted = last.info.depleted;
  rec.truncated = last.truncated;
  rec.battery_used = last.info.battery_used;
  return rec;
}

// Runs `steps` more environment steps of training. `act(obs)` is the agent's
// exploring action, `update()` one gradient update of all its networks;
// `who` names the agent in errors.
template <class Act, class Update>
void train_off_policy(const char* who, OffPolicyState s, const OffPolicySchedule& schedule, env::DroneEnv& env,
                      long steps, const TrainCallbacks& callbacks, Act&& act, Update&& update) {
  if (steps < 0) throw std::invalid_argument(std::string(who) + "::train: steps = " + std::to_string(steps) + ": must be >= 0");
  for (long k = 0; k < steps; ++k) {
    if (env.episode_over()) {
      env.reset();
      s.episode_return = 0;
    }
    if (s.assembly.deciding()) {
      const env::Observation obs = env.observation();
      env::Vec3 action;
      if (schedule.random_warmup_actions && s.buffer.size() < schedule.warmup) {
        for (int j = 0; j < env::kActDim; ++j) action(j) = s.rng.uniform(-1.0, 1.0);
      } else {
        action = act(obs);
      }
      s.assembly.begin(obs, action);
    }
    const env::StepResult r = env.step(s.assembly.action());
    const bool decided = s.assembly.record(r, s.buffer, s.slot_discount);
    s.episode_return += r.reward;
    ++s.steps_done;
    if (r.terminated || r.truncated) {
      ++s.episodes_done;
      if (callbacks.on_episode) callbacks.on_episode(episode_record(r, s.episodes_done, s.steps_done, s.episode_return));
    }
    if (decided && s.buffer.size() >= std::max<long>(schedule.warmup, 1))
      for (int u = 0; u < schedule.updates_per_step; ++u) update();
  }
}

}  // namespace ag::rl
