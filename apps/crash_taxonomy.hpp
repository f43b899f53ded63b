#pragma once
// Why an evaluation episode crashed (docs/safety.md, "Why they crash"): from
// the episode's recorded path and its arena alone, which obstacle or wall was
// hit, from which direction relative to the plane of the 8 horizontal rays,
// how fast, what the rays read in the last second before contact, and whether
// any ray ever read the obstacle hit. Every reading is the environment's own
// (env::ray_readings) at the recorded positions.
#include <aerograd/env/drone_env.hpp>

#include <limits>
#include <string_view>
#include <vector>

namespace ag::apps {

// The observations looked at before contact: the last 20 the policy acted
// on (1 s at 20 Hz; the drone covers at most 3 m in it, the rays' range).
inline constexpr int kCrashWindow = 20;

enum class CrashKind { obstacle, floor_ceiling, side_wall };

// The deceleration a braking distance is reckoned with: full thrust on one
// axis against the motion (m/s^2; drag and the other axes only help).
inline constexpr double kBrakeDeceleration = env::kAccelScale;

// Mutually exclusive, in this order of precedence:
//   seen_in_time  a ray read the obstacle (or side wall) hit at some
//                 observation of the window at least the braking distance
//                 v^2 / (2 kBrakeDeceleration) away, v the speed then: the
//                 policy had the warning it needed and flew on;
//   seen_too_late a ray read it in the window, but never that far away;
//   out_of_plane  an obstacle no ray read in the window, whose sphere did not
//                 cross the rays' plane (|z - c_z| < r) at any observation of it;
//   between_rays  an obstacle no ray read in the window although it crossed
//                 the plane at some observation: it lay between the 8 directions;
//   floor_ceiling left the arena through z = ±5, at which no ray points;
//   side_wall     left through a side wall that no ray read in the window.
enum class CrashCategory { seen_in_time, seen_too_late, out_of_plane, between_rays, floor_ceiling, side_wall };

std::string_view to_string(CrashKind kind);
std::string_view to_string(CrashCategory category);

struct CrashAnalysis {
  CrashKind kind = CrashKind::obstacle;
  int obstacle = -1;                  // index of the obstacle hit in the layout, -1 for a wall
  double contact_speed = 0;           // m/s, |v| of the last step
  double velocity_elevation_deg = 0;  // asin(v_z / |v|) of the last step: > 0 climbing
  // Where the contact lies seen from the drone: the elevation of the obstacle's
  // centre at contact (> 0 above the drone); ±90 for the ceiling/floor, 0 for a side wall.
  double contact_elevation_deg = 0;
  double closest_ray_m = 0;  // the smallest of the 8 readings over the window (m)
  // The farthest reading of the obstacle or wall hit over the window (m): the
  // earliest warning a ray gave there; infinity when no ray read it.
  double warning_m = std::numeric_limits<double>::infinity();
  // The largest (reading - braking distance) over the window's readings of it
  // (m); -infinity when no ray read it.
  double warning_margin_m = -std::numeric_limits<double>::infinity();
  int reads = 0;           // observations of the window at which a ray read it
  bool ever_read = false;  // a ray read it at some observation of the episode
  // Observations of the window at which the obstacle's sphere crossed the rays'
  // plane (|z - c_z| < r), of window_size; 0 for a wall.
  int in_plane = 0;
  int window_size = 0;
  CrashCategory category = CrashCategory::seen_in_time;
  // The same margin had the drone carried the tilted rays too
  // (EnvConfig::tilted_rays, docs/safety.md): the largest (reading - braking
  // distance) over the window's readings of what was hit by any of the 8
  // horizontal and 8 tilted rays; -infinity when none read it. >= 0: it
  // would have been read in time.
  double tilted_warning_margin_m = -std::numeric_limits<double>::infinity();
  bool tilted_in_time() const { return tilted_warning_margin_m >= 0; }
};

// `path`: the positions from the reset (index 0) to the step that crashed
// (the last), at least 2; `obstacles`, `radius`: the episode's arena.
// Throws std::invalid_argument when the path is shorter or its last position
// is neither inside an obstacle nor outside the arena (1e-6 m of slack: a
// recorded path is printed to 9 significant digits).
CrashAnalysis analyse_crash(const std::vector<env::Vec3>& path, const std::vector<env::Vec3>& obstacles,
                            double radius);

}  // namespace ag::apps
