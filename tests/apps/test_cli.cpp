// The `aerograd` tool as its users see it: the built binary run as a
// subprocess, its exit code, its messages and the files it leaves behind.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <support/cli_runner.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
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
  const CliResult r = s.run(substitute(c.args, s));
  EXPECT_EQ(r.exit_code, 2) << "stderr: " << r.err;
  for (const auto& m : c.mention) EXPECT_NE(r.err.find(m), std::string::npos) << "stderr lacks '" << m << "': " << r.err;
  // The message is one clear line (or CLI11's short usage hint), not a dump.
  EXPECT_LT(lines_of(r.err).size(), 6u) << r.err;
  // Nothing at all written: not the output path, nor a default one in the working directory.
  EXPECT_FALSE(fs::exists(s.work() / "out"));
  EXPECT_TRUE(fs::is_empty(s.work())) << "the tool left files in its working directory";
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
        BadInput{"report_too_few_resamples", {"report", "{IN}", "--resamples", "1", "--out", "{OUT}"},
                 {"--resamples", "1"}},
        BadInput{"run_missing_spec", {"run", "--spec", "{IN}/no_such_spec.json", "--out", "{OUT}"},
                 {"no_such_spec.json"}}),
    [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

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

// ---------------------------------------------------------------- --help

TEST(Cli, HelpOfEverySubcommandExitsZeroListsItsOptionsAndDoesNothing) {
  const std::map<std::string, std::vector<std::string>> options = {
      {"train",
       {"--algo", "--preset", "--seed", "--steps", "--set", "--config", "--out", "--eval-every", "--eval-episodes",
        "--force", "--quiet"}},
      {"eval", {"--run", "--out", "--episodes", "--noise", "--wind"}},
      {"baseline", {"--policy", "--episodes", "--seed", "--obstacles", "--json"}},
      {"experiment", {"--out", "--seeds", "--steps", "--algos", "--preset", "--jobs", "--emit"}},
      {"run", {"--spec", "--out", "--force"}},
      {"report", {"root", "--out", "--no-figures", "--resamples", "--compare"}},
      {"archive", {"root", "dest", "--trajectories"}},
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
    ASSERT_EQ(f.size(), 10u) << episodes[i];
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
  const auto jobs = lines_of(read_file(study / "jobs.txt"));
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
  const std::string script = read_file(study / "experiment.sbatch");
  ASSERT_FALSE(script.empty());
  EXPECT_EQ(script.rfind("#!", 0), 0u);
  // Array tasks 0..3, one per line of jobs.txt.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(script, m, std::regex("#SBATCH --array=(\\d+)-(\\d+)"))) << script;
  EXPECT_EQ(m[1], "0");
  EXPECT_EQ(std::stoul(m[2]), ids.size() - 1);
  EXPECT_NE(script.find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  EXPECT_EQ(lines_of(read_file(study / "jobs.txt")).size(), ids.size());
}

}  // namespace
