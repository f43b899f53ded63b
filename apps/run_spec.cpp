#include "run_spec.hpp"

#include "algorithms.hpp"
#include "run_files.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace ag::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::vector<std::string> kPolicies = {"sac", "td3", "crossq", "redq", "droq", "ppo", "dqn", "astar", "random"};


template <class T>
T field(const json& j, const char* where, const char* key, const T& fallback) {
  if (!j.contains(key)) return fallback;
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    // A float (1e300) converted to an integer is undefined; a negative number
    // to an unsigned one wraps, and so does an integer beyond the field's
    // range (-4294967295 read as an int is 1): all are refused.
    const json& v = j.at(key);
    bool fits = false;
    if (v.is_number_unsigned()) {
      fits = v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    } else if (v.is_number_integer()) {  // a signed value (negative, or made so by normalise_numbers)
      const auto x = v.get<std::int64_t>();
      if constexpr (std::is_signed_v<T>)
        fits = x >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
               x <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
      else
        fits = x >= 0 && static_cast<std::uint64_t>(x) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    }
    if (!fits)
      throw std::invalid_argument(std::string(where) + "." + key + " = " + v.dump() + ": expected " +
                                  (std::is_signed_v<T> ? "an integer" : "a non-negative integer") + " in [" +
                                  std::to_string(std::numeric_limits<T>::min()) + ", " +
                                  std::to_string(std::numeric_limits<T>::max()) + "]");
  }
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw std::invalid_argument(std::string(where) + "." + key + " = " + j.at(key).dump() +
                                ": wrong type");
  }
}

void refuse_unknown(const json& j, const char* where, const std::vector<std::string>& known) {
  if (!j.is_object()) throw std::invalid_argument(std::string(where) + " must be a JSON object");
  for (const auto& [key, value] : j.items())
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string allowed;
      for (const auto& k : known) allowed += (allowed.empty() ? "" : ", ") + k;
      throw std::invalid_argument(std::string(where) + ": unknown key '" + key + "' (allowed: " + allowed + ")");
    }
}

}  // namespace

json env_config_to_json(const env::EnvConfig& c) {
  json j = {{"n_obstacles", c.n_obstacles},
            {"obstacle_radius", c.obstacle_radius},
            {"reward_mode", std::string(env::to_string(c.reward_mode))},
            {"sensor_noise", c.sensor_noise},
            {"wind_sigma", c.wind_sigma},
            {"max_steps", c.max_steps},
            {"domain_randomisation", c.domain_randomisation},
            {"obstacle_speed", c.obstacle_speed}};
  // Only when it is not the point mass: every run made before the quadrotor
  // existed keeps its config.json and its identity (config_hash).
  if (c.dynamics != env::Dynamics::point_mass) j["dynamics"] = std::string(env::to_string(c.dynamics));
  if (c.velocity_setpoint_only) j["velocity_setpoint_only"] = true;
  if (c.tilted_rays) j["tilted_rays"] = true;
  return j;
}

env::EnvConfig env_config_from_json(const json& j) {
  refuse_unknown(j, "env", {"n_obstacles", "obstacle_radius", "reward_mode", "sensor_noise", "wind_sigma",
                            "max_steps", "domain_randomisation", "obstacle_speed", "dynamics",
                            "velocity_setpoint_only", "tilted_rays"});
  env::EnvConfig c;
  c.n_obstacles = field(j, "env", "n_obstacles", c.n_obstacles);
  c.obstacle_radius = field(j, "env", "obstacle_radius", c.obstacle_radius);
  try {
    c.reward_mode = env::parse_reward_mode(field(j, "env", "reward_mode", std::string(env::to_string(c.reward_mode))));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("env.reward_mode: ") + e.what());
  }
  c.sensor_noise = field(j, "env", "sensor_noise", c.sensor_noise);
  c.wind_sigma = field(j, "env", "wind_sigma", c.wind_sigma);
  c.max_steps = field(j, "env", "max_steps", c.max_steps);
  c.domain_randomisation = field(j, "env", "domain_randomisation", c.domain_randomisation);
  c.obstacle_speed = field(j, "env", "obstacle_speed", c.obstacle_speed);
  try {
    c.dynamics = env::parse_dynamics(field(j, "env", "dynamics", std::string(env::to_string(c.dynamics))));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("env.dynamics: ") + e.what());
  }
  c.velocity_setpoint_only = field(j, "env", "velocity_setpoint_only", c.velocity_setpoint_only);
  c.tilted_rays = field(j, "env", "tilted_rays", c.tilted_rays);
  c.validate();
  return c;
}

