// Nothing lost: `aerograd train` killed with SIGKILL at a random point and
// started again with --resume finishes with weights, episode log, learning
// curve and evaluation byte-identical to a run that was never interrupted,
// for each of SAC, PPO, DQN and TD3. Also: checkpoints do not change results
// (a run without any is identical), and a run's directory is the same
// whatever the number of parallel jobs of the experiment that made it.
#include <aerograd/nn/checkpoint.hpp>
#include <aerograd/io/file_io.hpp>
#include <aerograd/random/rng.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

// Under AddressSanitizer every step is about 25 times slower here, so the
// sanitizer build trains 16-wide networks instead of the presets' 128: the
// same checkpoints, kills and comparisons, in a CI-sized time.
#if defined(__SANITIZE_ADDRESS__)
#define AG_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AG_SANITIZED 1
#endif
#endif
#ifndef AG_SANITIZED
#define AG_SANITIZED 0
#endif

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// Extra hyperparameter overrides of every training run here ({} normally).
std::vector<std::string> size_overrides(const std::string& algo_prefix) {
  if (!AG_SANITIZED) return {};
  return {"--set", algo_prefix + "hidden=[16,16]"};
}

const std::string kBinary = AEROGRAD_BINARY_DIR "/apps/aerograd";

// Starts the tool with stdout and stderr to `log`; returns its pid.
// The child leads a session of its own, so that kill_session reaches all it
// starts (GNU parallel puts each of its jobs in a process group of its own).
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    setsid();
    std::FILE* f = std::fopen(log.c_str(), "wb");
    if (f) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(kBinary.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(kBinary.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// The live (not zombie) processes of session `sid`, with their states.
std::vector<std::pair<pid_t, char>> session_processes(pid_t sid) {
  std::vector<std::pair<pid_t, char>> found;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // Fields after the parenthesised command: state ppid pgrp session ...
    std::istringstream rest(line.substr(line.rfind(')') + 2));
    std::string state;
    long ppid = 0, pgrp = 0, session = 0;
    if (rest >> state >> ppid >> pgrp >> session && session == sid && state != "Z")
      found.emplace_back(static_cast<pid_t>(std::stol(name)), state[0]);
  }
  return found;
}

// SIGKILLs every process of the session `sid` (a pre-empted node's end) and
// returns once none of them is left alive: one pass over /proc misses a
// process forked during the scan, and a killed process holds its run
// directory's lock until it has exited (a zombie holds nothing).
void kill_session(pid_t sid) {
  for (;;) {
    const auto alive = session_processes(sid);
    if (alive.empty()) return;
    for (const auto& [pid, state] : alive) kill(pid, SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// SIGSTOPs every process of the session and returns true once all of them are
// stopped, so that what is on disk cannot change until they are continued or
// killed: a test can look at the runs and then decide, without a race. A
// process in a ptrace stop ('t': under ASan, LeakSanitizer's exit check traces
// its own process) counts as stopped; if the session is not stopped within a
// second it is continued and false returned, to be tried again later.
bool stop_session(pid_t sid) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  for (;;) {
    bool all_stopped = true;
    for (const auto& [pid, state] : session_processes(sid))
      if (state != 'T' && state != 't') {
        kill(pid, SIGSTOP);
        all_stopped = false;
      }
    if (all_stopped) return true;
    if (std::chrono::steady_clock::now() >= give_up) {
      for (const auto& [pid, state] : session_processes(sid)) kill(pid, SIGCONT);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void continue_session(pid_t sid) {
  for (const auto& [pid, state] : session_processes(sid)) kill(pid, SIGCONT);
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

int run_tool(const std::vector<std::string>& args, const fs::path& log) { return wait_exit(spawn(args, log)); }

std::string bytes_of(const fs::path& p) { return fs::exists(p) ? ag::io::read_file_bytes(p) : std::string("<missing>"); }

// config.json without its "provenance" (timestamps), the one field allowed to differ.
json config_without_provenance(const fs::path& run) {
  json j = json::parse(bytes_of(run / "config.json"));
  j.erase("provenance");
  return j;
}

void expect_same_run(const fs::path& a, const fs::path& b) {
  for (const char* f : {"weights.safetensors", "episodes.csv", "curve.csv", "eval.json", "trajectories.csv", "COMPLETE"})
    EXPECT_TRUE(bytes_of(a / f) == bytes_of(b / f)) << f << " differs between " << a << " and " << b;
  EXPECT_EQ(config_without_provenance(a), config_without_provenance(b));
  EXPECT_FALSE(fs::exists(b / "checkpoint.agck")) << "a complete run keeps no checkpoint";
}

struct ResumeCase {
  std::string algo;
  long steps, checkpoint_every;
  std::string preset = "paper";
  std::vector<std::string> env_args = {};  // e.g. the tilted rays
  std::string suffix = "";
  std::string name() const { return algo + (preset == "paper" ? "" : "_" + preset) + suffix; }
};

std::ostream& operator<<(std::ostream& os, const ResumeCase& c) { return os << c.name(); }

class ResumeAfterSigkill : public ::testing::TestWithParam<ResumeCase> {};

fs::path scratch(const std::string& name) {
  const fs::path root = fs::current_path() / "resume_scratch" / name;
  fs::remove_all(root);
  fs::create_directories(root);
  return root;
}

std::vector<std::string> train_args(const ResumeCase& c, const fs::path& out, long checkpoint_every) {
  std::vector<std::string> args = {"train", "--algo", c.algo, "--preset", c.preset, "--seed", "7", "--steps",
                                   std::to_string(c.steps), "--eval-every", std::to_string(c.steps / 3),
                                   "--curve-episodes", "2", "--eval-episodes", "3", "--checkpoint-every",
                                   std::to_string(checkpoint_every), "--quiet", "--out", out.string()};
  for (const auto& a : size_overrides("")) args.push_back(a);
  for (const auto& a : c.env_args) args.push_back(a);
  return args;
}

// Resumes the interrupted run in `part`: it must end byte-identical to
// root/uninterrupted, its provenance recording exactly one resume.
void expect_resumes_as_uninterrupted(const ResumeCase& c, const fs::path& root, const fs::path& part,
                                     long checkpoint_every) {
  std::vector<std::string> resume = train_args(c, part, checkpoint_every);
  resume.push_back("--resume");
  ASSERT_EQ(run_tool(resume, root / "resumed.log"), 0) << bytes_of(root / "resumed.log");
  expect_same_run(root / "uninterrupted", part);
  const json provenance = json::parse(bytes_of(part / "config.json"))["provenance"];
  ASSERT_TRUE(provenance.contains("resumed_at")) << provenance.dump();
  EXPECT_EQ(provenance.at("resumed_at").size(), 1u) << provenance.dump();
}

TEST_P(ResumeAfterSigkill, ResumedRunIsByteIdenticalToAnUninterruptedOne) {
  const ResumeCase& c = GetParam();
  const fs::path root = scratch(c.name());
  ASSERT_EQ(run_tool(train_args(c, root / "uninterrupted", c.checkpoint_every), root / "uninterrupted.log"), 0)
      << bytes_of(root / "uninterrupted.log");

  // The kill lands at a random moment after the first checkpoint: a delay
  // drawn from [0, 0.5 s) (seeded, so a failure can be replayed).
  ag::Rng rng(std::hash<std::string>{}(c.name()));
  const fs::path part = root / "interrupted";
  const pid_t pid = spawn(train_args(c, part, c.checkpoint_every), root / "interrupted.log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(part / "checkpoint.agck") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>(rng.uniform(0, 500))));
  kill(pid, SIGKILL);
  ASSERT_EQ(wait_exit(pid), -SIGKILL) << "the run ended before it was killed: " << bytes_of(root / "interrupted.log");
  ASSERT_FALSE(fs::exists(part / "COMPLETE"));
  ASSERT_TRUE(fs::exists(part / "checkpoint.agck"));

  expect_resumes_as_uninterrupted(c, root, part, c.checkpoint_every);
}

// Checkpoints are a side channel: writing none gives the same results.
TEST_P(ResumeAfterSigkill, CheckpointsDoNotChangeTheResults) {
  const ResumeCase& c = GetParam();
  const fs::path root = scratch(c.name() + "_no_checkpoints");
  ASSERT_EQ(run_tool(train_args(c, root / "with", c.checkpoint_every), root / "with.log"), 0);
  ASSERT_EQ(run_tool(train_args(c, root / "without", 0), root / "without.log"), 0);
  expect_same_run(root / "with", root / "without");
}

// Sizes such that a run lasts a few seconds here (PPO's steps are cheapest),
// with several checkpoints before the end.
INSTANTIATE_TEST_SUITE_P(Algorithms, ResumeAfterSigkill,
                         ::testing::Values(ResumeCase{"sac", 6000, 1000}, ResumeCase{"ppo", 40000, 4096},
                                           ResumeCase{"dqn", 12000, 2000}, ResumeCase{"td3", 8000, 1000},
                                           // held actions: checkpoints fall inside a hold
                                           ResumeCase{"sac", 9000, 1001, "tuned"},
                                           ResumeCase{"td3", 9000, 1001, "tuned"},
                                           // the tilted readings, noisy, are part of the environment's state
                                           ResumeCase{"sac", 10000, 1001, "tuned", {"--tilted-rays", "--noise", "0.05"},
                                                      "_tilted"},
                                           // batch norms' running statistics in the checkpoint
                                           ResumeCase{"crossq", 9000, 1001, "tuned"},
                                           ResumeCase{"redq", 6000, 1001, "tuned"},
                                           ResumeCase{"droq", 6000, 1001, "tuned"}),
                         [](const ::testing::TestParamInfo<ResumeCase>& info) { return info.param.name(); });

// ---------------------------------------------------------------- signals

// SIGTERM (what Slurm and `kill` send first) and SIGINT (Ctrl-C): training
// finishes its current step, writes a checkpoint and exits with 128 + the
// signal; --resume then finishes a run byte-identical to an uninterrupted
// one. No periodic checkpoints here (--checkpoint-every 0), so the checkpoint
// resumed from can only be the one the signal wrote.
struct SignalCase {
  std::string algo;
  long steps;
  int signal;
  std::string name() const { return algo + (signal == SIGTERM ? "_sigterm" : "_sigint"); }
};

std::ostream& operator<<(std::ostream& os, const SignalCase& c) { return os << c.name(); }

class ResumeAfterSignal : public ::testing::TestWithParam<SignalCase> {};

long lines_in(const fs::path& file) {
  std::ifstream in(file);
  long n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST_P(ResumeAfterSignal, StopsWithACheckpointAndTheConventionalCodeAndResumesByteIdentically) {
  const SignalCase& c = GetParam();
  const fs::path root = scratch(c.name());
  const ResumeCase run{c.algo, c.steps, 0};
  ASSERT_EQ(run_tool(train_args(run, root / "uninterrupted", 0), root / "uninterrupted.log"), 0)
      << bytes_of(root / "uninterrupted.log");

  // The signal lands once a few episodes are logged, after a random delay in
  // [0, 0.3 s) (seeded, so a failure can be replayed).
  ag::Rng rng(std::hash<std::string>{}(c.name()));
  const fs::path part = root / "interrupted";
  const pid_t pid = spawn(train_args(run, part, 0), root / "interrupted.log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (lines_in(part / "episodes.csv") < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>(rng.uniform(0, 300))));
  kill(pid, c.signal);
  const std::string log_name = root / "interrupted.log";
  ASSERT_EQ(wait_exit(pid), 128 + c.signal) << bytes_of(log_name);
  EXPECT_NE(bytes_of(log_name).find(std::string("stopped by ") + (c.signal == SIGTERM ? "SIGTERM" : "SIGINT")),
            std::string::npos)
      << bytes_of(log_name);
  ASSERT_FALSE(fs::exists(part / "COMPLETE"));
  ASSERT_TRUE(fs::exists(part / "checkpoint.agck"));
  for (const auto& e : fs::directory_iterator(part))
    EXPECT_NE(e.path().extension(), ".tmp") << "left behind: " << e.path();

  expect_resumes_as_uninterrupted(run, root, part, 0);
}

INSTANTIATE_TEST_SUITE_P(Algorithms, ResumeAfterSignal,
                         ::testing::Values(SignalCase{"sac", 6000, SIGTERM}, SignalCase{"ppo", 40000, SIGTERM},
                                           SignalCase{"dqn", 12000, SIGTERM}, SignalCase{"td3", 8000, SIGTERM},
                                           SignalCase{"sac", 6000, SIGINT}, SignalCase{"ppo", 40000, SIGINT},
                                           SignalCase{"dqn", 12000, SIGINT}, SignalCase{"td3", 8000, SIGINT}),
                         [](const ::testing::TestParamInfo<SignalCase>& info) { return info.param.name(); });

// ---------------------------------------------------------------- experiments

std::vector<std::string> study_args(const fs::path& out, int jobs) {
  std::vector<std::string> args = {"experiment", "main", "--algos", "dqn,sac", "--seeds", "1,2", "--steps", "3000",
                                   "--eval-every", "1500", "--curve-episodes", "2", "--eval-episodes", "3",
                                   "--checkpoint-every", "500", "--jobs", std::to_string(jobs), "--out", out.string()};
  for (const char* algo : {"dqn.", "sac."})
    for (const auto& a : size_overrides(algo)) args.push_back(a);
  return args;
}

const std::vector<std::string> kStudyRuns = {"main/dqn_s1", "main/dqn_s2", "main/sac_s1",
                                             "main/sac_s2", "main/astar_s1", "main/astar_s2"};

// The same runs, executed in-process one after the other or as two parallel
// processes, leave byte-identical run directories and reports.
TEST(ExperimentDeterminism, RunDirectoriesAndReportDoNotDependOnJobs) {
  const fs::path root = scratch("jobs");
  ASSERT_EQ(run_tool(study_args(root / "one", 1), root / "one.log"), 0) << bytes_of(root / "one.log");
  ASSERT_EQ(run_tool(study_args(root / "two", 2), root / "two.log"), 0) << bytes_of(root / "two.log");
  for (const auto& id : kStudyRuns) expect_same_run(root / "one" / id, root / "two" / id);
  for (const char* study : {"one", "two"})
    ASSERT_EQ(run_tool({"report", (root / study).string()}, root / (std::string(study) + "_report.log")), 0);
  EXPECT_TRUE(bytes_of(root / "one/report/report.md") == bytes_of(root / "two/report/report.md"));
  EXPECT_TRUE(bytes_of(root / "one/report/report.json") == bytes_of(root / "two/report/report.json"));
}

// A study killed part-way (every process of it) and started again skips
// its complete runs, resumes the interrupted one from its checkpoint and
// reports exactly what an uninterrupted study reports: in-process runs
// (--jobs 1) and GNU parallel's processes (--jobs 2) alike.
class ExperimentResume : public ::testing::TestWithParam<int> {};

TEST_P(ExperimentResume, KilledStudyFinishesOnlyTheMissingRunsAndReportsTheSame) {
  const int jobs = GetParam();
  const fs::path root = scratch("study_jobs" + std::to_string(jobs));
  ASSERT_EQ(run_tool(study_args(root / "uninterrupted", jobs), root / "uninterrupted.log"), 0);

  const fs::path part = root / "interrupted";
  const pid_t pid = spawn(study_args(part, jobs), root / "interrupted.log");
  // Killed once a first run is complete and another has a checkpoint.
  auto some = [&](const char* file) {
    for (const auto& id : kStudyRuns)
      if (fs::exists(part / id / file) && !fs::exists(part / id / "COMPLETE")) return true;
    return false;
  };
  auto any_complete = [&] {
    for (const auto& id : kStudyRuns)
      if (fs::exists(part / id / "COMPLETE")) return true;
    return false;
  };
  // Once the runs look right, the session is stopped and looked at again
  // before the kill: a run seen with a checkpoint can complete between a
  // look and the kill, leaving nothing to resume.
  auto ready = [&] { return any_complete() && some("checkpoint.agck"); };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(180);
  while (std::chrono::steady_clock::now() < deadline) {
    if (ready() && stop_session(pid)) {
      if (ready()) break;
      continue_session(pid);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill_session(pid);
  ASSERT_EQ(wait_exit(pid), -SIGKILL) << bytes_of(root / "interrupted.log");
  std::vector<std::string> complete, resumable;
  for (const auto& id : kStudyRuns) {
    if (fs::exists(part / id / "COMPLETE"))
      complete.push_back(id);
    else if (fs::exists(part / id / "checkpoint.agck"))
      resumable.push_back(id);
  }
  ASSERT_FALSE(complete.empty());
  ASSERT_FALSE(resumable.empty());
  ASSERT_LT(complete.size(), kStudyRuns.size());

  ASSERT_EQ(run_tool(study_args(part, jobs), root / "restarted.log"), 0) << bytes_of(root / "restarted.log");
  const std::string log = bytes_of(root / "restarted.log");
  for (const auto& id : complete) {
    const bool skipped = log.find(id + " already complete, skipped") != std::string::npos ||  // --jobs 1
                         log.find(id + " is complete; skipped") != std::string::npos;         // aerograd run
    EXPECT_TRUE(skipped) << id << ": " << log;
  }
  for (const auto& id : resumable) {
    const json provenance = json::parse(bytes_of(part / id / "config.json"))["provenance"];
    ASSERT_TRUE(provenance.contains("resumed_at")) << id << " resumed from its checkpoint: " << provenance.dump();
    EXPECT_EQ(provenance.at("resumed_at").size(), 1u) << id;
  }

  for (const auto& id : kStudyRuns) expect_same_run(root / "uninterrupted" / id, part / id);
  for (const char* study : {"uninterrupted", "interrupted"})
    ASSERT_EQ(run_tool({"report", (root / study).string()}, root / (std::string(study) + "_report.log")), 0);
  EXPECT_TRUE(bytes_of(root / "uninterrupted/report/report.md") == bytes_of(part / "report/report.md"));
  EXPECT_TRUE(bytes_of(root / "uninterrupted/report/report.json") == bytes_of(part / "report/report.json"));
}

INSTANTIATE_TEST_SUITE_P(Jobs, ExperimentResume, ::testing::Values(1, 2),
                         [](const ::testing::TestParamInfo<int>& i) { return "jobs" + std::to_string(i.param); });

// A run whose training diverges stops with exit code 3, names the step and
// the tensor, and keeps its last good checkpoint (and writes no weights).
TEST(NonFiniteGuard, DivergingRunStopsNamingStepAndTensorAndKeepsTheLastCheckpoint) {
  const fs::path root = scratch("diverge");
  // lr 1e30: the first Adam step (at step 1,000, the end of warm-up) sends the
  // weights to ~1e30, and the next TD loss overflows.
  const int code = run_tool({"train", "--algo", "dqn", "--steps", "5000", "--set", "lr=1e30", "--eval-every", "0",
                             "--eval-episodes", "1", "--checkpoint-every", "500", "--quiet", "--out",
                             (root / "run").string()},
                            root / "run.log");
  const std::string log = bytes_of(root / "run.log");
  EXPECT_EQ(code, 3) << log;
  EXPECT_NE(log.find("step 1001: DQN TD loss is"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(root / "run" / "COMPLETE"));
  EXPECT_FALSE(fs::exists(root / "run" / "weights.safetensors"));
  const ag::nn::StateDict last = ag::nn::load_checkpoint(root / "run" / "checkpoint.agck");
  std::int64_t steps = 0;
  last.get("steps", ag::nn::DType::I64, &steps, 1, 1);
  EXPECT_EQ(steps, 1000) << "the checkpoint before the divergence is the one kept";
}

// Two processes on one run directory: the second is refused (exit 2, the
// directory named) and the first finishes undisturbed.
TEST(RunDirectoryLock, SecondProcessOnTheSameRunIsRefused) {
  const fs::path root = scratch("lock");
  const ResumeCase c{"sac", 6000, 1000};
  ASSERT_EQ(run_tool(train_args(c, root / "alone", c.checkpoint_every), root / "alone.log"), 0);
  const pid_t first = spawn(train_args(c, root / "run", c.checkpoint_every), root / "first.log");
  while (!fs::exists(root / "run" / "checkpoint.agck")) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::vector<std::string> again = train_args(c, root / "run", c.checkpoint_every);
  again.push_back("--resume");
  EXPECT_EQ(run_tool(again, root / "second.log"), 2);
  EXPECT_NE(bytes_of(root / "second.log").find("another process is running this run directory"), std::string::npos)
      << bytes_of(root / "second.log");
  ASSERT_EQ(wait_exit(first), 0);
  expect_same_run(root / "alone", root / "run");
}

}  // namespace
