#include "crash_taxonomy.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::apps {

namespace {

constexpr double kSlack = 1e-6;  // m: a recorded position has 9 significant digits
constexpr double kDegrees = 57.295779513082320876;  // 180 / pi
constexpr double kDiag = 0.70710678118654752440;
// The rays' horizontal directions, as env/drone_env.cpp writes them.
constexpr double kRayDir[env::kNumRays][2] = {{1, 0},  {kDiag, kDiag},   {0, 1},  {-kDiag, kDiag},
                                              {-1, 0}, {-kDiag, -kDiag}, {0, -1}, {kDiag, -kDiag}};

double elevation_deg(const env::Vec3& v) {
  const double n = v.norm();
  return n > 0 ? std::asin(std::clamp(v.z() / n, -1.0, 1.0)) * kDegrees : 0.0;
}

struct Readings {
  double all[env::kNumRays], walls[env::kNumRays];
};

Readings readings_at(const env::Vec3& p, const std::vector<env::Vec3>& obstacles, double radius) {
  Readings r;
  env::ray_readings(p, obstacles, radius, r.all);
  env::ray_readings(p, {}, radius, r.walls);
  return r;
}

// The smallest reading any ray takes of obstacle c at p (it is what the ray
// reads: nearer than the wall and than every other obstacle), or infinity.
double obstacle_read(const env::Vec3& p, const env::Vec3& c, double radius, const Readings& r) {
  double own[env::kNumRays];
  env::ray_readings(p, {c}, radius, own);
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < env::kNumRays; ++k)
    if (own[k] < r.walls[k] && own[k] == r.all[k]) best = std::min(best, own[k]);
  return best;
}

// The smallest reading any ray takes of the side wall at coordinate `axis`
// (0: x, 1: y) = sign * 5, or infinity.
double wall_read(const env::Vec3& p, int axis, double sign, const Readings& r) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < env::kNumRays; ++k) {
    const double d = kRayDir[k][axis];
    if (d * sign <= 0) continue;
    const double t = d > 0 ? (env::kArenaHalf - p(axis)) / d : (-env::kArenaHalf - p(axis)) / d;
    if (t < env::kRayRange && t == r.walls[k] && r.all[k] == r.walls[k]) best = std::min(best, t);
  }
  return best;
}

// The smallest reading any tilted ray takes of what was hit at p: obstacle c
// (wall_axis < 0), or the wall at coordinate wall_axis = wall_sign * 5; or
// infinity.
double tilted_read(const env::Vec3& p, const std::vector<env::Vec3>& obstacles, double radius, const env::Vec3* c,
                   int wall_axis, double wall_sign) {
  double all[env::kNumTiltedRays], walls[env::kNumTiltedRays], own[env::kNumTiltedRays];
  env::tilted_ray_readings(p, obstacles, radius, all);
  env::tilted_ray_readings(p, {}, radius, walls);
  if (c) env::tilted_ray_readings(p, {*c}, radius, own);
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < env::kNumTiltedRays; ++k) {
    if (c) {
      if (own[k] < walls[k] && own[k] == all[k]) best = std::min(best, own[k]);
      continue;
    }
    const double d = env::tilted_ray_direction(k)(wall_axis);
    if (d * wall_sign <= 0) continue;
    const double t = d > 0 ? (env::kArenaHalf - p(wall_axis)) / d : (-env::kArenaHalf - p(wall_axis)) / d;
    if (t < env::kRayRange && t == walls[k] && all[k] == walls[k]) best = std::min(best, t);
  }
  return best;
}

}  // namespace

std::string_view to_string(CrashKind kind) {
  switch (kind) {
    case CrashKind::obstacle: return "obstacle";
    case CrashKind::floor_ceiling: return "floor_ceiling";
    case CrashKind::side_wall: return "side_wall";
  }
  return "obstacle";
}

std::string_view to_string(CrashCategory category) {
  switch (category) {
    case CrashCategory::seen_in_time: return "seen_in_time";
    case CrashCategory::seen_too_late: return "seen_too_late";
    case CrashCategory::out_of_plane: return "out_of_plane";
    case CrashCategory::between_rays: return "between_rays";
    case CrashCategory::floor_ceiling: return "floor_ceiling";
    case CrashCategory::side_wall: return "side_wall";
  }
  return "seen_in_time";
}

