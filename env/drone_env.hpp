#pragma once
// The energy-aware drone navigation environment of the contract (docs/env-contract.md).
//
// A point-mass quadcopter in the cube [-5, 5]^3 m flies to a goal among
// spherical obstacles on a battery that drains with thrust. Every number here
// is the contract's; docs/environment.md lists the points it leaves open and
// how they are settled in this implementation. Beyond the contract, the same
// environment can fly a 6-DoF quadrotor instead (EnvConfig::dynamics,
// docs/quadrotor.md).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include <aerograd/env/quadrotor.hpp>
#include <aerograd/random/rng.hpp>

namespace ag::env {

using Vec3 = Eigen::Vector3d;

inline constexpr int kObsDim = 16;
inline constexpr int kActDim = 3;
inline constexpr int kNumDiscreteActions = 27;
inline constexpr int kNumRays = 8;
// With EnvConfig::tilted_rays: 8 more rays out of the horizontal plane, and
// the policy's observation grows by their 8 readings (docs/safety.md).
inline constexpr int kNumTiltedRays = 8;
inline constexpr int kTiltedObsDim = kObsDim + kNumTiltedRays;

using Observation = Eigen::Matrix<double, kObsDim, 1>;
using TiltedReadings = Eigen::Matrix<double, kNumTiltedRays, 1>;

// The fixed constants of docs/env-contract.md, named so that tests and the baseline use the
// same values as the environment.
inline constexpr double kArenaHalf = 5.0;         // arena is [-5, 5]^3
inline constexpr double kCentreHalf = 4.0;        // obstacle centres, start, goal in [-4, 4]^3
inline constexpr double kDt = 0.05;               // s
inline constexpr double kDrag = 0.05;             // zeta
inline constexpr double kMaxSpeed = 3.0;          // m/s
inline constexpr double kAccelScale = 2.0;        // a = 2 u
inline constexpr double kStartClearance = 0.5;    // start/goal at least radius + 0.5 from centres
inline constexpr double kMinStartGoal = 4.0;      // m between start and goal
inline constexpr int kMaxPairDraws = 1000;        // failed start/goal draws before redrawing obstacles
inline constexpr double kGoalRadius = 0.5;        // success within this distance
inline constexpr double kBatteryFull = 100.0;     // %
inline constexpr double kHoverDrain = 0.10;       // % per step
inline constexpr double kThrustDrain = 0.05;      // % per step per m/s^2
inline constexpr double kRayRange = 3.0;          // m
inline constexpr double kStepPenalty = 0.05;
inline constexpr double kProgressWeight = 2.0;
inline constexpr double kEnergyWeight = 0.20;
inline constexpr double kGoalBonus = 200.0;
inline constexpr double kCrashPenalty = 100.0;
inline constexpr double kDepletionPenalty = 50.0;

enum class RewardMode { full, no_energy, no_bat_scale, standard };

// "full", "no_energy", "no_bat_scale", "standard"; anything else throws
// std::invalid_argument naming the value and the allowed names.
RewardMode parse_reward_mode(std::string_view name);
std::string_view to_string(RewardMode mode);

// What flies: the contract's point mass (the default), or the 6-DoF
// quadrotor of docs/quadrotor.md under its cascaded controller, the action
// then its velocity setpoint (env/quadrotor.hpp).
enum class Dynamics { point_mass, quadrotor };

// "point_mass", "quadrotor"; anything else throws std::invalid_argument
// naming the value and the allowed names.
Dynamics parse_dynamics(std::string_view name);
std::string_view to_string(Dynamics dynamics);

struct EnvConfig {
  int n_obstacles = 8;            // [0, 64]
  double obstacle_radius = 0.6;   // m, (0, 1.5]
  RewardMode reward_mode = RewardMode::full;
  double sensor_noise = 0.0;      // sigma of the observation noise, >= 0
  double wind_sigma = 0.0;        // m/s^2, >= 0
  int max_steps = 400;            // >= 1
  // Beyond the paper, all off by default.
  // Per reset, drawn from the layout stream: obstacle radius x U(0.8, 1.2),
  // drag zeta x U(0.7, 1.3), mass x U(0.85, 1.15) (the commanded acceleration
  // is divided by the mass factor; wind and battery drain are not).
  bool domain_randomisation = false;
  // > 0: obstacles move at this constant speed (m/s) in a direction drawn at
  // reset from the layout stream, their centres reflecting off the walls of
  // [-4, 4]^3.
  double obstacle_speed = 0.0;
  // The same arena, sensors, reward and battery accounting with another
  // body: with `quadrotor`, the battery drains with the rotors' mechanical
  // power, scaled so that hovering costs the point mass's 0.10 % per step
  // (docs/quadrotor.md); domain randomisation scales the quadrotor's mass and
  // its drag coefficients by the same factors.
  Dynamics dynamics = Dynamics::point_mass;
  // With the quadrotor: send the flight controller the velocity setpoint
  // alone, without the acceleration feed-forward of docs/quadrotor.md's
  // mapping (the paper's "velocity setpoints" taken literally).
  bool velocity_setpoint_only = false;
  // Beyond the paper's sensors: 8 more rays, at 45° above and 45° below the
  // horizontal towards +x, +y, -x, -y (tilted_ray_readings), for the
  // obstacles a steep approach meets before the horizontal rays see them
  // (docs/safety.md, "A sensor for the blind spot"). The contract's 16
  // observation values are unchanged; the policy observation appends the 8
  // readings / 3 m (policy_observation()).
  bool tilted_rays = false;

