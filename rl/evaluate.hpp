#pragma once
// Deterministic evaluation of an agent on a fresh environment.
//
// Each call builds DroneEnv(config, eval_seed) and runs consecutive resets,
// so every method evaluated with the same seed meets the same arenas in the
// same order (the layout stream is used by reset() alone).
#include <env/drone_env.hpp>
#include <rl/agent.hpp>

#include <cstdint>
#include <vector>

namespace ag::rl {

struct EvalEpisode {
  double return_ = 0;
  int length = 0;
  bool success = false, crash = false, out_of_bounds = false, depleted = false, truncated = false;
  double battery_used = 0;                // %, at the episode's end
  std::vector<env::Vec3> trajectory;      // positions from the start, when recorded
};

struct EvalSummary {
  int episodes = 0;
  double success_rate = 0;                // fraction in [0, 1]
  double mean_battery_used = 0;           // %, over all episodes
  double mean_battery_used_success = 0;   // %, over successful episodes (0 if none)
  double mean_return = 0;
  double crash_rate = 0, truncation_rate = 0;
};

// episodes >= 1, else std::invalid_argument; the config is validated by DroneEnv.
std::vector<EvalEpisode> evaluate(Agent& agent, const env::EnvConfig& config, std::uint64_t eval_seed, int episodes,
                                  bool record_trajectories = false);

// Throws std::invalid_argument for an empty list.
EvalSummary summarize(const std::vector<EvalEpisode>& episodes);

}  // namespace ag::rl
