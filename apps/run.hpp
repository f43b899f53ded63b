#pragma once
// One run: train an agent (or evaluate a fixed policy) and write its run
// directory (see run_files.hpp for the files).
#include <env/astar.hpp>
#include <env/drone_env.hpp>
#include <rl/agent.hpp>
#include <rl/evaluate.hpp>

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

// Evaluation lives in rl/evaluate.hpp; eval.json records its summary.
using rl::EvalEpisode;
using rl::EvalSummary;
nlohmann::json to_json(const EvalSummary& s);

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
// The instruction set (-march) and compiler it was built with: results depend
// on both, so config.json records them beside the commit.
nlohmann::json project_build();

}  // namespace ag::apps
