#include "algorithms.hpp"

#include <aerograd/env/drone_env.hpp>
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include "run_files.hpp"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <concepts>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <string_view>

#include <unistd.h>

namespace ag::apps {
namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

bool fits_int(const nlohmann::json& v) {
  if (!v.is_number_integer()) return false;
  if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= static_cast<std::uint64_t>(INT32_MAX);
  const auto x = v.get<std::int64_t>();
  return x >= INT32_MIN && x <= INT32_MAX;
}

// Each value must have its default's type: an integer field takes an integer
// that fits (converting a float such as 1e300 to an integer is undefined),
// an integer list integers.
void check_integer_fields(const nlohmann::json& j, const nlohmann::json& defaults, const char* algo) {
  for (const auto& [key, value] : j.items()) {
    if (!defaults.contains(key)) continue;  // refused below as unknown
    const nlohmann::json& d = defaults.at(key);
    const bool integer_list = d.is_array() && !d.empty() && d.front().is_number_integer();
    if ((d.is_number_integer() && !fits_int(value)) ||
        (integer_list && (!value.is_array() || !std::all_of(value.begin(), value.end(), fits_int))))
      throw std::invalid_argument(std::string(algo) + " configuration: " + key + " = " + value.dump() + ": expected " +
                                  (integer_list ? "a list of integers" : "an integer") + " within 32 bits");
  }
}

// Hyperparameters that had another name in one agent: one name per concept
// now, and the old one refused with the new one named.
const std::map<std::string, std::string>& renamed_keys() {
  static const std::map<std::string, std::string> renamed = {
      {"buffer_capacity", "replay_capacity"}, {"warmup_steps", "warmup"}, {"max_grad_norm", "grad_clip_norm"}};
  return renamed;
}

void refuse_renamed(const std::string& key, const std::string& where) {
  const auto r = renamed_keys().find(key);
  if (r != renamed_keys().end())
    throw std::invalid_argument(where + "'" + key + "' is now called '" + r->second + "'");
}

// ---- a configuration's JSON, generated from its field table (rl/config_fields.hpp)

// Writes every field: numbers, flags and lists as JSON values, a choice as its
// name; a section (rl/config_fields.hpp) only when its flag is on, unless
// `every_section` (the key list with every default, for the type checks).
class JsonWriter {
 public:
  explicit JsonWriter(nlohmann::json& j, bool every_section = false) : j_(j), every_section_(every_section) {}
  template <class T>
  void field(const char* name, const T& value) {
    j_[name] = value;
  }
  template <class T>
  void field(const char* name, const T& value, const rl::Rule&) {
    j_[name] = value;
  }
  template <class T>
  void field(const char* name, const std::vector<T>& value, const rl::ListRule&) {
    j_[name] = value;
  }
  template <class E>
  void field(const char* name, const E& value, const rl::EnumNames<E>& names) {
    for (const auto& [v, text] : names)
      if (v == value) j_[name] = text;
  }
  template <class T>
  void check(bool, const std::string&, const T&, const std::string&) {}
  template <class Body>
  void section(const char* name, bool on, Body&& body) {
    if (!on && !every_section_) return;
    j_[name] = on;
    body();
  }

 private:
  nlohmann::json& j_;
  bool every_section_;
};

// Reads the fields `j` holds into a configuration; a missing key keeps the
// field's default, the paper preset's value: every option added later is off
// by default, so a config.json written before an option existed reads as the
// run was made.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& j, const char* algo) : j_(j), algo_(algo) {}
  template <class T>
  void field(const char* name, T& value) {
    read(name, value);
  }
  template <class T>
  void field(const char* name, T& value, const rl::Rule&) {
    read(name, value);
  }
  template <class T>
  void field(const char* name, std::vector<T>& value, const rl::ListRule&) {
    read(name, value);
  }
  template <class E>
  void field(const char* name, E& value, const rl::EnumNames<E>& names) {
    if (!j_.contains(name)) return;
    const nlohmann::json& v = j_.at(name);
    std::string allowed;
    for (const auto& [e, text] : names) {
      if (v.is_string() && v.get<std::string>() == text) {
        value = e;
        return;
      }
      allowed += (allowed.empty() ? "" : ", ") + std::string(text);
    }
    throw std::invalid_argument(std::string(algo_) + " configuration: " + name + " = " + v.dump() +
                                ": not a known name (allowed: " + allowed + ")");
  }
  template <class T>
  void check(bool, const std::string&, const T&, const std::string&) {}
  template <class Body>
  void section(const char* name, bool& on, Body&& body) {
    read(name, on);
    body();
  }

