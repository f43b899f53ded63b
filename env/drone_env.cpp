#include <aerograd/env/drone_env.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ag::env {

namespace {

constexpr double kDiag = 0.70710678118654752440;  // cos 45 deg
// Written out rather than computed from cos/sin so that the axis rays have
// exact zero components (cos 90 deg in floating point is 6e-17, not 0).
constexpr double kRayDir[kNumRays][2] = {{1, 0},  {kDiag, kDiag},   {0, 1},  {-kDiag, kDiag},
                                         {-1, 0}, {-kDiag, -kDiag}, {0, -1}, {kDiag, -kDiag}};
const Vec3 kTiltedDir[kNumTiltedRays] = {{kDiag, 0, kDiag},   {0, kDiag, kDiag},   {-kDiag, 0, kDiag},
                                         {0, -kDiag, kDiag},  {kDiag, 0, -kDiag},  {0, kDiag, -kDiag},
                                         {-kDiag, 0, -kDiag}, {0, -kDiag, -kDiag}};
constexpr double kGoalNorm = 8.66025403784438646764;  // 5 sqrt 3
constexpr int kMaxObstacleRedraws = 100000;

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] void bad_field(const std::string& field, const std::string& value, const std::string& rule) {
  throw std::invalid_argument("EnvConfig." + field + " = " + value + ": " + rule);
}

Vec3 uniform_centre(ag::Rng& rng) {
  // Component order x, y, z is part of the determinism contract.
  const double x = rng.uniform(-kCentreHalf, kCentreHalf);
  const double y = rng.uniform(-kCentreHalf, kCentreHalf);
  const double z = rng.uniform(-kCentreHalf, kCentreHalf);
  return {x, y, z};
}

bool clear_of(const Vec3& p, const std::vector<Vec3>& centres, double min_dist) {
  const double min_sq = min_dist * min_dist;
  for (const Vec3& c : centres) {
    if ((p - c).squaredNorm() < min_sq) return false;
  }
  return true;
}

bool finite(const Vec3& v) { return v.allFinite(); }

std::string vec_str(const Vec3& v) {
  return "(" + fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z()) + ")";
}

}  // namespace

RewardMode parse_reward_mode(std::string_view name) {
  if (name == "full") return RewardMode::full;
  if (name == "no_energy") return RewardMode::no_energy;
  if (name == "no_bat_scale") return RewardMode::no_bat_scale;
  if (name == "standard") return RewardMode::standard;
  throw std::invalid_argument("reward mode '" + std::string(name) +
                              "': must be one of full, no_energy, no_bat_scale, standard");
}

std::string_view to_string(RewardMode mode) {
  switch (mode) {
    case RewardMode::full: return "full";
    case RewardMode::no_energy: return "no_energy";
    case RewardMode::no_bat_scale: return "no_bat_scale";
    case RewardMode::standard: return "standard";
  }
  return "full";
}

Dynamics parse_dynamics(std::string_view name) {
  if (name == "point_mass") return Dynamics::point_mass;
  if (name == "quadrotor") return Dynamics::quadrotor;
  throw std::invalid_argument("dynamics '" + std::string(name) + "': must be one of point_mass, quadrotor");
}

std::string_view to_string(Dynamics dynamics) {
  switch (dynamics) {
    case Dynamics::point_mass: return "point_mass";
    case Dynamics::quadrotor: return "quadrotor";
  }
  return "point_mass";
}

