#pragma once
// A runtime safety filter that needs no map (docs/safety.md, "The shield"): it
// corrects the commanded action u before the environment applies it, from
// what the drone senses alone: the 8 ray readings and the velocity of its
// observation, and its altitude (z, an altimeter's reading). Usable with any
// policy, learned or not.
//
// The braking envelope. For each sensed direction e (the 8 horizontal rays,
// up and down) with free distance d (the ray's reading; 5 - z up, z + 5
// down), the speed towards it after the step, s' = e · v', must let the
// drone stop before it at the braking deceleration a_b:
//     s' dt + s'^2 / (2 a_b) <= d - margin,
// i.e. s' <= s_max(d) = sqrt((a_b dt)^2 + 2 a_b (d - margin)) - a_b dt (0
// when d <= margin). With v' = (v + 2 u dt)(1 - zeta) (docs/env-contract.md)
// that is a half-space of the action, e · u <= b(d, v). The filter returns
// u itself when it lies in every half-space; otherwise the point the
// cyclic projection onto the half-spaces and the box [-1, 1]^3 reaches, or
// full braking (u = -v / (2 dt), clipped), whichever violates the envelope
// least, and never an action that violates it more than u did.
#include <aerograd/env/drone_env.hpp>

namespace ag::env {

struct ShieldConfig {
  double margin = 0.1;        // m kept free before a surface
  double deceleration = 2.0;  // a_b, m/s^2: full thrust on one axis
  int sweeps = 20;            // cyclic projection sweeps at most

  // Throws std::invalid_argument naming the field: margin in [0, 1) m,
  // deceleration in (0, 2] m/s^2 (more than the drone has would not brake),
  // sweeps in [1, 1000].
  void validate() const;
};

// The number of sensed directions: 8 rays, up, down; with the tilted rays
// (EnvConfig::tilted_rays) their 8 directions too.
inline constexpr int kShieldDirections = kNumRays + 2;
inline constexpr int kMaxShieldDirections = kShieldDirections + kNumTiltedRays;

// The envelope's half-spaces e_k · u <= b_k for the sensed state: rays from
// obs (indices 8-15, times 3 m), velocity from obs (3-5, times 3 m/s), and
// the tilted readings (times 3 m) when given.
struct ShieldEnvelope {
  int count = kShieldDirections;  // the half-spaces in use
  Vec3 direction[kMaxShieldDirections];
  double bound[kMaxShieldDirections];
  Vec3 velocity = Vec3::Zero();
  // max_k (e_k · clip(u) - b_k): <= 0 when u keeps the drone in the envelope.
  double violation(const Vec3& u) const;
};
ShieldEnvelope shield_envelope(const Observation& obs, double altitude, const ShieldConfig& config = {},
                               const TiltedReadings* tilted = nullptr);

// The shielded action: u unchanged (bit for bit) when it violates no
// half-space, else the correction above. A non-finite u is returned as it is
// (the environment refuses it). `tilted`: the normalised tilted readings, or
// none for the paper's sensors.
Vec3 shield_action(const Observation& obs, double altitude, const Vec3& u, const ShieldConfig& config = {},
                   const TiltedReadings* tilted = nullptr);

// The same from what `env` senses: its observation, its altitude and, with
// tilted_rays, its tilted readings.
Vec3 shield_action(const DroneEnv& env, const Vec3& u, const ShieldConfig& config = {});

}  // namespace ag::env
