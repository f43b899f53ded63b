#pragma once
// The algorithms the tools know, their presets as JSON, key=value overrides,
// and construction of an agent for the drone from a resolved configuration.
//
// A configuration round-trips through JSON field by field, the fields and
// their order being the Config's own table (rl/config_fields.hpp), so the
// resolved hyperparameters written into a run are exactly the ones it
// trained with. An algorithm is one line of the table in algorithms.cpp.
#include <aerograd/env/drone_gym.hpp>
#include <aerograd/rl/agent.hpp>

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ag::apps {

const std::vector<std::string>& algorithm_names();  // sac, td3, crossq, redq, droq, ppo, dqn
const std::vector<std::string>& preset_names();     // paper, tuned, tuned-lag
// The presets an algorithm has: paper and tuned, and tuned-lag for sac and ppo.
const std::vector<std::string>& algorithm_presets(const std::string& algo);

// Throws std::invalid_argument naming the value and the allowed ones.
void check_algorithm(const std::string& algo);
void check_preset(const std::string& preset);

// The preset's hyperparameters as a JSON object.
nlohmann::json preset_config(const std::string& algo, const std::string& preset);

// The drone's actions an algorithm takes: discrete for DQN, continuous for the others.
env::DroneGymEnv::Actions drone_actions(const std::string& algo);

// Applies "key=value" to a configuration: the key must exist, the value must
// parse as JSON of the same kind (number, bool, string, array); anything else
// throws std::invalid_argument naming the key and what is allowed. Strings
// may be given without quotes.
void apply_override(nlohmann::json& config, const std::string& key_value);

// The command line's `--set` list of one run (train): each key once, applied
// in order with apply_override. Refused (std::invalid_argument naming the
// --set) when a key is given twice or when `algo` has no hyperparameters
// (astar, random).
void apply_overrides(const std::string& algo, nlohmann::json& config, const std::vector<std::string>& overrides);

// A study's `--set` item "algo.key=value" (experiment): the algorithm (one
// of algorithm_names()) and "key=value"; std::invalid_argument otherwise.
std::pair<std::string, std::string> split_study_override(const std::string& item);

// The memory an agent of this configuration takes (networks with their
// gradients, optimiser moments and target copies, the replay buffer or
// rollout, one update's activations), estimated from above. Refused with
// std::invalid_argument naming the field that needs the most, and both
// figures, when it exceeds agent_memory_limit(). make_agent checks it.
void check_agent_memory(const std::string& algo, const nlohmann::json& config);
// The smallest of kMaxAgentBytes, the machine's physical memory and the
// memory limit of the process's control group (cgroup v1 or v2), if any.
inline constexpr double kMaxAgentBytes = 64.0 * (1ull << 30);  // 64 GiB
double agent_memory_limit();
// A cgroup memory-limit file's text as bytes: "max" (v2's no limit), an empty
// or unreadable text: infinity.
double memory_limit_from_cgroup_text(std::string_view text);
// The estimate check_agent_memory compares with the limit, in bytes; `algo`
// one of algorithm_names() (std::invalid_argument otherwise).
double agent_memory_bytes(const std::string& algo, const nlohmann::json& config);
// `jobs` agents run at once (experiment --jobs): the `jobs` largest of
// `agents` (bytes from agent_memory_bytes, run id) must fit together in
// agent_memory_limit(); std::invalid_argument naming --jobs and the largest run.
void check_memory_at_once(std::vector<std::pair<double, std::string>> agents, int jobs);

// Parses and validates the configuration without building anything.
void validate_algo_config(const std::string& algo, const nlohmann::json& config);

// The configuration with every key present: a missing key takes its default,
// as the agent would read it (std::invalid_argument on a bad value).
nlohmann::json resolved_algo_config(const std::string& algo, const nlohmann::json& config);

// Parses and validates the configuration (std::invalid_argument naming the
// field on a bad value) and builds the agent for the drone's spaces
// (env/drone_gym.hpp: the observation of `env`, 16 values or 24 with
// tilted_rays; drone_actions(algo)).
std::unique_ptr<rl::Agent> make_agent(const std::string& algo, const nlohmann::json& config, std::uint64_t seed,
                                      const env::EnvConfig& env = {});

}  // namespace ag::apps