void EnvConfig::validate() const {
  // Beyond 64 obstacles or a 1.5 m radius the start/goal rejection sampling
  // can take arbitrarily long; nothing in the paper goes near either.
  if (n_obstacles < 0 || n_obstacles > 64) bad_field("n_obstacles", std::to_string(n_obstacles), "must be in [0, 64]");
  if (!(obstacle_radius > 0.0 && obstacle_radius <= 1.5))
    bad_field("obstacle_radius", fmt(obstacle_radius), "must be in (0, 1.5]");
  if (reward_mode != RewardMode::full && reward_mode != RewardMode::no_energy &&
      reward_mode != RewardMode::no_bat_scale && reward_mode != RewardMode::standard)
    bad_field("reward_mode", std::to_string(static_cast<int>(reward_mode)), "must be a RewardMode");
  if (!(std::isfinite(sensor_noise) && sensor_noise >= 0.0))
    bad_field("sensor_noise", fmt(sensor_noise), "must be >= 0 and finite");
  if (!(std::isfinite(wind_sigma) && wind_sigma >= 0.0))
    bad_field("wind_sigma", fmt(wind_sigma), "must be >= 0 and finite");
  if (max_steps < 1) bad_field("max_steps", std::to_string(max_steps), "must be >= 1");
  if (!(std::isfinite(obstacle_speed) && obstacle_speed >= 0.0))
    bad_field("obstacle_speed", fmt(obstacle_speed), "must be >= 0 and finite");
  if (dynamics != Dynamics::point_mass && dynamics != Dynamics::quadrotor)
    bad_field("dynamics", std::to_string(static_cast<int>(dynamics)), "must be a Dynamics (point_mass, quadrotor)");
  if (velocity_setpoint_only && dynamics != Dynamics::quadrotor)
    bad_field("velocity_setpoint_only", "true", "only with dynamics = quadrotor (the point mass has no flight controller)");
}

Vec3 discrete_action(int index) {
  if (index < 0 || index >= kNumDiscreteActions)
    throw std::invalid_argument("discrete action index " + std::to_string(index) + ": must be in [0, 27)");
  return {static_cast<double>(index / 9 - 1), static_cast<double>((index / 3) % 3 - 1),
          static_cast<double>(index % 3 - 1)};
}

double battery_drain(const Vec3& accel) { return kHoverDrain + kThrustDrain * accel.norm(); }

DroneEnv::DroneEnv(EnvConfig config, std::uint64_t seed)
    : config_(config),
      seed_(seed),
      layout_rng_(ag::Rng::derive(seed, 0)),
      step_rng_(ag::Rng::derive(seed, 1)),
      radius_(config.obstacle_radius) {
  config_.validate();
  policy_obs_ = Eigen::VectorXd::Zero(config_.observation_size());
}

void DroneEnv::assemble_policy_observation() {
  policy_obs_.head<kObsDim>() = obs_;
  if (config_.tilted_rays) policy_obs_.tail<kNumTiltedRays>() = tilted_obs_;
}

void DroneEnv::sample_layout() {
  const int n = config_.n_obstacles;
  radius_ = config_.obstacle_radius;
  drag_ = kDrag;
  mass_scale_ = 1.0;
  if (config_.domain_randomisation) {
    radius_ *= layout_rng_.uniform(0.8, 1.2);
    drag_ *= layout_rng_.uniform(0.7, 1.3);
    mass_scale_ = layout_rng_.uniform(0.85, 1.15);
  }
  const double clearance = radius_ + kStartClearance;
  layout_.obstacles.resize(static_cast<std::size_t>(n));
  // One draw is a (start, goal) pair; after kMaxPairDraws failed draws the
  // obstacles are redrawn, so an unlucky obstacle layout cannot stall reset.
  bool placed = false;
  for (int redraw = 0; !placed; ++redraw) {
    if (redraw == kMaxObstacleRedraws)
      throw std::runtime_error("DroneEnv::reset: no start/goal pair found after " +
                               std::to_string(kMaxObstacleRedraws) + " obstacle layouts; the arena is too crowded");
    for (Vec3& c : layout_.obstacles) c = uniform_centre(layout_rng_);
    for (int draw = 0; draw < kMaxPairDraws && !placed; ++draw) {
      const Vec3 start = uniform_centre(layout_rng_);
      const Vec3 goal = uniform_centre(layout_rng_);
      if ((start - goal).norm() >= kMinStartGoal && clear_of(start, layout_.obstacles, clearance) &&
          clear_of(goal, layout_.obstacles, clearance)) {
        layout_.start = start;
        layout_.goal = goal;
        placed = true;
      }
    }
  }
  layout_.obstacle_velocities.clear();
  if (config_.obstacle_speed > 0.0) {
    layout_.obstacle_velocities.resize(static_cast<std::size_t>(n));
    for (Vec3& v : layout_.obstacle_velocities) {
      // Isotropic direction: a normalised standard normal triple.
      Vec3 dir;
      do {
        const double x = layout_rng_.normal();
        const double y = layout_rng_.normal();
        const double z = layout_rng_.normal();
        dir = {x, y, z};
      } while (dir.squaredNorm() < 1e-12);
      v = dir.normalized() * config_.obstacle_speed;
    }
  }
}

