// `aerograd baseline --scenario`: the A*+P baseline on one explicit arena,
// written as `aerograd replay`'s per-step CSV, so that a planner and a
// learned policy can be compared step by step on the same arena.
#include <gtest/gtest.h>

#include <support/cli_runner.hpp>

#include <aerograd/env/astar.hpp>
#include <aerograd/env/scenario.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace {
namespace fs = std::filesystem;
using ag::test::CliResult;
using ag::test::current_test_name;
using ag::test::lines_of;
using ag::test::read_file;
using ag::test::Scratch;
using ag::test::write_file;

// Three obstacles between start and goal, wind and sensor noise on (so the
// step stream matters), a fixed step seed.
const char* kScenario = R"({
  "obstacles": [[0.0, 0.0, 0.0], [1.0, 1.5, 0.0], [-1.0, -1.5, 0.5]],
  "start": [-3.0, 0.2, 0.0],
  "goal": [3.0, -0.2, 0.3],
  "config": {"sensor_noise": 0.05, "wind_sigma": 0.3, "seed": 11}
})";

TEST(BaselineScenario, WritesReplaysCsvAndActionsThatReplayToTheSameBytes) {
  const Scratch s(current_test_name());
  write_file(s.inputs() / "arena.json", kScenario);
  const std::string scenario = (s.inputs() / "arena.json").string();
  const CliResult b = s.run({"baseline", "--scenario", scenario, "--out", "astar.csv", "--actions-out", "astar.txt"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(b.out.find("success"), std::string::npos) << b.out;
  const CliResult r = s.run({"replay", "--scenario", scenario, "--actions", "astar.txt", "--out", "replay.csv"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = read_file(s.work() / "astar.csv");
  EXPECT_EQ(csv, read_file(s.work() / "replay.csv"));
  EXPECT_FALSE(fs::exists(s.work() / "astar.csv.tmp"));

  // The episode is the library's A*+P episode on that arena.
  const ag::env::Scenario sc = ag::env::load_scenario(scenario);
  ag::env::DroneEnv env(sc.config, sc.seed);
  env.reset_to(sc.layout);
  const ag::env::EpisodeOutcome outcome = ag::env::run_astar_episode(env);
  const std::vector<std::string> rows = lines_of(csv);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(outcome.length) + 2);  // header, the reset, one per step
  EXPECT_EQ(lines_of(read_file(s.work() / "astar.txt")).size(), static_cast<std::size_t>(outcome.length));
  ASSERT_TRUE(outcome.success) << "A*+P should reach the goal of this open arena";
  // Columns: ..., terminated, truncated, success, crash, out_of_bounds, depleted.
  EXPECT_EQ(rows.back().substr(rows.back().size() - 11), "1,0,1,0,0,0");
}

TEST(BaselineScenario, RandomPolicyOnAScenario) {
  const Scratch s(current_test_name());
  write_file(s.inputs() / "arena.json", kScenario);
  const std::string scenario = (s.inputs() / "arena.json").string();
  const CliResult b = s.run({"baseline", "--scenario", scenario, "--policy", "random", "--seed", "5", "--out",
                             "random.csv", "--actions-out", "random.txt"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const CliResult r = s.run({"replay", "--scenario", scenario, "--actions", "random.txt", "--out", "replay.csv"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(s.work() / "random.csv"), read_file(s.work() / "replay.csv"));
  // Another policy seed, other actions.
  ASSERT_EQ(s.run({"baseline", "--scenario", scenario, "--policy", "random", "--seed", "6", "--out", "other.csv"})
                .exit_code,
            0);
  EXPECT_NE(read_file(s.work() / "random.csv"), read_file(s.work() / "other.csv"));
}

TEST(BaselineScenario, BadInputExitsTwoAndWritesNothing) {
  const Scratch s(current_test_name());
  write_file(s.inputs() / "arena.json", kScenario);
  write_file(s.inputs() / "inside.json",
             R"({"obstacles": [[-3.0, 0.0, 0.0]], "start": [-3.0, 0.1, 0.0], "goal": [3.0, 0.0, 0.0]})");
  const std::string arena = (s.inputs() / "arena.json").string();
  struct Case {
    std::vector<std::string> args;
    std::string mention;
  };
  const std::vector<Case> cases = {
      {{"baseline", "--scenario", (s.inputs() / "missing.json").string(), "--out", "b.csv"}, "missing.json"},
      {{"baseline", "--scenario", (s.inputs() / "inside.json").string(), "--out", "b.csv"}, "inside.json"},
      {{"baseline", "--scenario", arena, "--episodes", "3"}, "--episodes"},
      {{"baseline", "--scenario", arena, "--obstacles", "4"}, "--obstacles"},
      {{"baseline", "--out", "b.csv"}, "--scenario"},
      {{"baseline", "--scenario", arena, "--policy", "ppo"}, "--policy 'ppo'"},
  };
  for (const Case& c : cases) {
    const ag::test::TreeSnapshot before = ag::test::snapshot_tree(s.work());
    const CliResult r = s.run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.mention << ": " << r.err;
    EXPECT_NE(r.err.find(c.mention), std::string::npos) << "stderr lacks '" << c.mention << "': " << r.err;
    EXPECT_EQ(ag::test::tree_changes(before, ag::test::snapshot_tree(s.work())), "") << r.err;
  }
}

}  // namespace