 private:
  template <class T>
  void read(const char* name, T& value) {
    if (!j_.contains(name)) return;
    try {
      value = j_.at(name).get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument(std::string(algo_) + " configuration: " + name + ": " + e.what());
    }
  }
  const nlohmann::json& j_;
  const char* algo_;
};

template <class Config>
nlohmann::json config_json(const Config& c, bool every_section = false) {
  nlohmann::json j = nlohmann::json::object();
  JsonWriter w(j, every_section);
  Config::fields(c, w);
  return j;
}

template <class Config>
Config parse_config(const nlohmann::json& j, const char* algo) {
  if (!j.is_object())
    throw std::invalid_argument(std::string(algo) + " configuration: expected an object of hyperparameters, got " +
                                j.dump());
  for (const auto& [key, value] : j.items()) refuse_renamed(key, std::string(algo) + " configuration: ");
  check_integer_fields(j, config_json(Config{}, /*every_section=*/true), algo);
  // Unknown keys would be silently ignored: refuse them.
  const std::vector<std::string> keys = rl::field_names<Config>();
  for (const auto& [key, value] : j.items())
    if (std::find(keys.begin(), keys.end(), key) == keys.end())
      throw std::invalid_argument(std::string(algo) + " configuration: unknown key '" + key + "'");
  Config c;
  JsonReader r(j, algo);
  Config::fields(c, r);
  c.validate();
  return c;
}

const char* kind(const nlohmann::json& v) {
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}

// ---- the memory an agent takes, estimated from above

// Floats of an MLP in -> hidden... -> out: weights and biases.
double mlp_floats(double in, const std::vector<int>& hidden, double out) {
  double n = 0, prev = in;
  for (int h : hidden) {
    n += (prev + 1) * h;
    prev = h;
  }
  return n + (prev + 1) * out;
}

// Values of one forward pass of one row: every layer's width.
double mlp_widths(double in, const std::vector<int>& hidden, double out) {
  double n = in + out;
  for (int h : hidden) n += h;
  return n;
}

std::string hidden_text(const std::vector<int>& hidden) { return nlohmann::json(hidden).dump(); }

struct MemoryPart {
  std::string field;  // what to name: "hidden = [...]", "replay_capacity = N", ...
  std::string what;   // what it sizes
  double bytes;
};

std::string gib(double bytes) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / double(1ull << 30));
  return buf;
}

// Each tape node keeps a value and a gradient, a layer makes about three
// nodes (product, bias, activation), and an update runs about eight forward
// passes (online and target networks, current and next observations).
constexpr double kActivationFactor = 2 * 3 * 8;
constexpr double kFloat = sizeof(float);
constexpr double kObs = env::kObsDim, kAct = env::kActDim;

// A replay buffer row: obs, next_obs, action, reward, terminated, truncated,
// the discrete index, the per-slot discount.
double replay_bytes(double capacity, double act_dim) { return capacity * (2 * kObs + act_dim + 5) * kFloat; }
// The n-step ring of pending decisions (observations in double).
double ring_bytes(double n_step) { return n_step * (2 * kObs + kAct + 8) * sizeof(double); }

template <class Config>
std::vector<MemoryPart> off_policy_parts(const Config& c, double network_floats, double widths, double act_dim) {
  return {{"hidden = " + hidden_text(c.hidden), "the networks with gradients, Adam moments and targets",
           network_floats * kFloat},
          {"replay_capacity = " + std::to_string(c.replay_capacity), "the replay buffer",
           replay_bytes(static_cast<double>(c.replay_capacity), act_dim)},
          {"batch_size = " + std::to_string(c.batch_size) + " (with hidden = " + hidden_text(c.hidden) + ")",
           "one update's activations", static_cast<double>(c.batch_size) * widths * kActivationFactor * kFloat},
          {"n_step = " + std::to_string(c.n_step), "the n-step ring", ring_bytes(c.n_step)}};
}