CrashAnalysis analyse_crash(const std::vector<env::Vec3>& path, const std::vector<env::Vec3>& obstacles,
                            double radius) {
  if (path.size() < 2)
    throw std::invalid_argument(std::string("analyse_crash: a path of ")
                                    .append(std::to_string(path.size()))
                                    .append(" positions: needs the reset's and at least one step's"));
  const int contact = static_cast<int>(path.size()) - 1;
  const env::Vec3& p = path.back();
  CrashAnalysis a;

  // The obstacle hit: the nearest one the drone ended inside.
  double nearest = radius + kSlack;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const double d = (p - obstacles[k]).norm();
    if (d < nearest) {
      nearest = d;
      a.obstacle = static_cast<int>(k);
    }
  }
  int wall_axis = -1;
  double wall_sign = 0;
  if (a.obstacle < 0) {
    double excess = kSlack;
    for (int i = 0; i < 3; ++i) {
      const double e = std::abs(p(i)) - env::kArenaHalf;
      if (e > -kSlack && (wall_axis < 0 || e > excess)) {
        wall_axis = i;
        excess = e;
        wall_sign = p(i) > 0 ? 1.0 : -1.0;
      }
    }
    if (wall_axis < 0)
      throw std::invalid_argument(std::string("analyse_crash: the last position (")
                                      .append(std::to_string(p.x()))
                                      .append(", ")
                                      .append(std::to_string(p.y()))
                                      .append(", ")
                                      .append(std::to_string(p.z()))
                                      .append(") is inside no obstacle and inside the arena"));
    a.kind = wall_axis == 2 ? CrashKind::floor_ceiling : CrashKind::side_wall;
  }

  const env::Vec3 v = (p - path[static_cast<std::size_t>(contact - 1)]) / env::kDt;
  a.contact_speed = v.norm();
  a.velocity_elevation_deg = elevation_deg(v);
  if (a.kind == CrashKind::obstacle)
    a.contact_elevation_deg = elevation_deg(obstacles[static_cast<std::size_t>(a.obstacle)] - p);
  else
    a.contact_elevation_deg = a.kind == CrashKind::floor_ceiling ? 90.0 * wall_sign : 0.0;

  // Backwards from the last observation before contact to the reset's.
  const int window_start = std::max(0, contact - kCrashWindow);
  a.window_size = contact - window_start;
  a.closest_ray_m = std::numeric_limits<double>::infinity();
  double farthest = -1;
  for (int t = contact - 1; t >= 0; --t) {
    const env::Vec3& q = path[static_cast<std::size_t>(t)];
    const bool in_window = t >= window_start;
    if (!in_window && (a.ever_read || a.kind == CrashKind::floor_ceiling)) break;
    const Readings r = readings_at(q, obstacles, radius);
    double hit = std::numeric_limits<double>::infinity();
    if (a.kind == CrashKind::obstacle) {
      const env::Vec3& c = obstacles[static_cast<std::size_t>(a.obstacle)];
      hit = obstacle_read(q, c, radius, r);
      if (in_window && std::abs(q.z() - c.z()) < radius) ++a.in_plane;
    } else if (a.kind == CrashKind::side_wall) {
      hit = wall_read(q, wall_axis, wall_sign, r);
    }
    if (std::isfinite(hit)) a.ever_read = true;
    if (!in_window) continue;
    for (double x : r.all) a.closest_ray_m = std::min(a.closest_ray_m, x);
    // The speed the drone had at that observation: its step there.
    const double speed = t > 0 ? (q - path[static_cast<std::size_t>(t - 1)]).norm() / env::kDt : 0.0;
    const double braking = speed * speed / (2 * kBrakeDeceleration);
    if (std::isfinite(hit)) {
      ++a.reads;
      farthest = std::max(farthest, hit);
      a.warning_margin_m = std::max(a.warning_margin_m, hit - braking);
    }
    const double tilted = tilted_read(
        q, obstacles, radius, a.kind == CrashKind::obstacle ? &obstacles[static_cast<std::size_t>(a.obstacle)] : nullptr,
        wall_axis, wall_sign);
    // Each ray that reads it is a warning: the farthest one counts.
    const double best = std::isfinite(hit) && std::isfinite(tilted) ? std::max(hit, tilted)
                                                                     : (std::isfinite(hit) ? hit : tilted);
    if (std::isfinite(best)) a.tilted_warning_margin_m = std::max(a.tilted_warning_margin_m, best - braking);
  }
  if (farthest >= 0) a.warning_m = farthest;

  if (a.reads > 0)
    a.category = a.warning_margin_m >= 0 ? CrashCategory::seen_in_time : CrashCategory::seen_too_late;
  else if (a.kind == CrashKind::obstacle)
    a.category = a.in_plane == 0 ? CrashCategory::out_of_plane : CrashCategory::between_rays;
  else
    a.category = a.kind == CrashKind::floor_ceiling ? CrashCategory::floor_ceiling : CrashCategory::side_wall;
  return a;
}

}  // namespace ag::apps
