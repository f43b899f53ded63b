#include "experiments.hpp"

#include "algorithms.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace ag::apps {
namespace {

// A learned algorithm is planned only at the presets it has (tuned-lag: sac
// and ppo); A*+P at every one (it has none).
bool has_preset(const std::string& algo, const std::string& preset) {
  if (algo == "astar" || algo == "random" || preset.empty()) return true;
  const auto& p = algorithm_presets(algo);
  return std::find(p.begin(), p.end(), preset) != p.end();
}

RunSpec base_spec(const std::string& algo, const std::string& preset, std::uint64_t seed, const StudyOptions& o) {
  RunSpec s;
  s.algo = algo;
  s.seed = seed;
  s.eval_every = o.eval_every;
  s.curve_episodes = o.curve_episodes;
  s.eval_episodes = o.eval_episodes;
  s.trajectories = std::min(s.trajectories, o.eval_episodes);
  if (algo == "astar" || algo == "random") {
    s.steps = 0;
    s.preset = "none";
  } else {
    s.preset = preset;
    s.steps = o.steps;
    s.algo_config = preset_config(algo, preset);
    for (const auto& ov : o.overrides) {
      const auto [target, key_value] = split_study_override(ov);
      if (target == algo) apply_override(s.algo_config, key_value);
    }
  }
  return s;
}

// The id of a run: the preset in it only when the study has several.
RunId make_id(RunGroup group, const std::string& algo, const std::string& preset, std::uint64_t seed,
              const StudyOptions& o, const std::string& variant = "", int obstacles = 8) {
  RunId r;
  r.group = group;
  r.algo = algo;
  r.preset = (o.presets.size() > 1 || o.preset_in_ids) && algo != "astar" && algo != "random" ? preset : "";
  r.variant = variant;
  r.obstacles = obstacles;
  r.seed = seed;
  return r;
}

void add(std::vector<PlannedRun>& out, const RunId& id, const RunSpec& spec) { out.push_back({id, id.str(), spec}); }

// A learned agent's main run also evaluates under every robustness condition.
void add_robustness_evals(RunSpec& s) {
  for (const auto& c : robustness_conditions()) {
    env::EnvConfig e = s.eval_env;
    e.sensor_noise = c.noise;
    e.wind_sigma = c.wind;
    s.extra_evals.emplace_back(c.name, e);
  }
}

void plan_main(const StudyOptions& o, std::vector<PlannedRun>& out) {
  for (const auto& preset : o.presets)
    for (const auto& algo : o.algos)
      for (auto seed : o.seeds) {
        if (!has_preset(algo, preset)) continue;
        RunSpec s = base_spec(algo, preset, seed, o);
        add_robustness_evals(s);
        add(out, make_id(RunGroup::main, algo, preset, seed, o), s);
      }
  for (auto seed : o.seeds) add(out, make_id(RunGroup::main, "astar", "", seed, o), base_spec("astar", "", seed, o));
}

void plan_ablation(const StudyOptions& o, std::vector<PlannedRun>& out) {
  const auto n = o.ablation_seeds == 0 ? o.seeds.size()
                                       : std::min<std::size_t>(o.seeds.size(), static_cast<std::size_t>(o.ablation_seeds));
  for (const auto& preset : o.presets)
    for (const auto& mode : ablation_modes())
      for (std::size_t i = 0; i < n; ++i) {
        const auto seed = o.seeds[i];
        RunSpec s = base_spec("sac", preset, seed, o);
        s.train_env.reward_mode = s.eval_env.reward_mode = env::parse_reward_mode(mode);
        add(out, make_id(RunGroup::ablation, "sac", preset, seed, o, mode), s);
      }
}

void plan_robustness(const StudyOptions& o, std::vector<PlannedRun>& out) {
  const auto n = std::min<std::size_t>(o.seeds.size(), static_cast<std::size_t>(o.robustness_seeds));
  for (const auto& preset : o.presets)
    for (const auto& c : robustness_conditions())
      for (std::size_t i = 0; i < n; ++i) {
        RunSpec s = base_spec("sac", preset, o.seeds[i], o);
        s.train_env.sensor_noise = s.eval_env.sensor_noise = c.noise;
        s.train_env.wind_sigma = s.eval_env.wind_sigma = c.wind;
        add(out, make_id(RunGroup::robustness, "sac", preset, o.seeds[i], o, c.name), s);
      }
}

void plan_density(const StudyOptions& o, std::vector<PlannedRun>& out) {
  const auto n = std::min<std::size_t>(o.seeds.size(), static_cast<std::size_t>(o.density_seeds));
  for (int k : density_levels()) {
    if (k == 8) continue;  // the main runs
    for (const char* algo : {"sac", "dqn", "astar"}) {
      // A*+P once, the learned agents once per preset.
      const std::vector<std::string> presets =
          std::string(algo) == "astar" ? std::vector<std::string>{""} : o.presets;
      for (const auto& preset : presets)
        for (std::size_t i = 0; i < n; ++i) {
          if (!has_preset(algo, preset)) continue;
          RunSpec s = base_spec(algo, preset, o.seeds[i], o);
          s.train_env.n_obstacles = s.eval_env.n_obstacles = k;
          add(out, make_id(RunGroup::density, algo, preset, o.seeds[i], o, "", k), s);
        }
    }
  }
}

std::vector<std::uint64_t> retrain_seeds_of(const StudyOptions& o) {
  if (!o.retrain_seeds.empty()) return o.retrain_seeds;
  const auto n = std::min<std::size_t>(o.seeds.size(), 5);
  return {o.seeds.begin(), o.seeds.begin() + static_cast<std::ptrdiff_t>(n)};
}

// Every transfer run is evaluated on the quadrotor, and on the point mass
// beside it, on the same arenas (the same eval seed).
void evaluate_on_both(RunSpec& s) {
  s.eval_env = transfer_eval_env();
  s.extra_evals = {{kTransferPointMassEval, env::EnvConfig{}}};
}

// The evaluations of trained policies (not the retraining runs) also fly the
// quadrotor on velocity setpoints alone: how much of the transfer is the
// mapping's feed-forward.
void evaluate_on_all_three(RunSpec& s) {
  evaluate_on_both(s);
  env::EnvConfig velocity_only = transfer_eval_env();
  velocity_only.velocity_setpoint_only = true;
  s.extra_evals.emplace_back(kTransferVelocityOnlyEval, velocity_only);
}

void plan_transfer(const StudyOptions& o, std::vector<PlannedRun>& out) {
  // Main's trained policies, unchanged: evaluations of their weights.
  for (const auto& preset : o.presets)
    for (const auto& algo : o.algos)
      for (auto seed : o.seeds) {
        if (!has_preset(algo, preset)) continue;
        RunSpec s;
        s.algo = algo;
        s.preset = preset;
        s.seed = seed;
        s.steps = 0;
        s.eval_every = 0;
        s.curve_episodes = o.curve_episodes;
        s.eval_episodes = o.eval_episodes;
        s.trajectories = std::min(s.trajectories, o.eval_episodes);
        s.weights_run = make_id(RunGroup::main, algo, preset, seed, o).str();
        evaluate_on_all_three(s);
        add(out, make_id(RunGroup::transfer, algo, preset, seed, o), s);
      }
  for (auto seed : o.seeds) {
    RunSpec s = base_spec("astar", "", seed, o);
    evaluate_on_all_three(s);
    add(out, make_id(RunGroup::transfer, "astar", "", seed, o), s);
  }
  // SAC retrained: on the point mass with the paper's domain randomisation
  // (4.5: obstacle sizes +-20 %, mass +-15 %, drag +-30 %), and on the
  // quadrotor itself.
  for (const auto& preset : o.presets)
    for (auto seed : retrain_seeds_of(o)) {
      RunSpec dr = base_spec("sac", preset, seed, o);
      dr.train_env.domain_randomisation = true;
      evaluate_on_both(dr);
      add(out, make_id(RunGroup::transfer, "sac", preset, seed, o, "dr"), dr);
      if (!o.train_on_quadrotor) continue;
      RunSpec quad = base_spec("sac", preset, seed, o);
      quad.train_env = transfer_eval_env();
      evaluate_on_both(quad);
      add(out, make_id(RunGroup::transfer, "sac", preset, seed, o, "quadrotor"), quad);
    }
}

// Every (algorithm, preset, seed) once per variant: the trained runs first,
// then A*+P once per seed, then the evaluations of the trained weights (so
// that run in order, each finds its weights complete).
void plan_safety(const StudyOptions& o, std::vector<PlannedRun>& out) {
  StudyOptions ids = o;
  ids.preset_in_ids = true;
  for (const bool evaluations : {false, true}) {
    if (evaluations)
      for (auto seed : o.seeds)
        add(out, make_id(RunGroup::safety, "astar", "", seed, ids), base_spec("astar", "", seed, o));
    for (const auto& v : safety_variants()) {
      if (v.evaluates_weights != evaluations) continue;
      for (const auto& algo : safety_algos())
        for (const auto& preset : safety_presets())
          for (auto seed : o.seeds) {
          RunSpec s = base_spec(algo, preset, seed, o);
          if (v.env) {
            v.env(s.train_env);
            v.env(s.eval_env);
          }
          s.shield = v.shield;
          if (v.evaluates_weights) {
            s.steps = 0;
            s.eval_every = 0;
            s.algo_config = nlohmann::json::object();  // the evaluated run's
            s.weights_run = make_id(RunGroup::safety, algo, preset, seed, ids, v.weights_of).str();
          }
          add(out, make_id(RunGroup::safety, algo, preset, seed, ids, v.name), s);
        }
    }
  }
}

// The same protocol as main's runs (8 obstacles, the final 40-episode
// evaluation, a curve point every eval_every steps), without the robustness
// evaluations: only the learning speed is asked about.
void plan_sample_efficiency(const StudyOptions& o, std::vector<PlannedRun>& out) {
  for (const auto& preset : o.presets)
    for (const auto& algo : sample_efficiency_algos())
      for (auto seed : o.seeds) add(out, make_id(RunGroup::sample_efficiency, algo, preset, seed, o), base_spec(algo, preset, seed, o));
}

}  // namespace

