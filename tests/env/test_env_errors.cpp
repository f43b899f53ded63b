// Bad input: refused with a message naming the value, and nothing changed.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include <aerograd/env/drone_env.hpp>

namespace ag::env {
namespace {

template <class E, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

Layout simple_layout() {
  Layout layout;
  layout.start = Vec3(0, 0, 0);
  layout.goal = Vec3(3, 0, 0);
  layout.obstacles = {Vec3(0, 2, 0)};
  return layout;
}

TEST(BadAction, NonFiniteIsRefusedAndTheStateIsUntouched) {
  EnvConfig config;
  config.wind_sigma = 0.5;
  config.sensor_noise = 0.1;
  DroneEnv env(config, 4);
  env.reset_to(simple_layout());
  env.step(Vec3(0.5, 0.5, 0));
  const Vec3 pos = env.position(), vel = env.velocity();
  const double battery = env.battery();
  const int steps = env.steps();
  const ag::Rng step_rng = env.step_rng(), layout_rng = env.layout_rng();
  const Observation obs = env.observation();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  std::string msg = message_of<std::invalid_argument>([&] { env.step(Vec3(0, nan, 0)); });
  EXPECT_TRUE(contains(msg, "action[1]")) << msg;
  EXPECT_TRUE(contains(msg, "finite")) << msg;
  msg = message_of<std::invalid_argument>([&] { env.step(Vec3(-inf, 0, 0)); });
  EXPECT_TRUE(contains(msg, "action[0]")) << msg;
  msg = message_of<std::invalid_argument>([&] { env.step(Vec3(0, 0, inf)); });
  EXPECT_TRUE(contains(msg, "action[2]")) << msg;
  const double two[2] = {0.1, 0.2};
  msg = message_of<std::invalid_argument>([&] { env.step(std::span<const double>(two, 2)); });
  EXPECT_TRUE(contains(msg, "2 values")) << msg;
  EXPECT_TRUE(contains(msg, "3")) << msg;

  EXPECT_EQ(env.position(), pos);
  EXPECT_EQ(env.velocity(), vel);
  EXPECT_EQ(env.battery(), battery);
  EXPECT_EQ(env.steps(), steps);
  EXPECT_EQ(env.step_rng(), step_rng);
  EXPECT_EQ(env.layout_rng(), layout_rng);
  EXPECT_EQ(env.observation(), obs);
  EXPECT_FALSE(env.episode_over());
}

TEST(BadAction, OutOfRangeIsClippedNotRefused) {
  DroneEnv a(EnvConfig{}, 0), b(EnvConfig{}, 0);
  a.reset_to(simple_layout());
  b.reset_to(simple_layout());
  a.step(Vec3(7, -3, 1e300));
  b.step(Vec3(1, -1, 1));
  EXPECT_EQ(a.position(), b.position());
  EXPECT_EQ(a.battery(), b.battery());
}

TEST(EpisodeState, StepBeforeResetIsALogicError) {
  DroneEnv env(EnvConfig{}, 0);
  EXPECT_TRUE(env.episode_over());
  EXPECT_THROW(env.step(Vec3(0, 0, 0)), std::logic_error);
}

TEST(EpisodeState, StepAfterTheEndIsALogicErrorUntilReset) {
  EnvConfig config;
  config.max_steps = 2;
  DroneEnv env(config, 0);
  env.reset_to(simple_layout());
  env.step(Vec3(0, 0, 0));
  EXPECT_FALSE(env.episode_over());
  EXPECT_TRUE(env.step(Vec3(0, 0, 0)).truncated);
  EXPECT_TRUE(env.episode_over());
  const std::string msg = message_of<std::logic_error>([&] { env.step(Vec3(0, 0, 0)); });
  EXPECT_TRUE(contains(msg, "reset")) << msg;
  EXPECT_EQ(env.steps(), 2);
  env.reset();
  EXPECT_FALSE(env.episode_over());
  EXPECT_NO_THROW(env.step(Vec3(0, 0, 0)));
}

struct BadConfig {
  const char* field;
  void (*spoil)(EnvConfig&);
};

class InvalidConfig : public ::testing::TestWithParam<BadConfig> {};

TEST_P(InvalidConfig, IsRefusedNamingTheField) {
  EnvConfig config;
  GetParam().spoil(config);
  const std::string want = std::string("EnvConfig.") + GetParam().field;
  std::string msg = message_of<std::invalid_argument>([&] { config.validate(); });
  EXPECT_TRUE(contains(msg, want)) << msg;
  msg = message_of<std::invalid_argument>([&] { DroneEnv env(config, 0); });
  EXPECT_TRUE(contains(msg, want)) << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Fields, InvalidConfig,
    ::testing::Values(BadConfig{"sensor_noise", [](EnvConfig& c) { c.sensor_noise = -0.1; }},
                      BadConfig{"sensor_noise", [](EnvConfig& c) { c.sensor_noise = std::nan(""); }},
                      BadConfig{"wind_sigma", [](EnvConfig& c) { c.wind_sigma = -1.0; }},
                      BadConfig{"obstacle_radius", [](EnvConfig& c) { c.obstacle_radius = 0.0; }},
                      BadConfig{"obstacle_radius", [](EnvConfig& c) { c.obstacle_radius = 2.0; }},
                      BadConfig{"max_steps", [](EnvConfig& c) { c.max_steps = 0; }},
                      BadConfig{"n_obstacles", [](EnvConfig& c) { c.n_obstacles = -1; }},
                      BadConfig{"n_obstacles", [](EnvConfig& c) { c.n_obstacles = 65; }},
                      BadConfig{"obstacle_speed", [](EnvConfig& c) { c.obstacle_speed = -0.5; }},
                      BadConfig{"reward_mode", [](EnvConfig& c) { c.reward_mode = static_cast<RewardMode>(9); }}));

TEST(InvalidConfig, MessageCarriesTheValueAndTheRule) {
  EnvConfig config;
  config.sensor_noise = -0.1;
  const std::string msg = message_of<std::invalid_argument>([&] { config.validate(); });
  EXPECT_EQ(msg, "EnvConfig.sensor_noise = -0.1: must be >= 0 and finite");
}

TEST(InvalidConfig, LimitsThemselvesAreAccepted) {
  EnvConfig config;
  config.n_obstacles = 0;
  config.max_steps = 1;
  config.obstacle_radius = 1.5;
  EXPECT_NO_THROW(config.validate());
}

TEST(InvalidLayout, EachProblemIsNamed) {
  DroneEnv env(EnvConfig{}, 0);
  Layout l = simple_layout();
  l.start = Vec3(0, 5.5, 0);
  EXPECT_TRUE(contains(message_of<std::invalid_argument>([&] { env.reset_to(l); }), "Layout.start"));
  l = simple_layout();
  l.goal = Vec3(0, std::nan(""), 0);
  EXPECT_TRUE(contains(message_of<std::invalid_argument>([&] { env.reset_to(l); }), "Layout.goal"));
  l = simple_layout();
  l.obstacles.push_back(Vec3(-6, 0, 0));
  EXPECT_TRUE(contains(message_of<std::invalid_argument>([&] { env.reset_to(l); }), "Layout.obstacles[1]"));
  l = simple_layout();
  l.obstacles.push_back(Vec3(0.3, 0, 0));  // start 0.3 from a centre: inside r = 0.6
  EXPECT_TRUE(contains(message_of<std::invalid_argument>([&] { env.reset_to(l); }), "inside obstacle 1"));
  l = simple_layout();
  l.obstacle_velocities = {Vec3(1, 0, 0), Vec3(0, 1, 0)};
  EXPECT_TRUE(contains(message_of<std::invalid_argument>([&] { env.reset_to(l); }), "obstacle_velocities"));
  l = simple_layout();
  l.obstacles = {Vec3(4.5, 0, 0)};
  l.obstacle_velocities = {Vec3(1, 0, 0)};
  EXPECT_TRUE(contains(message_of<std::invalid_argument>([&] { env.reset_to(l); }), "[-4, 4]"));
  // A refused layout leaves no episode half-started.
  EXPECT_TRUE(env.episode_over());
}

}  // namespace
}  // namespace ag::env