void RunSpec::validate() const {
  if (std::find(kPolicies.begin(), kPolicies.end(), algo) == kPolicies.end())
    throw std::invalid_argument("unknown algorithm '" + algo + "' (allowed: sac, td3, crossq, redq, droq, ppo, dqn, astar, random)");
  if (trains() && steps < 1) throw std::invalid_argument("steps = " + std::to_string(steps) + ": must be >= 1");
  if (steps > kMaxSteps)
    throw std::invalid_argument("steps = " + std::to_string(steps) + ": must be at most " + std::to_string(kMaxSteps));
  if (eval_every > kMaxSteps)
    throw std::invalid_argument("eval_every = " + std::to_string(eval_every) + ": must be at most " +
                                std::to_string(kMaxSteps));
  if (!trains() && steps != 0)
    throw std::invalid_argument("steps = " + std::to_string(steps) + ": " +
                                (!evaluates_weights() ? algo : std::string("an evaluation run (weights_from)")) +
                                " does not train (use 0)");
  // Nothing given is ignored: a run that does not train has no hyperparameters.
  if (!trains() && !algo_config.empty())
    throw std::invalid_argument("algo_config: " +
                                (!evaluates_weights() ? algo + " has no hyperparameters"
                                                      : std::string("an evaluation run (weights_from) takes those of "
                                                                    "the run it evaluates")) +
                                " (give {} or leave it out)");
  if (eval_every < 0) throw std::invalid_argument("eval_every = " + std::to_string(eval_every) + ": must be >= 0");
  if (curve_episodes < 1 || curve_episodes > kMaxEpisodes)
    throw std::invalid_argument("curve_episodes = " + std::to_string(curve_episodes) + ": must be >= 1 and at most " +
                                std::to_string(kMaxEpisodes));
  if (eval_episodes < 1 || eval_episodes > kMaxEpisodes)
    throw std::invalid_argument("eval_episodes = " + std::to_string(eval_episodes) + ": must be >= 1 and at most " +
                                std::to_string(kMaxEpisodes));
  if (trajectories < 0 || trajectories > eval_episodes || trajectories > kMaxTrajectories)
    throw std::invalid_argument("trajectories = " + std::to_string(trajectories) +
                                ": must be in [0, eval_episodes] and at most " + std::to_string(kMaxTrajectories));
  train_env.validate();
  eval_env.validate();
  // The tilted rays are a sensor of the drone, not a condition it meets:
  // a policy is evaluated with the observation it was trained on.
  if (eval_env.tilted_rays != train_env.tilted_rays)
    throw std::invalid_argument(std::string("eval_env.tilted_rays = ") + (eval_env.tilted_rays ? "true" : "false") +
                                ": must equal train_env.tilted_rays (the policy's observation size)");
  if (!weights_from.empty() && !weights_run.empty())
    throw std::invalid_argument("weights_from = " + weights_from + " and weights_run = " + weights_run +
                                ": give one (a directory, or a run id of the same study)");
  if (!weights_run.empty()) {
    const fs::path id(weights_run);
    bool plain = id.is_relative() && std::distance(id.begin(), id.end()) == 2;
    for (const auto& part : id) plain = plain && part != "." && part != ".." && !part.empty();
    if (!plain)
      throw std::invalid_argument("weights_run = " + weights_run +
                                  ": must be a run id of the same study, GROUP/NAME (e.g. main/sac_s42)");
  }
  for (const auto& [name, c] : extra_evals) {
    if (name.empty() || name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
      throw std::invalid_argument("extra_evals name '" + name + "': use lower-case letters, digits and _");
    c.validate();
    if (c.tilted_rays != train_env.tilted_rays)
      throw std::invalid_argument("extra_evals." + name + ".tilted_rays: must equal train_env.tilted_rays");
  }
}

json to_json(const RunSpec& s) {
  json extra = json::object();
  for (const auto& [name, c] : s.extra_evals) extra[name] = env_config_to_json(c);
  json j = {{"algo", s.algo},
            {"preset", s.preset},
            {"seed", s.seed},
            {"steps", s.steps},
            {"algo_config", s.algo_config},
            {"train_env", env_config_to_json(s.train_env)},
            {"eval_env", env_config_to_json(s.eval_env)},
            {"eval_seed", s.eval_seed()},
            {"eval_every", s.eval_every},
            {"curve_episodes", s.curve_episodes},
            {"eval_episodes", s.eval_episodes},
            {"trajectories", s.trajectories},
            {"weights_from", s.weights_from},
            {"extra_evals", extra}};
  // Only when given: every other run keeps its config.json and identity.
  if (!s.weights_run.empty()) j["weights_run"] = s.weights_run;
  if (s.shield) j["shield"] = true;
  return j;
}

RunSpec read_run_spec(const fs::path& file) {
  try {
    RunSpec spec = run_spec_from_json(read_json(file));
    if (spec.trains()) validate_algo_config(spec.algo, spec.algo_config);
    return spec;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(file.string() + ": " + e.what());
  }
}

RunSpec run_spec_from_json(const json& j) {
  refuse_unknown(j, "run", {"algo", "preset", "seed", "steps", "algo_config", "train_env", "eval_env", "eval_seed",
                            "eval_every", "curve_episodes", "eval_episodes", "trajectories", "weights_from",
                            "weights_run", "extra_evals", "shield", "version", "commit", "build", "provenance"});
  RunSpec s;
  s.algo = field(j, "run", "algo", s.algo);
  s.preset = field(j, "run", "preset", s.preset);
  s.seed = field(j, "run", "seed", s.seed);
  s.steps = field(j, "run", "steps", s.steps);
  s.algo_config = j.value("algo_config", json::object());
  s.train_env = env_config_from_json(j.value("train_env", json::object()));
  s.eval_env = env_config_from_json(j.value("eval_env", json::object()));
  s.eval_every = field(j, "run", "eval_every", s.eval_every);
  s.curve_episodes = field(j, "run", "curve_episodes", s.curve_episodes);
  s.eval_episodes = field(j, "run", "eval_episodes", s.eval_episodes);
  s.trajectories = field(j, "run", "trajectories", s.trajectories);
  s.weights_from = field(j, "run", "weights_from", s.weights_from);
  s.shield = field(j, "run", "shield", s.shield);
  s.weights_run = field(j, "run", "weights_run", s.weights_run);
  if (j.contains("extra_evals")) {
    if (!j.at("extra_evals").is_object()) throw std::invalid_argument("run.extra_evals must be an object");
    for (const auto& [name, c] : j.at("extra_evals").items()) s.extra_evals.emplace_back(name, env_config_from_json(c));
  }
  s.validate();
  // eval_seed is written into config.json for the reader; it is always
  // seed + 9999 (paper 2.6) and cannot be chosen, so another value is refused
  // instead of ignored.
  if (j.contains("eval_seed")) {
    const auto given = field(j, "run", "eval_seed", s.eval_seed());
    if (given != s.eval_seed())
      throw std::invalid_argument("run.eval_seed = " + std::to_string(given) + ": the evaluation seed is always seed + "
                                  "9999 (here " + std::to_string(s.eval_seed()) + ") and cannot be chosen; leave it out");
  }
  return s;
}

}  // namespace ag::apps
