// VecEnv: N copies seeded seed + i, stepped together with auto-reset and the
// ended episode's last observation kept apart.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <env/vec_env.hpp>

namespace ag::env {
namespace {

TEST(VecEnv, CopiesMatchStandaloneEnvironmentsSeededSeedPlusI) {
  EnvConfig config;
  config.sensor_noise = 0.05;
  VecEnv vec(3, config, 100);
  ag::Rng actions(4);
  std::vector<DroneEnv> solo;
  for (int i = 0; i < 3; ++i) {
    solo.emplace_back(config, 100 + i);
    const ResetResult r = solo.back().reset();
    ASSERT_EQ(Observation(vec.observations().row(i).transpose()), r.obs) << "copy " << i;
  }
  Eigen::MatrixXd u(3, 3);
  for (int t = 0; t < 50; ++t) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) u(i, j) = actions.uniform(-1, 1);
    const VecStepResult vr = vec.step(u);
    for (int i = 0; i < 3; ++i) {
      StepResult r = solo[i].step(Vec3(u(i, 0), u(i, 1), u(i, 2)));
      ASSERT_EQ(vr.rewards(i), r.reward);
      ASSERT_EQ(bool(vr.terminated[i]), r.terminated);
      ASSERT_EQ(bool(vr.truncated[i]), r.truncated);
      if (r.terminated || r.truncated) {
        ASSERT_EQ(Observation(vr.final_obs.row(i).transpose()), r.obs);
        r.obs = solo[i].reset().obs;
      }
      ASSERT_EQ(Observation(vr.obs.row(i).transpose()), r.obs);
    }
  }
}

TEST(VecEnv, AutoResetsAndReportsTheFinalObservation) {
  EnvConfig config;
  config.max_steps = 2;
  VecEnv vec(2, config, 7);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(2, 3);
  VecStepResult r = vec.step(zero);
  EXPECT_FALSE(r.truncated[0]);
  const Vec3 first_start = vec.env(0).layout().start;
  r = vec.step(zero);
  ASSERT_TRUE(r.truncated[0]);
  ASSERT_TRUE(r.truncated[1]);
  EXPECT_FALSE(r.terminated[0]);
  // Final observation: two hover steps, battery 100 - 0.2 = 99.8.
  EXPECT_NEAR(r.final_obs(0, 6), 0.998, 1e-12);
  // Next observation: a fresh episode, full battery, a new arena, step 0.
  EXPECT_EQ(r.obs(0, 6), 1.0);
  EXPECT_EQ(vec.env(0).steps(), 0);
  EXPECT_NE(vec.env(0).layout().start, first_start);
  EXPECT_EQ(r.infos[0].step, 2);
  EXPECT_FALSE(vec.env(0).episode_over());
}

TEST(VecEnv, BadActionsAreRefusedBeforeAnyCopySteps) {
  VecEnv vec(3, EnvConfig{}, 1);
  EXPECT_THROW(vec.step(Eigen::MatrixXd::Zero(2, 3)), std::invalid_argument);
  EXPECT_THROW(vec.step(Eigen::MatrixXd::Zero(3, 2)), std::invalid_argument);
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(3, 3);
  u(2, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    vec.step(u);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("actions(2, 1)"), std::string::npos) << e.what();
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(vec.env(i).steps(), 0);
  EXPECT_THROW(VecEnv(0, EnvConfig{}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ag::env
