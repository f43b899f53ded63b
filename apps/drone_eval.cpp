#include "drone_eval.hpp"

#include <aerograd/env/drone_gym.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::apps {

std::vector<EvalEpisode> evaluate_policy(const env::EnvPolicy& policy, const env::EnvConfig& config,
                                         std::uint64_t seed, int episodes, int record_trajectories) {
  if (episodes < 1)
    throw std::invalid_argument("evaluate: episodes = " + std::to_string(episodes) + ": must be >= 1");
  env::DroneEnv env(config, seed);
  std::vector<EvalEpisode> out(static_cast<std::size_t>(episodes));
  for (int i = 0; i < episodes; ++i) {
    env.reset();
    EvalEpisode& e = out[static_cast<std::size_t>(i)];
    if (i < record_trajectories) {
      e.layout = env.initial_layout();
      e.trajectory.push_back(env.position());
      e.outcome = env::run_episode(env, [&](const env::DroneEnv& s) {
        if (s.steps() > 0) e.trajectory.push_back(s.position());
        return policy(s);
      });
      e.trajectory.push_back(env.position());
    } else {
      e.outcome = env::run_episode(env, policy);
    }
  }
  return out;
}

env::Vec3 drone_action(rl::Agent& agent, const Eigen::Ref<const Eigen::VectorXd>& obs) {
  const auto actions = agent.action_space().is_discrete() ? env::DroneGymEnv::Actions::discrete
                                                          : env::DroneGymEnv::Actions::continuous;
  return env::DroneGymEnv::drone_action(agent.act_deterministic(obs), actions);
}

env::EnvPolicy deterministic_policy(rl::Agent& agent) {
  return [&agent](const env::DroneEnv& e) { return drone_action(agent, e.policy_observation()); };
}

EvalSummary summarize(const std::vector<EvalEpisode>& episodes) {
  if (episodes.empty()) throw std::invalid_argument("summarize: no episodes");
  EvalSummary s;
  s.episodes = static_cast<int>(episodes.size());
  double ret2 = 0, bat_success = 0;
  int successes = 0;
  for (const auto& e : episodes) {
    const auto& o = e.outcome;
    s.success_rate += o.success;
    s.crash_rate += o.crash;
    s.out_of_bounds_rate += o.out_of_bounds;
    s.depletion_rate += o.depleted;
    s.truncation_rate += o.truncated;
    s.battery_used += o.battery_used;
    s.mean_return += o.episode_return;
    ret2 += o.episode_return * o.episode_return;
    s.mean_length += o.length;
    if (o.success) {
      ++successes;
      bat_success += o.battery_used;
    }
  }
  const double n = static_cast<double>(episodes.size());
  s.success_rate /= n;
  s.crash_rate /= n;
  s.out_of_bounds_rate /= n;
  s.depletion_rate /= n;
  s.truncation_rate /= n;
  s.battery_used /= n;
  s.mean_return /= n;
  s.mean_length /= n;
  s.std_return = n > 1 ? std::sqrt(std::max(0.0, (ret2 - n * s.mean_return * s.mean_return) / (n - 1))) : 0.0;
  s.battery_used_success = successes > 0 ? bat_success / successes : 0.0;
  return s;
}

}  // namespace ag::apps
