#pragma once
// DroneEnv behind the environment interface of the learning library
// (gym/env.hpp), changing none of its numbers: the observation is the 16
// values of docs/env-contract.md (each in [-1, 1]; with EnvConfig::tilted_rays
// followed by the 8 tilted readings, DroneEnv::policy_observation), the action either the
// continuous u in [-1, 1]^3 (SAC, TD3, PPO) or one of the 27 discrete
// actions (DQN: discrete_action), terminated and truncated as DroneEnv
// reports them (a time limit is a truncation). info() names the StepInfo of
// the last step (0 after a reset): success, crash, out_of_bounds, depleted
// (0 or 1), battery_used (%), goal_distance (m), battery_drain (%), step, and
// the reward terms r_step, r_progress, r_energy, r_terminal, and the step's
// safety cost (1 on a crash or out-of-bounds step, else 0; never in the reward).
#include <aerograd/env/drone_env.hpp>
#include <aerograd/env/shield.hpp>
#include <aerograd/gym/env.hpp>

#include <cstdint>
#include <optional>

namespace ag::env {

class DroneGymEnv final : public gym::Env {
 public:
  enum class Actions { continuous, discrete };

  // DroneEnv(config, seed) with the given kind of actions.
  DroneGymEnv(EnvConfig config, std::uint64_t seed, Actions actions);

  // The spaces, for sizing an agent without an environment at hand.
  static gym::Box observation_box();                // Box(16,) [-1, 1]
  static gym::Box observation_box(const EnvConfig& config);  // Box(config.observation_size(),) [-1, 1]
  static gym::Space action_space_of(Actions actions);  // Box(3,) [-1, 1] or Discrete(27)

  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  gym::Observation reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  // A continuous action of 3 values (clipped to [-1, 1]^3, a non-finite one
  // refused), or a discrete one in [0, 27); DroneEnv's errors otherwise.
  gym::Step step(const gym::Action& action) override;
  const gym::Info& info() const override { return info_; }

  // From now on every action passes the shield (env/shield.hpp) on the way
  // to the drone: the agent's own action is what it stores and learns from,
  // the shielded one is what flies. Off by default.
  void enable_shield(const ShieldConfig& config = {}) {
    config.validate();
    shield_ = config;
  }
  bool shielded() const { return shield_.has_value(); }

  // The environment itself: its state for checkpoints, its arena for plots.
  DroneEnv& drone() { return env_; }
  const DroneEnv& drone() const { return env_; }
  // The drone's action u for an action of the interface of the given kind
  // (std::invalid_argument for a continuous one of another size than 3, or a
  // discrete one outside [0, 27)).
  static Vec3 drone_action(const gym::Action& action, Actions actions);

 private:
  void set_info(const StepInfo& info);

  DroneEnv env_;
  Actions actions_;
  gym::Box observation_space_;
  gym::Space action_space_;
  gym::Info info_;
  std::optional<ShieldConfig> shield_;
};

}  // namespace ag::env