const std::vector<SafetyVariant>& safety_variants() {
  // The shield is a runtime filter for any policy (docs/safety.md): the
  // trained policy with it switched on, not a policy trained under it.
  // The tilted rays (docs/safety.md, "A sensor for the blind spot") are a
  // sensor, trained and evaluated with; the shield then uses them too.
  static const std::vector<SafetyVariant> v = {
      {"", "", false, false, nullptr},
      {"shield", "", true, true, nullptr},
      {"tilted", "", false, false, [](env::EnvConfig& c) { c.tilted_rays = true; }},
      {"tilted_shield", "tilted", true, true, [](env::EnvConfig& c) { c.tilted_rays = true; }},
  };
  return v;
}

const std::vector<std::string>& safety_algos() {
  static const std::vector<std::string> a = {"sac", "ppo"};
  return a;
}

const std::vector<std::string>& safety_presets() {
  static const std::vector<std::string> p = {"tuned", "tuned-lag"};
  return p;
}

const std::vector<std::string>& sample_efficiency_algos() {
  static const std::vector<std::string> algos = {"sac", "redq", "crossq"};
  return algos;
}

env::EnvConfig transfer_eval_env() {
  env::EnvConfig c;
  c.dynamics = env::Dynamics::quadrotor;
  return c;
}

