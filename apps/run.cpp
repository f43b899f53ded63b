#include "run.hpp"

#include "algorithms.hpp"
#include "drone_diagnostics.hpp"
#include "progress.hpp"
#include "run_checkpoint.hpp"
#include "run_files.hpp"

#include <aerograd/env/astar.hpp>
#include <aerograd/env/drone_gym.hpp>
#include <aerograd/nn/safetensors.hpp>
#include <aerograd/rl/train_loop.hpp>

#include <chrono>
#include <ctime>
#include <deque>
#include <memory>
#include <optional>
#include <stdexcept>

namespace ag::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The episode's safety cost (env/drone_gym.hpp's "cost") is the last column;
// logs written before it existed end at battery_used, and a run resumed on
// one keeps that header's columns.
constexpr const char* kEpisodesHeader =
    "episode,end_step,return,length,success,crash,out_of_bounds,depleted,truncated,battery_used,cost";
constexpr const char* kCurveHeader =
    "step,success_rate,battery_used,mean_return,crash_rate,mean_length,out_of_bounds_rate,truncation_rate";

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

json outcome_json(const env::EpisodeOutcome& o) {
  return {{"return", o.episode_return}, {"length", o.length}, {"success", o.success},
          {"crash", o.crash}, {"out_of_bounds", o.out_of_bounds}, {"depleted", o.depleted},
          {"truncated", o.truncated}, {"battery_used", o.battery_used}};
}

json vec_json(const env::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

void write_evaluation(const fs::path& dir, const std::string& file, const RunSpec& spec,
                      const env::EnvConfig& eval_env, const std::vector<EvalEpisode>& episodes) {
  json eps = json::array();
  json layouts = json::array();
  std::string traj = "episode,step,x,y,z\n";
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    eps.push_back(outcome_json(episodes[i].outcome));
    if (episodes[i].trajectory.empty()) continue;
    json obstacles = json::array();
    for (const auto& c : episodes[i].layout.obstacles) obstacles.push_back(vec_json(c));
    layouts.push_back({{"episode", i},
                       {"obstacles", obstacles},
                       {"obstacle_radius", eval_env.obstacle_radius},
                       {"start", vec_json(episodes[i].layout.start)},
                       {"goal", vec_json(episodes[i].layout.goal)},
                       {"success", episodes[i].outcome.success}});
    for (std::size_t k = 0; k < episodes[i].trajectory.size(); ++k) {
      const auto& p = episodes[i].trajectory[k];
      traj += std::to_string(i) + "," + std::to_string(k) + "," + fmt(p.x()) + "," + fmt(p.y()) + "," +
              fmt(p.z()) + "\n";
    }
  }
  write_json_atomic(dir / (file + ".json"), {{"eval_seed", spec.eval_seed()},
                                             {"eval_env", env_config_to_json(eval_env)},
                                             {"summary", to_json(summarize(episodes))},
                                             {"episodes", eps},
                                             {"layouts", layouts}});
  if (!layouts.empty()) write_file_atomic(dir / ("trajectories" + file.substr(4) + ".csv"), traj);
}

// An episode of the drone: the flags, the battery and the cost from the info
// of its last step (env/drone_gym.hpp). The cost is nonzero only on the step
// that ends an episode, so the last step's is the episode's sum.
std::string episode_row(const rl::EpisodeRecord& e, bool with_cost) {
  auto flag = [&e](const char* name) { return gym::info_value(e.info, name) != 0 ? "1" : "0"; };
  std::string row = std::to_string(e.episode) + "," + std::to_string(e.end_step) + "," + fmt(e.return_) + "," +
                    std::to_string(e.length) + "," + flag("success") + "," + flag("crash") + "," +
                    flag("out_of_bounds") + "," + flag("depleted") + "," + (e.truncated ? "1" : "0") + "," +
                    fmt(gym::info_value(e.info, "battery_used"));
  if (with_cost) row.append(",").append(fmt(gym::info_value(e.info, "cost")));
  return row;
}

