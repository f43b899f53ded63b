#include <aerograd/env/scenario.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <aerograd/env/json_read.hpp>
#include <aerograd/io/file_io.hpp>

namespace ag::env {

namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& source, const std::string& field, const std::string& rule) {
  throw std::invalid_argument(source + ": field '" + field + "' " + rule);
}

void refuse_unknown(const json& obj, const std::set<std::string>& allowed, const std::string& source,
                    const std::string& prefix) {
  for (const auto& [key, value] : obj.items()) {
    if (!allowed.count(key)) {
      std::string names;
      for (const auto& a : allowed) names += (names.empty() ? "" : ", ") + a;
      bad(source, prefix + key, "is not a known key (allowed: " + names + ")");
    }
  }
}

Vec3 read_vec3(const json& v, const std::string& source, const std::string& field) {
  if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
    bad(source, field, "must be an array of 3 numbers");
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

std::vector<Vec3> read_vec3_list(const json& v, const std::string& source, const std::string& field) {
  if (!v.is_array()) bad(source, field, "must be an array of [x, y, z] arrays");
  std::vector<Vec3> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(read_vec3(v[i], source, field + "[" + std::to_string(i) + "]"));
  return out;
}

double read_number(const json& v, const std::string& source, const std::string& field) {
  if (!v.is_number()) bad(source, field, "must be a number");
  return v.get<double>();
}

int read_int(const json& v, const std::string& source, const std::string& field) {
  if (!v.is_number_integer()) bad(source, field, "must be an integer");
  // An unsigned value beyond INT64_MAX would wrap to a negative one if read as signed.
  const bool fits = v.is_number_unsigned()
                        ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<int>::max())
                        : v.get<std::int64_t>() >= std::numeric_limits<int>::min() &&
                              v.get<std::int64_t>() <= std::numeric_limits<int>::max();
  if (!fits) bad(source, field, "= " + v.dump() + " is out of range for an int");
  return static_cast<int>(v.get<std::int64_t>());
}

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Scenario scenario_from_json(const json& doc, const std::string& source) {
  if (!doc.is_object()) throw std::invalid_argument(source + ": must hold a JSON object");
  refuse_unknown(doc, {"obstacles", "obstacle_velocities", "start", "goal", "config"}, source, "");
  for (const char* required : {"obstacles", "start", "goal"}) {
    if (!doc.contains(required)) bad(source, required, "is missing");
  }
  Scenario sc;
  sc.layout.obstacles = read_vec3_list(doc["obstacles"], source, "obstacles");
  if (doc.contains("obstacle_velocities"))
    sc.layout.obstacle_velocities = read_vec3_list(doc["obstacle_velocities"], source, "obstacle_velocities");
  sc.layout.start = read_vec3(doc["start"], source, "start");
  sc.layout.goal = read_vec3(doc["goal"], source, "goal");

  if (doc.contains("config")) {
    const json& c = doc["config"];
    if (!c.is_object()) bad(source, "config", "must be an object");
    refuse_unknown(c,
                   {"n_obstacles", "obstacle_radius", "reward_mode", "sensor_noise", "wind_sigma", "max_steps",
                    "domain_randomisation", "obstacle_speed", "dynamics", "velocity_setpoint_only", "tilted_rays", "seed"},
                   source, "config.");
    EnvConfig& cfg = sc.config;
    if (c.contains("n_obstacles")) cfg.n_obstacles = read_int(c["n_obstacles"], source, "config.n_obstacles");
    if (c.contains("obstacle_radius"))
      cfg.obstacle_radius = read_number(c["obstacle_radius"], source, "config.obstacle_radius");
    if (c.contains("reward_mode")) {
      if (!c["reward_mode"].is_string()) bad(source, "config.reward_mode", "must be a string");
      try {
        cfg.reward_mode = parse_reward_mode(c["reward_mode"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        bad(source, "config.reward_mode", std::string("is invalid: ") + e.what());
      }
    }
    if (c.contains("sensor_noise")) cfg.sensor_noise = read_number(c["sensor_noise"], source, "config.sensor_noise");
    if (c.contains("wind_sigma")) cfg.wind_sigma = read_number(c["wind_sigma"], source, "config.wind_sigma");
    if (c.contains("max_steps")) cfg.max_steps = read_int(c["max_steps"], source, "config.max_steps");
    if (c.contains("domain_randomisation")) {
      if (!c["domain_randomisation"].is_boolean()) bad(source, "config.domain_randomisation", "must be true or false");
      cfg.domain_randomisation = c["domain_randomisation"].get<bool>();
    }
    if (c.contains("obstacle_speed"))
      cfg.obstacle_speed = read_number(c["obstacle_speed"], source, "config.obstacle_speed");
    if (c.contains("velocity_setpoint_only")) {
      if (!c["velocity_setpoint_only"].is_boolean()) bad(source, "config.velocity_setpoint_only", "must be true or false");
      cfg.velocity_setpoint_only = c["velocity_setpoint_only"].get<bool>();
    }
    if (c.contains("tilted_rays")) {
      if (!c["tilted_rays"].is_boolean()) bad(source, "config.tilted_rays", "must be true or false");
      cfg.tilted_rays = c["tilted_rays"].get<bool>();
    }
    if (c.contains("dynamics")) {
      if (!c["dynamics"].is_string()) bad(source, "config.dynamics", "must be a string");
      try {
        cfg.dynamics = parse_dynamics(c["dynamics"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        bad(source, "config.dynamics", std::string("is invalid: ") + e.what());
      }
    }
    if (c.contains("seed")) {
      if (!c["seed"].is_number_unsigned()) bad(source, "config.seed", "must be a non-negative integer");
      sc.seed = c["seed"].get<std::uint64_t>();
    }
  }
  // The environment's own checks, with the file named in front.
  try {
    sc.config.validate();
    DroneEnv probe(sc.config, sc.seed);
    probe.reset_to(sc.layout);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
  return sc;
}

json scenario_to_json(const Scenario& sc) {
  json doc;
  json obstacles = json::array();
  for (const Vec3& c : sc.layout.obstacles) obstacles.push_back(vec_json(c));
  doc["obstacles"] = obstacles;
  if (!sc.layout.obstacle_velocities.empty()) {
    json vels = json::array();
    for (const Vec3& v : sc.layout.obstacle_velocities) vels.push_back(vec_json(v));
    doc["obstacle_velocities"] = vels;
  }
  doc["start"] = vec_json(sc.layout.start);
  doc["goal"] = vec_json(sc.layout.goal);
  const EnvConfig& cfg = sc.config;
  doc["config"] = {{"n_obstacles", cfg.n_obstacles},
                   {"obstacle_radius", cfg.obstacle_radius},
                   {"reward_mode", std::string(to_string(cfg.reward_mode))},
                   {"sensor_noise", cfg.sensor_noise},
                   {"wind_sigma", cfg.wind_sigma},
                   {"max_steps", cfg.max_steps},
                   {"domain_randomisation", cfg.domain_randomisation},
                   {"obstacle_speed", cfg.obstacle_speed},
                   {"seed", sc.seed}};
  // Written only when it is not the default, so that a point-mass scenario
  // saves as it always did.
  if (cfg.dynamics != Dynamics::point_mass) doc["config"]["dynamics"] = std::string(to_string(cfg.dynamics));
  if (cfg.velocity_setpoint_only) doc["config"]["velocity_setpoint_only"] = true;
  if (cfg.tilted_rays) doc["config"]["tilted_rays"] = true;
  return doc;
}

Scenario load_scenario(const std::filesystem::path& path) {
  const std::string source = path.string();
  const std::string text = read_json_file(path);  // a directory, or a file of gigabytes, named
  json doc;
  try {
    doc = json::parse(text, json_read_limits(source));
  } catch (const json::exception& e) {
    // Not only parse_error: a number too large for a double is out_of_range.
    throw std::runtime_error(path.string() + ": not valid JSON: " + e.what());
  }
  return scenario_from_json(doc, source);
}

void save_scenario(const Scenario& scenario, const std::filesystem::path& path) {
  // nlohmann-json writes the shortest text that reads back as the same
  // double, so a saved scenario reloads bit for bit.
  io::write_file_atomic(path, scenario_to_json(scenario).dump(2) + "\n");
}

}  // namespace ag::env
