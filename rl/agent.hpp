#pragma once
// What every learning algorithm offers the rest of the project: a
// deterministic policy for evaluation, incremental training on an
// environment, and its named parameters (for safetensors and checkpoints).
//
// Training is incremental: train(env, n) runs n more environment steps,
// continuing the episode in progress, so a caller can interleave evaluations
// and checkpoints without the agent knowing about them.
#include <autograd/tape.hpp>
#include <env/drone_env.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ag::rl {

// One finished training episode, as the episode log records it.
struct EpisodeRecord {
  long episode = 0;        // 1-based count of finished episodes
  long end_step = 0;       // total environment steps when it ended
  double return_ = 0;      // undiscounted sum of rewards
  int length = 0;
  bool success = false, crash = false, out_of_bounds = false, depleted = false, truncated = false;
  double battery_used = 0;  // %
};

struct TrainCallbacks {
  std::function<void(const EpisodeRecord&)> on_episode;  // may be empty
};

// The observation as the float row the networks read.
inline Eigen::Matrix<float, 1, env::kObsDim> to_row(const env::Observation& obs) {
  return obs.cast<float>().transpose();
}

class Agent {
 public:
  virtual ~Agent() = default;
  virtual std::string name() const = 0;
  // The deterministic action u in [-1, 1]^3 for evaluation (SAC/TD3: tanh of
  // the mean; PPO: the clipped mean; DQN: the greedy action's u).
  virtual env::Vec3 act_deterministic(const env::Observation& obs) = 0;
  // Runs `steps` more environment steps of training on `env` (resetting it
  // when no episode is running), updating as the algorithm prescribes.
  virtual void train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) = 0;
  // Total environment steps trained so far.
  virtual long steps_done() const = 0;
  // Every trainable and target tensor, with unique names ("actor.0.weight", ...).
  virtual std::vector<Parameter<float>*> parameters() = 0;
};

}  // namespace ag::rl