std::vector<MemoryPart> memory_parts(const rl::SacConfig& c) {
  // SAC-Lag: a third critic (the cost's, with its target) and a cost column in the buffer.
  const double critics = c.lagrangian ? 3 : 2;
  const double actor = mlp_floats(kObs, c.hidden, 2 * kAct), critic = mlp_floats(kObs + kAct, c.hidden, 1);
  const double widths = mlp_widths(kObs, c.hidden, 2 * kAct) + critics * mlp_widths(kObs + kAct, c.hidden, 1);
  auto parts = off_policy_parts(c, 4 * actor + critics * 5 * critic, widths, kAct);
  if (c.lagrangian) parts[1].bytes += static_cast<double>(c.replay_capacity) * kFloat;
  return parts;
}

std::vector<MemoryPart> memory_parts(const rl::Td3Config& c) {
  const double actor = mlp_floats(kObs, c.hidden, kAct), critic = mlp_floats(kObs + kAct, c.hidden, 1);
  const double widths = mlp_widths(kObs, c.hidden, kAct) + 2 * mlp_widths(kObs + kAct, c.hidden, 1);
  return off_policy_parts(c, 5 * actor + 2 * 5 * critic, widths, kAct);
}

std::vector<MemoryPart> memory_parts(const rl::CrossQConfig& c) {
  // No target networks; the joint forward runs twice the batch through the critics.
  const double actor = mlp_floats(kObs, c.hidden, 2 * kAct), critic = mlp_floats(kObs + kAct, c.critic_hidden, 1);
  const double widths = mlp_widths(kObs, c.hidden, 2 * kAct) + 2 * 2 * 2 * mlp_widths(kObs + kAct, c.critic_hidden, 1);
  std::vector<MemoryPart> parts = off_policy_parts(c, 4 * actor + 2 * 4 * critic, widths, kAct);
  parts.front().field += " and critic_hidden = " + hidden_text(c.critic_hidden);
  return parts;
}

std::vector<MemoryPart> memory_parts(const rl::RedqConfig& c) {
  // N critics and their N targets.
  const double n = c.ensemble_size;
  const double actor = mlp_floats(kObs, c.hidden, 2 * kAct), critic = mlp_floats(kObs + kAct, c.hidden, 1);
  const double widths = mlp_widths(kObs, c.hidden, 2 * kAct) + n * mlp_widths(kObs + kAct, c.hidden, 1);
  return off_policy_parts(c, 4 * actor + n * 5 * critic, widths, kAct);
}

std::vector<MemoryPart> memory_parts(const rl::DroqConfig& c) {
  const double actor = mlp_floats(kObs, c.hidden, 2 * kAct), critic = mlp_floats(kObs + kAct, c.hidden, 1);
  // Each hidden layer adds its dropout and layer-norm values to the critics' passes.
  const double widths = mlp_widths(kObs, c.hidden, 2 * kAct) + 2 * 3 * mlp_widths(kObs + kAct, c.hidden, 1);
  return off_policy_parts(c, 4 * actor + 2 * 5 * critic, widths, kAct);
}

std::vector<MemoryPart> memory_parts(const rl::DqnConfig& c) {
  const double out = env::kNumDiscreteActions + 1;
  return off_policy_parts(c, 5 * mlp_floats(kObs, c.hidden, out), mlp_widths(kObs, c.hidden, out), 1);
}

std::vector<MemoryPart> memory_parts(const rl::PpoConfig& c) {
  // PPO-Lag: a second value network (the cost's) and 5 more floats a rollout step.
  const double values = c.lagrangian ? 2 : 1;
  const double nets = mlp_floats(kObs, c.hidden, kAct) + values * mlp_floats(kObs, c.hidden, 1);
  const double widths = mlp_widths(kObs, c.hidden, kAct) + values * mlp_widths(kObs, c.hidden, 1);
  // The rollout: obs, actions, log-probabilities, rewards, values, flags,
  // advantages and returns; its values are computed over the whole of it.
  const double rows = std::max(c.n_steps, c.minibatch_size);
  return {{"hidden = " + hidden_text(c.hidden), "the networks with gradients and Adam moments", 4 * nets * kFloat},
          {"n_steps = " + std::to_string(c.n_steps), "the rollout",
           static_cast<double>(c.n_steps) * (2 * kObs + kAct + (c.lagrangian ? 15 : 10)) * kFloat},
          {"n_steps = " + std::to_string(c.n_steps) + " (with hidden = " + hidden_text(c.hidden) + ")",
           "one update's activations", rows * widths * kActivationFactor * kFloat}};
}

