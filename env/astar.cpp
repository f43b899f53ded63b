#include <aerograd/env/astar.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>

namespace ag::env {

namespace {

std::string format_vec(const Vec3& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

int manhattan(const GridCell& a, const GridCell& b) {
  return std::abs(a.x - b.x) + std::abs(a.y - b.y) + std::abs(a.z - b.z);
}

bool in_grid(const GridCell& c) {
  return c.x >= 0 && c.x < kGridCellsPerAxis && c.y >= 0 && c.y < kGridCellsPerAxis && c.z >= 0 &&
         c.z < kGridCellsPerAxis;
}

// The unchecked inverse of grid_cell_index, for indices the planner made itself.
GridCell cell_at(int index) {
  return {index / (kGridCellsPerAxis * kGridCellsPerAxis), (index / kGridCellsPerAxis) % kGridCellsPerAxis,
          index % kGridCellsPerAxis};
}

constexpr std::array<std::array<int, 3>, 6> kNeighbourOffsets{
    {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}}};

}  // namespace

GridCell grid_cell_from_index(int index) {
  if (index < 0 || index >= kGridCellCount) {
    throw std::invalid_argument("grid cell index " + std::to_string(index) +
                                " is outside [0, " + std::to_string(kGridCellCount) + ")");
  }
  return cell_at(index);
}

GridCell grid_cell_of(const Vec3& point) {
  std::array<int, 3> idx{};
  for (int i = 0; i < 3; ++i) {
    const double p = point[i];
    if (!std::isfinite(p) || p < -kArenaHalf || p > kArenaHalf) {
      throw std::invalid_argument("point " + format_vec(point) +
                                  " is outside the arena [-5, 5]^3 of the planning grid");
    }
    idx[i] = std::min(kGridCellsPerAxis - 1, static_cast<int>(std::floor(p + kArenaHalf)));
  }
  return {idx[0], idx[1], idx[2]};
}

OccupancyGrid::OccupancyGrid(const std::vector<Vec3>& obstacles, double obstacle_radius,
                             const Vec3& start, const Vec3& goal)
    : blocked_(kGridCellCount, false), start_(grid_cell_of(start)), goal_(grid_cell_of(goal)) {
  if (!std::isfinite(obstacle_radius) || obstacle_radius < 0.0) {
    throw std::invalid_argument("obstacle_radius " + std::to_string(obstacle_radius) +
                                " must be finite and >= 0");
  }
  for (const Vec3& c : obstacles) {
    if (!c.allFinite()) {
      throw std::invalid_argument("obstacle centre " + format_vec(c) + " is not finite");
    }
  }
  const double reach = obstacle_radius + kGridBlockClearance;
  const double reach_sq = reach * reach;
  // Only cells whose centre lies in the obstacle's bounding box of half-width
  // `reach` can be blocked by it, so each obstacle visits a few cells instead
  // of all 1,000 (the planner's cost is dominated by this loop otherwise).
  for (const Vec3& c : obstacles) {
    std::array<int, 3> lo{}, hi{};
    for (int i = 0; i < 3; ++i) {
      // centre_i = i - 4.5 lies within reach of c_i iff i in (c_i + 4.5 - reach, c_i + 4.5 + reach)
      const double shifted = c[i] + kArenaHalf - 0.5;
      // Clamped as doubles first: a far-away (finite) centre must not overflow the int.
      const double top = kGridCellsPerAxis - 1;
      lo[i] = static_cast<int>(std::clamp(std::floor(shifted - reach), 0.0, top + 1));
      hi[i] = static_cast<int>(std::clamp(std::ceil(shifted + reach), -1.0, top));
    }
    for (int x = lo[0]; x <= hi[0]; ++x) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        for (int z = lo[2]; z <= hi[2]; ++z) {
          const GridCell cell{x, y, z};
          if ((grid_cell_centre(cell) - c).squaredNorm() < reach_sq) blocked_[grid_cell_index(cell)] = true;
        }
      }
    }
  }
  blocked_[grid_cell_index(start_)] = false;
  blocked_[grid_cell_index(goal_)] = false;
}

int OccupancyGrid::blocked_count() const {
  int n = 0;
  for (bool b : blocked_) n += b ? 1 : 0;
  return n;
}

