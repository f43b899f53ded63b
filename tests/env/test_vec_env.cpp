// VecEnv: N copies seeded seed + i, stepped together with auto-reset and the
// ended episode's last observation kept apart.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <aerograd/env/vec_env.hpp>
#include <support/malloc_counter.hpp>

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

// step_into writes what step() returns, into the caller's arrays.
struct IntoArrays {
  explicit IntoArrays(int n)
      : obs(std::size_t(n) * kObsDim), final_obs(std::size_t(n) * kObsDim), rewards(n), used(n), distance(n),
        drain(n), r_step(n), r_progress(n), r_energy(n), r_terminal(n), terminated(n), truncated(n), success(n),
        crash(n), oob(n), depleted(n), steps(n) {}
  VecStepBuffers buffers() {
    VecStepBuffers b;
    b.obs = obs.data();
    b.final_obs = final_obs.data();
    b.rewards = rewards.data();
    b.terminated = terminated.data();
    b.truncated = truncated.data();
    b.success = success.data();
    b.crash = crash.data();
    b.out_of_bounds = oob.data();
    b.depleted = depleted.data();
    b.battery_used = used.data();
    b.goal_distance = distance.data();
    b.battery_drain = drain.data();
    b.steps = steps.data();
    b.r_step = r_step.data();
    b.r_progress = r_progress.data();
    b.r_energy = r_energy.data();
    b.r_terminal = r_terminal.data();
    return b;
  }
  std::vector<double> obs, final_obs, rewards, used, distance, drain, r_step, r_progress, r_energy, r_terminal;
  std::vector<std::uint8_t> terminated, truncated, success, crash, oob, depleted;
  std::vector<std::int32_t> steps;
};

TEST(VecEnv, StepIntoWritesWhatStepReturns) {
  EnvConfig config;
  config.sensor_noise = 0.05;
  config.max_steps = 30;  // several auto-resets
  const int n = 4;
  VecEnv a(n, config, 11), b(n, config, 11);
  IntoArrays into(n);
  ag::Rng rng(5);
  Eigen::MatrixXd u(n, 3);
  std::vector<double> flat(std::size_t(n) * 3);
  int ended = 0;
  for (int t = 0; t < 100; ++t) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < 3; ++j) flat[std::size_t(i) * 3 + j] = u(i, j) = rng.uniform(-1.2, 1.2);
    const VecStepResult r = a.step(u);
    b.step_into(flat, into.buffers());
    for (int i = 0; i < n; ++i) {
      const auto k = std::size_t(i);
      ASSERT_EQ(into.rewards[k], r.rewards(i));
      ASSERT_EQ(into.terminated[k], r.terminated[k]);
      ASSERT_EQ(into.truncated[k], r.truncated[k]);
      const StepInfo& info = r.infos[k];
      ASSERT_EQ(into.success[k], info.success);
      ASSERT_EQ(into.crash[k], info.crash);
      ASSERT_EQ(into.oob[k], info.out_of_bounds);
      ASSERT_EQ(into.depleted[k], info.depleted);
      ASSERT_EQ(into.used[k], info.battery_used);
      ASSERT_EQ(into.distance[k], info.goal_distance);
      ASSERT_EQ(into.drain[k], info.battery_drain);
      ASSERT_EQ(into.steps[k], info.step);
      ASSERT_EQ(into.r_step[k], info.terms.step);
      ASSERT_EQ(into.r_progress[k], info.terms.progress);
      ASSERT_EQ(into.r_energy[k], info.terms.energy);
      ASSERT_EQ(into.r_terminal[k], info.terms.terminal);
      for (int j = 0; j < kObsDim; ++j) {
        ASSERT_EQ(into.obs[k * kObsDim + j], r.obs(i, j));
        ASSERT_EQ(into.final_obs[k * kObsDim + j], r.final_obs(i, j));
      }
      ended += r.terminated[k] || r.truncated[k];
    }
    ASSERT_EQ(a.observations(), b.observations());
  }
  EXPECT_GE(ended, n * 3);  // the auto-reset path ran
}

TEST(VecEnv, StepIntoAllocatesNothingAcrossAutoResets) {
  if (!AG_COUNT_MALLOC) GTEST_SKIP() << "allocation counting is off under sanitizers";
  EnvConfig config;
  config.max_steps = 20;
  config.obstacle_speed = 0.3;  // the velocity lists are rebuilt at every reset
  const int n = 16;
  VecEnv vec(n, config, 3);
  IntoArrays into(n);
  const VecStepBuffers buffers = into.buffers();
  std::vector<double> flat(std::size_t(n) * 3, 0.25);
  vec.step_into(flat, buffers);  // warm
  const long before = ag::test::mallocs();
  for (int t = 0; t < 200; ++t) vec.step_into(flat, buffers);
  EXPECT_EQ(ag::test::mallocs() - before, 0);  // 200 steps of max_steps 20: ten resets per copy
}

TEST(VecEnv, StepIntoRefusesBadActionsBeforeAnyCopySteps) {
  VecEnv vec(3, EnvConfig{}, 1);
  IntoArrays into(3);
  std::vector<double> wrong(8, 0.0);
  EXPECT_THROW(vec.step_into(wrong, into.buffers()), std::invalid_argument);
  std::vector<double> flat(9, 0.0);
  flat[7] = std::numeric_limits<double>::infinity();
  try {
    vec.step_into(flat, into.buffers());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("actions(2, 1)"), std::string::npos) << e.what();
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(vec.env(i).steps(), 0);
}

TEST(VecEnv, ResetWithASeedRestartsCopyIFromSeedPlusI) {
  VecEnv vec(3, EnvConfig{}, 1);
  std::vector<double> obs(3 * kObsDim);
  vec.reset_into(obs, 50);
  for (int i = 0; i < 3; ++i) {
    DroneEnv solo(EnvConfig{}, 50 + i);
    const ResetResult r = solo.reset();
    for (int j = 0; j < kObsDim; ++j) ASSERT_EQ(obs[std::size_t(i) * kObsDim + j], r.obs(j));
    EXPECT_EQ(vec.env(i).layout().start, solo.layout().start);
  }
  const ObsBatch again = vec.reset(50);
  for (int j = 0; j < kObsDim; ++j) EXPECT_EQ(again(0, j), obs[std::size_t(j)]);
  std::vector<double> small(5);
  EXPECT_THROW(vec.reset_into(small), std::invalid_argument);
}

}  // namespace
}  // namespace ag::env
