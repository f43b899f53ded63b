#include "run_checkpoint.hpp"

#include "algorithms.hpp"
#include "provenance.hpp"
#include "run_files.hpp"

#include <aerograd/nn/checkpoint.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/rl/agent_state.hpp>

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <vector>

namespace ag::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Vec3 lists as (n, 3) arrays, n itself part of the state.
void vec3_list(rl::StateVisitor& v, const std::string& name, std::vector<env::Vec3>& list) {
  long n = static_cast<long>(list.size());
  v.value(name + ".count", n);
  if (v.restoring()) {
    if (n < 0 || n > 4096) v.dict().fail(name + ".count", std::to_string(n) + " (allowed: 0 to 4096)");
    list.assign(static_cast<std::size_t>(n), env::Vec3::Zero());
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> rows(n, 3);
  for (long i = 0; i < n; ++i) rows.row(i) = list[static_cast<std::size_t>(i)].transpose();
  v.raw(name, nn::DType::F64, rows.data(), n, 3);
  for (long i = 0; i < n; ++i) list[static_cast<std::size_t>(i)] = rows.row(i).transpose();
}

void visit_layout(rl::StateVisitor& v, const std::string& name, env::Layout& l) {
  vec3_list(v, name + ".obstacles", l.obstacles);
  vec3_list(v, name + ".obstacle_velocities", l.obstacle_velocities);
  v.dense(name + ".start", l.start);
  v.dense(name + ".goal", l.goal);
}

// The drone's state between two steps (DroneEnv::State), both streams included.
void visit_drone(rl::StateVisitor& v, const std::string& name, env::DroneEnv& e) {
  env::DroneEnv::State s = e.state();
  visit_layout(v, name + ".layout", s.layout);
  visit_layout(v, name + ".initial_layout", s.initial_layout);
  v.dense(name + ".position", s.position);
  v.dense(name + ".velocity", s.velocity);
  v.value(name + ".battery", s.battery);
  v.value(name + ".steps", s.steps);
  v.value(name + ".over", s.over);
  v.value(name + ".obstacle_radius", s.obstacle_radius);
  v.value(name + ".drag", s.drag);
  v.value(name + ".mass_scale", s.mass_scale);
  v.dense(name + ".observation", s.observation);
  // Only with the tilted rays: a checkpoint of the paper's sensors holds what it always held.
  if (e.config().tilted_rays) v.dense(name + ".tilted_observation", s.tilted_observation);
  v.raw(name + ".layout_rng", nn::DType::U64, s.layout_rng.data(), 1, 4);
  v.raw(name + ".step_rng", nn::DType::U64, s.step_rng.data(), 1, 4);
  // Only a quadrotor's: a point mass's checkpoint holds what it always held.
  if (e.config().dynamics == env::Dynamics::quadrotor) {
    env::QuadrotorState& q = s.quadrotor;
    env::QuadrotorControllerState& c = s.quadrotor_controller;
    v.dense(name + ".quadrotor.position", q.position);
    v.dense(name + ".quadrotor.velocity", q.velocity);
    Eigen::Vector4d attitude = q.attitude.coeffs();  // x, y, z, w
    v.dense(name + ".quadrotor.attitude", attitude);
    q.attitude.coeffs() = attitude;
    v.dense(name + ".quadrotor.body_rates", q.body_rates);
    v.dense(name + ".quadrotor.rotor_speeds", q.rotor_speeds);
    v.value(name + ".quadrotor.energy", q.energy);
    v.dense(name + ".quadrotor.velocity_integral", c.velocity_integral);
    v.dense(name + ".quadrotor.rate_integral", c.rate_integral);
    v.dense(name + ".quadrotor.previous_velocity", c.previous_velocity);
    v.value(name + ".quadrotor.has_previous", c.has_previous);
    v.value(name + ".quadrotor.tick", c.tick);
    v.value(name + ".quadrotor.thrust", c.thrust);
    Eigen::Vector4d attitude_setpoint = c.attitude_setpoint.coeffs();
    v.dense(name + ".quadrotor.attitude_setpoint", attitude_setpoint);
    c.attitude_setpoint.coeffs() = attitude_setpoint;
    v.dense(name + ".quadrotor.setpoint_velocity", s.quadrotor_setpoint.velocity);
    v.dense(name + ".quadrotor.setpoint_acceleration", s.quadrotor_setpoint.acceleration);
  }
  if (v.restoring()) {
    try {
      e.set_state(s);
    } catch (const std::invalid_argument& err) {
      v.dict().fail(name, err.what());
    }
  }
}

void visit_training_state(rl::StateVisitor& v, rl::Agent& agent, env::DroneEnv& env, TrainingState& logs) {
  agent.visit_state(v);
  visit_drone(v, "env", env);
  v.value("log.episodes_csv_bytes", logs.episodes_csv_bytes);
  v.value("log.curve_csv_bytes", logs.curve_csv_bytes);
}

}  // namespace

void write_checkpoint(const fs::path& file, const RunSpec& spec, rl::Agent& agent, env::DroneEnv& env,
                      TrainingState logs) {
  nn::StateDict dict(file.string());
  dict.put_string("algo", spec.algo);
  dict.put_string("run", to_json(spec).dump());
  dict.put_string("version", project_version());
  dict.put_string("commit", project_commit());
  rl::StateVisitor saver(dict, /*restoring=*/false);
  visit_training_state(saver, agent, env, logs);
  nn::save_checkpoint(file, dict);
}

std::uintmax_t checkpoint_size_limit() { return static_cast<std::uintmax_t>(agent_memory_limit()); }

TrainingState read_checkpoint(const fs::path& file, const RunSpec& spec, rl::Agent& agent, env::DroneEnv& env) {
  nn::StateDict dict = nn::load_checkpoint(file, checkpoint_size_limit());
  const std::string& algo = dict.get_string("algo");
  if (algo != spec.algo)
    throw std::runtime_error(file.string() + ": entry 'algo': checkpoint of a " + algo + " run, this run is " +
                             spec.algo);
  const json saved = parse_json_text(dict.get_string("run"), file.string() + ": entry 'run'");
  const json wanted = to_json(spec);
  if (saved != wanted) {
    std::string field = "run";
    if (saved.is_object())
      for (const auto& [key, value] : wanted.items())
        if (!saved.contains(key) || saved.at(key) != value) {
          field = key;
          break;
        }
    throw std::runtime_error(file.string() + ": entry 'run': written for another run configuration ('" + field +
                             "' differs); start the run afresh without --resume, or with --force");
  }
  TrainingState logs;
  rl::StateVisitor loader(dict, /*restoring=*/true);
  visit_training_state(loader, agent, env, logs);
  return logs;
}

void check_log_length(const fs::path& file, long bytes, const fs::path& checkpoint) {
  if (bytes < 0)
    throw std::runtime_error(checkpoint.string() + ": entry 'log': " + file.string() + " recorded as " +
                             std::to_string(bytes) + " bytes long; a length is >= 0");
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec || static_cast<long>(size) < bytes)
    throw std::runtime_error(checkpoint.string() + ": entry 'log': " + file.string() + " should hold at least " +
                             std::to_string(bytes) + " bytes, it has " + (ec ? std::string("none") : std::to_string(size)));
}

}  // namespace ag::apps