double total_bytes(const std::vector<MemoryPart>& parts) {
  double total = 0;
  for (const auto& p : parts) total += p.bytes;
  return total;
}

void check_memory(const char* algo, const std::vector<MemoryPart>& parts) {
  const double total = total_bytes(parts);
  const MemoryPart* largest = &parts.front();
  for (const auto& p : parts)
    if (p.bytes > largest->bytes) largest = &p;
  const double limit = agent_memory_limit();
  if (!(total <= limit))
    throw std::invalid_argument(std::string(algo) + " configuration: " + largest->field + ": " + largest->what +
                                " would take about " + gib(largest->bytes) + ", the agent about " + gib(total) +
                                " in all; at most " + gib(limit) +
                                " is allowed (the smallest of 64 GiB, the machine's physical memory and its"
                                " control group's limit)");
}

// ---- the algorithms: each one line of the table below, generated from its
// Config (field table, presets) and Agent (constructor from the drone's spaces)

struct Algorithm {
  std::string name;
  env::DroneGymEnv::Actions actions;
  std::vector<std::string> presets;  // those of preset_names() it has
  std::function<nlohmann::json(const std::string& preset)> preset;  // one of `presets`
  std::function<nlohmann::json(const nlohmann::json&)> resolved;  // parsed, validated, every key present
  std::function<std::vector<MemoryPart>(const nlohmann::json&)> memory;
  std::function<std::unique_ptr<rl::Agent>(const nlohmann::json&, std::uint64_t seed, const env::EnvConfig&)> make;
};

// Every algorithm has paper and tuned; the ones whose Config has a
// Lagrangian variant (SAC, PPO) also tuned-lag.
template <class Config>
std::vector<std::string> presets_of() {
  if constexpr (requires { { Config::tuned_lag() } -> std::same_as<Config>; })
    return {"paper", "tuned", "tuned-lag"};
  else
    return {"paper", "tuned"};
}

template <class Config>
Config preset_of(const std::string& preset) {
  if constexpr (requires { { Config::tuned_lag() } -> std::same_as<Config>; })
    if (preset == "tuned-lag") return Config::tuned_lag();
  return preset == "paper" ? Config::paper() : Config::tuned();
}

template <class Config, class AgentType>
Algorithm algorithm(const char* name, env::DroneGymEnv::Actions actions) {
  return {name,
          actions,
          presets_of<Config>(),
          [](const std::string& preset) { return config_json(preset_of<Config>(preset)); },
          [name](const nlohmann::json& j) { return config_json(parse_config<Config>(j, name)); },
          [name](const nlohmann::json& j) { return memory_parts(parse_config<Config>(j, name)); },
          [name, actions](const nlohmann::json& j, std::uint64_t seed,
                          const env::EnvConfig& env) -> std::unique_ptr<rl::Agent> {
            Config config = parse_config<Config>(j, name);
            // An obs_scale of the contract's 16 values leaves the tilted rays'
            // readings as they are (factor 1, as the horizontal rays' in the
            // tuned presets): the presets serve either sensor set.
            if constexpr (requires { config.obs_scale; }) {
              if (env.tilted_rays && config.obs_scale.size() == static_cast<std::size_t>(env::kObsDim))
                config.obs_scale.resize(static_cast<std::size_t>(env::kTiltedObsDim), 1.0);
            }
            return std::make_unique<AgentType>(config, env::DroneGymEnv::observation_box(env),
                                               env::DroneGymEnv::action_space_of(actions), seed);
          }};
}

const std::vector<Algorithm>& algorithms() {
  using A = env::DroneGymEnv::Actions;
  static const std::vector<Algorithm> table = {
      algorithm<rl::SacConfig, rl::SacAgent>("sac", A::continuous),
      algorithm<rl::Td3Config, rl::Td3Agent>("td3", A::continuous),
      algorithm<rl::CrossQConfig, rl::CrossQAgent>("crossq", A::continuous),
      algorithm<rl::RedqConfig, rl::RedqAgent>("redq", A::continuous),
      algorithm<rl::DroqConfig, rl::DroqAgent>("droq", A::continuous),
      algorithm<rl::PpoConfig, rl::PpoAgent>("ppo", A::continuous),
      algorithm<rl::DqnConfig, rl::DqnAgent>("dqn", A::discrete),
  };
  return table;
}