const std::vector<std::string>& transfer_variants() {
  static const std::vector<std::string> v = {"dr", "quadrotor"};
  return v;
}

void StudyOptions::validate() const {
  if (seeds.empty()) throw std::invalid_argument("seeds: need at least one seed");
  std::set<std::uint64_t> seen;
  for (auto seed : seeds)
    if (!seen.insert(seed).second)
      throw std::invalid_argument("seeds: seed " + std::to_string(seed) + " is listed twice");
  if (steps < 1 || steps > kMaxSteps)
    throw std::invalid_argument("steps = " + std::to_string(steps) + ": must be in [1, " + std::to_string(kMaxSteps) + "]");
  if (robustness_seeds < 1 || density_seeds < 1) throw std::invalid_argument("seed counts must be >= 1");
  std::set<std::uint64_t> seen_retrain;
  for (auto seed : retrain_seeds)
    if (!seen_retrain.insert(seed).second)
      throw std::invalid_argument("retrain seeds: seed " + std::to_string(seed) + " is listed twice");
  if (ablation_seeds < 0) throw std::invalid_argument("ablation seeds = " + std::to_string(ablation_seeds) + ": must be >= 0 (0: every seed)");
  if (presets.empty()) throw std::invalid_argument("presets: need at least one preset (allowed: paper, tuned)");
  std::set<std::string> seen_presets;
  for (const auto& p : presets) {
    check_preset(p);
    if (!seen_presets.insert(p).second) throw std::invalid_argument("presets: preset '" + p + "' is listed twice");
  }
  std::set<std::string> seen_algos;
  for (const auto& a : algos) {
    check_algorithm(a);
    // Twice would plan the same run directory twice, and run it twice at once with --jobs.
    if (!seen_algos.insert(a).second) throw std::invalid_argument("algos: '" + a + "' is listed twice");
  }
  std::set<std::string> override_keys;
  for (const auto& ov : overrides)
    if (!override_keys.insert(ov.substr(0, ov.find('='))).second)
      throw std::invalid_argument("--set " + ov.substr(0, ov.find('=')) + ": given twice; give each hyperparameter once");
  for (const auto& ov : overrides) {
    const auto [algo, key_value] = split_study_override(ov);
    for (const auto& p : presets) {
      if (!has_preset(algo, p)) continue;
      nlohmann::json probe = preset_config(algo, p);
      apply_override(probe, key_value);  // refuses unknown keys and wrong kinds now
    }
  }
}

