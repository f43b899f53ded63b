#pragma once
// The algorithms the tools know, their presets as JSON, key=value overrides,
// and construction of an agent from a resolved configuration.
//
// A configuration round-trips through JSON field by field, so the resolved
// hyperparameters written into a run are exactly the ones it trained with.
#include <aerograd/rl/agent.hpp>

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace ag::apps {

const std::vector<std::string>& algorithm_names();  // sac, td3, ppo, dqn
const std::vector<std::string>& preset_names();     // paper, tuned

// Throws std::invalid_argument naming the value and the allowed ones.
void check_algorithm(const std::string& algo);
void check_preset(const std::string& preset);

// The preset's hyperparameters as a JSON object.
nlohmann::json preset_config(const std::string& algo, const std::string& preset);

// Applies "key=value" to a configuration: the key must exist, the value must
// parse as JSON of the same kind (number, bool, string, array); anything else
// throws std::invalid_argument naming the key and what is allowed. Strings
// may be given without quotes.
void apply_override(nlohmann::json& config, const std::string& key_value);

// Parses and validates the configuration without building anything.
void validate_algo_config(const std::string& algo, const nlohmann::json& config);

// The configuration with every key present: a missing key takes its default,
// as the agent would read it (std::invalid_argument on a bad value).
nlohmann::json resolved_algo_config(const std::string& algo, const nlohmann::json& config);

// Parses and validates the configuration (std::invalid_argument naming the
// field on a bad value) and builds the agent.
std::unique_ptr<rl::Agent> make_agent(const std::string& algo, const nlohmann::json& config, std::uint64_t seed);

}  // namespace ag::apps