  // The size of the policy observation: 16, or 24 with tilted_rays.
  int observation_size() const { return tilted_rays ? kTiltedObsDim : kObsDim; }

  // Throws std::invalid_argument naming the field, e.g.
  // "EnvConfig.sensor_noise = -0.1: must be >= 0".
  void validate() const;
};

// An arena: obstacle centres, their velocities (empty = static), start, goal.
struct Layout {
  std::vector<Vec3> obstacles;
  std::vector<Vec3> obstacle_velocities;
  Vec3 start = Vec3::Zero();
  Vec3 goal = Vec3::Zero();
};

struct RewardTerms {
  double step = 0, progress = 0, energy = 0, terminal = 0;
};

struct StepInfo {
  bool success = false, crash = false, out_of_bounds = false, depleted = false;
  double battery_used = 0;    // 100 - b'
  double goal_distance = 0;   // |goal - x'| (true state, no noise)
  double battery_drain = 0;   // the step's drain: 0.10 + 0.05 |a| (point mass), from the rotors' power (quadrotor)
  int step = 0;               // t'
  // The safety cost of the step (docs/env-contract.md, "Cost"): 1 on the step
  // that ends the episode by a crash or by leaving the arena, else 0. It is
  // reported beside the reward and never enters it.
  double cost = 0;
  RewardTerms terms;
};

struct StepResult {
  Observation obs;
  double reward = 0;
  bool terminated = false, truncated = false;
  StepInfo info;
};

struct ResetResult {
  Observation obs;
  StepInfo info;
};

// The discrete action index i = 9 ix + 3 iy + iz, ix, iy, iz in {0,1,2} mapping
// to {-1, 0, +1}; throws std::invalid_argument outside [0, 27).
Vec3 discrete_action(int index);

// Battery drain in % per step for the commanded acceleration a (m/s^2).
double battery_drain(const Vec3& accel);

// The 8 ray readings of the observation in metres (before the division by
// the range and any noise): for ray k, the distance along the horizontal
// direction (cos 45°k, sin 45°k, 0) from pos to the first surface of the
// spheres of the given radius or the arena's side walls, capped at 3 m;
// all 0 inside a sphere (docs/environment.md).
void ray_readings(const Vec3& pos, const std::vector<Vec3>& obstacles, double radius, double out[kNumRays]);

// The unit directions of the tilted rays: k = 0..3 at +45° elevation towards
// +x, +y, -x, -y, k = 4..7 the same at -45°.
const Vec3& tilted_ray_direction(int k);

// The 8 tilted readings in metres: for ray k, the distance along
// tilted_ray_direction(k) from pos to the first surface of the spheres or
// of any of the arena's six walls (floor and ceiling included), capped at
// 3 m; all 0 inside a sphere, as ray_readings.
void tilted_ray_readings(const Vec3& pos, const std::vector<Vec3>& obstacles, double radius,
                         double out[kNumTiltedRays]);

class DroneEnv {
 public:
  // Validates the config. The environment starts without an episode:
  // call reset() or reset_to() before step().
  DroneEnv(EnvConfig config, std::uint64_t seed);

  // Draws a new arena from the layout stream. With a seed, both streams are
  // first restarted from that seed (the environment's seed becomes it).
  ResetResult reset(std::optional<std::uint64_t> seed = std::nullopt);

