// `aerograd baseline`: the classical A* + P-controller baseline (or a uniform
// random policy, for scale) evaluated over consecutive resets of one
// environment, with the metrics every method is compared on.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <env/astar.hpp>
#include <env/drone_env.hpp>
#include <random/rng.hpp>

#include "aerograd_version.hpp"
#include "commands.hpp"

namespace ag::apps {

namespace {

struct BaselineOptions {
  std::string policy = "astar";
  int episodes = 200;
  std::uint64_t seed = 42;
  int obstacles = 8;
  std::string reward_mode = "full";
  std::string json_path;
};

struct BaselineSummary {
  double success_pct = 0, crash_pct = 0, out_of_bounds_pct = 0, depleted_pct = 0, truncated_pct = 0;
  double battery_used_mean = 0;
  double return_mean = 0, return_std = 0;
  double length_mean = 0;
};

// The policy's own stream: the environment uses streams 0 (layout) and 1
// (step) of the same seed.
constexpr std::uint64_t kPolicyStream = 2;

BaselineSummary evaluate(const BaselineOptions& options) {
  env::EnvConfig config;
  config.n_obstacles = options.obstacles;
  config.reward_mode = env::parse_reward_mode(options.reward_mode);
  env::DroneEnv environment(config, options.seed);
  Rng policy_rng = Rng::derive(options.seed, kPolicyStream);

  std::vector<env::EpisodeOutcome> outcomes;
  outcomes.reserve(static_cast<std::size_t>(options.episodes));
  for (int episode = 0; episode < options.episodes; ++episode) {
    environment.reset();
    outcomes.push_back(options.policy == "astar" ? env::run_astar_episode(environment)
                                                 : env::run_random_episode(environment, policy_rng));
  }

  BaselineSummary s;
  const double n = static_cast<double>(outcomes.size());
  for (const env::EpisodeOutcome& o : outcomes) {
    s.success_pct += o.success ? 1 : 0;
    s.crash_pct += o.crash ? 1 : 0;
    s.out_of_bounds_pct += o.out_of_bounds ? 1 : 0;
    s.depleted_pct += o.depleted ? 1 : 0;
    s.truncated_pct += o.truncated ? 1 : 0;
    s.battery_used_mean += o.battery_used;
    s.return_mean += o.episode_return;
    s.length_mean += o.length;
  }
  for (double* pct : {&s.success_pct, &s.crash_pct, &s.out_of_bounds_pct, &s.depleted_pct, &s.truncated_pct}) {
    *pct *= 100.0 / n;
  }
  s.battery_used_mean /= n;
  s.return_mean /= n;
  s.length_mean /= n;
  // Sample standard deviation (n - 1); a single episode has no spread.
  if (outcomes.size() > 1) {
    double ss = 0;
    for (const env::EpisodeOutcome& o : outcomes) ss += (o.episode_return - s.return_mean) * (o.episode_return - s.return_mean);
    s.return_std = std::sqrt(ss / (n - 1));
  }
  return s;
}

void write_json(const BaselineOptions& options, const BaselineSummary& s) {
  std::ofstream out(options.json_path);
  if (!out) throw std::runtime_error("cannot open --json file '" + options.json_path + "' for writing");
  const nlohmann::json doc = {
      {"command", "baseline"},
      {"version", AEROGRAD_VERSION},
      {"commit", AEROGRAD_GIT_COMMIT},
      {"policy", options.policy},
      {"episodes", options.episodes},
      {"seed", options.seed},
      {"obstacles", options.obstacles},
      {"reward_mode", options.reward_mode},
      {"success_pct", s.success_pct},
      {"crash_pct", s.crash_pct},
      {"out_of_bounds_pct", s.out_of_bounds_pct},
      {"depleted_pct", s.depleted_pct},
      {"truncated_pct", s.truncated_pct},
      {"battery_used_mean_pct", s.battery_used_mean},
      {"return_mean", s.return_mean},
      {"return_std", s.return_std},
      {"length_mean", s.length_mean},
  };
  out << doc.dump(2) << "\n";
  if (!out) throw std::runtime_error("failed writing --json file '" + options.json_path + "'");
}

void run_baseline(const BaselineOptions& options) {
  if (options.policy != "astar" && options.policy != "random") {
    throw std::invalid_argument("--policy '" + options.policy + "': allowed values are astar, random");
  }
  if (options.episodes < 1) {
    throw std::invalid_argument("--episodes " + std::to_string(options.episodes) + ": must be >= 1");
  }
  const BaselineSummary s = evaluate(options);
  std::printf("baseline: policy %s, %d episodes, seed %llu, %d obstacles, reward mode %s\n",
              options.policy.c_str(), options.episodes, static_cast<unsigned long long>(options.seed),
              options.obstacles, options.reward_mode.c_str());
  std::printf("  success        %6.1f %%\n", s.success_pct);
  std::printf("  crash          %6.1f %%\n", s.crash_pct);
  std::printf("  out of bounds  %6.1f %%\n", s.out_of_bounds_pct);
  std::printf("  depleted       %6.1f %%\n", s.depleted_pct);
  std::printf("  truncated      %6.1f %%\n", s.truncated_pct);
  std::printf("  battery used   %6.1f %% (mean)\n", s.battery_used_mean);
  std::printf("  return         %8.2f +/- %.2f (mean +/- sample std)\n", s.return_mean, s.return_std);
  std::printf("  episode length %6.1f steps (mean)\n", s.length_mean);
  if (!options.json_path.empty()) write_json(options, s);
}

}  // namespace

void register_baseline(CLI::App& app) {
  auto options = std::make_shared<BaselineOptions>();
  CLI::App* cmd = app.add_subcommand(
      "baseline", "Evaluate the A* + P-controller baseline (or a uniform random policy) over consecutive resets");
  cmd->add_option("--policy", options->policy, "astar or random")->capture_default_str();
  cmd->add_option("--episodes", options->episodes, "number of episodes (>= 1)")->capture_default_str();
  cmd->add_option("--seed", options->seed, "environment seed")->capture_default_str();
  cmd->add_option("--obstacles", options->obstacles, "obstacles per arena")->capture_default_str();
  cmd->add_option("--reward-mode", options->reward_mode, "full, no_energy, no_bat_scale or standard")
      ->capture_default_str();
  cmd->add_option("--json", options->json_path, "also write the metrics to this JSON file");
  cmd->callback([options]() { run_baseline(*options); });
}

}  // namespace ag::apps
