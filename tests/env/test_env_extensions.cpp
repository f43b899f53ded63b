// Beyond the paper, each off by default: domain randomisation and moving
// obstacles.
#include <gtest/gtest.h>

#include <cmath>

#include <aerograd/env/drone_env.hpp>

namespace ag::env {
namespace {

TEST(DomainRandomisation, OffByDefaultGivesNominalPhysics) {
  DroneEnv env(EnvConfig{}, 1);
  for (int i = 0; i < 10; ++i) {
    env.reset();
    EXPECT_EQ(env.obstacle_radius(), 0.6);
    EXPECT_EQ(env.drag(), 0.05);
    EXPECT_EQ(env.mass_scale(), 1.0);
  }
}

TEST(DomainRandomisation, ValuesStayInTheStatedRangesAndVary) {
  EnvConfig config;
  config.domain_randomisation = true;
  DroneEnv env(config, 17);
  double r_min = 1e9, r_max = -1e9, m_min = 1e9, m_max = -1e9;
  for (int i = 0; i < 2000; ++i) {
    env.reset();
    ASSERT_GE(env.obstacle_radius(), 0.6 * 0.8);
    ASSERT_LT(env.obstacle_radius(), 0.6 * 1.2);
    ASSERT_GE(env.drag(), 0.05 * 0.7);
    ASSERT_LT(env.drag(), 0.05 * 1.3);
    ASSERT_GE(env.mass_scale(), 0.85);
    ASSERT_LT(env.mass_scale(), 1.15);
    r_min = std::min(r_min, env.obstacle_radius());
    r_max = std::max(r_max, env.obstacle_radius());
    m_min = std::min(m_min, env.mass_scale());
    m_max = std::max(m_max, env.mass_scale());
    // Clearance follows the episode's radius.
    for (const Vec3& c : env.layout().obstacles) {
      ASSERT_GE((env.layout().start - c).norm(), env.obstacle_radius() + 0.5);
      ASSERT_GE((env.layout().goal - c).norm(), env.obstacle_radius() + 0.5);
    }
  }
  // 2000 uniform draws cover nearly the whole range.
  EXPECT_LT(r_min, 0.49);
  EXPECT_GT(r_max, 0.71);
  EXPECT_LT(m_min, 0.86);
  EXPECT_GT(m_max, 1.14);
}

TEST(DomainRandomisation, DrawnFirstFromTheLayoutStream) {
  EnvConfig config;
  config.domain_randomisation = true;
  config.wind_sigma = 0.5;  // the step stream is busy but must not matter
  DroneEnv env(config, 23);
  ag::Rng layout_stream = ag::Rng::derive(23, 0);
  env.reset();
  EXPECT_EQ(env.obstacle_radius(), 0.6 * layout_stream.uniform(0.8, 1.2));
  EXPECT_EQ(env.drag(), 0.05 * layout_stream.uniform(0.7, 1.3));
  EXPECT_EQ(env.mass_scale(), layout_stream.uniform(0.85, 1.15));
  DroneEnv twin(config, 23);
  for (int i = 0; i < 5; ++i) {
    twin.reset();
    if (i > 0) env.reset();
    EXPECT_EQ(env.obstacle_radius(), twin.obstacle_radius());
    EXPECT_EQ(env.drag(), twin.drag());
    EXPECT_EQ(env.mass_scale(), twin.mass_scale());
    while (!env.episode_over()) env.step(Vec3(1, 0, 0));
  }
}

TEST(DomainRandomisation, DragAndMassEnterTheDynamics) {
  EnvConfig config;
  config.domain_randomisation = true;
  DroneEnv env(config, 5);
  env.reset();
  const double m = env.mass_scale(), zeta = env.drag(), r = env.obstacle_radius();
  const Vec3 start = env.position();
  const double battery = env.battery();
  env.step(Vec3(1, -0.5, 0));  // a = (2, -1, 0), |a| = sqrt 5
  // v' = (a / m) 0.05 (1 - zeta); the drain ignores the mass.
  EXPECT_NEAR(env.velocity().x(), 2.0 / m * 0.05 * (1 - zeta), 1e-15);
  EXPECT_NEAR(env.velocity().y(), -1.0 / m * 0.05 * (1 - zeta), 1e-15);
  EXPECT_NEAR(env.position().x(), start.x() + env.velocity().x() * 0.05, 1e-15);
  EXPECT_NEAR(env.battery(), battery - (0.10 + 0.05 * std::sqrt(5.0)), 1e-12);
  EXPECT_EQ(env.obstacle_radius(), r);
}

// Distance along a horizontal ray to the first sphere of radius r or wall,
// found by marching in 1e-4 m steps: independent of the analytic solution.
double marched_ray(const Vec3& from, double dx, double dy, const std::vector<Vec3>& centres, double r) {
  for (double t = 0.0; t < 3.0; t += 1e-4) {
    const Vec3 p = from + t * Vec3(dx, dy, 0);
    if (std::abs(p.x()) > 5 || std::abs(p.y()) > 5) return t;
    for (const Vec3& c : centres)
      if ((p - c).norm() < r) return t;
  }
  return 3.0;
}

TEST(DomainRandomisation, RaysSeeTheEpisodesRadius) {
  EnvConfig config;
  config.domain_randomisation = true;
  DroneEnv env(config, 9);
  const double d = std::sqrt(0.5);
  const double dirs[8][2] = {{1, 0}, {d, d}, {0, 1}, {-d, d}, {-1, 0}, {-d, -d}, {0, -1}, {d, -d}};
  int checked_hits = 0;
  for (int episode = 0; episode < 40; ++episode) {
    const ResetResult rr = env.reset();
    const double r = env.obstacle_radius();
    for (int k = 0; k < 8; ++k) {
      const double expected = marched_ray(env.position(), dirs[k][0], dirs[k][1], env.layout().obstacles, r);
      ASSERT_NEAR(rr.obs(8 + k) * 3.0, expected, 2e-4) << "episode " << episode << " ray " << k;
      const double nominal = marched_ray(env.position(), dirs[k][0], dirs[k][1], env.layout().obstacles, 0.6);
      if (std::abs(expected - nominal) > 1e-3) ++checked_hits;
    }
  }
  EXPECT_GT(checked_hits, 0);  // some rays would read differently at the nominal radius
}

TEST(MovingObstacles, ConstantVelocity) {
  DroneEnv env(EnvConfig{}, 0);
  Layout l;
  l.start = Vec3(-3, -3, -3);
  l.goal = Vec3(3, 3, 3);
  l.obstacles = {Vec3(0, 0, 0), Vec3(2, 2, 2)};
  l.obstacle_velocities = {Vec3(0.3, -0.2, 0.1), Vec3(0, 0, 0)};
  env.reset_to(l);
  for (int t = 0; t < 10; ++t) env.step(Vec3(0, 0, 0));
  // 10 steps of 0.05 s: displacement 0.5 v.
  EXPECT_NEAR(env.layout().obstacles[0].x(), 0.15, 1e-14);
  EXPECT_NEAR(env.layout().obstacles[0].y(), -0.10, 1e-14);
  EXPECT_NEAR(env.layout().obstacles[0].z(), 0.05, 1e-14);
  EXPECT_EQ(env.layout().obstacles[1], Vec3(2, 2, 2));
  EXPECT_EQ(env.initial_layout().obstacles[0], Vec3(0, 0, 0));
}

TEST(MovingObstacles, ReflectOffTheCentreBox) {
  DroneEnv env(EnvConfig{}, 0);
  Layout l;
  l.start = Vec3(-3, -3, -3);
  l.goal = Vec3(3, 3, -3);
  l.obstacles = {Vec3(3.96, 0, 0), Vec3(0, -3.98, 0)};
  l.obstacle_velocities = {Vec3(1, 0, 0), Vec3(0, -1, 0.5)};
  env.reset_to(l);
  env.step(Vec3(0, 0, 0));
  // 3.96 + 0.05 = 4.01 -> mirrored to 3.99, heading back; -3.98 - 0.05 -> -3.97.
  EXPECT_NEAR(env.layout().obstacles[0].x(), 3.99, 1e-14);
  EXPECT_EQ(env.layout().obstacle_velocities[0], Vec3(-1, 0, 0));
  EXPECT_NEAR(env.layout().obstacles[1].y(), -3.97, 1e-14);
  EXPECT_EQ(env.layout().obstacle_velocities[1], Vec3(0, 1, 0.5));
  EXPECT_NEAR(env.layout().obstacles[1].z(), 0.025, 1e-15);
  env.step(Vec3(0, 0, 0));
  EXPECT_NEAR(env.layout().obstacles[0].x(), 3.94, 1e-14);
}

TEST(MovingObstacles, AnObstacleCanHitAHoveringDrone) {
  DroneEnv env(EnvConfig{}, 0);
  Layout l;
  l.start = Vec3(0, 0, 0);
  l.goal = Vec3(0, 3, 0);
  l.obstacles = {Vec3(0.65, 0, 0)};
  l.obstacle_velocities = {Vec3(-2, 0, 0)};
  env.reset_to(l);
  const StepResult r = env.step(Vec3(0, 0, 0));  // centre moves to 0.55 < 0.6
  EXPECT_TRUE(r.info.crash);
  EXPECT_TRUE(r.terminated);
}

TEST(MovingObstacles, RandomVelocitiesHaveTheConfiguredSpeedAndStayInTheBox) {
  EnvConfig config;
  config.obstacle_speed = 0.8;
  DroneEnv env(config, 31), twin(config, 31);
  ag::Rng actions(1);
  for (int episode = 0; episode < 5; ++episode) {
    env.reset();
    twin.reset();
    ASSERT_EQ(env.layout().obstacle_velocities.size(), 8u);
    ASSERT_EQ(env.layout().obstacle_velocities, twin.layout().obstacle_velocities);
    for (const Vec3& v : env.layout().obstacle_velocities) EXPECT_NEAR(v.norm(), 0.8, 1e-12);
    while (!env.episode_over()) {
      env.step(Vec3(actions.uniform(-1, 1), actions.uniform(-1, 1), actions.uniform(-1, 1)));
      for (std::size_t k = 0; k < 8; ++k) {
        ASSERT_TRUE((env.layout().obstacles[k].array().abs() <= 4.0).all());
        ASSERT_NEAR(env.layout().obstacle_velocities[k].norm(), 0.8, 1e-12);  // reflection keeps speed
      }
    }
  }
}

TEST(MovingObstacles, OffByDefault) {
  DroneEnv env(EnvConfig{}, 31);
  env.reset();
  const Layout before = env.layout();
  env.step(Vec3(0, 0, 0));
  EXPECT_TRUE(env.layout().obstacle_velocities.empty());
  EXPECT_EQ(env.layout().obstacles, before.obstacles);
}

}  // namespace
}  // namespace ag::env
