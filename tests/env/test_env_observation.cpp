// The 16-value observation: scaling, rays to spheres and walls, clipping, and
// sensor noise touching the observation alone.
#include <gtest/gtest.h>

#include <cmath>

#include <aerograd/env/drone_env.hpp>

namespace ag::env {
namespace {

const double kNorm = 5.0 * std::sqrt(3.0);

Layout arena(Vec3 start, Vec3 goal, std::vector<Vec3> obstacles = {}) {
  Layout layout;
  layout.start = start;
  layout.goal = goal;
  layout.obstacles = std::move(obstacles);
  return layout;
}

Observation observe(const Layout& layout, EnvConfig config = {}) {
  DroneEnv env(config, 0);
  return env.reset_to(layout).obs;
}

TEST(Observation, GoalVelocityBatteryScaling) {
  // goal - x = (-4, 0, 3), |.| = 5.
  const Observation o = observe(arena({1, 2, -1}, {-3, 2, 2}));
  EXPECT_NEAR(o(0), -4.0 / kNorm, 1e-15);
  EXPECT_EQ(o(1), 0.0);
  EXPECT_NEAR(o(2), 3.0 / kNorm, 1e-15);
  EXPECT_EQ(o(3), 0.0);
  EXPECT_EQ(o(4), 0.0);
  EXPECT_EQ(o(5), 0.0);
  EXPECT_EQ(o(6), 1.0);
  EXPECT_NEAR(o(7), 5.0 / kNorm, 1e-15);
}

TEST(Observation, VelocityIsDividedByThree) {
  DroneEnv env(EnvConfig{}, 0);
  env.reset_to(arena({0, 0, 0}, {3, 3, 3}));
  const StepResult r = env.step(Vec3(1, -1, 0));  // v' = (0.095, -0.095, 0)
  EXPECT_NEAR(r.obs(3), 0.095 / 3.0, 1e-15);
  EXPECT_NEAR(r.obs(4), -0.095 / 3.0, 1e-15);
  EXPECT_EQ(r.obs(5), 0.0);
}

TEST(Observation, GoalDisplacementBeyondFiveRootThreeIsClipped) {
  // goal - x = (9.8, 0, 0): 9.8 / 8.66 = 1.13 -> 1; the distance likewise.
  const Observation o = observe(arena({-4.9, 0, 0}, {4.9, 0, 0}));
  EXPECT_EQ(o(0), 1.0);
  EXPECT_EQ(o(7), 1.0);
  const Observation back = observe(arena({4.9, 0, 0}, {-4.9, 0, 0}));
  EXPECT_EQ(back(0), -1.0);
}

TEST(Rays, OpenArenaCentreSeesNothingWithinRange) {
  // Walls are 5 m away along the axes and 7.07 m along the diagonals: all capped.
  const Observation o = observe(arena({0, 0, 0}, {3, 3, 3}));
  for (int k = 0; k < 8; ++k) EXPECT_EQ(o(8 + k), 1.0) << "ray " << k;
}

TEST(Rays, WallsAreSeen) {
  const Observation o = observe(arena({4, 0, 0}, {0, 0, 0}));
  EXPECT_NEAR(o(8 + 0), 1.0 / 3.0, 1e-15);                  // +x: wall 1 m away
  EXPECT_NEAR(o(8 + 1), std::sqrt(2.0) / 3.0, 1e-15);       // 45 deg: 1 / cos45
  EXPECT_NEAR(o(8 + 7), std::sqrt(2.0) / 3.0, 1e-15);       // -45 deg
  EXPECT_EQ(o(8 + 2), 1.0);                                  // +y: 5 m, capped
  EXPECT_EQ(o(8 + 4), 1.0);                                  // -x: 9 m, capped
  // Corner: the 45 deg ray meets x = 5 after 0.5/cos45 and y = 5 after 1/cos45.
  const Observation c = observe(arena({4.5, 4, 0}, {0, 0, 0}));
  EXPECT_NEAR(c(8 + 1), 0.5 * std::sqrt(2.0) / 3.0, 1e-15);
  EXPECT_NEAR(c(8 + 2), 1.0 / 3.0, 1e-15);
}

TEST(Rays, SphereHitsAlongAnAxisAndADiagonal) {
  // Centre (2,0,0), r 0.6: the +x ray meets the surface at 1.4.
  Observation o = observe(arena({0, 0, 0}, {0, 3, 3}, {{2, 0, 0}}));
  EXPECT_NEAR(o(8 + 0), 1.4 / 3.0, 1e-15);
  // The 45 deg ray passes 2 sin45 = 1.41 m from the centre: a miss.
  EXPECT_EQ(o(8 + 1), 1.0);
  EXPECT_EQ(o(8 + 4), 1.0);  // sphere behind the -x ray's direction
  // Centre (2,2,0): the 45 deg ray goes through the centre, hit at 2 sqrt2 - 0.6.
  o = observe(arena({0, 0, 0}, {0, -3, 3}, {{2, 2, 0}}));
  EXPECT_NEAR(o(8 + 1), (2.0 * std::sqrt(2.0) - 0.6) / 3.0, 1e-15);
  EXPECT_EQ(o(8 + 3), 1.0);  // perpendicular to the centre direction: b = 0, miss
  // Centre behind: (-2, 0, 0) is seen by ray 4 (-x) only.
  o = observe(arena({0, 0, 0}, {0, 3, 3}, {{-2, 0, 0}}));
  EXPECT_NEAR(o(8 + 4), 1.4 / 3.0, 1e-15);
  EXPECT_EQ(o(8 + 0), 1.0);
}

TEST(Rays, SphereOffThePlaneIsCutAtTheRayHeight) {
  // Centre 0.3 m above: the slice radius is sqrt(0.36 - 0.09) = sqrt 0.27.
  Observation o = observe(arena({0, 0, 0}, {0, 3, 3}, {{2, 0, 0.3}}));
  EXPECT_NEAR(o(8 + 0), (2.0 - std::sqrt(0.27)) / 3.0, 1e-14);
  // 0.6 m above: the horizontal ray only grazes (no slice): a miss.
  o = observe(arena({0, 0, 0}, {0, 3, 3}, {{2, 0, 0.6}}));
  EXPECT_EQ(o(8 + 0), 1.0);
}

TEST(Rays, RangeCapAtThreeMetres) {
  Observation o = observe(arena({0, 0, 0}, {0, 3, 3}, {{3.5, 0, 0}}));
  EXPECT_NEAR(o(8 + 0), 2.9 / 3.0, 1e-15);  // surface at 2.9 < 3
  o = observe(arena({0, 0, 0}, {0, 3, 3}, {{3.7, 0, 0}}));
  EXPECT_EQ(o(8 + 0), 1.0);  // surface at 3.1: beyond the cap
}

TEST(Rays, NearestOfTwoObstaclesWins) {
  const Observation o = observe(arena({0, 0, 0}, {0, 3, 3}, {{2.5, 0, 0}, {1.5, 0, 0}}));
  EXPECT_NEAR(o(8 + 0), 0.9 / 3.0, 1e-15);
}

TEST(Rays, InsideASphereAfterACrashAllRaysAreZero) {
  DroneEnv env(EnvConfig{}, 0);
  env.reset_to(arena({0, 0, 0}, {0, 3, 3}, {{0.604, 0, 0}}));
  const StepResult r = env.step(Vec3(1, 0, 0));
  ASSERT_TRUE(r.info.crash);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(r.obs(8 + k), 0.0) << "ray " << k;
}

TEST(Rays, OutsideTheArenaTheWallRayIsZero) {
  DroneEnv env(EnvConfig{}, 0);
  env.reset_to(arena({4.999, 0, 0}, {0, 0, 0}));
  const StepResult r = env.step(Vec3(1, 0, 0));
  ASSERT_TRUE(r.info.out_of_bounds);
  EXPECT_EQ(r.obs(8 + 0), 0.0);
  EXPECT_EQ(r.obs(8 + 4), 1.0);
}

TEST(Noise, TouchesOnlyTheObservation) {
  EnvConfig noisy_config;
  noisy_config.sensor_noise = 0.1;
  DroneEnv noisy(noisy_config, 5), clean(EnvConfig{}, 5);
  const Layout layout = arena({-2, -1, 0}, {2, 1, 0.5}, {{0, 0, 0}});
  const Observation o_noisy = noisy.reset_to(layout).obs;
  const Observation o_clean = clean.reset_to(layout).obs;
  EXPECT_NE(o_noisy, o_clean);
  ag::Rng actions(9);
  int differing = 0;
  for (int t = 0; t < 100 && !clean.episode_over(); ++t) {
    const Vec3 u(actions.uniform(-1, 1), actions.uniform(-1, 1), actions.uniform(-1, 1));
    const StepResult rn = noisy.step(u);
    const StepResult rc = clean.step(u);
    ASSERT_EQ(noisy.position(), clean.position());
    ASSERT_EQ(noisy.velocity(), clean.velocity());
    ASSERT_EQ(noisy.battery(), clean.battery());
    ASSERT_EQ(rn.reward, rc.reward);
    ASSERT_EQ(rn.terminated, rc.terminated);
    ASSERT_EQ(rn.truncated, rc.truncated);
    ASSERT_EQ(rn.info.goal_distance, rc.info.goal_distance);
    if (rn.obs != rc.obs) ++differing;
  }
  EXPECT_GT(differing, 90);
}

TEST(Noise, IsTheStepStreamsNormalTimesSigmaThenClipped) {
  EnvConfig config;
  config.sensor_noise = 0.05;
  DroneEnv noisy(config, 21), clean(EnvConfig{}, 21);
  const Layout layout = arena({0.5, -0.5, 1}, {-1, 1, -1});
  const Observation on = noisy.reset_to(layout).obs;
  const Observation oc = clean.reset_to(layout).obs;
  ag::Rng stream = ag::Rng::derive(21, 1);
  for (int i = 0; i < kObsDim; ++i) {
    const double expected = std::clamp(oc(i) + 0.05 * stream.normal(), -1.0, 1.0);
    EXPECT_NEAR(on(i), expected, 1e-15) << "index " << i;
  }
}

TEST(Noise, LargeNoiseIsClippedToUnitRange) {
  EnvConfig config;
  config.sensor_noise = 10.0;
  DroneEnv env(config, 2);
  env.reset();
  int saturated = 0;
  for (int t = 0; t < 50 && !env.episode_over(); ++t) {
    const StepResult r = env.step(Vec3(0, 0, 0));
    for (int i = 0; i < kObsDim; ++i) {
      ASSERT_LE(std::abs(r.obs(i)), 1.0);
      if (std::abs(r.obs(i)) == 1.0) ++saturated;
    }
  }
  // P(|x + 10 z| >= 1) > 0.9 for |x| <= 1, so most values sit on the bounds.
  EXPECT_GT(saturated, 50 * 16 * 8 / 10);
}

}  // namespace
}  // namespace ag::env