DroneEnv::State DroneEnv::state() const {
  State s;
  s.layout = layout_;
  s.initial_layout = initial_layout_;
  s.position = pos_;
  s.velocity = vel_;
  s.battery = battery_;
  s.steps = steps_;
  s.over = over_;
  s.obstacle_radius = radius_;
  s.drag = drag_;
  s.mass_scale = mass_scale_;
  s.observation = obs_;
  s.tilted_observation = tilted_obs_;
  s.layout_rng = layout_rng_.state();
  s.step_rng = step_rng_.state();
  s.quadrotor = quad_.state();
  s.quadrotor_controller = quad_.controller();
  s.quadrotor_setpoint = quad_.setpoint();
  return s;
}

void DroneEnv::set_state(const State& s) {
  auto refuse = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("DroneEnv::set_state: " + field + " " + what);
  };
  for (const Layout* l : {&s.layout, &s.initial_layout}) {
    for (const auto& c : l->obstacles)
      if (!c.allFinite()) refuse("obstacle centre", "is not finite");
    for (const auto& v : l->obstacle_velocities)
      if (!v.allFinite()) refuse("obstacle velocity", "is not finite");
    if (!l->obstacle_velocities.empty() && l->obstacle_velocities.size() != l->obstacles.size())
      refuse("obstacle velocities", "must be none or one per obstacle (" + std::to_string(l->obstacles.size()) + ")");
    if (!l->start.allFinite() || !l->goal.allFinite()) refuse("start/goal", "is not finite");
  }
  if (!s.position.allFinite() || !s.velocity.allFinite() || !s.observation.allFinite() ||
      !s.tilted_observation.allFinite())
    refuse("position/velocity/observation", "is not finite");
  if (!(s.battery >= 0 && s.battery <= kBatteryFull))
    refuse("battery = " + std::to_string(s.battery), "is outside [0, 100]");
  if (s.steps < 0 || s.steps > config_.max_steps)
    refuse("steps = " + std::to_string(s.steps), "is outside [0, max_steps = " + std::to_string(config_.max_steps) + "]");
  if (!(s.obstacle_radius > 0) || !std::isfinite(s.obstacle_radius) || !std::isfinite(s.drag) ||
      !(s.mass_scale > 0) || !std::isfinite(s.mass_scale))
    refuse("obstacle_radius/drag/mass_scale", "must be finite (radius and mass scale > 0)");
  const QuadrotorState& q = s.quadrotor;
  const QuadrotorControllerState& c = s.quadrotor_controller;
  if (!q.position.allFinite() || !q.velocity.allFinite() || !q.attitude.coeffs().allFinite() ||
      !q.body_rates.allFinite() || !q.rotor_speeds.allFinite() || !std::isfinite(q.energy) ||
      !c.velocity_integral.allFinite() || !c.rate_integral.allFinite() || !c.previous_velocity.allFinite() ||
      !std::isfinite(c.thrust) || !c.attitude_setpoint.coeffs().allFinite() ||
      !s.quadrotor_setpoint.velocity.allFinite() || !s.quadrotor_setpoint.acceleration.allFinite())
    refuse("quadrotor state", "is not finite");
  if (std::abs(q.attitude.norm() - 1.0) > 1e-6)
    refuse("quadrotor attitude", "is not a unit quaternion (norm " + fmt(q.attitude.norm()) + ")");
  if ((q.rotor_speeds.array() < 0).any()) refuse("quadrotor rotor speeds", "must be >= 0");
  if (std::abs(c.attitude_setpoint.norm() - 1.0) > 1e-6)
    refuse("quadrotor attitude setpoint", "is not a unit quaternion (norm " + fmt(c.attitude_setpoint.norm()) + ")");
  if (c.tick < 0 || c.tick >= QuadrotorGains{}.velocity_loop_divider)
    refuse("quadrotor controller tick = " + std::to_string(c.tick),
           "is outside [0, " + std::to_string(QuadrotorGains{}.velocity_loop_divider) + ")");
  layout_ = s.layout;
  initial_layout_ = s.initial_layout;
  pos_ = s.position;
  vel_ = s.velocity;
  battery_ = s.battery;
  steps_ = s.steps;
  over_ = s.over;
  radius_ = s.obstacle_radius;
  drag_ = s.drag;
  mass_scale_ = s.mass_scale;
  obs_ = s.observation;
  tilted_obs_ = s.tilted_observation;
  assemble_policy_observation();
  quad_.restore(s.quadrotor, s.quadrotor_controller, s.quadrotor_setpoint, quadrotor_plant());
  layout_rng_.set_state(s.layout_rng);
  step_rng_.set_state(s.step_rng);
}

