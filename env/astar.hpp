#pragma once
// The classical baseline of docs/env-contract.md ("The classical baseline", paper 2.5): A* on
// the 10 x 10 x 10 grid of 1 m cells over the arena, given the true obstacle
// positions at episode start, followed by a P velocity controller through the
// path's cell centres. docs/baseline.md explains the choices docs/env-contract.md leaves open.
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <aerograd/env/drone_env.hpp>
#include <aerograd/random/rng.hpp>

namespace ag::env {

// The planning grid: cells of side 1 m tiling [-5, 5]^3, centres -4.5 .. 4.5.
inline constexpr int kGridCellsPerAxis = 10;
inline constexpr int kGridCellCount = kGridCellsPerAxis * kGridCellsPerAxis * kGridCellsPerAxis;
// A cell is blocked when its centre is closer than obstacle_radius + this to an
// obstacle centre: the same clearance the start and goal keep from obstacles.
inline constexpr double kGridBlockClearance = 0.5;

// The P velocity controller's constants (docs/env-contract.md).
inline constexpr double kBaselineGainKp = 1.5;          // 1/s
inline constexpr double kBaselineMaxSpeed = 2.0;        // m/s, bound on |v_des|
inline constexpr double kBaselineControlDt = kDt;       // s, the environment's step
inline constexpr double kBaselineMaxAccel = 2.0;        // m/s^2, clip per component
inline constexpr double kBaselineWaypointRadius = 0.5;  // m, "reached" when closer

struct GridCell {
  int x = 0, y = 0, z = 0;  // each in [0, 10)
  friend bool operator==(const GridCell&, const GridCell&) = default;
};

// index = 100 x + 10 y + z: the order used to break ties between equal cells.
// Inline, like grid_cell_centre: the planner calls them in its inner loops, and
// a call across the shared-library boundary (-fPIC) cannot be inlined there.
inline int grid_cell_index(const GridCell& cell) {
  return (cell.x * kGridCellsPerAxis + cell.y) * kGridCellsPerAxis + cell.z;
}
// Throws std::invalid_argument outside [0, 1000).
GridCell grid_cell_from_index(int index);
// The cell holding a point of the closed arena [-5, 5]^3 (a point on the face
// x = 5 belongs to the last cell). Throws std::invalid_argument outside it.
GridCell grid_cell_of(const Vec3& point);
inline Vec3 grid_cell_centre(const GridCell& cell) {
  return Vec3(cell.x + 0.5 - kArenaHalf, cell.y + 0.5 - kArenaHalf, cell.z + 0.5 - kArenaHalf);
}

// The blocked cells for one layout, start and goal cells always free.
class OccupancyGrid {
 public:
  // Throws std::invalid_argument for a negative or non-finite obstacle_radius,
  // a non-finite obstacle, or a start/goal outside the arena.
  OccupancyGrid(const std::vector<Vec3>& obstacles, double obstacle_radius, const Vec3& start,
                const Vec3& goal);

  bool blocked(const GridCell& cell) const { return blocked_[grid_cell_index(cell)]; }  // cell in the grid
  bool blocked(int index) const { return blocked_[index]; }  // index in [0, 1000)
  GridCell start_cell() const { return start_; }
  GridCell goal_cell() const { return goal_; }
  int blocked_count() const;

 private:
  std::vector<bool> blocked_;
  GridCell start_, goal_;
};

struct GridPath {
  std::vector<GridCell> cells;  // start cell first, goal cell last, 6-neighbours in between
  int expanded = 0;             // cells A* closed, for the benchmark and the docs
};

// A* with the Manhattan heuristic and unit step cost; among open cells the one
// with the lowest f is expanded first, then the lowest h, then the lowest index.
// std::nullopt when the goal cell cannot be reached.
std::optional<GridPath> plan_grid_path(const OccupancyGrid& grid);
std::optional<GridPath> plan_grid_path(const Layout& layout, double obstacle_radius);

// The path's cell centres with the exact goal in place of the last one.
std::vector<Vec3> waypoints_from_path(const GridPath& path, const Vec3& goal);
std::optional<std::vector<Vec3>> plan_waypoints(const Layout& layout, double obstacle_radius);

// One step of the P velocity controller towards a waypoint; returns the
// environment's action u = a / 2, a the clipped commanded acceleration.
Vec3 p_controller_action(const Vec3& position, const Vec3& velocity, const Vec3& waypoint);

class AStarPController {
 public:
  // Plans for a new episode; throws like OccupancyGrid.
  void reset(const Layout& layout, double obstacle_radius);
  // Advances past every waypoint closer than 0.5 m (never past the last: the
  // goal), then steers towards the current one. Zero without a path.
  Vec3 act(const Vec3& position, const Vec3& velocity);

  bool has_path() const { return has_path_; }
  const std::vector<Vec3>& waypoints() const { return waypoints_; }
  std::size_t current_waypoint() const { return current_; }

 private:
  std::vector<Vec3> waypoints_;
  std::size_t current_ = 0;
  bool has_path_ = false;
};

// Actions uniform in [-1, 1]^3, drawn x, then y, then z.
Vec3 uniform_random_action(Rng& rng);

struct EpisodeOutcome {
  double episode_return = 0.0;
  int length = 0;
  bool success = false, crash = false, out_of_bounds = false, depleted = false,
       truncated = false;
  double battery_used = 0.0;  // % of the battery, 100 - b at the end
};

// Called before each step with the environment in its current state.
using EnvPolicy = std::function<Vec3(const DroneEnv& env)>;

// Steps a freshly reset environment with the policy until the episode ends.
EpisodeOutcome run_episode(DroneEnv& env, const EnvPolicy& policy);
// Plans on env.initial_layout() with the episode's obstacle radius
// (env.obstacle_radius()) and runs the A* + P controller for the whole episode.
EpisodeOutcome run_astar_episode(DroneEnv& env);
EpisodeOutcome run_random_episode(DroneEnv& env, Rng& rng);

}  // namespace ag::env
