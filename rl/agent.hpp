#pragma once
// What every learning algorithm offers the rest of the project: a
// deterministic policy for evaluation, incremental training on an
// environment, and its named parameters (for safetensors and checkpoints).
//
// Training is incremental: train(env, n) runs n more environment steps,
// continuing the episode in progress, so a caller can interleave evaluations
// and checkpoints without the agent knowing about them.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/rl/diagnostics.hpp>

#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ag::rl {

class StateVisitor;  // rl/agent_state.hpp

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

// Training produced a NaN or an infinity; the message names the step and the
// tensor (a loss, a gradient or a parameter). Tools exit with code 3 on it.
struct NonFiniteError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The guards the agents run every update (the loss: one number, free) and
// the training loop runs between chunks (every parameter and gradient).
inline void require_finite_loss(float loss, const char* what, long step) {
  if (!std::isfinite(loss))
    throw NonFiniteError("step " + std::to_string(step) + ": " + what + " is " + std::to_string(loss));
}
inline void require_finite_parameters(const std::vector<Parameter<float>*>& params, long step) {
  for (const Parameter<float>* p : params) {
    if (!p->value.allFinite())
      throw NonFiniteError("step " + std::to_string(step) + ": parameter " + p->name + " holds NaN or infinity");
    if (!p->grad.allFinite())
      throw NonFiniteError("step " + std::to_string(step) + ": gradient of " + p->name + " holds NaN or infinity");
  }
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
  // Walks everything training changes, for checkpoints (rl/agent_state.hpp):
  // restoring a saved state into an agent built from the same config and
  // seed continues training bit for bit as if it had never stopped.
  virtual void visit_state(StateVisitor& v) = 0;
  // How the networks see the states visited lately (rl/diagnostics.hpp),
  // written beside each learning-curve point; must not change the agent's
  // state or draw random numbers. Empty for an agent without a probe.
  virtual Diagnostics diagnostics() { return {}; }
};

}  // namespace ag::rl