  // Starts an episode in the given arena without drawing from the layout
  // stream; dynamics are nominal (no domain randomisation). Throws
  // std::invalid_argument if the layout is not finite, not inside the arena,
  // starts inside an obstacle, or has a velocity count that is neither 0 nor
  // the obstacle count (moving centres must lie in [-4, 4]^3).
  ResetResult reset_to(const Layout& layout);

  // One 20 Hz step with the action u (clipped to [-1, 1]^3). A non-finite
  // component throws std::invalid_argument and leaves the state untouched; a
  // step with no episode running (before the first reset or after the end)
  // throws std::logic_error.
  StepResult step(const Vec3& action);
  StepResult step(std::span<const double> action);  // size must be 3

  // True before the first reset and after a terminal or truncated step.
  bool episode_over() const { return over_; }

  const Vec3& position() const { return pos_; }
  const Vec3& velocity() const { return vel_; }
  double battery() const { return battery_; }
  int steps() const { return steps_; }
  // The current arena (moving obstacles: the current centres and velocities).
  const Layout& layout() const { return layout_; }
  // The arena as it was at the start of the episode.
  const Layout& initial_layout() const { return initial_layout_; }
  const EnvConfig& config() const { return config_; }
  std::uint64_t seed() const { return seed_; }
  // The last observation returned (with its noise): the contract's 16 values.
  const Observation& observation() const { return obs_; }
  // What the policy observes: observation(), followed with tilted_rays by
  // the 8 tilted readings / 3 m (with their own noise, drawn after the 16
  // values'); observation_size() values.
  const Eigen::VectorXd& policy_observation() const { return policy_obs_; }

  // The episode's effective physics (differ from nominal only with domain
  // randomisation).
  double obstacle_radius() const { return radius_; }
  double drag() const { return drag_; }
  double mass_scale() const { return mass_scale_; }
  // The quadrotor's plant, controller and setpoint (dynamics = quadrotor;
  // with the point mass it is never stepped).
  const Quadrotor& quadrotor() const { return quad_; }

  // Everything the environment is between two steps, for checkpoints:
  // set_state(state()) on an environment of the same config continues the
  // episode and both streams exactly where they were.
  struct State {
    Layout layout, initial_layout;
    Vec3 position = Vec3::Zero(), velocity = Vec3::Zero();
    double battery = kBatteryFull;
    int steps = 0;
    bool over = true;
    double obstacle_radius = 0, drag = kDrag, mass_scale = 1.0;
    Observation observation = Observation::Zero();
    TiltedReadings tilted_observation = TiltedReadings::Zero();  // tilted_rays only: the normalised readings
    ag::Rng::State layout_rng{}, step_rng{};
    // dynamics = quadrotor only (a point mass's are left at their defaults).
    QuadrotorState quadrotor;
    QuadrotorControllerState quadrotor_controller;
    VelocitySetpoint quadrotor_setpoint;
  };
  State state() const;
  // Throws std::invalid_argument naming the field when the state cannot be
  // one of this environment's (non-finite values, battery outside [0, 100],
  // steps outside [0, max_steps], obstacle velocities neither none nor one
  // per obstacle); the environment is unchanged then.
  void set_state(const State& state);

  // The two streams, so a checkpoint can save and restore them exactly.
  const ag::Rng& layout_rng() const { return layout_rng_; }
  const ag::Rng& step_rng() const { return step_rng_; }
  void set_rngs(const ag::Rng& layout, const ag::Rng& step) {
    layout_rng_ = layout;
    step_rng_ = step;
  }

 private:
  void sample_layout();
  ResetResult begin_episode();
  QuadrotorPlant quadrotor_plant() const;
  void compute_observation();
  void compute_rays(double* out) const;
  void assemble_policy_observation();

  EnvConfig config_;
  std::uint64_t seed_;
  ag::Rng layout_rng_;
  ag::Rng step_rng_;
  Layout layout_;
  Layout initial_layout_;
  Vec3 pos_ = Vec3::Zero();
  Vec3 vel_ = Vec3::Zero();
  double battery_ = kBatteryFull;
  int steps_ = 0;
  bool over_ = true;
  double radius_;
  double drag_ = kDrag;
  double mass_scale_ = 1.0;
  Observation obs_ = Observation::Zero();
  TiltedReadings tilted_obs_ = TiltedReadings::Zero();
  Eigen::VectorXd policy_obs_;  // obs_, then tilted_obs_ with tilted_rays
  Quadrotor quad_;
};

}  // namespace ag::env
