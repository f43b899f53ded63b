// Seeding and the layout sampler: the two streams, what continues and what
// restarts, the rejection rules of docs/env-contract.md on 10,000 arenas, and the sampling
// order re-derived here from the contract with the project's Rng.
#include <gtest/gtest.h>

#include <vector>

#include <aerograd/env/drone_env.hpp>

namespace ag::env {
namespace {

bool same_layout(const Layout& a, const Layout& b) {
  return a.obstacles == b.obstacles && a.obstacle_velocities == b.obstacle_velocities && a.start == b.start &&
         a.goal == b.goal;
}

TEST(Determinism, SameSeedSameEpisodes) {
  EnvConfig config;
  config.sensor_noise = 0.05;
  config.wind_sigma = 0.3;
  DroneEnv a(config, 42), b(config, 42);
  for (int episode = 0; episode < 5; ++episode) {
    const ResetResult ra = a.reset();
    const ResetResult rb = b.reset();
    ASSERT_TRUE(same_layout(a.layout(), b.layout()));
    ASSERT_EQ(ra.obs, rb.obs);
    ag::Rng actions(episode);
    while (!a.episode_over()) {
      const Vec3 u(actions.uniform(-1, 1), actions.uniform(-1, 1), actions.uniform(-1, 1));
      const StepResult sa = a.step(u);
      const StepResult sb = b.step(u);
      ASSERT_EQ(sa.obs, sb.obs);
      ASSERT_EQ(sa.reward, sb.reward);
    }
  }
}

TEST(Determinism, DifferentSeedsDifferentArenas) {
  DroneEnv a(EnvConfig{}, 1), b(EnvConfig{}, 2);
  a.reset();
  b.reset();
  EXPECT_FALSE(same_layout(a.layout(), b.layout()));
}

TEST(Determinism, LayoutsDoNotDependOnTheActionsTaken) {
  EnvConfig config;
  config.wind_sigma = 0.5;  // the step stream is used, and must not leak into layouts
  config.sensor_noise = 0.1;
  DroneEnv lazy(config, 7), busy(config, 7);
  ag::Rng actions(3);
  for (int episode = 0; episode < 20; ++episode) {
    lazy.reset();
    busy.reset();
    ASSERT_TRUE(same_layout(lazy.layout(), busy.layout())) << "episode " << episode;
    // lazy takes one step; busy flies a whole random episode.
    lazy.step(Vec3(0, 0, 0));
    while (!busy.episode_over())
      busy.step(Vec3(actions.uniform(-1, 1), actions.uniform(-1, 1), actions.uniform(-1, 1)));
  }
}

TEST(Determinism, ResetWithSeedRestartsBothStreams) {
  EnvConfig config;
  config.wind_sigma = 0.5;
  DroneEnv used(config, 1);
  for (int i = 0; i < 3; ++i) {
    used.reset();
    used.step(Vec3(1, 0, 0));
  }
  DroneEnv fresh(config, 99);
  const ResetResult ru = used.reset(99);
  const ResetResult rf = fresh.reset();
  EXPECT_TRUE(same_layout(used.layout(), fresh.layout()));
  EXPECT_EQ(ru.obs, rf.obs);
  EXPECT_EQ(used.step_rng(), fresh.step_rng());
  EXPECT_EQ(used.layout_rng(), fresh.layout_rng());
  EXPECT_EQ(used.step(Vec3(0.3, 0.3, 0)).obs, fresh.step(Vec3(0.3, 0.3, 0)).obs);  // same wind
  EXPECT_EQ(used.seed(), 99u);
}

TEST(Determinism, SavedStreamsRestoreExactly) {
  DroneEnv env(EnvConfig{}, 5);
  env.reset();
  const ag::Rng layout = env.layout_rng();
  const ag::Rng step = env.step_rng();
  env.reset();
  const Layout second = env.layout();
  env.reset();
  env.set_rngs(layout, step);
  env.reset();
  EXPECT_TRUE(same_layout(env.layout(), second));
}

TEST(Determinism, ResetToDrawsNothingFromTheLayoutStream) {
  DroneEnv a(EnvConfig{}, 8), b(EnvConfig{}, 8);
  Layout explicit_layout;
  explicit_layout.start = Vec3(0, 0, 0);
  explicit_layout.goal = Vec3(3, 0, 0);
  a.reset_to(explicit_layout);
  a.reset();
  b.reset();
  EXPECT_TRUE(same_layout(a.layout(), b.layout()));
}

// The sampler re-derived from docs/env-contract.md: layout stream = Rng::derive(seed, 0);
// centres x, y, z uniform in [-4, 4); one draw = start then goal; a draw is
// accepted when both clear every centre by >= 1.1 and are >= 4 apart; 1,000
// failures redraw the obstacles.
Layout reference_layout(ag::Rng& rng, int n_obstacles, double radius = 0.6, int* redraws = nullptr) {
  auto centre = [&rng] {
    const double x = rng.uniform(-4, 4), y = rng.uniform(-4, 4), z = rng.uniform(-4, 4);
    return Vec3(x, y, z);
  };
  Layout out;
  for (int set = 0;; ++set) {
    if (redraws) *redraws = set;
    out.obstacles.clear();
    for (int k = 0; k < n_obstacles; ++k) out.obstacles.push_back(centre());
    for (int draw = 0; draw < 1000; ++draw) {
      const Vec3 s = centre();
      const Vec3 g = centre();
      bool ok = (s - g).norm() >= 4.0;
      for (const Vec3& c : out.obstacles) ok = ok && (s - c).norm() >= radius + 0.5 && (g - c).norm() >= radius + 0.5;
      if (ok) {
        out.start = s;
        out.goal = g;
        return out;
      }
    }
  }
}

TEST(Sampler, MatchesTheContractsDrawOrder) {
  for (std::uint64_t seed : {0ull, 1ull, 12345ull}) {
    DroneEnv env(EnvConfig{}, seed);
    ag::Rng reference = ag::Rng::derive(seed, 0);
    for (int episode = 0; episode < 10; ++episode) {
      env.reset();
      const Layout expected = reference_layout(reference, 8);
      ASSERT_TRUE(same_layout(env.layout(), expected)) << "seed " << seed << " episode " << episode;
    }
  }
}

TEST(Sampler, RedrawsTheObstaclesAfterAThousandFailedDraws) {
  // 64 obstacles of radius 1.5 (clearance 2 m) leave little free space, so
  // about one obstacle set in eight has no valid pair in 1,000 draws.
  EnvConfig config;
  config.n_obstacles = 64;
  config.obstacle_radius = 1.5;
  DroneEnv env(config, 3);
  ag::Rng reference = ag::Rng::derive(3, 0);
  int total_redraws = 0;
  for (int episode = 0; episode < 30; ++episode) {
    env.reset();
    int redraws = 0;
    const Layout expected = reference_layout(reference, 64, 1.5, &redraws);
    total_redraws += redraws;
    ASSERT_TRUE(same_layout(env.layout(), expected)) << "episode " << episode;
  }
  EXPECT_GT(total_redraws, 0);  // the redraw path was exercised
}

TEST(Sampler, TenThousandResetsMeetTheRules) {
  DroneEnv env(EnvConfig{}, 2024);
  for (int i = 0; i < 10000; ++i) {
    env.reset();
    const Layout& l = env.layout();
    ASSERT_EQ(l.obstacles.size(), 8u);
    ASSERT_TRUE(l.obstacle_velocities.empty());
    ASSERT_GE((l.start - l.goal).norm(), 4.0);
    ASSERT_TRUE((l.start.array().abs() <= 4.0).all());
    ASSERT_TRUE((l.goal.array().abs() <= 4.0).all());
    for (const Vec3& c : l.obstacles) {
      ASSERT_TRUE((c.array().abs() <= 4.0).all());
      ASSERT_GE((l.start - c).norm(), 1.1);
      ASSERT_GE((l.goal - c).norm(), 1.1);
    }
    ASSERT_EQ(env.position(), l.start);
    ASSERT_EQ(env.velocity(), Vec3::Zero());
    ASSERT_EQ(env.battery(), 100.0);
    ASSERT_EQ(env.steps(), 0);
  }
}

}  // namespace
}  // namespace ag::env