ResetResult DroneEnv::reset(std::optional<std::uint64_t> seed) {
  if (seed) {
    seed_ = *seed;
    layout_rng_ = ag::Rng::derive(seed_, 0);
    step_rng_ = ag::Rng::derive(seed_, 1);
  }
  sample_layout();
  return begin_episode();
}

ResetResult DroneEnv::reset_to(const Layout& layout) {
  const double r = config_.obstacle_radius;
  auto inside = [](const Vec3& p, double half) { return (p.array().abs() <= half).all(); };
  for (std::size_t k = 0; k < layout.obstacles.size(); ++k) {
    const Vec3& c = layout.obstacles[k];
    if (!finite(c) || !inside(c, kArenaHalf))
      throw std::invalid_argument("Layout.obstacles[" + std::to_string(k) + "] = " + vec_str(c) +
                                  ": must be finite and inside [-5, 5]^3");
  }
  if (!layout.obstacle_velocities.empty()) {
    if (layout.obstacle_velocities.size() != layout.obstacles.size())
      throw std::invalid_argument("Layout.obstacle_velocities has " + std::to_string(layout.obstacle_velocities.size()) +
                                  " entries: must be empty or one per obstacle (" +
                                  std::to_string(layout.obstacles.size()) + ")");
    for (std::size_t k = 0; k < layout.obstacles.size(); ++k) {
      if (!finite(layout.obstacle_velocities[k]))
        throw std::invalid_argument("Layout.obstacle_velocities[" + std::to_string(k) + "] = " +
                                    vec_str(layout.obstacle_velocities[k]) + ": must be finite");
      if (!inside(layout.obstacles[k], kCentreHalf))
        throw std::invalid_argument("Layout.obstacles[" + std::to_string(k) + "] = " + vec_str(layout.obstacles[k]) +
                                    ": a moving obstacle's centre must lie in [-4, 4]^3");
    }
  }
  if (!finite(layout.start) || !inside(layout.start, kArenaHalf))
    throw std::invalid_argument("Layout.start = " + vec_str(layout.start) + ": must be finite and inside [-5, 5]^3");
  if (!finite(layout.goal) || !inside(layout.goal, kArenaHalf))
    throw std::invalid_argument("Layout.goal = " + vec_str(layout.goal) + ": must be finite and inside [-5, 5]^3");
  for (std::size_t k = 0; k < layout.obstacles.size(); ++k) {
    if ((layout.start - layout.obstacles[k]).norm() < r)
      throw std::invalid_argument("Layout.start = " + vec_str(layout.start) + ": lies inside obstacle " +
                                  std::to_string(k) + " (radius " + fmt(r) + ")");
  }
  layout_ = layout;
  radius_ = r;
  drag_ = kDrag;
  mass_scale_ = 1.0;
  return begin_episode();
}

