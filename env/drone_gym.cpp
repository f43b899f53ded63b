#include <aerograd/env/drone_gym.hpp>

#include <stdexcept>
#include <string>

namespace ag::env {

DroneGymEnv::DroneGymEnv(EnvConfig config, std::uint64_t seed, Actions actions)
    : env_(config, seed), actions_(actions), observation_space_(observation_box(config)),
      action_space_(action_space_of(actions)) {
  set_info(StepInfo{});
}

gym::Box DroneGymEnv::observation_box() { return gym::Box::vector(kObsDim, -1.0, 1.0); }

gym::Box DroneGymEnv::observation_box(const EnvConfig& config) {
  return gym::Box::vector(config.observation_size(), -1.0, 1.0);
}

gym::Space DroneGymEnv::action_space_of(Actions actions) {
  if (actions == Actions::discrete) return gym::Discrete(kNumDiscreteActions);
  return gym::Box::vector(kActDim, -1.0, 1.0);
}

void DroneGymEnv::set_info(const StepInfo& i) {
  info_ = {{"success", i.success ? 1.0 : 0.0},
           {"crash", i.crash ? 1.0 : 0.0},
           {"out_of_bounds", i.out_of_bounds ? 1.0 : 0.0},
           {"depleted", i.depleted ? 1.0 : 0.0},
           {"battery_used", i.battery_used},
           {"goal_distance", i.goal_distance},
           {"battery_drain", i.battery_drain},
           {"step", static_cast<double>(i.step)},
           {"r_step", i.terms.step},
           {"r_progress", i.terms.progress},
           {"r_energy", i.terms.energy},
           {"r_terminal", i.terms.terminal},
           {"cost", i.cost}};
}

gym::Observation DroneGymEnv::reset(std::optional<std::uint64_t> seed) {
  const ResetResult r = env_.reset(seed);
  set_info(r.info);
  return env_.policy_observation();
}

Vec3 DroneGymEnv::drone_action(const gym::Action& action, Actions actions) {
  if (actions == Actions::discrete) return discrete_action(action.discrete);
  if (action.continuous.size() != kActDim)
    throw std::invalid_argument("DroneGymEnv::step: a continuous action has " + std::to_string(kActDim) +
                                " values, got " + std::to_string(action.continuous.size()));
  return action.continuous;
}

gym::Step DroneGymEnv::step(const gym::Action& action) {
  Vec3 u = drone_action(action, actions_);
  if (shield_) u = shield_action(env_, u, *shield_);
  const StepResult r = env_.step(u);
  // In place: the names stay, the values change, nothing is allocated.
  const StepInfo& i = r.info;
  const double values[] = {i.success ? 1.0 : 0.0, i.crash ? 1.0 : 0.0, i.out_of_bounds ? 1.0 : 0.0,
                           i.depleted ? 1.0 : 0.0, i.battery_used, i.goal_distance, i.battery_drain,
                           static_cast<double>(i.step), i.terms.step, i.terms.progress, i.terms.energy,
                           i.terms.terminal, i.cost};
  for (std::size_t k = 0; k < info_.size(); ++k) info_[k].value = values[k];
  gym::Step s;
  s.obs = env_.policy_observation();
  s.reward = r.reward;
  s.terminated = r.terminated;
  s.truncated = r.truncated;
  return s;
}

}  // namespace ag::env
