#pragma once
// The drone's deterministic evaluation, the one the tools, the report and the
// tests share: a run's final evaluation (eval.json, with trajectories and
// arenas) and A*+P's. (A learning curve's points are rl::evaluate's, on the
// same episodes: env/drone_gym.hpp.)
//
// Each call builds DroneEnv(config, seed) and runs consecutive resets, so
// every method evaluated with the same seed meets the same arenas in the
// same order (the layout stream is used by reset() alone).
#include <aerograd/env/astar.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/rl/agent.hpp>

#include <cstdint>
#include <vector>

namespace ag::apps {

struct EvalEpisode {
  env::EpisodeOutcome outcome;
  std::vector<env::Vec3> trajectory;  // positions from the reset to the end (when recorded)
  env::Layout layout;                 // the arena at the reset (when recorded)
};

struct EvalSummary {
  int episodes = 0;
  double success_rate = 0, crash_rate = 0, out_of_bounds_rate = 0, depletion_rate = 0, truncation_rate = 0;
  double battery_used = 0;          // %, mean over all episodes
  double battery_used_success = 0;  // %, mean over successful episodes (0 if none)
  double mean_return = 0, std_return = 0, mean_length = 0;
};

// `episodes` consecutive episodes of `policy`; the first
// `record_trajectories` keep their positions and arena. episodes < 1 throws
// std::invalid_argument; the config is validated by DroneEnv.
std::vector<EvalEpisode> evaluate_policy(const env::EnvPolicy& policy, const env::EnvConfig& config,
                                         std::uint64_t seed, int episodes, int record_trajectories = 0);

// The agent's deterministic action for a drone observation, as the drone's
// u (act_deterministic through env/drone_gym.hpp: a discrete agent's index
// as its u in {-1, 0, 1}^3).
env::Vec3 drone_action(rl::Agent& agent, const Eigen::Ref<const Eigen::VectorXd>& obs);

// The agent's deterministic policy on the drone: drone_action on the observation.
env::EnvPolicy deterministic_policy(rl::Agent& agent);

inline std::vector<EvalEpisode> evaluate(rl::Agent& agent, const env::EnvConfig& config, std::uint64_t seed,
                                         int episodes, int record_trajectories = 0) {
  return evaluate_policy(deterministic_policy(agent), config, seed, episodes, record_trajectories);
}

// Throws std::invalid_argument for an empty list.
EvalSummary summarize(const std::vector<EvalEpisode>& episodes);

}  // namespace ag::apps
