#include <aerograd/env/shield.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ag::env {

namespace {

constexpr double kDiag = 0.70710678118654752440;
// The rays' directions as env/drone_env.cpp casts them, then up and down.
const Vec3 kDirections[kShieldDirections] = {{1, 0, 0},  {kDiag, kDiag, 0},   {0, 1, 0},  {-kDiag, kDiag, 0},
                                             {-1, 0, 0}, {-kDiag, -kDiag, 0}, {0, -1, 0}, {kDiag, -kDiag, 0},
                                             {0, 0, 1},  {0, 0, -1}};

// A projected action within this of every half-space is inside the envelope
// (the projection's own rounding).
constexpr double kInside = 1e-12;

Vec3 clip(const Vec3& u) { return u.cwiseMax(-1.0).cwiseMin(1.0); }

std::string str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

void ShieldConfig::validate() const {
  if (!(margin >= 0 && margin < 1))
    throw std::invalid_argument("ShieldConfig.margin = " + str(margin) + ": must be in [0, 1) m");
  if (!(deceleration > 0 && deceleration <= kAccelScale))
    throw std::invalid_argument("ShieldConfig.deceleration = " + str(deceleration) + ": must be in (0, 2] m/s^2");
  if (sweeps < 1 || sweeps > 1000)
    throw std::invalid_argument("ShieldConfig.sweeps = " + std::to_string(sweeps) + ": must be in [1, 1000]");
}

double ShieldEnvelope::violation(const Vec3& u) const {
  const Vec3 c = clip(u);
  double worst = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < count; ++k) worst = std::max(worst, direction[k].dot(c) - bound[k]);
  return worst;
}

ShieldEnvelope shield_envelope(const Observation& obs, double altitude, const ShieldConfig& config,
                               const TiltedReadings* tilted) {
  config.validate();
  ShieldEnvelope env;
  env.count = tilted ? kMaxShieldDirections : kShieldDirections;
  env.velocity = obs.segment<3>(3) * kMaxSpeed;
  const double a = config.deceleration;
  for (int k = 0; k < env.count; ++k) {
    double free = 0;
    if (k < kNumRays)
      free = obs(8 + k) * kRayRange;
    else if (k < kShieldDirections)
      free = k == kNumRays ? kArenaHalf - altitude : altitude + kArenaHalf;
    else
      free = (*tilted)(k - kShieldDirections) * kRayRange;
    const Vec3& e = k < kShieldDirections ? kDirections[k] : tilted_ray_direction(k - kShieldDirections);
    const double room = free - config.margin;
    const double s_max = room > 0 ? std::sqrt(a * kDt * a * kDt + 2 * a * room) - a * kDt : 0.0;
    env.direction[k] = e;
    // e · v' = (1 - zeta)(e · v + a_scale dt e · u) <= s_max.
    env.bound[k] = (s_max / (1.0 - kDrag) - e.dot(env.velocity)) / (kAccelScale * kDt);
  }
  return env;
}

Vec3 shield_action(const DroneEnv& env, const Vec3& u, const ShieldConfig& config) {
  if (!env.config().tilted_rays) return shield_action(env.observation(), env.position().z(), u, config);
  const TiltedReadings tilted = env.policy_observation().tail<kNumTiltedRays>();
  return shield_action(env.observation(), env.position().z(), u, config, &tilted);
}

Vec3 shield_action(const Observation& obs, double altitude, const Vec3& u, const ShieldConfig& config,
                   const TiltedReadings* tilted) {
  if (!u.allFinite()) return u;
  const ShieldEnvelope env = shield_envelope(obs, altitude, config, tilted);
  const double given = env.violation(u);
  if (given <= 0) return u;

  // Cyclic projection onto each violated half-space (along its direction,
  // away from what was sensed there), then onto the box, until it is inside
  // all of them (to rounding: kInside).
  Vec3 w = clip(u);
  for (int sweep = 0; sweep < config.sweeps && env.violation(w) > kInside; ++sweep) {
    for (int k = 0; k < env.count; ++k) {
      const double over = env.direction[k].dot(w) - env.bound[k];
      if (over > 0) w -= over * env.direction[k];
    }
    w = clip(w);
  }
  const double projected = env.violation(w);
  if (projected <= std::min(kInside, given)) return w;
  // No action of the box is inside the envelope (the drone is already too
  // fast for what it senses): full braking, the action that cancels the
  // velocity as far as the box allows, if that violates it less.
  const Vec3 brake = clip(-env.velocity / (kAccelScale * kDt));
  const double braking = env.violation(brake);
  Vec3 best = braking < projected ? brake : w;
  if (std::min(projected, braking) > given) best = u;  // never worse than the command itself
  return best;
}

}  // namespace ag::env
