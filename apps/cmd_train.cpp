// aerograd train / aerograd eval: one run directory.
#include "algorithms.hpp"
#include "commands.hpp"
#include "run.hpp"
#include "run_files.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>

namespace ag::apps {
namespace {

struct EnvOptions {
  int obstacles = 8;
  std::string reward_mode = "full";
  double noise = 0, wind = 0;
  int max_steps = 400;
  std::string dynamics = "point_mass";
  bool velocity_setpoint_only = false;
  bool tilted_rays = false;
};

void add_env_options(CLI::App* cmd, EnvOptions& o) {
  cmd->add_option("--obstacles", o.obstacles, "Number of obstacles")->capture_default_str()->transform(whole_number(0, 64));
  cmd->add_option("--reward-mode", o.reward_mode, "Reward mode")
      ->capture_default_str()
      ->check(CLI::IsMember({"full", "no_energy", "no_bat_scale", "standard"}));
  cmd->add_option("--noise", o.noise, "Sensor-noise sigma on the observation")
      ->capture_default_str()
      ->check(non_negative_real());
  cmd->add_option("--wind", o.wind, "Wind sigma (m/s^2)")->capture_default_str()->check(non_negative_real());
  cmd->add_option("--max-steps", o.max_steps, "Episode step limit")
      ->capture_default_str()
      ->transform(whole_number(1, static_cast<std::uint64_t>(INT32_MAX)));
  cmd->add_option("--dynamics", o.dynamics,
                  "What flies: the contract's point mass, or the 6-DoF quadrotor under its flight controller, the "
                  "action its velocity setpoint (docs/quadrotor.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"point_mass", "quadrotor"}));
  cmd->add_flag("--velocity-setpoint-only", o.velocity_setpoint_only,
                "With --dynamics quadrotor: the flight controller gets the velocity setpoint alone, without the "
                "mapping's acceleration feed-forward");
  cmd->add_flag("--tilted-rays", o.tilted_rays,
                "Beyond the paper's sensors: 8 more rays at 45 degrees above and below the horizontal, their "
                "readings appended to the observation (24 values; docs/safety.md)");
}

env::EnvConfig env_config(const EnvOptions& o) {
  env::EnvConfig c;
  c.n_obstacles = o.obstacles;
  c.reward_mode = env::parse_reward_mode(o.reward_mode);
  c.sensor_noise = o.noise;
  c.wind_sigma = o.wind;
  c.max_steps = o.max_steps;
  c.dynamics = env::parse_dynamics(o.dynamics);
  if (o.velocity_setpoint_only && c.dynamics != env::Dynamics::quadrotor)
    throw std::invalid_argument("--velocity-setpoint-only: only with --dynamics quadrotor (the point mass has no "
                                "flight controller)");
  c.velocity_setpoint_only = o.velocity_setpoint_only;
  c.tilted_rays = o.tilted_rays;
  c.validate();
  return c;
}

struct TrainOptions {
  std::string algo, preset = "paper", out, config_file;
  std::uint64_t seed = 42;
  long steps = 200'000, eval_every = 10'000;
  int eval_episodes = 40, curve_episodes = 10, trajectories = 4;
  std::vector<std::string> overrides;
  EnvOptions env;
  bool force = false, quiet = false, resume = false, shield = false;
  long checkpoint_every = 10'000;
  bool trajectories_given = false;
};

void run_train(const TrainOptions& o) {
  RunSpec spec;
  spec.algo = o.algo;
  spec.preset = o.preset;
  spec.seed = o.seed;
  spec.steps = o.steps;
  spec.eval_every = o.eval_every;
  spec.eval_episodes = o.eval_episodes;
  spec.curve_episodes = o.curve_episodes;
  // The default keeps 4 trajectories, or every episode of a shorter evaluation.
  spec.trajectories = o.trajectories_given ? o.trajectories : std::min(o.trajectories, o.eval_episodes);
  spec.train_env = spec.eval_env = env_config(o.env);
  spec.shield = o.shield;
  if (spec.algo == "astar" || spec.algo == "random") {
    if (!o.config_file.empty())
      throw std::invalid_argument("--config " + o.config_file + ": " + o.algo + " has no hyperparameters");
    apply_overrides(spec.algo, spec.algo_config, o.overrides);  // refuses any --set
    spec.steps = 0;
  } else {
    spec.algo_config = preset_config(o.algo, o.preset);
    if (!o.config_file.empty()) {
      const auto file = read_json(o.config_file);
      if (!file.is_object()) throw std::invalid_argument(o.config_file + ": must hold a JSON object of hyperparameters");
      for (const auto& [key, value] : file.items()) {
        try {
          apply_override(spec.algo_config, key + "=" + value.dump());
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument(o.config_file + ": " + e.what());
        }
      }
      try {
        validate_algo_config(spec.algo, spec.algo_config);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(o.config_file + ": " + e.what());
      }
    }
    apply_overrides(spec.algo, spec.algo_config, o.overrides);
  }
  const std::string out =
      o.out.empty() ? "runs/" + o.algo + "_" + o.preset + "_s" + std::to_string(o.seed) : o.out;
  RunOptions options;
  options.force = o.force;
  options.quiet = o.quiet;
  options.resume = o.resume;
  options.checkpoint_every = o.checkpoint_every;
  options.inputs = {{"--config", o.config_file}};
  if (!execute_run(spec, out, options))
    std::fprintf(stderr, "%s is complete; skipped (use --force to run it again)\n", out.c_str());
  std::printf("%s\n", out.c_str());
}

}  // namespace

void register_train(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Train one agent and write its run directory");
  cmd->add_option("--algo", o->algo, "Algorithm")
      ->required()
      ->check(CLI::IsMember({"sac", "td3", "crossq", "redq", "droq", "ppo", "dqn", "astar", "random"}));
  cmd->add_option("--preset", o->preset, "Hyperparameter preset (tuned-lag: sac and ppo only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"paper", "tuned", "tuned-lag"}));
  cmd->add_option("--seed", o->seed, "Seed of the environment and the agent")
      ->capture_default_str()
      ->transform(whole_number(0, UINT64_MAX));
  cmd->add_option("--steps", o->steps, "Training steps")
      ->capture_default_str()
      ->transform(whole_number(1, static_cast<std::uint64_t>(kMaxSteps)));
  cmd->add_option("--set", o->overrides, "Override a hyperparameter: key=value (repeatable)");
  cmd->add_option("--config", o->config_file, "JSON file of hyperparameter overrides")->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Run directory (default runs/ALGO_PRESET_sSEED)")->check(non_empty_path());
  cmd->add_option("--eval-every", o->eval_every, "Learning-curve evaluation period in steps (0: none)")
      ->capture_default_str()
      ->transform(whole_number(0, static_cast<std::uint64_t>(kMaxSteps)));
  cmd->add_option("--curve-episodes", o->curve_episodes, "Episodes per learning-curve point")
      ->capture_default_str()
      ->transform(whole_number(1, kMaxEpisodes));
  cmd->add_option("--eval-episodes", o->eval_episodes, "Final deterministic evaluation episodes")
      ->capture_default_str()
      ->transform(whole_number(1, kMaxEpisodes));
  cmd->add_option("--trajectories", o->trajectories, "Evaluation episodes whose trajectories are kept")
      ->capture_default_str()
      ->transform(whole_number(0, kMaxTrajectories));
  add_env_options(cmd, o->env);
  cmd->add_option("--checkpoint-every", o->checkpoint_every,
                  "Training steps between checkpoints (OUT/checkpoint.agck, removed when the run completes; 0: none)")
      ->capture_default_str()
      ->transform(whole_number(0, static_cast<std::uint64_t>(kMaxSteps)));
  CLI::Option* resume = cmd->add_flag(
      "--resume", o->resume, "Continue an interrupted run from its checkpoint (bit-exact); without one, start afresh");
  cmd->add_flag("--force", o->force,
                "Reuse the run directory: run again from the start even if it is complete, holds another "
                "configuration or is not a run directory (never deletes another run's checkpoint)")
      ->excludes(resume);
  cmd->add_flag("--quiet", o->quiet, "No progress lines");
  cmd->add_flag("--shield", o->shield,
                "Pass every action, in training and evaluation, through the map-free safety filter (docs/safety.md) "
                "before the drone applies it");
  cmd->callback([o, cmd] {
    o->trajectories_given = cmd->count("--trajectories") > 0;
    run_train(*o);
  });
}

void register_eval(CLI::App& app) {
  struct EvalOptions {
    std::string run, out;
    int episodes = 40, trajectories = 4;
    EnvOptions env;
    bool quiet = false, force = false, shield = false;
  };
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Evaluate a trained run's weights (deterministic policy) under a given condition, without retraining");
  cmd->add_option("--run", o->run, "A complete training run directory")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out,
                  "Output run directory: new, empty, or an evaluation run of the same configuration (evaluated again)")
      ->check(non_empty_path())
      ->required();
  cmd->add_option("--episodes", o->episodes, "Evaluation episodes")
      ->capture_default_str()
      ->transform(whole_number(1, kMaxEpisodes));
  cmd->add_option("--trajectories", o->trajectories, "Episodes whose trajectories are kept")
      ->capture_default_str()
      ->transform(whole_number(0, kMaxTrajectories));
  add_env_options(cmd, o->env);
  cmd->add_flag("--quiet", o->quiet, "No progress lines");
  cmd->add_flag("--shield", o->shield,
                "Pass every action through the map-free safety filter (docs/safety.md) before the drone applies it");
  cmd->add_flag("--force", o->force,
                "Reuse the output directory even if it holds another configuration or is not an evaluation run "
                "(never deletes a training run's checkpoint)");
  cmd->callback([o] {
    if (!run_is_complete(o->run)) throw std::invalid_argument("--run " + o->run + ": not a complete run");
    const RunSpec source = read_complete_run(o->run);  // its COMPLETE marker vouches for config.json
    RunSpec spec;
    spec.algo = source.algo;
    spec.preset = source.preset;
    spec.seed = source.seed;
    spec.steps = 0;
    spec.train_env = source.train_env;
    if (o->env.tilted_rays && !source.train_env.tilted_rays)
      throw std::invalid_argument("--tilted-rays: " + o->run + " was trained without the tilted rays (its policy "
                                  "observes 16 values)");
    spec.eval_env = env_config(o->env);
    spec.eval_env.tilted_rays = source.train_env.tilted_rays;  // the run's sensors, with or without the flag
    spec.eval_every = 0;
    spec.eval_episodes = o->episodes;
    spec.trajectories = std::min(o->trajectories, o->episodes);
    spec.weights_from = o->run;
    spec.shield = o->shield;
    RunOptions options;
    options.force = o->force;
    options.redo_complete = true;  // evaluating again is cheap and follows the weights as they are now
    options.quiet = o->quiet;
    options.inputs = {{"--run", o->run}};
    execute_run(spec, o->out, options);
    std::printf("%s\n", o->out.c_str());
  });
}

}  // namespace ag::apps