// Whether an episode log begins with the header that has the cost column.
bool log_has_cost(const fs::path& file) {
  const std::string head = io::read_file_head(file, std::char_traits<char>::length(kEpisodesHeader) + 1);
  return head.rfind(std::string(kEpisodesHeader) + "\n", 0) == 0;
}

}  // namespace

json to_json(const EvalSummary& s) {
  return {{"episodes", s.episodes},
          {"success_rate", s.success_rate},
          {"crash_rate", s.crash_rate},
          {"out_of_bounds_rate", s.out_of_bounds_rate},
          {"depletion_rate", s.depletion_rate},
          {"truncation_rate", s.truncation_rate},
          {"battery_used", s.battery_used},
          {"battery_used_success", s.battery_used_success},
          {"mean_return", s.mean_return},
          {"std_return", s.std_return},
          {"mean_length", s.mean_length}};
}

fs::path weights_source(const RunSpec& spec, const fs::path& dir) {
  if (spec.weights_run.empty()) return spec.weights_from;
  fs::path run = fs::absolute(dir).lexically_normal();
  if (run.filename().empty()) run = run.parent_path();  // "ROOT/GROUP/NAME/"
  return run.parent_path().parent_path() / spec.weights_run;
}

bool execute_run(const RunSpec& spec, const fs::path& dir, const RunOptions& options) {
  spec.validate();
  if (spec.trains()) validate_algo_config(spec.algo, spec.algo_config);
  if (options.checkpoint_every < 0)
    throw std::invalid_argument("checkpoint_every = " + std::to_string(options.checkpoint_every) + ": must be >= 0");
  const StopSignals signals;
  const bool quiet = options.quiet;
  const std::string label = dir.filename().string();
  const fs::path checkpoint = dir / kCheckpointFile;
  RunDirectoryLock lock;
  if (fs::is_directory(dir)) lock.acquire(dir);  // before the directory is inspected and the checkpoint read
  const RunDirectory found = inspect_run_directory(spec, dir, options);
  if (!found.refusal.empty()) throw std::invalid_argument(found.refusal);
  const bool complete = found.state == RunDirectory::State::complete ||
                        found.state == RunDirectory::State::complete_unchecked;
  if (complete && !options.force && !options.redo_complete) {
    // A run killed between writing COMPLETE and removing its checkpoint left
    // the checkpoint behind: removed now, if it is this run's own.
    if (found.state == RunDirectory::State::complete && spec.trains()) remove_stale_checkpoint(spec, dir);
    return false;
  }
  const std::string hash = config_hash(to_json(spec));

  // Everything that can be refused is read and checked before the run
  // directory is created or changed.
  std::unique_ptr<rl::Agent> agent;
  std::unique_ptr<env::DroneGymEnv> train_env;
  std::optional<TrainingState> resumed;
  if (spec.evaluates_weights()) {
    const fs::path src = weights_source(spec, dir);
    const std::string named = spec.weights_from.empty() ? "weights_run = " + spec.weights_run + " (" + src.string() + ")"
                                                        : "weights_from = " + spec.weights_from;
    if (!spec.weights_run.empty() && !run_is_complete(src))
      throw std::invalid_argument(named + ": not a complete run (no " + std::string(kCompleteMarker) + " marker)");
    if (!fs::exists(src / "weights.safetensors"))
      throw std::invalid_argument(named + ": no weights.safetensors there");
    const RunSpec source = read_complete_run(src);  // its COMPLETE marker vouches for config.json
    if (!source.trains())
      throw std::invalid_argument(src.string() + ": run of '" + source.algo + "' has no weights");
    agent = make_agent(source.algo, source.algo_config, source.seed, source.train_env);
    nn::load_safetensors(src / "weights.safetensors", agent->parameters(),
                         nn::max_safetensors_bytes(agent->parameters()));
  } else if (spec.trains()) {
    agent = make_agent(spec.algo, spec.algo_config, spec.seed, spec.train_env);
    train_env = std::make_unique<env::DroneGymEnv>(spec.train_env, spec.seed, drone_actions(spec.algo));
    if (spec.shield) train_env->enable_shield();
    if (options.resume && !options.force && fs::exists(checkpoint)) {
      resumed = read_checkpoint(checkpoint, spec, *agent, train_env->drone());
      check_log_length(dir / "episodes.csv", resumed->episodes_csv_bytes, checkpoint);
      check_log_length(dir / "curve.csv", resumed->curve_csv_bytes, checkpoint);
    }
  }

  fs::create_directories(dir);
  lock.acquire(dir);
  remove_run_leftovers(dir);
  fs::remove(dir / kCompleteMarker);
  const auto started = std::chrono::steady_clock::now();
  json config = to_json(spec);
  config["version"] = project_version();
  config["commit"] = project_commit();
  config["build"] = project_build();
  // Timestamps live under "provenance" only: the rest of the directory is a
  // function of the spec and the build.
  json provenance = {{"started_at", utc_now()}};
  if (resumed) {
    try {
      const json previous = read_json(dir / "config.json");
      if (previous.contains("provenance") && previous["provenance"].is_object()) provenance = previous["provenance"];
    } catch (const std::exception&) {
      // A missing or torn config.json is rewritten below; only timestamps are lost.
    }
    provenance["resumed_at"].push_back({{"at", utc_now()}, {"step", agent->steps_done()}});
  }
  config["provenance"] = provenance;
  write_json_atomic(dir / "config.json", config);

  if (spec.trains()) {
    env::DroneGymEnv& env = *train_env;
    const rl::TaskProbe probe = drone_probe();
    if (!resumed) fs::remove(checkpoint);
    // A resumed log is cut to what the checkpoint saw written.
    CsvLog episodes = resumed ? CsvLog::reopen(dir / "episodes.csv", resumed->episodes_csv_bytes)
                              : CsvLog::create(dir / "episodes.csv", kEpisodesHeader);
    const bool episodes_with_cost = !resumed || log_has_cost(dir / "episodes.csv");
    // The curve's columns: the evaluation's, then the agent's diagnostics
    // (rl/diagnostics.hpp; their names do not depend on its state).
    std::string curve_header = kCurveHeader;
    for (const auto& d : agent->diagnostics(probe)) curve_header += "," + d.name;
    CsvLog curve = resumed ? CsvLog::reopen(dir / "curve.csv", resumed->curve_csv_bytes)
                           : CsvLog::create(dir / "curve.csv", curve_header);
    Progress progress(label, spec.steps);
    std::deque<bool> recent;  // the last 20 episodes' success, for progress
    long n_episodes = 0;
    // rl::train runs the loop (chunks at the evaluation and checkpoint
    // boundaries, one step at a time so that SIGTERM or SIGINT stops it after
    // the current step, the non-finite guard, the curve's evaluations); the
    // hooks write what it hands them into the run directory.
    rl::TrainHooks hooks;
    hooks.on_episode = [&](const rl::EpisodeRecord& e) {
      episodes.row(episode_row(e, episodes_with_cost));
      n_episodes = e.episode;
      recent.push_back(gym::info_value(e.info, "success") != 0);
      if (recent.size() > 20) recent.pop_front();
      if (!quiet) {
        int s = 0;
        for (bool b : recent) s += b;
        progress.update(e.end_step, "episodes " + std::to_string(n_episodes) + " success(last " +
                                        std::to_string(recent.size()) + ") " +
                                        std::to_string(100 * s / static_cast<int>(recent.size())) + "%");
      }
    };
    hooks.on_eval = [&](long step, const rl::EvalSummary& s, const rl::Diagnostics& diagnostics) {
      std::string row = std::to_string(step) + "," + fmt(s.info("success")) + "," + fmt(s.info("battery_used")) + "," +
                        fmt(s.mean_return) + "," + fmt(s.info("crash")) + "," + fmt(s.mean_length) + "," +
                        fmt(s.info("out_of_bounds")) + "," + fmt(s.truncation_rate);
      for (const auto& d : diagnostics) {
        row += ',';
        row += fmt(d.value);
      }
      curve.row(row);
    };
    hooks.on_checkpoint = [&](long) {
      write_checkpoint(checkpoint, spec, *agent, env.drone(), {episodes.bytes_written(), curve.bytes_written()});
    };
    hooks.should_stop = [] { return stop_signal() != 0; };
    hooks.probe = probe;
    // The curve's episodes: eval_env from the evaluation seed, as the final evaluation's.
    env::DroneGymEnv curve_env(spec.eval_env, spec.eval_seed(), drone_actions(spec.algo));
    if (spec.shield) curve_env.enable_shield();
    rl::TrainSchedule schedule;
    schedule.steps = spec.steps;
    schedule.eval_every = spec.eval_every;
    schedule.checkpoint_every = options.checkpoint_every;
    schedule.eval_env = &curve_env;
    schedule.eval_seed = spec.eval_seed();
    schedule.eval_episodes = spec.curve_episodes;
    schedule.eval_at_start = !resumed;  // a resumed curve has its first point
    if (rl::train(*agent, env, schedule, hooks) == rl::TrainStatus::stopped) {
      const int sig = stop_signal();
      throw Interrupted(sig, dir.string() + ": stopped by " + signal_name(sig) + " after step " +
                                 std::to_string(agent->steps_done()) + " of " + std::to_string(spec.steps) +
                                 "; checkpoint written, continue with --resume");
    }
    if (!quiet) progress.finish("episodes " + std::to_string(n_episodes));
    nn::save_safetensors(dir / "weights.safetensors", agent->parameters(),
                         {{"algo", spec.algo}, {"seed", std::to_string(spec.seed)},
                          {"steps", std::to_string(spec.steps)}, {"version", project_version()}});
  }

  env::EnvPolicy policy;
  env::AStarPController controller;
  Rng random_policy_rng = Rng::derive(spec.seed, 7);
  if (agent) {
    policy = deterministic_policy(*agent);
  } else if (spec.algo == "astar") {
    policy = [&controller](const env::DroneEnv& e) {
      if (e.steps() == 0) controller.reset(e.initial_layout(), e.obstacle_radius());
      return controller.act(e.position(), e.velocity());
    };
  } else {
    policy = [&random_policy_rng](const env::DroneEnv&) { return env::uniform_random_action(random_policy_rng); };
  }
  if (spec.shield)  // the filter sees what the drone senses: its observation and its altitude
    policy = [inner = policy](const env::DroneEnv& e) {
      return env::shield_action(e, inner(e));
    };
  const auto episodes = evaluate_policy(policy, spec.eval_env, spec.eval_seed(), spec.eval_episodes, spec.trajectories);
  write_evaluation(dir, "eval", spec, spec.eval_env, episodes);
  for (const auto& [name, condition] : spec.extra_evals) {
    // The transfer group's point-mass evaluation keeps its trajectories, to be
    // drawn beside the quadrotor's (trajectories_point_mass.csv); the others none.
    const int keep = name == kTransferPointMassEval ? spec.trajectories : 0;
    write_evaluation(dir, "eval_" + name, spec, condition,
                     evaluate_policy(policy, condition, spec.eval_seed(), spec.eval_episodes, keep));
  }

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  config["provenance"]["finished_at"] = utc_now();
  config["provenance"]["wall_seconds"] = wall;
  write_json_atomic(dir / "config.json", config);
  mark_run_complete(dir, hash);
  fs::remove(checkpoint);  // the weights are the run's product; the checkpoint was only for getting there
  if (!quiet) {
    const auto s = summarize(episodes);
    std::fprintf(stderr, "%s: success %.1f%% battery %.1f%% return %.1f (%d episodes, %.1f s)\n", label.c_str(),
                 100 * s.success_rate, s.battery_used, s.mean_return, s.episodes, wall);
  }
  if (const int sig = stop_signal(); sig != 0)
    throw Interrupted(sig, dir.string() + ": " + signal_name(sig) + " received after training; the run completed");
  return true;
}

}  // namespace ag::apps