const Algorithm& find_algorithm(const std::string& algo) {
  check_algorithm(algo);
  for (const Algorithm& a : algorithms())
    if (a.name == algo) return a;
  throw std::logic_error("algorithm '" + algo + "' is named but not in the table");
}

}  // namespace

const std::vector<std::string>& algorithm_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Algorithm& a : algorithms()) n.push_back(a.name);
    return n;
  }();
  return names;
}

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"paper", "tuned", "tuned-lag"};
  return names;
}

const std::vector<std::string>& algorithm_presets(const std::string& algo) { return find_algorithm(algo).presets; }

void check_algorithm(const std::string& algo) {
  const auto& n = algorithm_names();
  if (std::find(n.begin(), n.end(), algo) == n.end())
    throw std::invalid_argument("unknown algorithm '" + algo + "' (allowed: " + joined(n) + ")");
}

void check_preset(const std::string& preset) {
  const auto& n = preset_names();
  if (std::find(n.begin(), n.end(), preset) == n.end())
    throw std::invalid_argument("unknown preset '" + preset + "' (allowed: " + joined(n) + ")");
}

nlohmann::json preset_config(const std::string& algo, const std::string& preset) {
  const Algorithm& a = find_algorithm(algo);
  check_preset(preset);
  if (std::find(a.presets.begin(), a.presets.end(), preset) == a.presets.end())
    throw std::invalid_argument("preset '" + preset + "' does not exist for " + algo + " (allowed: " +
                                joined(a.presets) + ")");
  return a.preset(preset);
}

env::DroneGymEnv::Actions drone_actions(const std::string& algo) { return find_algorithm(algo).actions; }

void apply_override(nlohmann::json& config, const std::string& key_value) {
  const auto eq = key_value.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("override '" + key_value + "' must have the form key=value");
  const std::string key = key_value.substr(0, eq);
  const std::string text = key_value.substr(eq + 1);
  if (!config.contains(key)) {
    refuse_renamed(key, "hyperparameter ");
    std::vector<std::string> keys;
    for (const auto& [k, v] : config.items()) keys.push_back(k);
    throw std::invalid_argument("unknown hyperparameter '" + key + "' (allowed: " + joined(keys) + ")");
  }
  nlohmann::json value = nlohmann::json::parse(text, json_read_limits("hyperparameter '" + key + "'"),
                                               /*allow_exceptions=*/false);
  if (value.is_discarded()) {
    value = text;  // a bare word: a string
    try {
      (void)value.dump();  // JSON strings are UTF-8
    } catch (const nlohmann::json::exception&) {
      throw std::invalid_argument("hyperparameter '" + key + "': the value is not valid UTF-8 text");
    }
  }
  nlohmann::json& slot = config[key];
  const bool same_kind = (slot.is_number() && value.is_number()) || (slot.is_boolean() && value.is_boolean()) ||
                         (slot.is_string() && value.is_string()) || (slot.is_array() && value.is_array());
  if (!same_kind)
    throw std::invalid_argument("hyperparameter '" + key + "' = '" + text + "': expected " + kind(slot));
  if (slot.is_number_integer() && !value.is_number_integer())
    throw std::invalid_argument("hyperparameter '" + key + "' = '" + text + "': expected an integer");
  slot = value;
}

void apply_overrides(const std::string& algo, nlohmann::json& config, const std::vector<std::string>& overrides) {
  if (overrides.empty()) return;
  if (algo == "astar" || algo == "random")
    throw std::invalid_argument("--set " + overrides.front() + ": " + algo + " has no hyperparameters");
  std::set<std::string> keys;
  for (const auto& kv : overrides)
    if (!keys.insert(kv.substr(0, kv.find('='))).second)
      throw std::invalid_argument("--set " + kv.substr(0, kv.find('=')) +
                                  ": given twice; give each hyperparameter once");
  for (const auto& kv : overrides) apply_override(config, kv);
}

std::pair<std::string, std::string> split_study_override(const std::string& item) {
  const auto dot = item.substr(0, item.find('=')).find('.');  // the dot of the key, not of the value
  if (dot == std::string::npos || dot == 0)
    throw std::invalid_argument("--set '" + item + "': expected algo.key=value, e.g. sac.auto_alpha=true");
  std::string algo = item.substr(0, dot);
  if (algo == "astar" || algo == "random")
    throw std::invalid_argument("--set '" + item + "': " + algo + " has no hyperparameters");
  check_algorithm(algo);
  return {algo, item.substr(dot + 1)};
}

