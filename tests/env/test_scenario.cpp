// Scenario files: loading, round trip, and each kind of malformed file
// refused with the file and the field named.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <aerograd/env/scenario.hpp>

namespace ag::env {
namespace {

std::filesystem::path data(const std::string& name) {
  return std::filesystem::path(AEROGRAD_SOURCE_DIR) / "tests" / "env" / "data" / name;
}

TEST(Scenario, LoadsLayoutAndConfigOverrides) {
  const Scenario sc = load_scenario(data("corridor.json"));
  ASSERT_EQ(sc.layout.obstacles.size(), 3u);
  EXPECT_EQ(sc.layout.obstacles[2], Vec3(2.0, 0.0, 1.5));
  EXPECT_EQ(sc.layout.start, Vec3(-3, 0, 0));
  EXPECT_EQ(sc.layout.goal, Vec3(3, 0, 0));
  EXPECT_TRUE(sc.layout.obstacle_velocities.empty());
  EXPECT_EQ(sc.config.reward_mode, RewardMode::no_bat_scale);
  EXPECT_EQ(sc.config.sensor_noise, 0.05);
  EXPECT_EQ(sc.config.max_steps, 300);
  EXPECT_EQ(sc.seed, 17u);
  // Untouched fields keep the contract's defaults.
  EXPECT_EQ(sc.config.n_obstacles, 8);
  EXPECT_FALSE(sc.config.domain_randomisation);
}

TEST(Scenario, DefaultsWhenConfigIsAbsent) {
  const Scenario sc = load_scenario(data("moving.json"));
  EXPECT_EQ(sc.config.reward_mode, RewardMode::full);
  EXPECT_EQ(sc.config.max_steps, 400);
  EXPECT_EQ(sc.seed, 0u);
  ASSERT_EQ(sc.layout.obstacle_velocities.size(), 1u);
  EXPECT_EQ(sc.layout.obstacle_velocities[0], Vec3(0.5, 0, 0));
}

TEST(Scenario, RunsInTheEnvironment) {
  const Scenario sc = load_scenario(data("corridor.json"));
  DroneEnv env(sc.config, sc.seed);
  const ResetResult r = env.reset_to(sc.layout);
  EXPECT_EQ(env.position(), Vec3(-3, 0, 0));
  // Goal displacement (6, 0, 0) / (5 sqrt 3) = 0.6928, plus N(0, 0.05^2) noise.
  EXPECT_NEAR(r.obs(0), 6.0 / (5.0 * std::sqrt(3.0)), 0.3);
}

TEST(Scenario, SaveThenLoadIsExact) {
  Scenario sc;
  sc.layout.obstacles = {Vec3(0.1, -0.2, 1.0 / 3.0), Vec3(-2.5, 3.25, 0.7)};
  sc.layout.obstacle_velocities = {Vec3(0.1, 0, 0), Vec3(0, 0.2, -0.3)};
  sc.layout.start = Vec3(-3.3, 2.0 / 7.0, 0);
  sc.layout.goal = Vec3(3, 3, -3);
  sc.config.reward_mode = RewardMode::standard;
  sc.config.wind_sigma = 0.123456789012345;
  sc.config.max_steps = 250;
  sc.config.obstacle_speed = 0.4;
  sc.config.domain_randomisation = true;
  sc.seed = 0xFFFFFFFFFFFFFFFFull;
  const auto dir = std::filesystem::temp_directory_path() / ("aerograd_scenario_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "round_trip.json";
  save_scenario(sc, path);
  EXPECT_FALSE(std::filesystem::exists(dir / "round_trip.json.tmp"));
  const Scenario back = load_scenario(path);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(back.layout.obstacles, sc.layout.obstacles);
  EXPECT_EQ(back.layout.obstacle_velocities, sc.layout.obstacle_velocities);
  EXPECT_EQ(back.layout.start, sc.layout.start);
  EXPECT_EQ(back.layout.goal, sc.layout.goal);
  EXPECT_EQ(back.config.reward_mode, RewardMode::standard);
  EXPECT_EQ(back.config.wind_sigma, sc.config.wind_sigma);
  EXPECT_EQ(back.config.max_steps, 250);
  EXPECT_EQ(back.config.obstacle_speed, 0.4);
  EXPECT_TRUE(back.config.domain_randomisation);
  EXPECT_EQ(back.seed, sc.seed);
}

struct Malformed {
  const char* file;
  const char* field;  // must appear in the message
};

class MalformedScenario : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedScenario, IsRefusedNamingFileAndField) {
  const Malformed m = GetParam();
  try {
    load_scenario(data(m.file));
    FAIL() << m.file << " was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(m.file), std::string::npos) << msg;
    EXPECT_NE(msg.find(m.field), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, MalformedScenario,
    ::testing::Values(Malformed{"bad_start_size.json", "field 'start' must be an array of 3 numbers"},
                      Malformed{"missing_start.json", "field 'start' is missing"},
                      Malformed{"unknown_key.json", "field 'wind' is not a known key"},
                      Malformed{"unknown_config_key.json", "field 'config.noise' is not a known key"},
                      Malformed{"bad_reward_mode.json", "config.reward_mode"},
                      Malformed{"negative_noise.json", "EnvConfig.sensor_noise = -0.1"},
                      Malformed{"fractional_steps.json", "field 'config.max_steps' must be an integer"},
                      Malformed{"start_in_obstacle.json", "Layout.start"},
                      Malformed{"bad_obstacle.json", "field 'obstacles[0]'"}));

TEST(Scenario, MissingFileAndBrokenJsonAreIoErrors) {
  try {
    load_scenario(data("no_such_file.json"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_file.json"), std::string::npos);
  }
  try {
    load_scenario(data("truncated.json"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos);
  }
}

// The JSON rule of every file the tool reads (env/json_read.hpp): at most 64
// deep, each key once, at most 64 MiB, and a directory named as one. Each
// case is a valid scenario but for the one thing.
TEST(Scenario, FollowsTheJsonLimitsOfEveryFileTheToolReads) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("aerograd-scenario-limits-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  auto refusal = [](const fs::path& file) -> std::string {
    try {
      load_scenario(file);
      return "<accepted>";
    } catch (const std::exception& e) {
      return e.what();
    }
  };
  const std::string valid = R"("obstacles": [], "start": [-3, 0, 0], "goal": [3, 0, 0])";
  EXPECT_EQ(refusal(write("valid.json", "{" + valid + "}")), "<accepted>");
  // 70 arrays deep inside "config": refused for the depth, before any field is read.
  std::string deep = "{" + valid + R"(, "config": {"seed": )" + std::string(70, '[') + "1" + std::string(70, ']') + "}}";
  const std::string deep_message = refusal(write("deep.json", deep));
  EXPECT_NE(deep_message.find("deep.json: JSON nested deeper than 64 levels"), std::string::npos) << deep_message;
  const std::string dup = refusal(write("dup.json", "{" + valid + R"(, "goal": [2, 0, 0]})"));
  EXPECT_NE(dup.find("dup.json: key 'goal' appears twice"), std::string::npos) << dup;
  fs::create_directory(dir / "a_directory");
  const std::string directory = refusal(dir / "a_directory");
  EXPECT_NE(directory.find("a_directory: is a directory"), std::string::npos) << directory;
  // A sparse file: its size is refused before a byte is read.
  const fs::path huge = write("huge.json", "{" + valid + "}");
  fs::resize_file(huge, (64ull << 20) + 1);
  const std::string too_big = refusal(huge);
  EXPECT_NE(too_big.find("huge.json: 67108865 bytes"), std::string::npos) << too_big;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ag::env
