// Dynamics, battery and the discrete action table of docs/env-contract.md, each expected
// number worked out by hand from the contract's formulas.
#include <gtest/gtest.h>

#include <cmath>

#include <aerograd/env/drone_env.hpp>

namespace ag::env {
namespace {

Layout open_arena(Vec3 start, Vec3 goal) {
  Layout layout;
  layout.start = start;
  layout.goal = goal;
  return layout;
}

TEST(DiscreteAction, FollowsTheNineThreeOneOrdering) {
  // i = 9 ix + 3 iy + iz, {0,1,2} -> {-1,0,+1}
  EXPECT_EQ(discrete_action(0), Vec3(-1, -1, -1));
  EXPECT_EQ(discrete_action(13), Vec3(0, 0, 0));   // 9 + 3 + 1
  EXPECT_EQ(discrete_action(26), Vec3(1, 1, 1));
  EXPECT_EQ(discrete_action(5), Vec3(-1, 0, 1));   // 0 + 3 + 2
  EXPECT_EQ(discrete_action(19), Vec3(1, -1, 0));  // 18 + 0 + 1
  EXPECT_EQ(discrete_action(11), Vec3(0, -1, 1));  // 9 + 0 + 2
}

TEST(DiscreteAction, RefusesIndicesOutsideTheTable) {
  EXPECT_THROW(discrete_action(-1), std::invalid_argument);
  EXPECT_THROW(discrete_action(27), std::invalid_argument);
}

TEST(Battery, DrainIsHoverPlusThrustTerm) {
  EXPECT_DOUBLE_EQ(battery_drain(Vec3(0, 0, 0)), 0.10);
  EXPECT_DOUBLE_EQ(battery_drain(Vec3(3, 4, 0)), 0.10 + 0.05 * 5.0);  // 0.35
  // Paper 2.2: at |a| = 2 sqrt 3 the drain is 0.273 %/step.
  EXPECT_NEAR(battery_drain(Vec3(2, -2, 2)), 0.2732, 1e-4);
}

TEST(Dynamics, OneStepAppliesClippedActionDragAndDrain) {
  DroneEnv env(EnvConfig{}, 0);
  env.reset_to(open_arena({0, 0, 0}, {3, 3, 3}));
  // u = (0.5, -1, 2) clips to (0.5, -1, 1), a = (1, -2, 2), |a| = 3.
  const StepResult r = env.step(Vec3(0.5, -1, 2));
  // v' = a * 0.05 * 0.95 = (0.0475, -0.095, 0.095); x' = v' * 0.05.
  EXPECT_NEAR(env.velocity().x(), 0.0475, 1e-15);
  EXPECT_NEAR(env.velocity().y(), -0.095, 1e-15);
  EXPECT_NEAR(env.velocity().z(), 0.095, 1e-15);
  EXPECT_NEAR(env.position().x(), 0.002375, 1e-15);
  EXPECT_NEAR(env.position().y(), -0.00475, 1e-15);
  EXPECT_NEAR(env.position().z(), 0.00475, 1e-15);
  // Δb = 0.10 + 0.05 * 3 = 0.25.
  EXPECT_NEAR(env.battery(), 99.75, 1e-12);
  EXPECT_NEAR(r.info.battery_drain, 0.25, 1e-15);
  EXPECT_NEAR(r.info.battery_used, 0.25, 1e-12);
  EXPECT_EQ(r.info.step, 1);
  EXPECT_EQ(env.steps(), 1);

  // Second step, same action: v'' = (v' + a 0.05) 0.95.
  env.step(Vec3(0.5, -1, 2));
  EXPECT_NEAR(env.velocity().x(), (0.0475 + 0.05) * 0.95, 1e-15);
  EXPECT_NEAR(env.velocity().y(), (-0.095 - 0.1) * 0.95, 1e-15);
  EXPECT_NEAR(env.position().x(), 0.002375 + 0.092625 * 0.05, 1e-15);
  EXPECT_NEAR(env.battery(), 99.5, 1e-12);
}

TEST(Dynamics, SpeedIsClampedAtThree) {
  DroneEnv env(EnvConfig{}, 0);
  env.reset_to(open_arena({-4, -4, -4}, {4, -4, 4}));
  // Full thrust on all axes: unclamped, each component is v_n = 1.9 (1 - 0.95^n)
  // (fixed point of v = (v + 0.1) 0.95). The norm sqrt3 v_n first exceeds 3 at
  // n = 48 (0.95^47 = 0.0897 gives 2.9955; 0.95^48 = 0.0853 gives 3.0103).
  for (int n = 1; n <= 47; ++n) env.step(Vec3(1, 1, 1));
  const double v47 = 1.9 * (1.0 - std::pow(0.95, 47));
  EXPECT_NEAR(env.velocity().x(), v47, 1e-12);
  EXPECT_LT(env.velocity().norm(), 3.0);
  env.step(Vec3(1, 1, 1));
  // Clamped: the direction is (1,1,1)/sqrt3 and the norm exactly 3.
  const double s = std::sqrt(3.0);
  EXPECT_NEAR(env.velocity().x(), s, 1e-12);
  EXPECT_NEAR(env.velocity().z(), s, 1e-12);
  EXPECT_NEAR(env.velocity().norm(), 3.0, 1e-12);
  // Stays clamped: (sqrt3 + 0.1) 0.95 per axis has norm 3.0146 > 3.
  for (int n = 0; n < 5; ++n) env.step(Vec3(1, 1, 1));
  EXPECT_NEAR(env.velocity().norm(), 3.0, 1e-12);
}

TEST(Dynamics, WindMovesTheDroneButDrainsNothing) {
  EnvConfig config;
  config.wind_sigma = 1.0;
  DroneEnv windy(config, 3);
  DroneEnv calm(EnvConfig{}, 3);
  windy.reset_to(open_arena({0, 0, 0}, {4, 4, 4}));
  calm.reset_to(open_arena({0, 0, 0}, {4, 4, 4}));
  for (int n = 1; n <= 20; ++n) {
    windy.step(Vec3(0, 0, 0));
    calm.step(Vec3(0, 0, 0));
    // Zero command: drain is the hover 0.10 per step with or without wind.
    EXPECT_NEAR(windy.battery(), 100.0 - 0.10 * n, 1e-9);
  }
  EXPECT_EQ(calm.position(), Vec3(0, 0, 0));
  EXPECT_GT(windy.position().norm(), 1e-4);
  // 20 draws of N(0,1) each of 3 components: the drone cannot have stayed put,
  // but it cannot have gone far either (speed reached is at most ~20*0.05*|w|).
  EXPECT_LT(windy.position().norm(), 2.0);
}

TEST(Dynamics, WindIsTheStepStreamsNormalScaledBySigma) {
  EnvConfig config;
  config.wind_sigma = 0.7;
  DroneEnv env(config, 11);
  env.reset_to(open_arena({0, 0, 0}, {4, 4, 4}));
  // The step stream of seed 11, used by nothing else when noise is off.
  ag::Rng stream = ag::Rng::derive(11, 1);
  const double wx = stream.normal(), wy = stream.normal(), wz = stream.normal();
  env.step(Vec3(0.5, 0, 0));  // a = (1, 0, 0)
  // v' = (a + w) 0.05 * 0.95
  EXPECT_NEAR(env.velocity().x(), (1.0 + 0.7 * wx) * 0.05 * 0.95, 1e-15);
  EXPECT_NEAR(env.velocity().y(), 0.7 * wy * 0.05 * 0.95, 1e-15);
  EXPECT_NEAR(env.velocity().z(), 0.7 * wz * 0.05 * 0.95, 1e-15);
  // Drain from the commanded |a| = 1 only.
  EXPECT_NEAR(env.battery(), 100.0 - 0.15, 1e-12);
}

TEST(Dynamics, SpanStepMatchesVectorStep) {
  DroneEnv a(EnvConfig{}, 0), b(EnvConfig{}, 0);
  a.reset_to(open_arena({0, 0, 0}, {3, 3, 3}));
  b.reset_to(open_arena({0, 0, 0}, {3, 3, 3}));
  const double u[3] = {0.2, -0.4, 0.9};
  const StepResult ra = a.step(std::span<const double>(u, 3));
  const StepResult rb = b.step(Vec3(0.2, -0.4, 0.9));
  EXPECT_EQ(ra.obs, rb.obs);
  EXPECT_EQ(ra.reward, rb.reward);
  EXPECT_EQ(a.position(), b.position());
}

}  // namespace
}  // namespace ag::env
