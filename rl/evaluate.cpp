#include <rl/evaluate.hpp>

#include <stdexcept>
#include <string>

namespace ag::rl {

std::vector<EvalEpisode> evaluate(Agent& agent, const env::EnvConfig& config, std::uint64_t eval_seed, int episodes,
                                  bool record_trajectories) {
  if (episodes < 1)
    throw std::invalid_argument("evaluate: episodes = " + std::to_string(episodes) + ": must be >= 1");
  env::DroneEnv env(config, eval_seed);
  std::vector<EvalEpisode> out(static_cast<std::size_t>(episodes));
  for (EvalEpisode& ep : out) {
    env.reset();
    if (record_trajectories) ep.trajectory.push_back(env.position());
    while (!env.episode_over()) {
      const env::StepResult r = env.step(agent.act_deterministic(env.observation()));
      ep.return_ += r.reward;
      if (record_trajectories) ep.trajectory.push_back(env.position());
      if (r.terminated || r.truncated) {
        ep.length = r.info.step;
        ep.success = r.info.success;
        ep.crash = r.info.crash;
        ep.out_of_bounds = r.info.out_of_bounds;
        ep.depleted = r.info.depleted;
        ep.truncated = r.truncated;
        ep.battery_used = r.info.battery_used;
      }
    }
  }
  return out;
}

EvalSummary summarize(const std::vector<EvalEpisode>& episodes) {
  if (episodes.empty()) throw std::invalid_argument("summarize: no episodes");
  EvalSummary s;
  s.episodes = static_cast<int>(episodes.size());
  int successes = 0;
  for (const EvalEpisode& ep : episodes) {
    s.mean_return += ep.return_;
    s.mean_battery_used += ep.battery_used;
    s.crash_rate += (ep.crash || ep.out_of_bounds) ? 1 : 0;
    s.truncation_rate += ep.truncated ? 1 : 0;
    if (ep.success) {
      ++successes;
      s.mean_battery_used_success += ep.battery_used;
    }
  }
  const double n = static_cast<double>(s.episodes);
  s.success_rate = successes / n;
  s.mean_return /= n;
  s.mean_battery_used /= n;
  s.crash_rate /= n;
  s.truncation_rate /= n;
  if (successes > 0) s.mean_battery_used_success /= successes;
  return s;
}

}  // namespace ag::rl