QuadrotorPlant DroneEnv::quadrotor_plant() const {
  QuadrotorPlant plant;
  plant.mass_scale = mass_scale_;
  plant.drag_scale = drag_ / kDrag;
  return plant;
}

ResetResult DroneEnv::begin_episode() {
  initial_layout_ = layout_;
  pos_ = layout_.start;
  vel_.setZero();
  if (config_.dynamics == Dynamics::quadrotor) quad_.reset(pos_, quadrotor_plant());
  battery_ = kBatteryFull;
  steps_ = 0;
  over_ = false;
  compute_observation();
  ResetResult result;
  result.obs = obs_;
  result.info.goal_distance = (layout_.goal - pos_).norm();
  return result;
}

void ray_readings(const Vec3& pos, const std::vector<Vec3>& obstacles, double radius, double out[kNumRays]) {
  const double px = pos.x();
  const double py = pos.y();
  // Walls first: for each ray the nearest wall it heads towards (0 if the
  // drone is already past it, as after an out-of-bounds step).
  for (int k = 0; k < kNumRays; ++k) {
    const double dx = kRayDir[k][0];
    const double dy = kRayDir[k][1];
    double t = kRayRange;
    if (dx > 0) t = std::min(t, (kArenaHalf - px) / dx);
    if (dx < 0) t = std::min(t, (-kArenaHalf - px) / dx);
    if (dy > 0) t = std::min(t, (kArenaHalf - py) / dy);
    if (dy < 0) t = std::min(t, (-kArenaHalf - py) / dy);
    out[k] = std::max(t, 0.0);
  }
  const double r2 = radius * radius;
  const double reach = kRayRange + radius;
  for (const Vec3& c : obstacles) {
    const double ox = px - c.x();
    const double oy = py - c.y();
    const double oz = pos.z() - c.z();
    const double h2 = ox * ox + oy * oy;
    const double cc = h2 + oz * oz - r2;
    if (cc <= 0.0) {  // inside the sphere: every ray is blocked at once
      for (int k = 0; k < kNumRays; ++k) out[k] = 0.0;
      return;
    }
    // Horizontal rays miss a sphere whose slice at this height is empty or
    // wholly beyond the range.
    if (oz * oz >= r2 || h2 >= reach * reach) continue;
    for (int k = 0; k < kNumRays; ++k) {
      const double b = ox * kRayDir[k][0] + oy * kRayDir[k][1];
      if (b >= 0.0) continue;  // the sphere is behind or beside the ray
      const double disc = b * b - cc;
      if (disc < 0.0) continue;
      out[k] = std::min(out[k], -b - std::sqrt(disc));
    }
  }
}

const Vec3& tilted_ray_direction(int k) {
  if (k < 0 || k >= kNumTiltedRays)
    throw std::invalid_argument("tilted_ray_direction: k = " + std::to_string(k) + ": must be in [0, 8)");
  return kTiltedDir[k];
}

