// The A* + P-controller baseline against the rules of docs/env-contract.md, each rule
// re-derived here (blocking, cells, shortest length by breadth-first search)
// rather than taken from the code under test.
#include <aerograd/env/astar.hpp>
#include <aerograd/env/drone_env.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <stdexcept>
#include <utility>
#include <vector>

namespace {

using ag::env::GridCell;
using ag::env::Layout;
using ag::env::Vec3;

constexpr double kRadius = 0.6;

// Cell of a point: 1 m cells from -5, the face x = 5 in the last cell.
std::array<int, 3> cell_coords(const Vec3& p) {
  std::array<int, 3> c{};
  for (int i = 0; i < 3; ++i) c[i] = std::min(9, static_cast<int>(std::floor(p[i] + 5.0)));
  return c;
}

Vec3 centre_of(const std::array<int, 3>& c) {
  return Vec3(-4.5 + c[0], -4.5 + c[1], -4.5 + c[2]);
}

// docs/env-contract.md's rule: blocked when the centre is within radius + 0.5 of an obstacle
// centre, unless the cell holds the start or the goal.
bool blocked_by_rule(const std::array<int, 3>& c, const Layout& layout, double radius) {
  if (c == cell_coords(layout.start) || c == cell_coords(layout.goal)) return false;
  const Vec3 centre = centre_of(c);
  for (const Vec3& o : layout.obstacles) {
    if ((centre - o).norm() < radius + 0.5) return true;
  }
  return false;
}

// Breadth-first search over the free cells: the number of moves of a shortest
// 6-connected path, or -1 when the goal cell is unreachable.
int bfs_moves(const Layout& layout, double radius) {
  auto flat = [](const std::array<int, 3>& c) { return c[0] * 100 + c[1] * 10 + c[2]; };
  std::vector<int> dist(1000, -1);
  const auto start = cell_coords(layout.start);
  const auto goal = cell_coords(layout.goal);
  std::deque<std::array<int, 3>> frontier{start};
  dist[flat(start)] = 0;
  while (!frontier.empty()) {
    const auto c = frontier.front();
    frontier.pop_front();
    if (c == goal) return dist[flat(c)];
    for (int axis = 0; axis < 3; ++axis) {
      for (int step : {-1, 1}) {
        auto n = c;
        n[axis] += step;
        if (n[axis] < 0 || n[axis] > 9) continue;
        if (dist[flat(n)] >= 0 || blocked_by_rule(n, layout, radius)) continue;
        dist[flat(n)] = dist[flat(c)] + 1;
        frontier.push_back(n);
      }
    }
  }
  return -1;
}

Vec3 uniform_point(ag::Rng& rng, double half) {
  const double x = rng.uniform(-half, half);
  const double y = rng.uniform(-half, half);
  const double z = rng.uniform(-half, half);
  return Vec3(x, y, z);
}

Layout random_layout(ag::Rng& rng, int n_obstacles) {
  Layout layout;
  for (int k = 0; k < n_obstacles; ++k) layout.obstacles.push_back(uniform_point(rng, 4.0));
  layout.start = uniform_point(rng, 5.0);
  layout.goal = uniform_point(rng, 5.0);
  return layout;
}

std::array<int, 3> coords(const GridCell& c) { return {c.x, c.y, c.z}; }

TEST(AStarGrid, CellOfAndCentreFollowTheOneMetreGrid) {
  EXPECT_EQ(ag::env::grid_cell_of(Vec3(-5.0, -4.99, 4.99)), (GridCell{0, 0, 9}));
  EXPECT_EQ(ag::env::grid_cell_of(Vec3(5.0, 0.0, -0.01)), (GridCell{9, 5, 4}));
  // centre of cell (2, 7, 9) = -4.5 + (2, 7, 9)
  const Vec3 centre = ag::env::grid_cell_centre(GridCell{2, 7, 9});
  EXPECT_EQ(centre, Vec3(-2.5, 2.5, 4.5));
  EXPECT_THROW(ag::env::grid_cell_of(Vec3(5.01, 0.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(ag::env::grid_cell_of(Vec3(0.0, std::nan(""), 0.0)), std::invalid_argument);
}

TEST(AStarGrid, OneObstacleAtACellCentreBlocksThatCellAndItsSixFaceNeighbours) {
  // Face neighbours are 1 m away (< 1.1), edge neighbours sqrt(2) = 1.41 m
  // (> 1.1): 1 + 6 = 7 blocked cells.
  const Vec3 obstacle(0.5, 0.5, 0.5);
  const ag::env::OccupancyGrid grid({obstacle}, kRadius, Vec3(-4.5, -4.5, -4.5), Vec3(4.5, 4.5, 4.5));
  EXPECT_EQ(grid.blocked_count(), 7);
  EXPECT_TRUE(grid.blocked(GridCell{5, 5, 5}));
  EXPECT_TRUE(grid.blocked(GridCell{6, 5, 5}));
  EXPECT_TRUE(grid.blocked(GridCell{5, 5, 4}));
  EXPECT_FALSE(grid.blocked(GridCell{6, 6, 5}));
}

TEST(AStarGrid, StartAndGoalCellsAreFreeEvenInsideTheClearance) {
  const Vec3 obstacle(0.5, 0.5, 0.5);
  const Vec3 start(0.9, 0.2, 0.3);   // cell (5, 5, 5), the obstacle's own
  const Vec3 goal(1.5, 0.5, 0.5);    // cell (6, 5, 5), 1 m from it
  const ag::env::OccupancyGrid grid({obstacle}, kRadius, start, goal);
  EXPECT_FALSE(grid.blocked(GridCell{5, 5, 5}));
  EXPECT_FALSE(grid.blocked(GridCell{6, 5, 5}));
  EXPECT_EQ(grid.blocked_count(), 5);
}

TEST(AStarGrid, ObstaclesFarOutsideTheArenaBlockNothing) {
  // 1e300 m away, or 1.2 m beyond a face: farther than 1.1 m from every centre
  // (the nearest centre is 0.5 m inside the face, so 1.7 m away).
  const ag::env::OccupancyGrid grid({Vec3(1e300, 0, 0), Vec3(0, -1e300, 0), Vec3(0.5, 0.5, 6.2)}, kRadius,
                                    Vec3(-4.5, -4.5, -4.5), Vec3(4.5, 4.5, 4.5));
  EXPECT_EQ(grid.blocked_count(), 0);
}

TEST(AStarGrid, RejectsBadRadiusAndPointsOutsideTheArena) {
  EXPECT_THROW(ag::env::OccupancyGrid({}, -0.1, Vec3::Zero(), Vec3::Ones()), std::invalid_argument);
  EXPECT_THROW(ag::env::OccupancyGrid({}, kRadius, Vec3(0, 0, 6), Vec3::Ones()), std::invalid_argument);
  EXPECT_THROW(ag::env::OccupancyGrid({Vec3(0, std::nan(""), 0)}, kRadius, Vec3::Zero(), Vec3::Ones()),
               std::invalid_argument);
}

TEST(AStarGrid, EveryCellIsBlockedExactlyByTheRule) {
  ag::Rng rng(31);
  for (double radius : {0.0, 0.3, kRadius, 0.95, 1.5}) {
    for (int trial = 0; trial < 40; ++trial) {
      const Layout layout = random_layout(rng, 12);
      const ag::env::OccupancyGrid grid(layout.obstacles, radius, layout.start, layout.goal);
      int expected_blocked = 0;
      for (int x = 0; x < 10; ++x) {
        for (int y = 0; y < 10; ++y) {
          for (int z = 0; z < 10; ++z) {
            const bool expected = blocked_by_rule({x, y, z}, layout, radius);
            expected_blocked += expected ? 1 : 0;
            ASSERT_EQ(grid.blocked(GridCell{x, y, z}), expected)
                << "cell " << x << " " << y << " " << z << " radius " << radius;
          }
        }
      }
      EXPECT_EQ(grid.blocked_count(), expected_blocked);
    }
  }
}

TEST(AStarPlan, EmptyGridPathLengthIsTheManhattanDistance) {
  ag::Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    Layout layout;
    layout.start = uniform_point(rng, 5.0);
    layout.goal = uniform_point(rng, 5.0);
    const auto path = ag::env::plan_grid_path(layout, kRadius);
    ASSERT_TRUE(path.has_value());
    const auto s = cell_coords(layout.start);
    const auto g = cell_coords(layout.goal);
    const int manhattan = std::abs(s[0] - g[0]) + std::abs(s[1] - g[1]) + std::abs(s[2] - g[2]);
    EXPECT_EQ(static_cast<int>(path->cells.size()) - 1, manhattan);
  }
}

TEST(AStarPlan, RandomLayoutsGiveShortestValidPathsExactlyWhenOneExists) {
  // Radii other than 0.6 too: the planner takes the episode's radius (domain
  // randomisation scales it), and a blocking reach far from 1.1 m exercises
  // cells the default never touches.
  ag::Rng rng(2024);
  int with_path = 0, without_path = 0;
  for (double radius : {0.3, kRadius, 1.2}) {
    for (int n_obstacles : {8, 20, 40, 70}) {
      for (int trial = 0; trial < 100; ++trial) {
        const Layout layout = random_layout(rng, n_obstacles);
        const int expected_moves = bfs_moves(layout, radius);
        const auto path = ag::env::plan_grid_path(layout, radius);
        ASSERT_EQ(path.has_value(), expected_moves >= 0)
            << "radius " << radius << " obstacles " << n_obstacles << " trial " << trial;
        if (!path) {
          ++without_path;
          continue;
        }
        ++with_path;
        ASSERT_FALSE(path->cells.empty());
        EXPECT_EQ(static_cast<int>(path->cells.size()) - 1, expected_moves);
        EXPECT_EQ(coords(path->cells.front()), cell_coords(layout.start));
        EXPECT_EQ(coords(path->cells.back()), cell_coords(layout.goal));
        for (std::size_t i = 0; i < path->cells.size(); ++i) {
          const auto c = coords(path->cells[i]);
          for (int axis = 0; axis < 3; ++axis) {
            ASSERT_GE(c[axis], 0);
            ASSERT_LE(c[axis], 9);
          }
          EXPECT_FALSE(blocked_by_rule(c, layout, radius)) << "path enters a blocked cell";
          if (i > 0) {
            const auto p = coords(path->cells[i - 1]);
            const int step = std::abs(c[0] - p[0]) + std::abs(c[1] - p[1]) + std::abs(c[2] - p[2]);
            EXPECT_EQ(step, 1) << "consecutive cells are not 6-neighbours";
          }
        }
      }
    }
  }
  // Both branches must have been exercised for the test to mean anything.
  EXPECT_GT(with_path, 100);
  EXPECT_GT(without_path, 0);
}

TEST(AStarPlan, TieBreakingIsDeterministicAndPrefersLowerIndexAmongEqualF) {
  // From cell (0,0,0) to (1,1,0) in an empty grid both (1,0,0) and (0,1,0)
  // lie on a shortest path with f = 2 and h = 1; the lower index, 10 for
  // (0,1,0) against 100 for (1,0,0), is expanded first and becomes the parent.
  Layout layout;
  layout.start = Vec3(-4.5, -4.5, -4.5);
  layout.goal = Vec3(-3.5, -3.5, -4.5);
  const auto path = ag::env::plan_grid_path(layout, kRadius);
  ASSERT_TRUE(path.has_value());
  ASSERT_EQ(path->cells.size(), 3u);
  EXPECT_EQ(path->cells[1], (GridCell{0, 1, 0}));
}

TEST(AStarPlan, WaypointsAreCellCentresWithTheExactGoalLast) {
  Layout layout;
  layout.start = Vec3(-3.2, 0.1, 0.1);   // cell (1, 5, 5)
  layout.goal = Vec3(1.3, 0.4, 0.45);    // cell (6, 5, 5)
  const auto waypoints = ag::env::plan_waypoints(layout, kRadius);
  ASSERT_TRUE(waypoints.has_value());
  // cells x = 1..6 along y = z = 5: centres x = -3.5 .. 0.5, then the goal.
  ASSERT_EQ(waypoints->size(), 6u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ((*waypoints)[i], Vec3(-3.5 + i, 0.5, 0.5));
  }
  EXPECT_EQ(waypoints->back(), layout.goal);
}

TEST(AStarController, HandWorkedActions) {
  // Unsaturated: v_des = 1.5 (1, 0.4, 0) = (1.5, 0.6, 0), |v_des| = 1.62 <= 2;
  // a = (v_des - v) / 0.05 = ((1.5-1.45), 0, (0-0.1)) / 0.05 = (1, 0, -2);
  // u = a / 2 = (0.5, 0, -1).
  {
    const Vec3 u = ag::env::p_controller_action(Vec3(0, 0, 0), Vec3(1.45, 0.6, 0.1), Vec3(1, 0.4, 0));
    EXPECT_NEAR(u.x(), 0.5, 1e-12);
    EXPECT_NEAR(u.y(), 0.0, 1e-12);
    EXPECT_NEAR(u.z(), -1.0, 1e-12);
  }
  // Speed-limited: 1.5 (3, 4, 0) = (4.5, 6, 0), norm 7.5 > 2, scaled to
  // (1.2, 1.6, 0); a = ((1.2-1.18), (1.6-1.65), (0-0.03)) / 0.05
  // = (0.4, -1.0, -0.6); u = (0.2, -0.5, -0.3).
  {
    const Vec3 u = ag::env::p_controller_action(Vec3(1, -1, 2), Vec3(1.18, 1.65, 0.03), Vec3(4, 3, 2));
    EXPECT_NEAR(u.x(), 0.2, 1e-12);
    EXPECT_NEAR(u.y(), -0.5, 1e-12);
    EXPECT_NEAR(u.z(), -0.3, 1e-12);
  }
  // Clipped: from rest towards (0.2, -0.2, 0): v_des = (0.3, -0.3, 0),
  // a = (6, -6, 0) -> clipped (2, -2, 0), u = (1, -1, 0).
  {
    const Vec3 u = ag::env::p_controller_action(Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(0.2, -0.2, 0));
    EXPECT_EQ(u, Vec3(1, -1, 0));
  }
}

TEST(AStarController, AdvancesPastReachedWaypointsButNeverPastTheGoal) {
  Layout layout;
  layout.start = Vec3(-3.2, 0.1, 0.1);  // waypoints (-3.5, .5, .5), (-2.5, .5, .5), ..., goal
  layout.goal = Vec3(1.3, 0.4, 0.45);
  ag::env::AStarPController controller;
  controller.reset(layout, kRadius);
  ASSERT_TRUE(controller.has_path());
  // 0.49 m from the first waypoint: reached, so the controller steers at the
  // second, (-2.5, 0.5, 0.5), which is 1 - 0.49 = 0.51 m ahead along +x.
  const Vec3 position(-3.5 + 0.49, 0.5, 0.5);
  controller.act(position, Vec3::Zero());
  EXPECT_EQ(controller.current_waypoint(), 1u);
  // Only the current waypoint is tested, so a position far from it (the goal)
  // does not skip ahead.
  controller.act(layout.goal, Vec3::Zero());
  EXPECT_EQ(controller.current_waypoint(), 1u);
  // Passing through every waypoint in turn stops at the last one, the goal.
  ag::env::AStarPController at_goal;
  at_goal.reset(layout, kRadius);
  for (const Vec3& w : at_goal.waypoints()) at_goal.act(w, Vec3::Zero());
  EXPECT_EQ(at_goal.current_waypoint(), at_goal.waypoints().size() - 1);
  // 0.51 m short of the first waypoint: not reached.
  ag::env::AStarPController short_of_it;
  short_of_it.reset(layout, kRadius);
  short_of_it.act(Vec3(-3.5 - 0.51, 0.5, 0.5), Vec3::Zero());
  EXPECT_EQ(short_of_it.current_waypoint(), 0u);
}

TEST(AStarEpisode, ReachesTheGoalInAnEmptyArena) {
  ag::env::EnvConfig config;
  config.n_obstacles = 0;
  ag::env::DroneEnv env(config, 5);
  // Each 1 m move between cell centres takes the controller about 1 s (v_des
  // falls from 2 to 0.75 m/s as a waypoint nears), so a path must stay well
  // under 20 moves to fit in 400 steps of 0.05 s; these need 8 to 14 moves.
  // A corner-to-corner flight, (-4,-4,-4) to (4,4,4), needs 24 and does not.
  const std::vector<std::pair<Vec3, Vec3>> pairs{
      {Vec3(-4, -4, -4), Vec3(0.5, 0.5, 0.5)},
      {Vec3(3.7, -2.2, 0.3), Vec3(-1.1, 2.9, -3.6)},
      {Vec3(0, 0, -4), Vec3(0, 0, 4)},
      {Vec3(-3.3, 3.3, 1.0), Vec3(2.0, -1.0, 1.0)},
  };
  for (const auto& [start, goal] : pairs) {
    Layout layout;
    layout.start = start;
    layout.goal = goal;
    env.reset_to(layout);
    const ag::env::EpisodeOutcome outcome = ag::env::run_astar_episode(env);
    EXPECT_TRUE(outcome.success) << "start " << start.transpose() << " goal " << goal.transpose();
    EXPECT_FALSE(outcome.crash);
    EXPECT_FALSE(outcome.out_of_bounds);
    EXPECT_LT((env.position() - goal).norm(), 0.5);
    EXPECT_LT(outcome.length, 400);
  }
}

TEST(AStarEpisode, WalledInGoalGivesNoPathAndZeroActionsUntilTruncation) {
  // Six obstacles 1.6 m from the goal along the axes: the goal keeps 1.6 m >=
  // 1.1 m clearance, but each of the goal cell's six face neighbours has its
  // centre 1.6 - 1.0 = 0.6 m < 1.1 m from one obstacle, so none is free.
  Layout layout;
  layout.goal = Vec3(0.5, 0.5, 0.5);
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      Vec3 o = layout.goal;
      o[axis] += sign * 1.6;
      layout.obstacles.push_back(o);
    }
  }
  layout.start = Vec3(-3.0, -3.0, -3.0);
  EXPECT_FALSE(ag::env::plan_waypoints(layout, kRadius).has_value());

  ag::env::DroneEnv env(ag::env::EnvConfig{}, 3);
  env.reset_to(layout);
  ag::env::AStarPController controller;
  controller.reset(env.initial_layout(), env.obstacle_radius());
  EXPECT_FALSE(controller.has_path());
  int nonzero_actions = 0;
  const ag::env::EpisodeOutcome outcome = ag::env::run_episode(env, [&](const ag::env::DroneEnv& e) {
    const Vec3 u = controller.act(e.position(), e.velocity());
    if (u != Vec3::Zero()) ++nonzero_actions;
    return u;
  });
  EXPECT_EQ(nonzero_actions, 0);
  // At rest with no thrust and no wind the drone never moves; each step drains
  // 0.10 % (a = 0), so 400 steps use 40 % < 100 %: no crash, no success, no
  // depletion, the episode is truncated at max_steps = 400. Each reward is
  // -0.05 + 2 * 0 - 0.20 * 0.10 = -0.07, so the return is 400 * -0.07 = -28.
  EXPECT_TRUE(outcome.truncated);
  EXPECT_FALSE(outcome.success || outcome.crash || outcome.out_of_bounds || outcome.depleted);
  EXPECT_EQ(outcome.length, 400);
  EXPECT_NEAR(outcome.battery_used, 40.0, 1e-9);
  EXPECT_NEAR(outcome.episode_return, -28.0, 1e-9);
  EXPECT_EQ(env.position(), layout.start);
}

TEST(AStarEpisode, SameSeedGivesBitwiseIdenticalEpisodes) {
  ag::env::DroneEnv a(ag::env::EnvConfig{}, 77), b(ag::env::EnvConfig{}, 77);
  for (int episode = 0; episode < 5; ++episode) {
    a.reset();
    b.reset();
    const auto ra = ag::env::run_astar_episode(a);
    const auto rb = ag::env::run_astar_episode(b);
    EXPECT_EQ(ra.episode_return, rb.episode_return);
    EXPECT_EQ(ra.length, rb.length);
    EXPECT_EQ(ra.battery_used, rb.battery_used);
    EXPECT_EQ(a.position(), b.position());
  }
}

TEST(RandomPolicy, ActionsAreUniformInTheUnitCube) {
  ag::Rng rng(9);
  Vec3 sum = Vec3::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Vec3 u = ag::env::uniform_random_action(rng);
    ASSERT_TRUE((u.array() >= -1.0).all() && (u.array() < 1.0).all());
    sum += u;
  }
  // U(-1, 1) has mean 0 and variance 1/3: the standard error of a mean of
  // 20000 draws is sqrt(1/3 / 20000) = 0.0041; 5 standard errors = 0.02.
  EXPECT_LT((sum / n).cwiseAbs().maxCoeff(), 0.02);
}

}  // namespace
