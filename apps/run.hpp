#pragma once
// One run: train an agent (or evaluate a fixed policy) and write its run
// directory (see run_files.hpp for the files).
#include <env/astar.hpp>
#include <env/drone_env.hpp>
#include <rl/agent.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace ag::apps {

// Everything that determines a run's results; written as config.json.
struct RunSpec {
  std::string algo = "sac";   // sac | td3 | ppo | dqn | astar | random
  std::string preset = "paper";
  std::uint64_t seed = 42;
  long steps = 200'000;       // training steps (0 for astar/random)
  nlohmann::json algo_config = nlohmann::json::object();  // resolved hyperparameters (empty for astar/random)
  env::EnvConfig train_env;   // the training environment
  env::EnvConfig eval_env;    // the evaluation environment (robustness: another condition)
  long eval_every = 10'000;   // learning-curve period in training steps; 0: none
  int curve_episodes = 10;    // deterministic episodes per learning-curve point
  int eval_episodes = 40;     // final deterministic evaluation
  int trajectories = 4;       // evaluation episodes whose positions are kept
  std::string weights_from;   // non-empty: evaluate the weights of this run directory, no training
  // Further evaluations of the final policy under other conditions, without
  // retraining (robustness); each writes eval_<name>.json.
  std::vector<std::pair<std::string, env::EnvConfig>> extra_evals;

  bool trains() const { return weights_from.empty() && algo != "astar" && algo != "random"; }
  // The evaluation environment's seed: training seed + 9999 (paper 2.6).
  std::uint64_t eval_seed() const { return seed + 9999; }
  void validate() const;  // std::invalid_argument naming the field
};

nlohmann::json to_json(const RunSpec& spec);
RunSpec run_spec_from_json(const nlohmann::json& j);  // std::invalid_argument naming the field
// A run spec file (or a run's config.json), hyperparameters checked too;
// errors name the file and the field.
RunSpec read_run_spec(const std::filesystem::path& file);
nlohmann::json env_config_to_json(const env::EnvConfig& c);
env::EnvConfig env_config_from_json(const nlohmann::json& j);

// One evaluation episode as eval.json records it.
struct EvalEpisode {
  env::EpisodeOutcome outcome;
  std::vector<env::Vec3> trajectory;  // positions from the reset to the end (when recorded)
  env::Layout layout;                 // the arena (when recorded)
};

struct EvalSummary {
  int episodes = 0;
  double success_rate = 0, crash_rate = 0, out_of_bounds_rate = 0, depletion_rate = 0, truncation_rate = 0;
  double battery_used = 0, battery_used_success = 0, mean_return = 0, std_return = 0, mean_length = 0;
};
EvalSummary summarize(const std::vector<EvalEpisode>& episodes);
nlohmann::json to_json(const EvalSummary& s);

// Deterministic evaluation of `policy` over `episodes` consecutive resets of
// DroneEnv(config, seed): every method sees the same arenas.
std::vector<EvalEpisode> evaluate_policy(const env::EnvPolicy& policy, const env::EnvConfig& config,
                                         std::uint64_t seed, int episodes, int record_trajectories);

struct RunOptions {
  bool force = false;             // run again even if the directory is complete
  bool quiet = false;             // no progress lines
  bool resume = false;            // continue from dir/checkpoint.agck when there is one
  long checkpoint_every = 10'000;  // training steps between checkpoints; 0: none
};

// Runs (or finishes) the run in `dir`. Returns false when it was already
// complete and `force` is off.
//
// Training writes dir/checkpoint.agck every checkpoint_every steps (and
// removes it once the run is complete). With `resume`, a run that has one
// continues from it: agent, environment, random streams and the logs'
// positions restored, so the finished directory is byte-identical to an
// uninterrupted run's (config.json's "provenance" aside). A checkpoint that
// is broken or belongs to another run configuration is refused
// (std::runtime_error naming the file and the entry) before anything in
// `dir` changes. A NaN or infinity in training throws rl::NonFiniteError,
// leaving the last good checkpoint in place.
bool execute_run(const RunSpec& spec, const std::filesystem::path& dir, const RunOptions& options);

// The git commit and version compiled into the tool.
std::string project_version();
std::string project_commit();

}  // namespace ag::apps