void tilted_ray_readings(const Vec3& pos, const std::vector<Vec3>& obstacles, double radius,
                         double out[kNumTiltedRays]) {
  // Walls: each tilted ray heads towards one side wall and the floor or the
  // ceiling; the nearer of the two (0 once past it).
  for (int k = 0; k < kNumTiltedRays; ++k) {
    const Vec3& d = kTiltedDir[k];
    double t = kRayRange;
    for (int axis = 0; axis < 3; ++axis) {
      if (d(axis) > 0) t = std::min(t, (kArenaHalf - pos(axis)) / d(axis));
      if (d(axis) < 0) t = std::min(t, (-kArenaHalf - pos(axis)) / d(axis));
    }
    out[k] = std::max(t, 0.0);
  }
  const double r2 = radius * radius;
  const double reach = kRayRange + radius;
  for (const Vec3& c : obstacles) {
    const Vec3 o = pos - c;
    const double cc = o.squaredNorm() - r2;
    if (cc <= 0.0) {  // inside the sphere: every ray is blocked at once
      for (int k = 0; k < kNumTiltedRays; ++k) out[k] = 0.0;
      return;
    }
    if (o.squaredNorm() >= reach * reach) continue;
    for (int k = 0; k < kNumTiltedRays; ++k) {
      const double b = o.dot(kTiltedDir[k]);
      if (b >= 0.0) continue;  // the sphere is behind or beside the ray
      const double disc = b * b - cc;
      if (disc < 0.0) continue;
      out[k] = std::min(out[k], -b - std::sqrt(disc));
    }
  }
}

void DroneEnv::compute_rays(double* out) const { ray_readings(pos_, layout_.obstacles, radius_, out); }

void DroneEnv::compute_observation() {
  const Vec3 to_goal = layout_.goal - pos_;
  obs_.segment<3>(0) = to_goal / kGoalNorm;
  obs_.segment<3>(3) = vel_ / kMaxSpeed;
  obs_(6) = battery_ / kBatteryFull;
  obs_(7) = to_goal.norm() / kGoalNorm;
  double rays[kNumRays];
  compute_rays(rays);
  for (int k = 0; k < kNumRays; ++k) obs_(8 + k) = rays[k] / kRayRange;
  if (config_.sensor_noise > 0.0) {
    for (int i = 0; i < kObsDim; ++i) obs_(i) += config_.sensor_noise * step_rng_.normal();
  }
  // A scalar loop: GCC 12 reports a false -Wmaybe-uninitialized inside the
  // AVX-512 intrinsics Eigen's cwiseMax/cwiseMin use for this vector.
  for (int i = 0; i < kObsDim; ++i) obs_(i) = std::clamp(obs_(i), -1.0, 1.0);
  if (config_.tilted_rays) {
    double tilted[kNumTiltedRays];
    tilted_ray_readings(pos_, layout_.obstacles, radius_, tilted);
    for (int k = 0; k < kNumTiltedRays; ++k) {
      double reading = tilted[k] / kRayRange;
      if (config_.sensor_noise > 0.0) reading += config_.sensor_noise * step_rng_.normal();
      tilted_obs_(k) = std::clamp(reading, -1.0, 1.0);
    }
  }
  assemble_policy_observation();
}

StepResult DroneEnv::step(std::span<const double> action) {
  if (action.size() != static_cast<std::size_t>(kActDim))
    throw std::invalid_argument("DroneEnv::step: action has " + std::to_string(action.size()) +
                                " values: must have 3");
  return step(Vec3(action[0], action[1], action[2]));
}

