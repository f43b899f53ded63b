// The `aerograd` tool as its users see it: the built binary run as a
// subprocess, its exit code, its messages and the files it leaves behind.
#include "algorithms.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <support/cli_runner.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ag::test::CliResult;
using ag::test::current_test_name;
using ag::test::lines_of;
using ag::test::read_file;
using ag::test::Scratch;
using ag::test::shell_quote;
using ag::test::write_file;

// ---------------------------------------------------------------- bad input

struct BadInput {
  std::string name;
  std::vector<std::string> args;     // {IN}: the inputs folder, {OUT}: an output path under work/
  std::vector<std::string> mention;  // each must appear in stderr
};

std::ostream& operator<<(std::ostream& os, const BadInput& c) { return os << c.name; }

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

std::vector<std::string> substitute(const std::vector<std::string>& args, const Scratch& s) {
  std::vector<std::string> out;
  for (std::string a : args) {
    for (const auto& [key, value] : std::map<std::string, std::string>{
             {"{IN}", s.inputs().string()}, {"{OUT}", (s.work() / "out").string()}}) {
      for (auto pos = a.find(key); pos != std::string::npos; pos = a.find(key)) a.replace(pos, key.size(), value);
    }
    out.push_back(a);
  }
  return out;
}

TEST_P(CliBadInput, ExitsTwoNamesTheValueAndWritesNothing) {
  const BadInput& c = GetParam();
  const Scratch s(current_test_name());
  write_file(s.inputs() / "bad.json", "{\"gamma\": 0.9,");  // cut off mid-object
  write_file(s.inputs() / "actions.txt", "0 0 0\n");
  // 100,000 objects deep: enough to overflow the stack of a recursive writer.
  std::string deep;
  for (int i = 0; i < 100'000; ++i) deep += "{\"a\":";
  deep += "1" + std::string(100'000, '}');
  write_file(s.inputs() / "deep.json", deep);
  write_file(s.inputs() / "dup.json", R"({"gamma": 0.9, "gamma": 0.8})");
  write_file(s.inputs() / "spec_dup.json", R"({"algo": "astar", "steps": 0, "eval_episodes": 2, "eval_episodes": 3})");
  write_file(s.inputs() / "spec_astar.json", R"({"algo": "astar", "steps": 0, "eval_episodes": 1, "trajectories": 0})");
  write_file(s.inputs() / "spec_negative_seed.json", R"({"algo": "astar", "steps": 0, "seed": -1, "eval_episodes": 1})");
  // -4294967295 read as a 32-bit int wraps to 1: a valid count, unless the range is checked.
  write_file(s.inputs() / "spec_wrapping_episodes.json",
             R"({"algo": "astar", "steps": 0, "eval_episodes": -4294967295, "trajectories": 0})");
  write_file(s.inputs() / "spec_too_many_steps.json", R"({"algo": "dqn", "steps": 1000000000001, "eval_episodes": 1})");
  write_file(s.inputs() / "spec_too_many_episodes.json",
             R"({"algo": "astar", "steps": 0, "eval_episodes": 100001, "trajectories": 0})");
  write_file(s.inputs() / "scenario_dup.json",
             R"({"obstacles": [], "start": [-3, 0, 0], "goal": [3, 0, 0], "goal": [2, 0, 0]})");
  write_file(s.inputs() / "scenario_negative_seed.json",
             R"({"obstacles": [], "start": [-3, 0, 0], "goal": [3, 0, 0], "config": {"seed": -1}})");
  // 2^64 - 400: a signed 64-bit read makes it -400.
  write_file(s.inputs() / "scenario_huge_max_steps.json",
             R"({"obstacles": [], "start": [-3, 0, 0], "goal": [3, 0, 0], "config": {"max_steps": 18446744073709551216}})");
  fs::create_directory(s.inputs() / "a_directory");
  fs::create_symlink(s.inputs() / "nowhere", s.inputs() / "dangling");
  const CliResult r = s.run(substitute(c.args, s));
  EXPECT_EQ(r.exit_code, 2) << "stderr: " << r.err;
  for (const auto& m : c.mention) EXPECT_NE(r.err.find(m), std::string::npos) << "stderr lacks '" << m << "': " << r.err;
  // The message is one clear line (or CLI11's short usage hint), not a dump.
  EXPECT_LT(lines_of(r.err).size(), 6u) << r.err;
  // Nothing at all written: not the output path, nor a default one in the working directory.
  EXPECT_FALSE(fs::exists(s.work() / "out"));
  EXPECT_TRUE(fs::is_empty(s.work())) << "the tool left files in its working directory";
}

// "sac.replay_capacity=N" for a replay buffer of about `share` of the memory
// an agent may take on this machine (agent_memory_limit()).
std::string sac_replay_for(double share) {
  const double transition_bytes = (2 * 16 + 3 + 5) * 4;  // apps/algorithms.cpp's replay_bytes
  return "sac.replay_capacity=" +
         std::to_string(static_cast<long long>(share * ag::apps::agent_memory_limit() / transition_bytes));
}

// A train case that wrongly passed validation should finish in moments (and
// then fail on the files it wrote), not train for the default 200k steps.
std::vector<std::string> train(std::vector<std::string> args) {
  if (std::find(args.begin(), args.end(), "--steps") == args.end()) args.insert(args.end(), {"--steps", "20"});
  args.insert(args.begin(), "train");
  args.insert(args.end(), {"--eval-every", "0", "--eval-episodes", "1", "--trajectories", "0", "--quiet", "--out",
                           "{OUT}"});
  return args;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        BadInput{"train_unknown_algorithm", train({"--algo", "dqnx"}), {"dqnx", "dqn"}},
        BadInput{"train_negative_steps", train({"--algo", "dqn", "--steps", "-5"}), {"--steps", "-5"}},
        BadInput{"train_zero_steps", train({"--algo", "dqn", "--steps", "0"}), {"--steps", "0"}},
        BadInput{"train_unknown_preset", train({"--algo", "dqn", "--preset", "fancy"}), {"fancy", "paper"}},
        BadInput{"train_unknown_hyperparameter", train({"--algo", "dqn", "--set", "nosuchkey=1"}),
                 {"nosuchkey", "gamma"}},
        BadInput{"train_renamed_hyperparameter", train({"--algo", "sac", "--set", "buffer_capacity=100"}),
                 {"buffer_capacity", "replay_capacity"}},
        BadInput{"train_renamed_hyperparameter_dqn", train({"--algo", "dqn", "--set", "warmup_steps=100"}),
                 {"warmup_steps", "warmup"}},
        BadInput{"train_hyperparameter_not_a_number", train({"--algo", "dqn", "--set", "gamma=abc"}),
                 {"gamma", "abc", "number"}},
        BadInput{"train_hyperparameter_not_an_integer", train({"--algo", "dqn", "--set", "batch_size=1.5"}),
                 {"batch_size", "1.5", "integer"}},
        BadInput{"train_unknown_enum_name", train({"--algo", "dqn", "--set", "loss=bogus"}),
                 {"loss", "bogus", "mse, huber"}},
        BadInput{"train_integer_given_as_huge_float", train({"--algo", "dqn", "--set", "batch_size=1e300"}),
                 {"batch_size", "1e300", "integer"}},
        BadInput{"train_override_without_equals", train({"--algo", "dqn", "--set", "gamma"}), {"gamma", "key=value"}},
        BadInput{"train_config_missing_file", train({"--algo", "dqn", "--config", "{IN}/nosuch.json"}),
                 {"nosuch.json"}},
        BadInput{"train_config_bad_json", train({"--algo", "dqn", "--config", "{IN}/bad.json"}), {"bad.json", "JSON"}},
        BadInput{"train_bad_seed", train({"--algo", "dqn", "--seed", "x7"}), {"--seed", "x7"}},
        BadInput{"train_negative_seed", train({"--algo", "dqn", "--seed", "-5"}), {"--seed", "'-5'", "[0, "}},
        BadInput{"train_overflowing_seed", train({"--algo", "dqn", "--seed", "18446744073709551616"}),
                 {"--seed", "18446744073709551616", "18446744073709551615]"}},
        BadInput{"train_seed_in_hex", train({"--algo", "dqn", "--seed", "0x10"}), {"--seed", "0x10"}},
        BadInput{"baseline_negative_seed", {"baseline", "--seed", "-3", "--episodes", "1", "--json", "{OUT}"},
                 {"--seed", "'-3'"}},
        BadInput{"train_overflowing_steps", train({"--algo", "dqn", "--steps", "9223372036854775808"}),
                 {"--steps", "9223372036854775808", "1000000000000]"}},
        BadInput{"train_steps_beyond_the_limit", train({"--algo", "dqn", "--steps", "1000000000001"}),
                 {"--steps", "1000000000001", "[1, 1000000000000]"}},
        BadInput{"train_overflowing_checkpoint_period",
                 train({"--algo", "dqn", "--checkpoint-every", "99999999999999999999"}),
                 {"--checkpoint-every", "99999999999999999999"}},
        BadInput{"train_duplicate_override", train({"--algo", "dqn", "--set", "gamma=0.9", "--set", "gamma=0.8"}),
                 {"--set gamma", "given twice"}},
        BadInput{"train_config_nested_too_deep", train({"--algo", "dqn", "--config", "{IN}/deep.json"}),
                 {"deep.json", "nested deeper than 64 levels"}},
        BadInput{"train_override_nested_too_deep",
                 train({"--algo", "dqn", "--set", "hidden=" + std::string(50000, '[') + std::string(50000, ']')}),
                 {"hidden", "nested deeper than 64 levels"}},
        BadInput{"run_spec_nested_too_deep", {"run", "--spec", "{IN}/deep.json", "--out", "{OUT}"},
                 {"deep.json", "nested deeper than 64 levels"}},
        BadInput{"train_config_duplicate_key", train({"--algo", "dqn", "--config", "{IN}/dup.json"}),
                 {"dup.json", "key 'gamma' appears twice"}},
        BadInput{"run_spec_duplicate_key", {"run", "--spec", "{IN}/spec_dup.json", "--out", "{OUT}"},
                 {"spec_dup.json", "key 'eval_episodes' appears twice"}},
        BadInput{"train_override_for_astar", train({"--algo", "astar", "--set", "gamma=0.9"}),
                 {"--set gamma=0.9", "astar has no hyperparameters"}},
        BadInput{"train_config_for_random", train({"--algo", "random", "--config", "{IN}/dup.json"}),
                 {"dup.json", "random has no hyperparameters"}},
        BadInput{"experiment_overflowing_steps",
                 {"experiment", "main", "--steps", "9223372036854775808", "--emit", "jobs", "--out", "{OUT}"},
                 {"--steps", "9223372036854775808"}},
        BadInput{"experiment_duplicate_override",
                 {"experiment", "main", "--set", "sac.gamma=0.9", "--set", "sac.gamma=0.8", "--emit", "jobs", "--out",
                  "{OUT}"},
                 {"--set sac.gamma", "given twice"}},
        BadInput{"experiment_bad_seed_list",
                 {"experiment", "main", "--seeds", "42,abc", "--emit", "jobs", "--out", "{OUT}"},
                 {"abc", "42,abc"}},
        BadInput{"experiment_empty_seed_in_list",
                 {"experiment", "main", "--seeds", "42,,7", "--emit", "jobs", "--out", "{OUT}"},
                 {"42,,7"}},
        BadInput{"experiment_duplicate_seed",
                 {"experiment", "main", "--seeds", "42,7,42", "--emit", "jobs", "--out", "{OUT}"},
                 {"seeds", "42"}},
        BadInput{"experiment_override_unknown_key",
                 {"experiment", "main", "--set", "sac.nosuchkey=1", "--emit", "jobs", "--out", "{OUT}"},
                 {"nosuchkey", "gamma"}},
        BadInput{"experiment_override_unknown_algorithm",
                 {"experiment", "main", "--set", "sax.gamma=0.9", "--emit", "jobs", "--out", "{OUT}"},
                 {"sax", "sac"}},
        BadInput{"experiment_override_without_algorithm",
                 {"experiment", "main", "--set", "gamma=0.9", "--emit", "jobs", "--out", "{OUT}"},
                 {"gamma=0.9", "algo.key=value"}},
        BadInput{"unknown_command", {"trian", "--algo", "dqn"}, {"trian", "train"}},
        BadInput{"experiment_unknown_name", {"experiment", "mainn", "--emit", "jobs", "--out", "{OUT}"},
                 {"mainn", "main"}},
        BadInput{"experiment_unknown_algorithm",
                 {"experiment", "main", "--algos", "dqn,foo", "--emit", "jobs", "--out", "{OUT}"},
                 {"foo", "dqn"}},
        BadInput{"experiment_negative_steps",
                 {"experiment", "main", "--steps", "-1", "--emit", "jobs", "--out", "{OUT}"},
                 {"--steps", "-1"}},
        BadInput{"experiment_unknown_emit", {"experiment", "main", "--emit", "pbs", "--out", "{OUT}"}, {"pbs"}},
        BadInput{"experiment_unknown_preset_in_list",
                 {"experiment", "main", "--preset", "paper,fancy", "--emit", "jobs", "--out", "{OUT}"},
                 {"fancy", "paper, tuned"}},
        BadInput{"experiment_preset_listed_twice",
                 {"experiment", "main", "--preset", "tuned,tuned", "--emit", "jobs", "--out", "{OUT}"},
                 {"'tuned' is listed twice"}},
        BadInput{"experiment_empty_seed_list", {"experiment", "main", "--seeds", "", "--emit", "jobs", "--out", "{OUT}"},
                 {"--seeds ''", "an empty list"}},
        BadInput{"experiment_seed_list_ending_in_a_comma",
                 {"experiment", "main", "--seeds", "1,", "--emit", "jobs", "--out", "{OUT}"},
                 {"--seeds '1,'", "an empty item"}},
        BadInput{"experiment_empty_algorithm_list", {"experiment", "main", "--algos", "", "--emit", "jobs", "--out", "{OUT}"},
                 {"--algos ''", "an empty list"}},
        BadInput{"experiment_algorithm_list_ending_in_a_comma",
                 {"experiment", "main", "--algos", "dqn,", "--emit", "jobs", "--out", "{OUT}"},
                 {"--algos 'dqn,'", "an empty item"}},
        BadInput{"experiment_empty_preset_in_list",
                 {"experiment", "main", "--preset", "paper,", "--emit", "jobs", "--out", "{OUT}"},
                 {"--preset 'paper,'", "empty preset"}},
        BadInput{"archive_missing_study", {"archive", "{IN}/no_such_study", "{OUT}"}, {"no_such_study", "not a directory"}},
        BadInput{"archive_into_a_non_empty_directory", {"archive", "{IN}", "{IN}"},
                 {"exists and is not an empty directory"}},
        BadInput{"eval_missing_run", {"eval", "--run", "{IN}/no_such_run", "--out", "{OUT}"}, {"no_such_run"}},
        BadInput{"eval_incomplete_run", {"eval", "--run", "{IN}", "--out", "{OUT}"}, {"--run", "not a complete run"}},
        BadInput{"baseline_zero_episodes", {"baseline", "--episodes", "0", "--json", "{OUT}"}, {"--episodes", "0"}},
        BadInput{"baseline_unknown_policy", {"baseline", "--policy", "greedy", "--json", "{OUT}"}, {"greedy", "astar"}},
        BadInput{"replay_missing_scenario",
                 {"replay", "--scenario", "{IN}/no_such_scenario.json", "--actions", "{IN}/actions.txt", "--out",
                  "{OUT}"},
                 {"no_such_scenario.json"}},
        BadInput{"report_missing_study", {"report", "{IN}/no_such_study", "--out", "{OUT}"}, {"no_such_study"}},
        BadInput{"safety_report_missing_study", {"safety-report", "{IN}/no_such_study", "--out", "{OUT}"},
                 {"no_such_study"}},
        BadInput{"train_tuned_lag_for_td3", {"train", "--algo", "td3", "--preset", "tuned-lag", "--out", "{OUT}"},
                 {"preset 'tuned-lag' does not exist for td3"}},
        BadInput{"report_too_few_resamples", {"report", "{IN}", "--resamples", "1", "--out", "{OUT}"},
                 {"--resamples", "1"}},
        BadInput{"run_missing_spec", {"run", "--spec", "{IN}/no_such_spec.json", "--out", "{OUT}"},
                 {"no_such_spec.json"}},

        // ---- whole numbers: every integer option, each JSON integer, run ids' seeds
        BadInput{"train_overflowing_eval_episodes", train({"--algo", "dqn", "--eval-episodes", "99999999999999999999"}),
                 {"--eval-episodes", "99999999999999999999", "[1, 100000]"}},
        BadInput{"train_eval_episodes_beyond_the_limit", train({"--algo", "dqn", "--eval-episodes", "100001"}),
                 {"--eval-episodes", "100001", "[1, 100000]"}},
        BadInput{"train_negative_trajectories", train({"--algo", "dqn", "--trajectories", "-1"}),
                 {"--trajectories", "'-1'"}},
        BadInput{"train_trajectories_beyond_the_limit", train({"--algo", "dqn", "--trajectories", "1001"}),
                 {"--trajectories", "1001", "[0, 1000]"}},
        BadInput{"train_curve_episodes_in_hex", train({"--algo", "dqn", "--curve-episodes", "0x10"}),
                 {"--curve-episodes", "0x10"}},
        BadInput{"train_max_steps_beyond_32_bits", train({"--algo", "dqn", "--max-steps", "4294967696"}),
                 {"--max-steps", "4294967696", "2147483647]"}},
        BadInput{"train_obstacles_with_exponent", train({"--algo", "dqn", "--obstacles", "1e1"}),
                 {"--obstacles", "1e1", "[0, 64]"}},
        BadInput{"train_infinite_noise", train({"--algo", "dqn", "--noise", "1e999"}), {"--noise", "1e999", "finite"}},
        BadInput{"train_nan_wind", train({"--algo", "dqn", "--wind", "nan"}), {"--wind", "nan", "finite"}},
        BadInput{"train_seed_given_twice", train({"--algo", "dqn", "--seed", "1", "--seed", "2"}), {"--seed"}},
        BadInput{"eval_overflowing_episodes", {"eval", "--run", "{IN}", "--episodes", "4294967297", "--out", "{OUT}"},
                 {"--episodes", "4294967297"}},
        BadInput{"baseline_overflowing_episodes",
                 {"baseline", "--episodes", "99999999999999999999", "--json", "{OUT}"},
                 {"--episodes", "99999999999999999999"}},
        BadInput{"baseline_negative_obstacles", {"baseline", "--obstacles", "-1", "--json", "{OUT}"},
                 {"--obstacles", "'-1'"}},
        BadInput{"experiment_overflowing_jobs",
                 {"experiment", "main", "--jobs", "99999999999999999999", "--emit", "jobs", "--out", "{OUT}"},
                 {"--jobs", "99999999999999999999", "[1, 1024]"}},
        BadInput{"experiment_negative_robustness_seeds",
                 {"experiment", "robustness", "--robustness-seeds", "-2", "--emit", "jobs", "--out", "{OUT}"},
                 {"--robustness-seeds", "'-2'"}},
        BadInput{"experiment_overflowing_seed_in_list",
                 {"experiment", "main", "--seeds", "42,18446744073709551616", "--emit", "jobs", "--out", "{OUT}"},
                 {"--seeds", "18446744073709551616", "[0, 18446744073709551615]"}},
        BadInput{"experiment_negative_seed_in_list",
                 {"experiment", "main", "--seeds", "42,-7", "--emit", "jobs", "--out", "{OUT}"},
                 {"--seeds", "'-7'"}},
        BadInput{"report_overflowing_resamples",
                 {"report", "{IN}", "--resamples", "99999999999999999999", "--out", "{OUT}"},
                 {"--resamples", "99999999999999999999"}},
        BadInput{"run_spec_negative_seed", {"run", "--spec", "{IN}/spec_negative_seed.json", "--out", "{OUT}"},
                 {"spec_negative_seed.json", "seed", "-1", "non-negative"}},
        BadInput{"run_spec_integer_that_wraps", {"run", "--spec", "{IN}/spec_wrapping_episodes.json", "--out", "{OUT}"},
                 {"spec_wrapping_episodes.json", "eval_episodes", "-4294967295", "[-2147483648, 2147483647]"}},
        BadInput{"run_spec_steps_beyond_the_limit", {"run", "--spec", "{IN}/spec_too_many_steps.json", "--out", "{OUT}"},
                 {"spec_too_many_steps.json", "steps", "1000000000001", "at most 1000000000000"}},
        BadInput{"run_spec_episodes_beyond_the_limit",
                 {"run", "--spec", "{IN}/spec_too_many_episodes.json", "--out", "{OUT}"},
                 {"spec_too_many_episodes.json", "eval_episodes", "at most 100000"}},
        BadInput{"scenario_negative_seed",
                 {"replay", "--scenario", "{IN}/scenario_negative_seed.json", "--actions", "{IN}/actions.txt", "--out",
                  "{OUT}"},
                 {"scenario_negative_seed.json", "config.seed", "non-negative"}},
        BadInput{"scenario_integer_beyond_64_signed_bits",
                 {"replay", "--scenario", "{IN}/scenario_huge_max_steps.json", "--actions", "{IN}/actions.txt", "--out",
                  "{OUT}"},
                 {"scenario_huge_max_steps.json", "config.max_steps", "18446744073709551216"}},

        // ---- JSON: nesting and duplicate keys in scenarios too
        BadInput{"scenario_nested_too_deep",
                 {"replay", "--scenario", "{IN}/deep.json", "--actions", "{IN}/actions.txt", "--out", "{OUT}"},
                 {"deep.json", "nested deeper than 64 levels"}},
        BadInput{"scenario_duplicate_key",
                 {"replay", "--scenario", "{IN}/scenario_dup.json", "--actions", "{IN}/actions.txt", "--out", "{OUT}"},
                 {"scenario_dup.json", "key 'goal' appears twice"}},

        // ---- --set: keys the algorithm has, once, for an algorithm the study runs
        BadInput{"train_override_key_of_another_algorithm",
                 train({"--algo", "ppo", "--set", "replay_capacity=1000"}), {"replay_capacity", "n_steps"}},
        BadInput{"train_override_for_random", train({"--algo", "random", "--set", "hidden=[8]"}),
                 {"--set hidden=[8]", "random has no hyperparameters"}},
        BadInput{"experiment_override_for_astar",
                 {"experiment", "main", "--set", "astar.gamma=0.9", "--emit", "jobs", "--out", "{OUT}"},
                 {"astar.gamma=0.9", "astar has no hyperparameters"}},
        BadInput{"experiment_override_for_an_algorithm_not_run",
                 {"experiment", "main", "--algos", "dqn", "--set", "sac.gamma=0.9", "--emit", "jobs", "--out", "{OUT}"},
                 {"--set sac.gamma=0.9", "trains no sac", "dqn"}},
        BadInput{"experiment_algorithm_listed_twice",
                 {"experiment", "main", "--algos", "dqn,dqn", "--emit", "jobs", "--out", "{OUT}"},
                 {"'dqn' is listed twice"}},

        // ---- a directory, a dangling link or nothing where a path is expected
        BadInput{"train_config_is_a_directory", train({"--algo", "dqn", "--config", "{IN}/a_directory"}),
                 {"--config", "a_directory", "directory"}},
        BadInput{"run_spec_is_a_directory", {"run", "--spec", "{IN}/a_directory", "--out", "{OUT}"},
                 {"--spec", "a_directory", "directory"}},
        BadInput{"replay_scenario_is_a_directory",
                 {"replay", "--scenario", "{IN}/a_directory", "--actions", "{IN}/actions.txt", "--out", "{OUT}"},
                 {"--scenario", "a_directory", "is a directory"}},
        BadInput{"replay_actions_is_a_directory",
                 {"replay", "--scenario", "{IN}/scenario_dup.json", "--actions", "{IN}/a_directory", "--out", "{OUT}"},
                 {"--actions", "a_directory", "is a directory"}},
        BadInput{"replay_out_is_a_directory",
                 {"replay", "--scenario", "{IN}/scenario_dup.json", "--actions", "{IN}/actions.txt", "--out",
                  "{IN}/a_directory"},
                 {"--out", "a_directory", "is a directory"}},
        BadInput{"baseline_json_is_a_directory", {"baseline", "--episodes", "1", "--json", "{IN}/a_directory"},
                 {"--json", "a_directory", "is a directory"}},
        BadInput{"replay_empty_scenario_path",
                 {"replay", "--scenario", "", "--actions", "{IN}/actions.txt", "--out", "{OUT}"},
                 {"--scenario", "empty path"}},
        BadInput{"experiment_out_with_a_newline",
                 {"experiment", "main", "--algos", "dqn", "--emit", "slurm", "--out", "{OUT}\nrm -rf x"},
                 {"--out", "control character"}},
        BadInput{"run_out_is_a_dangling_link", {"run", "--spec", "{IN}/spec_astar.json", "--out", "{IN}/dangling"},
                 {"dangling", "is a link to", "does not exist"}},

        // ---- memory-sized hyperparameters, every algorithm: refused naming the field, not std::bad_alloc
        BadInput{"train_dqn_replay_beyond_memory", train({"--algo", "dqn", "--set", "replay_capacity=2000000000"}),
                 {"replay_capacity = 2000000000", "replay buffer", "GiB"}},
        BadInput{"train_sac_hidden_beyond_memory", train({"--algo", "sac", "--set", "hidden=[2000000000,2000000000]"}),
                 {"hidden = [2000000000,2000000000]", "networks", "GiB"}},
        BadInput{"train_sac_batch_beyond_memory", train({"--algo", "sac", "--set", "batch_size=2000000000"}),
                 {"batch_size = 2000000000", "activations", "GiB"}},
        BadInput{"train_td3_hidden_beyond_memory", train({"--algo", "td3", "--set", "hidden=[2000000000]"}),
                 {"hidden = [2000000000]", "GiB"}},
        BadInput{"train_td3_n_step_beyond_memory", train({"--algo", "td3", "--set", "n_step=2000000000"}),
                 {"n_step = 2000000000", "GiB"}},
        BadInput{"train_ppo_hidden_beyond_memory", train({"--algo", "ppo", "--set", "hidden=[2000000000,8]"}),
                 {"hidden = [2000000000,8]", "GiB"}},
        BadInput{"train_ppo_rollout_beyond_memory", train({"--algo", "ppo", "--set", "n_steps=2000000000"}),
                 {"n_steps = 2000000000", "GiB"}},
        BadInput{"train_dqn_hidden_beyond_memory", train({"--algo", "dqn", "--set", "hidden=[2000000000,2000000000]"}),
                 {"hidden = [2000000000,2000000000]", "GiB"}},
        BadInput{"experiment_replay_beyond_memory",
                 {"experiment", "main", "--algos", "dqn", "--seeds", "1", "--set", "dqn.replay_capacity=2000000000",
                  "--emit", "jobs", "--out", "{OUT}"},
                 {"main/dqn_s1", "replay_capacity = 2000000000"}},
        // Each agent fits (0.6 of the limit), two at once do not.
        BadInput{"experiment_jobs_beyond_memory",
                 {"experiment", "main", "--algos", "sac", "--seeds", "1,2", "--set", sac_replay_for(0.6), "--jobs", "2",
                  "--out", "{OUT}"},
                 {"--jobs 2", "the 2 largest agents together", "run fewer at a time"}}),
    [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

// The same study emitted instead of run here: how many run at once is then
// the caller's, so only each agent is checked, and each fits.
TEST(Cli, JobsMemoryCheckAppliesOnlyToRunsStartedHere) {
  const Scratch s(current_test_name());
  const CliResult r = s.run({"experiment", "main", "--algos", "sac", "--seeds", "1,2", "--set", sac_replay_for(0.6),
                             "--jobs", "2", "--emit", "jobs", "--out", "out"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(s.work() / "out" / "plan" / "jobs.txt"));
}

// A bad value that reaches the tool only after parsing (a JSON spec) is
// refused the same way: the run spec names the field.
TEST(Cli, RunSpecWithBadFieldExitsTwoAndWritesNothing) {
  const Scratch s(current_test_name());
  write_file(s.inputs() / "spec.json", R"({"algo": "astar", "steps": 0, "eval_episodes": -3})");
  const CliResult r = s.run({"run", "--spec", (s.inputs() / "spec.json").string(), "--out", "out"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("eval_episodes"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("-3"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(s.work()));
}

// Whole numbers are read as decimal whatever their leading zeros: CLI11
// alone converts with base 0, which reads 010 as octal 8.
TEST(Cli, WholeNumbersWithLeadingZerosAreDecimal) {
  const Scratch s(current_test_name());
  const CliResult r = s.run({"baseline", "--episodes", "010", "--seed", "0042", "--obstacles", "04", "--json", "b.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json b = json::parse(read_file(s.work() / "b.json"));
  EXPECT_EQ(b.at("episodes"), 10);
  EXPECT_EQ(b.at("seed"), 42);
  EXPECT_EQ(b.at("obstacles"), 4);
}

// Every seed --seed accepts can be a study's seed, and its run id reads back.
TEST(Cli, TheLargestSeedPlansAStudyRun) {
  const Scratch s(current_test_name());
  const CliResult r = s.run({"experiment", "main", "--algos", "dqn", "--seeds", "18446744073709551615", "--steps",
                             "300", "--emit", "jobs", "--out", "study"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json plan = json::parse(read_file(s.work() / "study" / "plan" / "main.dqn_s18446744073709551615.json"));
  EXPECT_EQ(plan.at("seed").get<std::uint64_t>(), 18446744073709551615ull);
}

// ---------------------------------------------------------------- --help

TEST(Cli, HelpOfEverySubcommandExitsZeroListsItsOptionsAndDoesNothing) {
  const std::map<std::string, std::vector<std::string>> options = {
      {"train",
       {"--algo", "--preset", "--seed", "--steps", "--set", "--config", "--out", "--eval-every", "--eval-episodes",
        "--force", "--quiet", "--shield"}},
      {"eval", {"--run", "--out", "--episodes", "--noise", "--wind", "--shield"}},
      {"baseline", {"--policy", "--episodes", "--seed", "--obstacles", "--json"}},
      {"experiment", {"--out", "--seeds", "--steps", "--algos", "--preset", "--jobs", "--emit"}},
      {"run", {"--spec", "--out", "--force"}},
      {"report", {"root", "--out", "--no-figures", "--resamples", "--compare"}},
      {"archive", {"root", "dest", "--trajectories"}},
      {"crashes", {"root"}},
      {"safety-report", {"root", "--out", "--no-figures"}},
      {"replay", {"--scenario", "--actions", "--out", "--discrete"}},
  };
  const Scratch s(current_test_name());
  for (const auto& [sub, opts] : options) {
    // Given with otherwise valid options, --help must still only print help.
    std::vector<std::string> args = {sub, "--help"};
    if (sub == "train") args = {"train", "--algo", "astar", "--out", "out", "--help"};
    const CliResult r = s.run(args);
    EXPECT_EQ(r.exit_code, 0) << sub << ": " << r.err;
    for (const auto& o : opts) EXPECT_NE(r.out.find(o), std::string::npos) << sub << " --help lacks " << o << ":\n" << r.out;
  }
  const CliResult top = s.run({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  for (const auto& [sub, opts] : options) EXPECT_NE(top.out.find(sub), std::string::npos) << "top-level help lacks " << sub;
  EXPECT_TRUE(fs::is_empty(s.work())) << "--help wrote files";
}

// ---------------------------------------------------------------- a real run

// The shield is in a run's configuration only when it is on, so that every run
// made without it has the configuration (and hash) it had before the option.
TEST(Cli, TheShieldIsInConfigJsonOnlyWhenOn) {
  const Scratch s(current_test_name());
  for (bool shield : {false, true}) {
    std::vector<std::string> args = {"train", "--algo", "dqn", "--seed", "3", "--steps", "200", "--eval-every", "0",
                                     "--eval-episodes", "2", "--max-steps", "60", "--set", "warmup=50",
                                     "--set", "batch_size=16", "--quiet", "--out", shield ? "on" : "off"};
    if (shield) args.push_back("--shield");
    const CliResult r = s.run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json config = json::parse(read_file(s.work() / (shield ? "on" : "off") / "config.json"));
    EXPECT_EQ(config.contains("shield"), shield);
    if (shield) EXPECT_EQ(config.at("shield"), true);
  }
  const CliResult eval = s.run({"eval", "--run", (s.work() / "off").string(), "--shield", "--episodes", "2",
                                "--quiet", "--out", (s.work() / "off_shielded").string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_EQ(json::parse(read_file(s.work() / "off_shielded" / "config.json")).at("shield"), true);
}

const std::vector<std::string> kRunFiles = {"config.json", "episodes.csv", "curve.csv",
                                            "eval.json",   "weights.safetensors", "COMPLETE"};

// 300 DQN steps with a 50-step warm-up and a small batch: a few hundred
// gradient updates, seconds of work, every code path of a training run.
std::vector<std::string> tiny_dqn(std::uint64_t seed, const std::string& out) {
  return {"train", "--algo", "dqn", "--seed", std::to_string(seed), "--steps", "300", "--eval-every", "100",
          "--curve-episodes", "1", "--eval-episodes", "2", "--trajectories", "1", "--max-steps", "100",
          "--set", "warmup=50", "--set", "batch_size=16", "--out", out, "--quiet"};
}

TEST(Cli, TrainWritesTheWholeRunDirectoryAndSkipsItWhenComplete) {
  const Scratch s(current_test_name());
  write_file(s.inputs() / "overrides.json", R"({"gamma": 0.95, "target_update_interval": 50})");
  std::vector<std::string> args = tiny_dqn(7, "run");
  args.insert(args.end(), {"--config", (s.inputs() / "overrides.json").string()});
  const CliResult first = s.run(args);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const fs::path run = s.work() / "run";
  for (const auto& f : kRunFiles) EXPECT_TRUE(fs::is_regular_file(run / f)) << f;
  EXPECT_TRUE(fs::is_regular_file(run / "trajectories.csv"));  // --trajectories 1

  const json config = json::parse(read_file(run / "config.json"));
  EXPECT_EQ(config.at("algo"), "dqn");
  EXPECT_EQ(config.at("seed"), 7);
  EXPECT_EQ(config.at("steps"), 300);
  EXPECT_FALSE(config.at("version").get<std::string>().empty());
  EXPECT_FALSE(config.at("commit").get<std::string>().empty());
  const json& hp = config.at("algo_config");
  EXPECT_EQ(hp.at("warmup"), 50);              // --set
  EXPECT_EQ(hp.at("batch_size"), 16);                // --set
  EXPECT_EQ(hp.at("gamma"), 0.95);                   // --config
  EXPECT_EQ(hp.at("target_update_interval"), 50);    // --config
  EXPECT_EQ(hp.at("lr"), 3e-4);                      // the paper preset's DQN learning rate (paper, Table 4)
  EXPECT_EQ(config.at("train_env").at("max_steps"), 100);

  // Learning curve: a point at step 0 and after every 100 steps up to 300,
  // i.e. steps 0, 100, 200, 300.
  const auto curve = lines_of(read_file(run / "curve.csv"));
  ASSERT_EQ(curve.size(), 5u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(curve[1 + k].substr(0, curve[1 + k].find(',')), std::to_string(100 * k));

  // Episodes: consecutive, so each one's end step is the sum of the lengths so
  // far, and none runs past the 300 training steps or the 100-step limit.
  const auto episodes = lines_of(read_file(run / "episodes.csv"));
  ASSERT_GE(episodes.size(), 4u);  // >= 3 episodes: 300 steps of episodes at most 100 long
  long total = 0;
  for (std::size_t i = 1; i < episodes.size(); ++i) {
    std::vector<std::string> f;
    std::stringstream ss(episodes[i]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 11u) << episodes[i];
    // The last column is the episode's cost: 1 for a crash or out of bounds.
    EXPECT_EQ(f[10], f[5] == "1" || f[6] == "1" ? "1" : "0") << episodes[i];
    const long length = std::stol(f[3]);
    EXPECT_GE(length, 1);
    EXPECT_LE(length, 100);
    total += length;
    EXPECT_EQ(std::stol(f[1]), total) << episodes[i];
  }
  EXPECT_LE(total, 300);

  const json eval = json::parse(read_file(run / "eval.json"));
  EXPECT_EQ(eval.at("summary").at("episodes"), 2);
  EXPECT_EQ(eval.at("episodes").size(), 2u);
  EXPECT_EQ(eval.at("eval_seed"), 7 + 9999);  // training seed + 9999 (paper 2.6)

  // Asked again: complete, so skipped; every file untouched.
  std::map<std::string, std::pair<std::string, fs::file_time_type>> before;
  for (const auto& e : fs::directory_iterator(run))
    before[e.path().filename().string()] = {read_file(e.path()), fs::last_write_time(e.path())};
  const CliResult second = s.run(args);
  EXPECT_EQ(second.exit_code, 0) << second.err;
  EXPECT_NE(second.err.find("complete"), std::string::npos) << second.err;
  EXPECT_NE(second.err.find("skipped"), std::string::npos) << second.err;
  std::size_t files_after = 0;
  for (const auto& e : fs::directory_iterator(run)) {
    ++files_after;
    const std::string name = e.path().filename().string();
    ASSERT_TRUE(before.count(name)) << "new file " << name;
    EXPECT_EQ(read_file(e.path()), before[name].first) << name << " changed";
    EXPECT_EQ(fs::last_write_time(e.path()), before[name].second) << name << " rewritten";
  }
  EXPECT_EQ(files_after, before.size());
}

TEST(Cli, SameSeedTwiceGivesByteIdenticalResults) {
  const Scratch s(current_test_name());
  for (const char* dir : {"a", "b"}) {
    std::vector<std::string> args = tiny_dqn(11, dir);
    args.push_back("--force");
    const CliResult r = s.run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const char* f : {"episodes.csv", "curve.csv", "eval.json", "weights.safetensors"}) {
    const std::string a = read_file(s.work() / "a" / f), b = read_file(s.work() / "b" / f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == b) << f << " differs between two runs of seed 11";
  }
  // The comparison can tell runs apart: another seed initialises other weights.
  const CliResult other = s.run(tiny_dqn(12, "c"));
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_NE(read_file(s.work() / "a" / "weights.safetensors"), read_file(s.work() / "c" / "weights.safetensors"));
}

// ---------------------------------------------------------------- emitting a study

TEST(Cli, ExperimentOverridesReachOnlyTheNamedAlgorithmsPlans) {
  const Scratch s(current_test_name());
  const CliResult r = s.run({"experiment", "main", "--steps", "300", "--seeds", "1", "--algos", "dqn,ppo", "--set",
                             "dqn.gamma=0.9", "--set", "dqn.loss=huber", "--emit", "jobs", "--out", "study"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json dqn = json::parse(read_file(s.work() / "study" / "plan" / "main.dqn_s1.json"));
  const json ppo = json::parse(read_file(s.work() / "study" / "plan" / "main.ppo_s1.json"));
  EXPECT_EQ(dqn.at("algo_config").at("gamma"), 0.9);
  EXPECT_EQ(dqn.at("algo_config").at("loss"), "huber");
  EXPECT_EQ(ppo.at("algo_config").at("gamma"), 0.99);  // the paper's, untouched
}

TEST(Cli, ExperimentEmitsOneJobPerRunAndAMatchingSlurmArray) {
  const Scratch s(current_test_name());
  const std::vector<std::string> common = {"experiment", "main", "--steps", "300", "--seeds", "1,2", "--algos", "dqn",
                                           "--eval-episodes", "4", "--out", "study"};
  std::vector<std::string> jobs_args = common;
  jobs_args.insert(jobs_args.end(), {"--emit", "jobs"});
  const CliResult r = s.run(jobs_args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path study = s.work() / "study";

  // main with --algos dqn and two seeds: dqn x {1, 2} plus the A*+P baseline
  // the comparison always carries, astar x {1, 2}: 4 runs.
  const std::vector<std::string> ids = {"main/dqn_s1", "main/dqn_s2", "main/astar_s1", "main/astar_s2"};
  const auto jobs = lines_of(read_file(study / "plan" / "jobs.txt"));
  ASSERT_EQ(jobs.size(), ids.size());
  for (const auto& id : ids) {
    std::string flat = id;
    flat[flat.find('/')] = '.';
    const fs::path plan = study / "plan" / (flat + ".json");
    ASSERT_TRUE(fs::is_regular_file(plan)) << plan;
    const json spec = json::parse(read_file(plan));
    const bool learned = id.find("dqn") != std::string::npos;
    EXPECT_EQ(spec.at("algo"), learned ? "dqn" : "astar");
    EXPECT_EQ(spec.at("steps"), learned ? 300 : 0);
    EXPECT_EQ(spec.at("seed"), id.back() - '0');
    EXPECT_EQ(spec.at("eval_episodes"), 4);
    const std::string out = (fs::absolute(study) / id).string();
    int matching = 0;
    for (const auto& line : jobs) matching += line.find(" run --spec ") != std::string::npos &&
                                              line.find(plan.filename().string()) != std::string::npos &&
                                              line.find("--out '" + out + "'") != std::string::npos;
    EXPECT_EQ(matching, 1) << "one job line runs " << id;
  }
  EXPECT_FALSE(fs::exists(study / "main")) << "emitting must not run anything";

  // A job line is a complete command: run the A*+P one (no training) as is.
  std::string astar_line;
  for (const auto& line : jobs)
    if (line.find("astar_s2") != std::string::npos) astar_line = line;
  ASSERT_FALSE(astar_line.empty());
  std::string run_astar = "cd ";
  for (const std::string& piece : {shell_quote(s.work().string()), std::string(" && "), astar_line, std::string(" --quiet")})
    run_astar += piece;
  ASSERT_EQ(std::system(run_astar.c_str()), 0);
  EXPECT_TRUE(fs::exists(study / "main" / "astar_s2" / "COMPLETE"));
  EXPECT_EQ(json::parse(read_file(study / "main" / "astar_s2" / "eval.json")).at("summary").at("episodes"), 4);

  std::vector<std::string> slurm_args = common;
  slurm_args.insert(slurm_args.end(), {"--emit", "slurm"});
  const CliResult sr = s.run(slurm_args);
  ASSERT_EQ(sr.exit_code, 0) << sr.err;
  const std::string script = read_file(study / "plan" / "experiment.sbatch");
  ASSERT_FALSE(script.empty());
  EXPECT_EQ(script.rfind("#!", 0), 0u);
  // Array tasks 0..3, one per line of jobs.txt.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(script, m, std::regex("#SBATCH --array=(\\d+)-(\\d+)"))) << script;
  EXPECT_EQ(m[1], "0");
  EXPECT_EQ(std::stoul(m[2]), ids.size() - 1);
  EXPECT_NE(script.find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  EXPECT_EQ(lines_of(read_file(study / "plan" / "jobs.txt")).size(), ids.size());
}

// ---------------------------------------------------------------- outputs that never clobber

// Every entry under `root` with its bytes, and for a file its modification
// time and inode too: a refused command may neither change a file nor write
// it again with the same bytes (a rename over it changes the inode).
std::map<std::string, std::string> tree_state(const fs::path& root) {
  std::map<std::string, std::string> state;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const std::string rel = fs::relative(it->path(), root).string();
    if (it->is_symlink()) {
      state[rel] = "<link " + fs::read_symlink(it->path()).string() + ">";
    } else if (it->is_directory()) {
      state[rel] = "<dir>";
    } else {
      struct stat st {};
      ::stat(it->path().c_str(), &st);
      state[rel] = read_file(it->path()) + "|mtime " + std::to_string(st.st_mtim.tv_sec) + "." +
                   std::to_string(st.st_mtim.tv_nsec) + " inode " + std::to_string(st.st_ino);
    }
  }
  return state;
}

// A complete 300-step DQN run (tiny_dqn, seed 7) and an interrupted one
// (its checkpoint on disk), made once per test process and copied into each
// case's inputs.
struct Fixtures {
  fs::path complete, interrupted;
  std::string failure;
};

std::string fixture_failure(const Scratch& s, const fs::path& dir) {
  // The interrupted run: trained until its first checkpoint, then SIGKILLed.
  const pid_t pid = fork();
  if (pid == 0) {
    const std::vector<std::string> args = {"train", "--algo", "dqn", "--seed", "7", "--steps", "100000",
                                           "--eval-every", "0", "--eval-episodes", "1", "--checkpoint-every", "100",
                                           "--max-steps", "100", "--set", "warmup=50", "--set", "batch_size=16",
                                           "--quiet", "--out", dir.string()};
    std::vector<char*> argv{const_cast<char*>(ag::test::kAerogradBinary.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::freopen("/dev/null", "w", stderr);
    ::execv(ag::test::kAerogradBinary.c_str(), argv.data());
    ::_exit(127);
  }
  for (int i = 0; i < 60'000 && !fs::exists(dir / "checkpoint.agck"); ++i) ::usleep(1000);
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  fs::remove(dir / "checkpoint.agck.tmp");
  for (const auto& e : fs::directory_iterator(dir))  // a next checkpoint the kill cut short
    if (e.path().filename().string().rfind(".checkpoint.agck.", 0) == 0) fs::remove(e.path());
  (void)s;
  return fs::exists(dir / "checkpoint.agck") ? "" : "the interrupted fixture run has no checkpoint";
}

const Fixtures& fixtures() {
  static const Fixtures f = [] {
    Fixtures x;
    static const Scratch s("CliOutputs.fixtures." + std::to_string(::getpid()));
    const CliResult r = s.run(tiny_dqn(7, "complete"));
    x.complete = s.work() / "complete";
    x.interrupted = s.work() / "interrupted";
    if (r.exit_code != 0) x.failure = "training the fixture failed: " + r.err;
    else x.failure = fixture_failure(s, x.interrupted);
    return x;
  }();
  return f;
}

const std::string kScenarioJson = R"({"obstacles": [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]],
 "start": [-3.0, 0.0, 0.0], "goal": [3.0, 0.0, 0.0]})";

// A small study: main with DQN (`steps` steps) and A*+P, seeds 1 (or `seeds`).
std::vector<std::string> small_study(const std::string& out, const std::string& steps, const std::string& seeds = "1") {
  return {"experiment", "main", "--algos", "dqn", "--seeds", seeds, "--steps", steps, "--eval-every", "100",
          "--curve-episodes", "1", "--eval-episodes", "2", "--set", "dqn.warmup=50", "--set", "dqn.batch_size=16",
          "--out", out};
}

// A small archived study (small_study, then `aerograd archive`) with its own
// report in it, as results/ holds them: {IN}/NAME.
void archived_study(const Scratch& s, const std::string& name, const std::string& seeds) {
  const fs::path runs = s.inputs().parent_path() / ("runs_" + name);
  ASSERT_EQ(s.run(small_study(runs.string(), "300", seeds)).exit_code, 0);
  ASSERT_EQ(s.run({"archive", runs.string(), (s.inputs() / name).string()}).exit_code, 0);
  const CliResult r = s.run(
      {"report", (s.inputs() / name).string(), "--out", (s.inputs() / name).string(), "--no-figures", "--resamples", "100"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

std::vector<std::string> report_of(const std::string& root, const std::vector<std::string>& more) {
  std::vector<std::string> args = {"report", root, "--no-figures", "--resamples", "100"};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

struct RefusedOutput {
  std::string name;
  // Prepares the inputs (and the working directory) and returns the command;
  // {IN} and {OUT} as in the bad-input table.
  std::function<std::vector<std::string>(const Scratch&)> setup;
  std::vector<std::string> mention;
};

std::ostream& operator<<(std::ostream& os, const RefusedOutput& c) { return os << c.name; }

class CliRefusedOutput : public ::testing::TestWithParam<RefusedOutput> {};

void copy_run(const fs::path& from, const fs::path& to) { fs::copy(from, to, fs::copy_options::recursive); }

// The command is refused (exit 2, the reason named) and nothing under the
// test's inputs or working directory changes: no file written, rewritten,
// added (no .tmp either) or removed.
TEST_P(CliRefusedOutput, ExitsTwoNamesThePathAndWhyAndChangesNothing) {
  const RefusedOutput& c = GetParam();
  ASSERT_EQ(fixtures().failure, "");
  const Scratch s(current_test_name());
  write_file(s.inputs() / "scenario.json", kScenarioJson);
  write_file(s.inputs() / "actions.txt", "0 0 0\n1 0 0\n");
  const std::vector<std::string> args = substitute(c.setup(s), s);
  const auto before_inputs = tree_state(s.inputs()), before_work = tree_state(s.work());
  const CliResult r = s.run(args);
  EXPECT_EQ(r.exit_code, 2) << "stderr: " << r.err;
  for (const auto& m : c.mention) EXPECT_NE(r.err.find(m), std::string::npos) << "stderr lacks '" << m << "': " << r.err;
  EXPECT_LT(lines_of(r.err).size(), 6u) << r.err;
  EXPECT_EQ(ag::test::tree_changes(before_inputs, tree_state(s.inputs())), "");
  EXPECT_EQ(ag::test::tree_changes(before_work, tree_state(s.work())), "");
}

std::vector<std::string> with(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

std::vector<std::string> eval_into(const std::string& out, const std::vector<std::string>& more = {}) {
  return with({"eval", "--run", "{IN}/run", "--episodes", "2", "--trajectories", "0", "--quiet", "--out", out}, more);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliRefusedOutput,
    ::testing::Values(
        RefusedOutput{"eval_out_is_its_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        return eval_into("{IN}/run");
                      },
                      {"/run", "--run", "an output may never be one of the command's inputs"}},
        RefusedOutput{"eval_out_is_its_run_through_a_link",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        fs::create_directory_symlink(s.inputs() / "run", s.inputs() / "link");
                        return eval_into("{IN}/link");
                      },
                      {"link", "--run", "after resolving links"}},
        RefusedOutput{"eval_out_is_another_training_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        copy_run(fixtures().complete, s.inputs() / "other");
                        return eval_into("{IN}/other");
                      },
                      {"other", "is a training run directory", "eval writes only into"}},
        RefusedOutput{"eval_out_is_an_interrupted_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        copy_run(fixtures().interrupted, s.inputs() / "interrupted");
                        return eval_into("{IN}/interrupted");
                      },
                      {"interrupted", "is a training run directory"}},
        RefusedOutput{"eval_forced_into_an_interrupted_run_keeps_its_checkpoint",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        copy_run(fixtures().interrupted, s.inputs() / "interrupted");
                        return eval_into("{IN}/interrupted", {"--force"});
                      },
                      {"interrupted", "checkpoint.agck", "never deletes another run's checkpoint"}},
        RefusedOutput{"eval_with_another_condition_into_its_own_eval_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        const CliResult made = s.run(substitute(eval_into("{IN}/eval"), s));
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return eval_into("{IN}/eval", {"--noise", "0.1"});
                      },
                      {"/eval", "another configuration", "'eval_env.sensor_noise' differs", "0.1"}},
        RefusedOutput{"train_into_an_eval_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        const CliResult made = s.run(substitute(eval_into("{IN}/eval"), s));
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return tiny_dqn(7, s.inputs().string() + "/eval");
                      },
                      {"/eval", "is an evaluation run directory", "train and run write only into"}},
        RefusedOutput{"train_with_other_steps_into_a_complete_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        auto args = tiny_dqn(7, s.inputs().string() + "/run");
                        args[std::find(args.begin(), args.end(), "300") - args.begin()] = "600";
                        return args;
                      },
                      {"/run", "complete run of another configuration", "'steps' differs (300 here, 600 asked for)",
                       "--force"}},
        RefusedOutput{"train_with_other_hyperparameter_into_an_interrupted_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().interrupted, s.inputs() / "interrupted");
                        return with(tiny_dqn(7, s.inputs().string() + "/interrupted"), {"--resume"});
                      },
                      {"interrupted", "interrupted run of another configuration", "differs"}},
        RefusedOutput{"train_forced_into_an_interrupted_run_of_another_configuration",
                      [](const Scratch& s) {
                        copy_run(fixtures().interrupted, s.inputs() / "interrupted");
                        return with(tiny_dqn(8, s.inputs().string() + "/interrupted"), {"--force"});
                      },
                      {"interrupted", "checkpoint.agck", "another configuration", "differs",
                       "never deletes another run's checkpoint"}},
        RefusedOutput{"train_into_a_users_directory",
                      [](const Scratch& s) {
                        write_file(s.inputs() / "mine" / "config.json", R"({"gamma": 0.9})");
                        write_file(s.inputs() / "mine" / "episodes.csv", "my own notes\n");
                        return tiny_dqn(7, s.inputs().string() + "/mine");
                      },
                      {"mine", "not an aerograd run directory", "--force"}},
        RefusedOutput{"train_into_the_working_directory",
                      [](const Scratch& s) {
                        write_file(s.work() / "notes.txt", "mine\n");
                        return tiny_dqn(7, ".");
                      },
                      {".: is not empty and is not an aerograd run directory"}},
        RefusedOutput{"train_out_is_a_file",
                      [](const Scratch&) { return tiny_dqn(7, "{IN}/actions.txt"); },
                      {"actions.txt", "exists and is not a directory"}},
        RefusedOutput{"train_config_inside_the_run_it_rewrites",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        write_file(s.inputs() / "run" / "curve.csv", R"({"gamma": 0.9})");
                        return with(tiny_dqn(7, s.inputs().string() + "/run"),
                                    {"--force", "--config", s.inputs().string() + "/run/curve.csv"});
                      },
                      {"curve.csv", "would rewrite its input --config"}},
        RefusedOutput{"run_spec_is_the_runs_own_config",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        fs::remove(s.inputs() / "run" / "COMPLETE");
                        return std::vector<std::string>{"run", "--spec", "{IN}/run/config.json", "--quiet", "--out",
                                                        "{IN}/run"};
                      },
                      {"config.json", "would rewrite its input --spec"}},
        RefusedOutput{"replay_out_is_its_actions",
                      [](const Scratch&) {
                        return std::vector<std::string>{"replay", "--scenario", "{IN}/scenario.json", "--actions",
                                                        "{IN}/actions.txt", "--out", "{IN}/actions.txt"};
                      },
                      {"--out", "actions.txt", "is the input --actions"}},
        RefusedOutput{"replay_out_is_its_scenario_through_a_link",
                      [](const Scratch& s) {
                        fs::create_symlink(s.inputs() / "scenario.json", s.inputs() / "link.csv");
                        return std::vector<std::string>{"replay", "--scenario", "{IN}/scenario.json", "--actions",
                                                        "{IN}/actions.txt", "--out", "{IN}/link.csv"};
                      },
                      {"link.csv", "is the input --scenario", "after resolving links"}},
        RefusedOutput{"baseline_out_is_its_scenario",
                      [](const Scratch&) {
                        return std::vector<std::string>{"baseline", "--scenario", "{IN}/scenario.json", "--out",
                                                        "{IN}/scenario.json"};
                      },
                      {"--out", "scenario.json", "is the input --scenario"}},
        RefusedOutput{"baseline_actions_out_is_its_out",
                      [](const Scratch&) {
                        return std::vector<std::string>{"baseline", "--scenario", "{IN}/scenario.json", "--out",
                                                        "{OUT}", "--actions-out", "{OUT}"};
                      },
                      {"--actions-out", "same file as --out"}},
        RefusedOutput{"experiment_with_other_steps_in_the_same_study",
                      [](const Scratch& s) {
                        const CliResult made = s.run(small_study((s.inputs() / "study").string(), "300"));
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return small_study("{IN}/study", "600");
                      },
                      {"main/dqn_s1", "complete run of another configuration", "'steps' differs (300 here, 600 asked for)"}},
        // ---- outputs the tool owns (WRITTEN_BY.json): one study's report, a user's files, another plan
        RefusedOutput{"report_over_another_studys_report",
                      [](const Scratch& s) {
                        archived_study(s, "a", "1");
                        archived_study(s, "b", "2");
                        return report_of("{IN}/a", {"--out", "{IN}/b"});
                      },
                      {"/b", "holds what aerograd report wrote from other inputs", "'root' differs", "--force"}},
        RefusedOutput{"report_into_the_study_it_compares_with",
                      [](const Scratch& s) {
                        archived_study(s, "a", "1");
                        archived_study(s, "b", "2");
                        return report_of("{IN}/a", {"--compare", "{IN}/b", "--out", "{IN}/b"});
                      },
                      {"is, or lies inside, the study --compare", "an output may never be one of the command's inputs"}},
        RefusedOutput{"report_into_another_studys_report_directory",
                      [](const Scratch& s) {
                        archived_study(s, "a", "1");
                        archived_study(s, "b", "2");
                        const CliResult made = s.run(substitute(report_of("{IN}/b", {}), s));  // b/report
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return report_of("{IN}/a", {"--out", "{IN}/b/report"});
                      },
                      {"b/report", "other inputs", "'root' differs"}},
        RefusedOutput{"report_over_a_users_report",
                      [](const Scratch& s) {
                        archived_study(s, "a", "1");
                        write_file(s.inputs() / "mine" / "report.md", "my own notes\n");
                        return report_of("{IN}/a", {"--out", "{IN}/mine"});
                      },
                      {"/mine", "holds report.md, which aerograd report did not write there", "--force"}},
        RefusedOutput{"report_into_an_experiments_root",
                      [](const Scratch& s) {
                        const CliResult made = s.run(small_study((s.inputs() / "study").string(), "300"));
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return report_of("{IN}/study", {"--out", "{IN}/study"});
                      },
                      {"is the root of an experiment", "archive the study first"}},
        RefusedOutput{"emit_over_a_users_jobs_txt",
                      [](const Scratch& s) {
                        write_file(s.inputs() / "mine" / "jobs.txt", "my own jobs\n");
                        return with(small_study("{IN}/mine", "300"), {"--emit", "jobs"});
                      },
                      {"/mine", "is not empty and holds no plan written by aerograd experiment", "--force"}},
        RefusedOutput{"emit_slurm_into_the_working_directory",
                      [](const Scratch& s) {
                        write_file(s.work() / "experiment.sbatch", "#!/bin/sh\n# mine\n");
                        return with(small_study(".", "300"), {"--emit", "slurm"});
                      },
                      {"--out .", "is not empty and holds no plan"}},
        RefusedOutput{"emit_another_plan_into_a_study",
                      [](const Scratch& s) {
                        const CliResult made = s.run(with(small_study((s.inputs() / "study").string(), "300"), {"--emit", "jobs"}));
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return with(small_study("{IN}/study", "300", "1,2"), {"--emit", "jobs"});
                      },
                      {"/plan", "holds what aerograd experiment wrote from other inputs", "'plan' differs"}},
        RefusedOutput{"export_over_a_hand_written_policy",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        write_file(s.inputs() / "mine" / "policy.c", "/* my own controller */\n");
                        return std::vector<std::string>{"export", "--run", "{IN}/run", "--out", "{IN}/mine"};
                      },
                      {"/mine", "holds policy.c, which aerograd export did not write there", "--force"}},
        RefusedOutput{"export_into_its_run",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        return std::vector<std::string>{"export", "--run", "{IN}/run", "--out", "{IN}/run"};
                      },
                      {"--out", "is the input --run", "an output may never be one of the command's inputs"}},
        RefusedOutput{"export_forced_where_policy_c_is_a_directory",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        fs::create_directories(s.inputs() / "out" / "policy.c");
                        return std::vector<std::string>{"export", "--run", "{IN}/run", "--out", "{IN}/out", "--force"};
                      },
                      {"holds policy.c, a directory, where aerograd export writes a file"}},
        RefusedOutput{"export_of_another_run_over_an_export",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        copy_run(fixtures().complete, s.inputs() / "other");
                        const CliResult made = s.run({"export", "--run", (s.inputs() / "run").string(), "--out",
                                                      (s.inputs() / "out").string()});
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return std::vector<std::string>{"export", "--run", "{IN}/other", "--out", "{IN}/out"};
                      },
                      {"/out", "other inputs", "'run' differs"}},
        RefusedOutput{"export_into_the_working_directory",
                      [](const Scratch& s) {
                        copy_run(fixtures().complete, s.inputs() / "run");
                        return std::vector<std::string>{"export", "--run", "{IN}/run", "--out", "."};
                      },
                      {"--out .", "is the working directory"}},
        RefusedOutput{"experiment_emit_with_other_steps_in_the_same_study",
                      [](const Scratch& s) {
                        const CliResult made = s.run(small_study((s.inputs() / "study").string(), "300"));
                        EXPECT_EQ(made.exit_code, 0) << made.err;
                        return with(small_study("{IN}/study", "600"), {"--emit", "jobs"});
                      },
                      {"main/dqn_s1", "'steps' differs"}}),
    [](const ::testing::TestParamInfo<RefusedOutput>& info) { return info.param.name; });

// What --force allows: a complete run of another configuration is run again
// (and its marker then vouches for the new one); the same study with other
// steps reruns only the runs that differ.
TEST(CliOutputs, ForceRunsAnotherConfigurationAgainAndTheMarkerFollows) {
  ASSERT_EQ(fixtures().failure, "");
  const Scratch s(current_test_name());
  copy_run(fixtures().complete, s.work() / "run");
  const std::string marker = read_file(s.work() / "run" / "COMPLETE");
  EXPECT_EQ(marker.rfind("complete\nconfig fnv1a64:", 0), 0u) << marker;
  auto args = tiny_dqn(7, "run");
  args[std::find(args.begin(), args.end(), "300") - args.begin()] = "600";
  const CliResult forced = s.run(with(args, {"--force"}));
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(json::parse(read_file(s.work() / "run" / "config.json")).at("steps"), 600);
  EXPECT_NE(read_file(s.work() / "run" / "COMPLETE"), marker);
  const CliResult again = s.run(args);  // now complete for 600 steps: skipped
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("skipped"), std::string::npos) << again.err;
}

TEST(CliOutputs, ExperimentWithForceRerunsOnlyTheRunsOfAnotherConfiguration) {
  const Scratch s(current_test_name());
  ASSERT_EQ(s.run(small_study("study", "300")).exit_code, 0);
  const std::string astar = read_file(s.work() / "study" / "main" / "astar_s1" / "eval.json");
  const CliResult r = s.run(with(small_study("study", "600"), {"--force"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("main/astar_s1 already complete, skipped"), std::string::npos) << r.err;
  EXPECT_EQ(json::parse(read_file(s.work() / "study" / "main" / "dqn_s1" / "config.json")).at("steps"), 600);
  EXPECT_EQ(read_file(s.work() / "study" / "main" / "astar_s1" / "eval.json"), astar);
}

// The configuration is compared by value and with defaults filled in: an
// integer written as a float, or a key left out that takes its default, is
// the same configuration, so the complete run is skipped.
TEST(CliOutputs, SameConfigurationWrittenDifferentlyIsTheSameRun) {
  ASSERT_EQ(fixtures().failure, "");
  const Scratch s(current_test_name());
  copy_run(fixtures().complete, s.work() / "run");
  json spec = json::parse(read_file(s.work() / "run" / "config.json"));
  for (const char* provenance : {"version", "commit", "build", "provenance"}) spec.erase(provenance);
  spec["algo_config"]["gamma"] = 0.99;                   // the paper value, as given
  spec["algo_config"]["reward_scale"] = 1;               // 1.0 written as an integer
  spec["algo_config"].erase("double_dqn");               // a missing key takes its default
  spec["train_env"]["obstacle_radius"] = spec["train_env"]["obstacle_radius"].get<double>();
  write_file(s.inputs() / "spec.json", spec.dump());
  const CliResult r = s.run({"run", "--spec", (s.inputs() / "spec.json").string(), "--quiet", "--out", "run"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("is complete; skipped"), std::string::npos) << r.err;
  // ... and a real difference is one.
  spec["algo_config"]["reward_scale"] = 2;
  write_file(s.inputs() / "spec.json", spec.dump());
  const CliResult other = s.run({"run", "--spec", (s.inputs() / "spec.json").string(), "--quiet", "--out", "run"});
  EXPECT_EQ(other.exit_code, 2) << other.err;
  EXPECT_NE(other.err.find("'algo_config.reward_scale' differs"), std::string::npos) << other.err;
}

// A COMPLETE marker written before markers carried the configuration's hash
// (runs made by older builds, committed studies) is accepted as it was:
// complete, its configuration not checked.
TEST(CliOutputs, MarkerWithoutAHashIsAcceptedUnchecked) {
  ASSERT_EQ(fixtures().failure, "");
  const Scratch s(current_test_name());
  copy_run(fixtures().complete, s.work() / "run");
  write_file(s.work() / "run" / "COMPLETE", "complete\n");
  auto args = tiny_dqn(7, "run");
  args[std::find(args.begin(), args.end(), "300") - args.begin()] = "600";
  const CliResult r = s.run(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("is complete; skipped"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(s.work() / "run" / "COMPLETE"), "complete\n");
}

// The report applies the same rule: a run whose config.json no longer is the
// configuration its marker vouches for, or that its study's plan no longer
// asks for, is left out and named with the reason.
TEST(CliOutputs, ReportLeavesOutRunsThatNoLongerMatchTheirMarkerOrPlan) {
  const Scratch s(current_test_name());
  ASSERT_EQ(s.run(small_study("study", "300", "1,2")).exit_code, 0);
  json plan = json::parse(read_file(s.work() / "study" / "plan" / "main.dqn_s1.json"));
  plan["steps"] = 600;
  write_file(s.work() / "study" / "plan" / "main.dqn_s1.json", plan.dump(2));
  json config = json::parse(read_file(s.work() / "study" / "main" / "astar_s1" / "config.json"));
  config["eval_episodes"] = 3;
  write_file(s.work() / "study" / "main" / "astar_s1" / "config.json", config.dump(2));
  const CliResult r = s.run({"report", "study", "--no-figures", "--resamples", "100"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = read_file(s.work() / "study" / "report" / "report.md");
  EXPECT_NE(md.find("main/dqn_s1: the study's plan (plan/main.dqn_s1.json) asks for another configuration: 'steps' "
                    "differs (300 here, 600 asked for)"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("main/astar_s1: config.json is not the configuration its COMPLETE marker was written for"),
            std::string::npos)
      << md;
}

}  // namespace