std::optional<GridPath> plan_grid_path(const OccupancyGrid& grid) {
  const GridCell start = grid.start_cell();
  const GridCell goal = grid.goal_cell();
  const int start_index = grid_cell_index(start);
  const int goal_index = grid_cell_index(goal);

  std::array<int, kGridCellCount> g;
  std::array<int, kGridCellCount> parent;
  std::array<bool, kGridCellCount> closed{};
  g.fill(-1);
  parent.fill(-1);

  // (f, h, index), smallest first: the full key is unique per cell, so the
  // expansion order, and with it the path, does not depend on the heap.
  using Key = std::tuple<int, int, int>;
  std::priority_queue<Key, std::vector<Key>, std::greater<Key>> open;
  g[start_index] = 0;
  const int h_start = manhattan(start, goal);
  open.emplace(h_start, h_start, start_index);

  GridPath path;
  bool found = false;
  while (!open.empty()) {
    const auto [f, h, index] = open.top();
    open.pop();
    if (closed[index]) continue;  // a stale entry superseded by a shorter g
    closed[index] = true;
    ++path.expanded;
    if (index == goal_index) {
      found = true;
      break;
    }
    const GridCell cell = cell_at(index);
    for (const auto& d : kNeighbourOffsets) {
      const GridCell next{cell.x + d[0], cell.y + d[1], cell.z + d[2]};
      if (!in_grid(next)) continue;
      const int next_index = grid_cell_index(next);
      if (closed[next_index] || grid.blocked(next_index)) continue;
      const int g_next = g[index] + 1;
      if (g[next_index] >= 0 && g[next_index] <= g_next) continue;
      g[next_index] = g_next;
      parent[next_index] = index;
      const int h_next = manhattan(next, goal);
      open.emplace(g_next + h_next, h_next, next_index);
    }
  }
  if (!found) return std::nullopt;

  for (int index = goal_index; index >= 0; index = parent[index]) {
    path.cells.push_back(cell_at(index));
  }
  std::reverse(path.cells.begin(), path.cells.end());
  return path;
}

std::optional<GridPath> plan_grid_path(const Layout& layout, double obstacle_radius) {
  return plan_grid_path(OccupancyGrid(layout.obstacles, obstacle_radius, layout.start, layout.goal));
}

std::vector<Vec3> waypoints_from_path(const GridPath& path, const Vec3& goal) {
  if (path.cells.empty()) {
    throw std::invalid_argument("waypoints_from_path: the path has no cells");
  }
  std::vector<Vec3> waypoints;
  waypoints.reserve(path.cells.size());
  for (const GridCell& cell : path.cells) waypoints.push_back(grid_cell_centre(cell));
  waypoints.back() = goal;
  return waypoints;
}

std::optional<std::vector<Vec3>> plan_waypoints(const Layout& layout, double obstacle_radius) {
  const std::optional<GridPath> path = plan_grid_path(layout, obstacle_radius);
  if (!path) return std::nullopt;
  return waypoints_from_path(*path, layout.goal);
}

Vec3 p_controller_action(const Vec3& position, const Vec3& velocity, const Vec3& waypoint) {
  Vec3 v_des = kBaselineGainKp * (waypoint - position);
  const double speed = v_des.norm();
  if (speed > kBaselineMaxSpeed) v_des *= kBaselineMaxSpeed / speed;
  const Vec3 accel =
      ((v_des - velocity) / kBaselineControlDt).cwiseMax(-kBaselineMaxAccel).cwiseMin(kBaselineMaxAccel);
  return accel / kAccelScale;  // the environment applies a = 2 u
}

void AStarPController::reset(const Layout& layout, double obstacle_radius) {
  std::optional<std::vector<Vec3>> planned = plan_waypoints(layout, obstacle_radius);
  has_path_ = planned.has_value();
  waypoints_ = has_path_ ? std::move(*planned) : std::vector<Vec3>{};
  current_ = 0;
}

Vec3 AStarPController::act(const Vec3& position, const Vec3& velocity) {
  if (!has_path_) return Vec3::Zero();
  while (current_ + 1 < waypoints_.size() &&
         (waypoints_[current_] - position).norm() < kBaselineWaypointRadius) {
    ++current_;
  }
  return p_controller_action(position, velocity, waypoints_[current_]);
}

Vec3 uniform_random_action(Rng& rng) {
  // Drawn in separate statements: the order of evaluation of constructor
  // arguments is unspecified, and the stream must not depend on the compiler.
  const double x = rng.uniform(-1.0, 1.0);
  const double y = rng.uniform(-1.0, 1.0);
  const double z = rng.uniform(-1.0, 1.0);
  return Vec3(x, y, z);
}

EpisodeOutcome run_episode(DroneEnv& env, const EnvPolicy& policy) {
  EpisodeOutcome outcome;
  while (true) {
    const StepResult result = env.step(policy(env));
    outcome.episode_return += result.reward;
    outcome.length = result.info.step;
    if (result.terminated || result.truncated) {
      outcome.success = result.info.success;
      outcome.crash = result.info.crash;
      outcome.out_of_bounds = result.info.out_of_bounds;
      outcome.depleted = result.info.depleted;
      outcome.truncated = result.truncated && !result.terminated;
      outcome.battery_used = result.info.battery_used;
      return outcome;
    }
  }
}

EpisodeOutcome run_astar_episode(DroneEnv& env) {
  AStarPController controller;
  controller.reset(env.initial_layout(), env.obstacle_radius());
  return run_episode(env, [&controller](const DroneEnv& e) {
    return controller.act(e.position(), e.velocity());
  });
}

EpisodeOutcome run_random_episode(DroneEnv& env, Rng& rng) {
  return run_episode(env, [&rng](const DroneEnv&) { return uniform_random_action(rng); });
}

}  // namespace ag::env
