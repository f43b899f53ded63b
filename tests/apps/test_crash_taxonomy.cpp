// The crash taxonomy (apps/crash_taxonomy.hpp, docs/safety.md) on
// constructed paths whose every reading is worked out by hand: a head-on
// approach in the rays' plane is read in time, a climb into an obstacle
// straight above is never read (out of the plane), a fast approach between
// two rays is read too late, the floor is never read, a side wall ahead is;
// a 45° climb is read too late by the horizontal rays and in time by the
// tilted ones; and a path that ends nowhere is refused.
#include "crash_taxonomy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace ag::apps {
namespace {

using env::Vec3;

// Positions start + t * step for t = 0..n.
std::vector<Vec3> line(const Vec3& start, const Vec3& step, int n) {
  std::vector<Vec3> out;
  for (int t = 0; t <= n; ++t) out.push_back(start + t * step);
  return out;
}

TEST(CrashTaxonomy, HeadOnInThePlaneIsReadInTime) {
  // 1 m/s along +x from x = 0.01 towards a sphere at (2, 0, 0): inside it
  // from x = 1.41 (t = 28). The window holds t = 8..27; ray 0 reads
  // 2 - 0.6 - x: 0.99 m at t = 8 (the farthest), 0.04 m at t = 27. The
  // braking distance at 1 m/s is 1 / (2 * 2) = 0.25 m: margin 0.74 m.
  const auto path = line({0.01, 0, 0}, {0.05, 0, 0}, 28);
  const CrashAnalysis a = analyse_crash(path, {{2, 0, 0}}, 0.6);
  EXPECT_EQ(a.kind, CrashKind::obstacle);
  EXPECT_EQ(a.obstacle, 0);
  EXPECT_NEAR(a.contact_speed, 1.0, 1e-12);
  EXPECT_NEAR(a.velocity_elevation_deg, 0.0, 1e-12);
  EXPECT_NEAR(a.contact_elevation_deg, 0.0, 1e-12);
  EXPECT_EQ(a.window_size, 20);
  EXPECT_EQ(a.reads, 20);
  EXPECT_EQ(a.in_plane, 20);
  EXPECT_TRUE(a.ever_read);
  EXPECT_NEAR(a.warning_m, 0.99, 1e-12);
  EXPECT_NEAR(a.closest_ray_m, 0.04, 1e-12);
  EXPECT_NEAR(a.warning_margin_m, 0.99 - 0.25, 1e-12);
  EXPECT_EQ(a.category, CrashCategory::seen_in_time);
}

TEST(CrashTaxonomy, AClimbIntoAnObstacleStraightAboveIsNeverRead) {
  // Up along z at 1 m/s into a sphere centred 2 m above the start: the
  // horizontal rays never cross it, and its sphere meets the rays' plane
  // (|z - 2| < 0.6) only at contact, after the last observation.
  const auto path = line({0, 0, 0.01}, {0, 0, 0.05}, 28);
  const CrashAnalysis a = analyse_crash(path, {{0, 0, 2}}, 0.6);
  EXPECT_EQ(a.kind, CrashKind::obstacle);
  EXPECT_NEAR(a.contact_elevation_deg, 90.0, 1e-9);
  EXPECT_NEAR(a.velocity_elevation_deg, 90.0, 1e-9);
  EXPECT_EQ(a.reads, 0);
  EXPECT_EQ(a.in_plane, 0);
  EXPECT_FALSE(a.ever_read);
  EXPECT_TRUE(std::isinf(a.warning_m));
  EXPECT_EQ(a.category, CrashCategory::out_of_plane);
}

TEST(CrashTaxonomy, A45DegreeClimbIsReadTooLateButInTimeWithTheTiltedRays) {
  // Along (1, 0, 1) at sqrt 2 m/s into a sphere centred at (2, 0, 2):
  // x = z = 0.01 + 0.05 t, inside it from t = 32 (sqrt 2 (2 - x) < 0.6).
  // The horizontal plane cuts the sphere only for z > 1.4 (t >= 28); there
  // ray 0 reads (2 - x) - sqrt(0.36 - (2 - x)^2), the most at t = 28:
  // 0.59 - sqrt(0.0119) = 0.48091 m, under the braking distance 2 / 4 =
  // 0.5 m. The +45° ray towards +x points at the centre and reads
  // sqrt 2 (2 - x) - 0.6, the most at the window's first observation t = 12
  // (x = 0.61): 1.365757 m, a margin of 0.865757 m.
  const auto path = line({0.01, 0, 0.01}, {0.05, 0, 0.05}, 32);
  const CrashAnalysis a = analyse_crash(path, {{2, 0, 2}}, 0.6);
  EXPECT_EQ(a.kind, CrashKind::obstacle);
  EXPECT_NEAR(a.velocity_elevation_deg, 45.0, 1e-9);
  EXPECT_EQ(a.in_plane, 4);
  EXPECT_NEAR(a.warning_margin_m, 0.59 - std::sqrt(0.36 - 0.59 * 0.59) - 0.5, 1e-9);
  EXPECT_EQ(a.category, CrashCategory::seen_too_late);
  EXPECT_NEAR(a.tilted_warning_margin_m, std::sqrt(2.0) * 1.39 - 0.6 - 0.5, 1e-9);
  EXPECT_TRUE(a.tilted_in_time());
}

TEST(CrashTaxonomy, AFastApproachBetweenTwoRaysIsReadTooLate) {
  // At 3 m/s along the bearing 22.5°, halfway between rays 0 and 1, straight
  // at a sphere 3 m ahead. Rays 0 and 1 pass the centre at d sin 22.5° =
  // 0.383 d (d the drone's distance to it), so they read the sphere only
  // within d < 0.6 / 0.383 = 1.568 m, and then less than d cos 22.5° <
  // 1.449 m away: less than the 3^2 / (2 * 2) = 2.25 m that 3 m/s needs to stop.
  const double b = 22.5 * M_PI / 180;
  const Vec3 dir(std::cos(b), std::sin(b), 0);
  const Vec3 centre = 3.0 * dir;
  std::vector<Vec3> path;
  for (int t = 0; (path.empty() || (path.back() - centre).norm() >= 0.6); ++t) path.push_back(0.15 * t * dir);
  const CrashAnalysis a = analyse_crash(path, {centre}, 0.6);
  EXPECT_GT(a.reads, 0);
  EXPECT_LT(a.warning_m, 1.449);
  EXPECT_LT(a.warning_margin_m, 0.0);
  EXPECT_EQ(a.category, CrashCategory::seen_too_late);
}

TEST(CrashTaxonomy, TheFloorIsNeverReadASideWallAheadIs) {
  const CrashAnalysis floor = analyse_crash(line({0, 0, -4.0}, {0, 0, -0.05}, 21), {}, 0.6);  // z = -5.05
  EXPECT_EQ(floor.kind, CrashKind::floor_ceiling);
  EXPECT_EQ(floor.contact_elevation_deg, -90.0);
  EXPECT_EQ(floor.category, CrashCategory::floor_ceiling);
  EXPECT_FALSE(floor.ever_read);
  // Along +x at 1 m/s from x = 2.99 to 5.04 (t = 41): the window holds
  // t = 21..40, where ray 0 reads the wall at 5 - x, 0.96 m at t = 21.
  const CrashAnalysis wall = analyse_crash(line({2.99, 0, 0}, {0.05, 0, 0}, 41), {}, 0.6);
  EXPECT_EQ(wall.kind, CrashKind::side_wall);
  EXPECT_EQ(wall.reads, 20);
  EXPECT_NEAR(wall.warning_m, 5 - (2.99 + 21 * 0.05), 1e-12);
  EXPECT_EQ(wall.category, CrashCategory::seen_in_time);
}

TEST(CrashTaxonomy, APathThatEndsInsideTheArenaAndNoObstacleIsRefused) {
  EXPECT_THROW(analyse_crash(line({0, 0, 0}, {0.05, 0, 0}, 10), {{3, 3, 3}}, 0.6), std::invalid_argument);
  EXPECT_THROW(analyse_crash({Vec3(0, 0, 0)}, {}, 0.6), std::invalid_argument);
}

}  // namespace
}  // namespace ag::apps
