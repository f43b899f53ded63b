#pragma once
// A scenario: one explicit arena plus the configuration and seed to run it
// with, stored as JSON so that an episode can be replayed exactly
// (docs/environment.md describes the format).
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include <aerograd/env/drone_env.hpp>

namespace ag::env {

struct Scenario {
  Layout layout;
  EnvConfig config;        // defaults, overridden by the file's "config" object
  std::uint64_t seed = 0;  // seeds the step stream (wind, noise)
};

// Reads and validates a scenario. A missing, unreadable or non-JSON file
// throws std::runtime_error; a wrong, missing or unknown field throws
// std::invalid_argument naming the file and the field. The layout is checked
// as DroneEnv::reset_to would check it.
Scenario load_scenario(const std::filesystem::path& path);

// Parses a scenario from JSON; `source` names it in error messages.
Scenario scenario_from_json(const nlohmann::json& doc, const std::string& source);
nlohmann::json scenario_to_json(const Scenario& scenario);

// Writes the scenario (through a temporary file renamed into place);
// throws std::runtime_error if the file cannot be written.
void save_scenario(const Scenario& scenario, const std::filesystem::path& path);

}  // namespace ag::env