StepResult DroneEnv::step(const Vec3& action) {
  for (int i = 0; i < kActDim; ++i) {
    if (!std::isfinite(action(i)))
      throw std::invalid_argument("DroneEnv::step: action[" + std::to_string(i) + "] = " + fmt(action(i)) +
                                  ": must be finite");
  }
  if (over_)
    throw std::logic_error("DroneEnv::step: no episode running (call reset() first; the last one ended at step " +
                           std::to_string(steps_) + ")");

  const Vec3 accel(kAccelScale * std::clamp(action.x(), -1.0, 1.0), kAccelScale * std::clamp(action.y(), -1.0, 1.0),
                   kAccelScale * std::clamp(action.z(), -1.0, 1.0));
  Vec3 wind = Vec3::Zero();
  if (config_.wind_sigma > 0.0) {
    const double wx = step_rng_.normal();
    const double wy = step_rng_.normal();
    const double wz = step_rng_.normal();
    wind = config_.wind_sigma * Vec3(wx, wy, wz);
  }

  // Obstacles move over the same interval as the drone; the checks below see
  // both at the end of it.
  for (std::size_t k = 0; k < layout_.obstacle_velocities.size(); ++k) {
    Vec3& c = layout_.obstacles[k];
    Vec3& v = layout_.obstacle_velocities[k];
    c += v * kDt;
    for (int i = 0; i < 3; ++i) {
      if (c(i) > kCentreHalf) {
        c(i) = 2 * kCentreHalf - c(i);
        v(i) = -std::abs(v(i));
      } else if (c(i) < -kCentreHalf) {
        c(i) = -2 * kCentreHalf - c(i);
        v(i) = std::abs(v(i));
      }
    }
  }

  const double d_before = (layout_.goal - pos_).norm();
  double drain = 0.0;
  if (config_.dynamics == Dynamics::quadrotor) {
    // The commanded acceleration becomes the flight controller's setpoint;
    // the wind is an acceleration of the body. Hovering for one step costs
    // exactly kHoverDrain.
    const double work = quad_.step(accel, wind, !config_.velocity_setpoint_only);
    vel_ = quad_.state().velocity;
    pos_ = quad_.state().position;
    drain = kHoverDrain * work / (quad_.plant().params.hover_power() * kDt);
  } else {
    Vec3 v_new = (vel_ + (accel / mass_scale_ + wind) * kDt) * (1.0 - drag_);
    const double speed = v_new.norm();
    if (speed > kMaxSpeed) v_new *= kMaxSpeed / speed;
    vel_ = v_new;
    pos_ += vel_ * kDt;
    drain = battery_drain(accel);
  }
  battery_ = std::max(0.0, battery_ - drain);
  ++steps_;

  StepResult result;
  StepInfo& info = result.info;
  info.step = steps_;
  info.battery_drain = drain;
  info.battery_used = kBatteryFull - battery_;
  const double d_after = (layout_.goal - pos_).norm();
  info.goal_distance = d_after;

  const double r2 = radius_ * radius_;
  for (const Vec3& c : layout_.obstacles) {
    if ((pos_ - c).squaredNorm() < r2) {
      info.crash = true;
      break;
    }
  }
  info.out_of_bounds = (pos_.array().abs() > kArenaHalf).any();

  const bool energy_term = config_.reward_mode == RewardMode::full || config_.reward_mode == RewardMode::no_bat_scale;
  const bool scaled_bonus = config_.reward_mode == RewardMode::full || config_.reward_mode == RewardMode::no_energy;
  RewardTerms& terms = info.terms;
  terms.step = -kStepPenalty;
  terms.progress = kProgressWeight * (d_before - d_after);
  terms.energy = energy_term ? -kEnergyWeight * drain : 0.0;

  if (info.crash || info.out_of_bounds) {
    info.cost = 1.0;
    terms.terminal = -kCrashPenalty;
    result.terminated = true;
  } else if (d_after < kGoalRadius) {
    info.success = true;
    terms.terminal = scaled_bonus ? kGoalBonus * (1.0 + 0.5 * battery_ / kBatteryFull) : kGoalBonus;
    result.terminated = true;
  } else if (battery_ <= 0.0) {
    info.depleted = true;
    terms.terminal = -kDepletionPenalty;
    result.terminated = true;
  } else if (steps_ >= config_.max_steps) {
    result.truncated = true;
  }
  result.reward = terms.step + terms.progress + terms.energy + terms.terminal;
  over_ = result.terminated || result.truncated;

  compute_observation();
  result.obs = obs_;
  return result;
}

}  // namespace ag::env