const std::vector<std::string>& experiment_names() {
  static const std::vector<std::string> names = {"main",    "ablation", "robustness",        "efficiency", "density",
                                                  "transfer", "safety", "sample_efficiency", "all"};
  return names;
}

const std::vector<Condition>& robustness_conditions() {
  static const std::vector<Condition> c = {
      {"noise5", 0.05, 0.0}, {"noise10", 0.10, 0.0}, {"wind05", 0.0, 0.5}, {"noise5_wind03", 0.05, 0.3}};
  return c;
}

const std::vector<std::string>& ablation_modes() {
  static const std::vector<std::string> modes = {"no_energy", "no_bat_scale", "standard"};
  return modes;
}

const std::vector<int>& density_levels() {
  static const std::vector<int> levels = {4, 8, 12, 16};
  return levels;
}

std::vector<PlannedRun> plan_experiment(const std::string& name, const StudyOptions& o) {
  o.validate();
  const auto& names = experiment_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string allowed;
    for (const auto& n : names) allowed += (allowed.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown experiment '" + name + "' (allowed: " + allowed + ")");
  }
  std::vector<PlannedRun> runs;
  if (name == "safety") {  // its own runs only: no main runs
    plan_safety(o, runs);
    return runs;
  }
  // Ablation's "full" mode, robustness's clean condition, efficiency's curves
  // and density's k = 8 all come from the main runs; sample_efficiency is a
  // group of its own.
  if (name == "sample_efficiency")
    plan_sample_efficiency(o, runs);
  else
    plan_main(o, runs);
  if (name == "ablation" || name == "all") plan_ablation(o, runs);
  if (name == "robustness" || name == "all") plan_robustness(o, runs);
  if (name == "density" || name == "all") plan_density(o, runs);
  // Beyond the paper's study: not part of "all".
  if (name == "transfer") plan_transfer(o, runs);
  if (name == "ablation" || name == "robustness") {
    // only SAC's main runs are needed there
    std::erase_if(runs, [](const PlannedRun& r) { return r.run.group == RunGroup::main && r.run.algo != "sac"; });
  }
  // An override that reaches no run would be ignored without a word.
  for (const auto& ov : o.overrides) {
    const std::string algo = split_study_override(ov).first;
    if (std::none_of(runs.begin(), runs.end(), [&](const PlannedRun& r) { return r.run.algo == algo; })) {
      std::set<std::string> trained;
      for (const auto& r : runs)
        if (r.spec.trains()) trained.insert(r.run.algo);
      std::string names;
      for (const auto& a : trained) names += (names.empty() ? "" : ", ") + a;
      throw std::invalid_argument("--set " + ov + ": experiment " + name + " trains no " + algo + " run (it trains " +
                                  names + ")");
    }
  }
  return runs;
}

}  // namespace ag::apps