namespace {

// The memory parts of a learner's configuration (`algo` checked).
std::vector<MemoryPart> memory_parts_for(const std::string& algo, const nlohmann::json& config) {
  return find_algorithm(algo).memory(config);
}

}  // namespace

double memory_limit_from_cgroup_text(std::string_view text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string_view::npos)
    return std::numeric_limits<double>::infinity();  // "max" (cgroup v2), or nothing to read
  return std::stod(std::string(text));
}

namespace {

namespace fs = std::filesystem;

// Kernel files of a line or a few; read bounded all the same (io/file_io.hpp).
constexpr std::size_t kMaxKernelLineBytes = 4096;
constexpr std::uintmax_t kMaxKernelFileBytes = 1u << 20;

double read_cgroup_limit(const fs::path& file) {
  std::string text;
  try {
    io::LineReader in(file, kMaxKernelLineBytes, kMaxKernelFileBytes);
    if (!in.next(text)) text.clear();
  } catch (const std::runtime_error&) {
    return std::numeric_limits<double>::infinity();  // no such file: no limit there
  }
  return memory_limit_from_cgroup_text(text);
}

// The memory limits of this process's control groups: cgroup v2's memory.max
// and v1's memory.limit_in_bytes, at the root of the mount (what a container
// sees as its own) and at the process's own group below it.
double cgroup_memory_limit() {
  double limit = std::numeric_limits<double>::infinity();
  limit = std::min(limit, read_cgroup_limit("/sys/fs/cgroup/memory.max"));
  limit = std::min(limit, read_cgroup_limit("/sys/fs/cgroup/memory/memory.limit_in_bytes"));
  std::vector<std::string> lines;
  try {
    io::LineReader groups("/proc/self/cgroup", kMaxKernelLineBytes, kMaxKernelFileBytes);
    for (std::string line; groups.next(line);) lines.push_back(line);
  } catch (const std::runtime_error&) {
  }
  for (const std::string& line : lines) {
    const auto first = line.find(':'), second = line.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1), path = line.substr(second + 1);
    if (path.empty() || path.front() != '/' || path.find("..") != std::string::npos) continue;
    if (controllers.empty()) limit = std::min(limit, read_cgroup_limit("/sys/fs/cgroup" + path + "/memory.max"));
    if (controllers == "memory")
      limit = std::min(limit, read_cgroup_limit("/sys/fs/cgroup/memory" + path + "/memory.limit_in_bytes"));
  }
  return limit;
}

}  // namespace

double agent_memory_limit() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  const double physical =
      pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : kMaxAgentBytes;
  return std::min({kMaxAgentBytes, physical, cgroup_memory_limit()});
}

double agent_memory_bytes(const std::string& algo, const nlohmann::json& config) {
  return total_bytes(memory_parts_for(algo, config));
}

void check_memory_at_once(std::vector<std::pair<double, std::string>> agents, int jobs) {
  std::sort(agents.begin(), agents.end(), std::greater<>());
  const std::size_t at_once = std::min<std::size_t>(agents.size(), static_cast<std::size_t>(std::max(jobs, 0)));
  double together = 0;
  for (std::size_t i = 0; i < at_once; ++i) together += agents[i].first;
  const double limit = agent_memory_limit();
  if (!(together <= limit))
    throw std::invalid_argument("--jobs " + std::to_string(jobs) + ": about " + gib(together) + " for the " +
                                std::to_string(at_once) + " largest agents together, at most " + gib(limit) +
                                " is allowed (the largest is run " + agents.front().second + "); run fewer at a time");
}

void check_agent_memory(const std::string& algo, const nlohmann::json& config) {
  check_memory(algo.c_str(), memory_parts_for(algo, config));
}

void validate_algo_config(const std::string& algo, const nlohmann::json& config) {
  (void)find_algorithm(algo).resolved(config);
}

nlohmann::json resolved_algo_config(const std::string& algo, const nlohmann::json& config) {
  return find_algorithm(algo).resolved(config);
}

std::unique_ptr<rl::Agent> make_agent(const std::string& algo, const nlohmann::json& config, std::uint64_t seed,
                                      const env::EnvConfig& env) {
  check_agent_memory(algo, config);  // a refusal naming the field, not std::bad_alloc or the OOM killer
  return find_algorithm(algo).make(config, seed, env);
}

}  // namespace ag::apps
