// `aerograd export`: the C99 policy it writes compiles warning-free as strict
// C99 and computes the library's deterministic action on 1,000 observations
// within 1e-6 (DQN: the same action index); bad input exits 2 writing nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <aerograd/env/astar.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/env/shield.hpp>
#include <filesystem>
#include <fstream>
#include <policy_export.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/dqn.hpp>
#include <sstream>
#include <string>
#include <support/cli_runner.hpp>
#include <trained_run.hpp>
#include <vector>

namespace {
namespace fs = std::filesystem;
using ag::test::CliResult;
using ag::test::current_test_name;
using ag::test::read_file;
using ag::test::Scratch;
using ag::test::shell_quote;

const fs::path kHarness = fs::path(AEROGRAD_SOURCE_DIR) / "tests/apps/data/export_harness.c";

// Strict C99, every warning an error: the exported code must build so.
const std::string kStrictFlags = "-std=c99 -pedantic -Wall -Wextra -Werror -O2";

// True when `program` is on PATH.
bool have(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

// One way to build and run the exported policy.
struct Build {
  std::string label, compiler, flags, runner;  // runner: prefix of the command that runs the program
};

// gcc for this machine; with -mfma too where the CPU has FMA (fmaf is then
// one instruction, without it the multiply-adds run in double), and so at
// -O3, where the compiler's loop transformations differ; and the
// cross build of docs/deploy.md for a Raspberry Pi 4 (Cortex-A72, AArch64),
// run under qemu, where `bash scripts/setup.sh test` installs both.
std::vector<Build> builds() {
  std::vector<Build> b = {{"gcc -O2", "gcc", kStrictFlags, ""}};
#if defined(__x86_64__)
  if (__builtin_cpu_supports("fma")) {
    b.push_back({"gcc -O2 -mfma", "gcc", kStrictFlags + " -mfma", ""});
    b.push_back({"gcc -O3 -mfma", "gcc", kStrictFlags + " -O3 -mfma", ""});  // the later -O3 wins
  }
#endif
  if (have("aarch64-linux-gnu-gcc") && have("qemu-aarch64"))
    b.push_back({"aarch64-linux-gnu-gcc -mcpu=cortex-a72 (qemu)", "aarch64-linux-gnu-gcc",
                 kStrictFlags + " -mcpu=cortex-a72 -static", "qemu-aarch64 "});
  else
    std::printf("no aarch64-linux-gnu-gcc and qemu-aarch64: the ARM build is not checked here\n");
  return b;
}

struct ExportCase {
  std::string name;
  std::vector<std::string> train;  // arguments of `aerograd train` after --out
};

std::ostream& operator<<(std::ostream& os, const ExportCase& c) { return os << c.name; }

// A short training with updates, so that the weights are not the initial ones.
std::vector<std::string> train_args(const std::string& algo, const std::string& preset,
                                    const std::vector<std::string>& sets, const std::string& steps = "1000") {
  std::vector<std::string> a = {"train",   "--algo",       algo, "--preset",        preset, "--steps", steps,
                                "--quiet", "--eval-every", "0",  "--eval-episodes", "1"};
  for (const auto& s : sets) {
    a.push_back("--set");
    a.push_back(s);
  }
  return a;
}

// 1,000 observations the policy meets: random-action episodes on several
// arenas, with sensor noise so that every component varies.
std::vector<ag::env::Observation> observations(int count) {
  ag::env::EnvConfig config;
  config.sensor_noise = 0.05;
  config.max_steps = 120;
  ag::env::DroneEnv env(config, 77);
  ag::Rng rng(78);
  std::vector<ag::env::Observation> obs;
  obs.push_back(env.reset().obs);
  while (static_cast<int>(obs.size()) < count) {
    const ag::env::StepResult r = env.step(ag::env::uniform_random_action(rng));
    obs.push_back(r.terminated || r.truncated ? env.reset().obs : r.obs);
  }
  return obs;
}

int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct HarnessRow {
  int index = -1;
  std::vector<double> action, output;
};

class ExportMatchesLibrary : public ::testing::TestWithParam<ExportCase> {};

TEST_P(ExportMatchesLibrary, OnAThousandObservations) {
  const ExportCase& c = GetParam();
  const Scratch s(current_test_name());
  std::vector<std::string> train = c.train;
  train.insert(train.begin() + 1, {"--out", "run"});
  const CliResult trained = s.run(train);
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const CliResult exported = s.run({"export", "--run", "run", "--out", "policy_c"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const fs::path dir = s.work() / "policy_c";
  ASSERT_TRUE(fs::exists(dir / "policy.h"));
  ASSERT_TRUE(fs::exists(dir / "policy.c"));

  // Every build of builds() must give the library's numbers.
  const std::vector<Build> variants = builds();
  const std::vector<ag::env::Observation> obs = observations(1000);
  {
    std::ofstream in(s.work() / "obs.txt");
    char buf[40];
    for (const auto& o : obs) {
      for (int j = 0; j < ag::env::kObsDim; ++j) {
        std::snprintf(buf, sizeof buf, "%a ", static_cast<double>(static_cast<float>(o(j))));
        in << buf;
      }
      in << '\n';
    }
  }
  std::vector<std::vector<HarnessRow>> results;
  for (const Build& variant : variants) {
    const fs::path exe = s.work() / "harness";
    const std::string compile = variant.compiler + " " + variant.flags + " -I" + shell_quote(dir.string()) + " " +
                                shell_quote((dir / "policy.c").string()) + " " + shell_quote(kHarness.string()) +
                                " -lm -o " + shell_quote(exe.string()) + " 2>" +
                                shell_quote((s.work() / "gcc.log").string());
    ASSERT_EQ(shell(compile), 0) << compile << "\n" << read_file(s.work() / "gcc.log");
    ASSERT_EQ(shell(variant.runner + shell_quote(exe.string()) + " <" + shell_quote((s.work() / "obs.txt").string()) +
                    " >" + shell_quote((s.work() / "out.txt").string())),
              0);
    std::vector<HarnessRow> rows;
    std::istringstream lines(read_file(s.work() / "out.txt"));
    for (std::string line; std::getline(lines, line);) {
      std::istringstream fields(line);
      HarnessRow row;
      fields >> row.index;
      for (std::string v; fields >> v;)
        (row.action.size() < 3 ? row.action : row.output).push_back(std::strtod(v.c_str(), nullptr));
      rows.push_back(row);
    }
    ASSERT_EQ(rows.size(), obs.size()) << variant.label;
    results.push_back(rows);
  }

  // The library: the run's agent as `aerograd eval` loads it.
  ag::apps::TrainedRun run = ag::apps::load_trained_run(s.work() / "run");
  ag::rl::Agent& agent = *run.agent;
  const ag::apps::PolicyNetwork net = ag::apps::policy_network(agent);
  auto* dqn = dynamic_cast<ag::rl::DqnAgent*>(&agent);
  ASSERT_EQ(dqn != nullptr, net.head == ag::apps::PolicyHead::argmax);
  for (std::size_t v = 0; v < results.size(); ++v) {
    const std::vector<HarnessRow>& rows = results[v];
    double worst = 0;
    int nonzero_outputs = 0;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      const ag::env::Vec3 u = ag::apps::drone_action(agent, obs[k]);
      ASSERT_EQ(rows[k].action.size(), 3u);
      ASSERT_EQ(rows[k].output.size(), static_cast<std::size_t>(net.output_dim()));
      if (dqn) {
        ASSERT_EQ(rows[k].index, dqn->greedy_action(obs[k])) << "observation " << k;
        for (int j = 0; j < 3; ++j) ASSERT_EQ(rows[k].action[static_cast<std::size_t>(j)], u(j)) << "observation " << k;
        // The Q values (dueling: V and the advantages) within 1e-6 too.
        ag::Mat<float> x = obs[k].cast<float>().transpose(), q;
        for (int j = 0; j < ag::env::kObsDim; ++j) x(0, j) *= net.obs_scale[static_cast<std::size_t>(j)];
        dqn->q_network().infer(x, q);
        for (int j = 0; j < q.cols(); ++j) {
          const double ref = static_cast<double>(q(0, j));
          const double d = std::abs(rows[k].output[static_cast<std::size_t>(j)] - ref);
          worst = std::max(worst, d);
          ASSERT_LE(d, 1e-6) << "observation " << k << ", output " << j << " = " << ref;
        }
      } else {
        EXPECT_EQ(rows[k].index, -1);
        for (int j = 0; j < 3; ++j) {
          const double d = std::abs(rows[k].action[static_cast<std::size_t>(j)] - u(j));
          worst = std::max(worst, d);
          ASSERT_LE(d, 1e-6) << "observation " << k << ", component " << j;
        }
      }
      nonzero_outputs += rows[k].output[0] != 0.0;
    }
    EXPECT_GT(nonzero_outputs, 900);  // the network computes something
    std::printf("%s, %s: largest difference from the library over %zu observations: %.3g%s\n", c.name.c_str(),
                variants[v].label.c_str(), obs.size(), worst,
                dqn ? " (Q values; every action index equal)" : " (actions)");
  }
}

INSTANTIATE_TEST_SUITE_P(Algorithms, ExportMatchesLibrary,
                         ::testing::Values(ExportCase{"sac_tuned", train_args("sac", "tuned", {"warmup=200"})},
                                           ExportCase{"td3_tuned", train_args("td3", "tuned", {"warmup=200"})},
                                           ExportCase{"ppo_tuned", train_args("ppo", "tuned", {"n_steps=512"})},
                                           ExportCase{"dqn_paper", train_args("dqn", "paper", {"warmup=600"})},
                                           ExportCase{"dqn_dueling_scaled",
                                                      train_args("dqn", "tuned",
                                                                 {"warmup=600", "dueling=true",
                                                                  "obs_scale=[5,5,5,1,1,1,1,5,1,1,1,1,1,1,1,1]"})}),
                         [](const ::testing::TestParamInfo<ExportCase>& info) { return info.param.name; });

// `export --shield` adds policy_shield: on 2,000 sensed states (rays and
// velocities over their whole range), altitudes and commands (half of them full thrust at the nearest reading and the nearer of
// floor and ceiling, so that many lie outside the braking envelope), compiled as strict
// C99, it returns the library's shielded action (env::shield_action) within
// 1e-6, and says when it changed the command exactly when the library did;
// for a run trained with the tilted rays too, whose 8 readings it also uses.
void expect_exported_shield_is_the_librarys(const Scratch& s, bool tilted) {
  std::vector<std::string> train = train_args("ppo", "tuned", {"n_steps=512"});
  train.insert(train.begin() + 1, {"--out", "run"});
  if (tilted) train.push_back("--tilted-rays");
  ASSERT_EQ(s.run(train).exit_code, 0);
  const CliResult exported = s.run({"export", "--run", "run", "--shield", "--out", "policy_c"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const fs::path dir = s.work() / "policy_c";
  {
    std::ofstream harness(s.work() / "shield_harness.c");
    harness << "#include <stdio.h>\n#include \"policy.h\"\n"
               "int main(void) {\n  float obs[POLICY_OBS_DIM], z, u[3];\n  int i;\n"
               "  for (;;) {\n    for (i = 0; i < POLICY_OBS_DIM; ++i) if (scanf(\"%a\", &obs[i]) != 1) return 0;\n"
               "    if (scanf(\"%a %a %a %a\", &z, &u[0], &u[1], &u[2]) != 4) return 1;\n"
               "    i = policy_shield(obs, z, u);\n"
               "    printf(\"%d %a %a %a\\n\", i, (double)u[0], (double)u[1], (double)u[2]);\n  }\n}\n";
  }
  // The policy's observations with the shield's inputs drawn over their whole
  // range: rays in [0, 3] m, velocities up to 3 m/s.
  std::vector<ag::env::Observation> obs = observations(2000);
  ag::Rng rng(91);
  for (auto& o : obs) {
    ag::env::Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    v *= rng.uniform(0.0, 1.0) / std::max(v.norm(), 1e-9);
    o.segment<3>(3) = v;
    for (int r = 0; r < ag::env::kNumRays; ++r) o(8 + r) = rng.uniform(0.0, 1.0);
  }
  std::vector<ag::env::TiltedReadings> tilted_readings(obs.size());
  for (auto& t : tilted_readings)
    for (int r = 0; r < ag::env::kNumTiltedRays; ++r) t(r) = rng.uniform(0.0, 1.0);
  std::vector<double> altitude;
  std::vector<ag::env::Vec3> command;
  {
    std::ofstream in(s.work() / "cases.txt");
    char buf[40];
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& o = obs[i];
      for (int j = 0; j < ag::env::kObsDim; ++j) {
        std::snprintf(buf, sizeof buf, "%a ", static_cast<double>(static_cast<float>(o(j))));
        in << buf;
      }
      for (int j = 0; tilted && j < ag::env::kNumTiltedRays; ++j) {
        std::snprintf(buf, sizeof buf, "%a ", static_cast<double>(static_cast<float>(tilted_readings[i](j))));
        in << buf;
      }
      altitude.push_back(static_cast<float>(rng.uniform(-5.0, 5.0)));
      command.emplace_back(static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1)),
                           static_cast<float>(rng.uniform(-1, 1)));
      if (command.size() % 2 == 0) {
        // Every other command: full thrust at the nearest reading and at the nearer of floor and ceiling.
        int nearest = 0;
        for (int r = 1; r < ag::env::kNumRays; ++r)
          if (o(8 + r) < o(8 + nearest)) nearest = r;
        const double bearing = nearest * M_PI / 4;
        command.back() = ag::env::Vec3(static_cast<float>(std::cos(bearing)), static_cast<float>(std::sin(bearing)),
                                       altitude.back() > 0 ? 1.0 : -1.0);
      }
      for (double x : {altitude.back(), command.back().x(), command.back().y(), command.back().z()}) {
        std::snprintf(buf, sizeof buf, "%a ", x);
        in << buf;
      }
      in << '\n';
    }
  }
  const fs::path exe = s.work() / "shield";
  const std::string compile = "gcc " + kStrictFlags + " -I" + shell_quote(dir.string()) + " " +
                              shell_quote((dir / "policy.c").string()) + " " +
                              shell_quote((s.work() / "shield_harness.c").string()) + " -lm -o " +
                              shell_quote(exe.string()) + " 2>" + shell_quote((s.work() / "gcc.log").string());
  ASSERT_EQ(shell(compile), 0) << compile << "\n" << read_file(s.work() / "gcc.log");
  ASSERT_EQ(shell(shell_quote(exe.string()) + " <" + shell_quote((s.work() / "cases.txt").string()) + " >" +
                  shell_quote((s.work() / "out.txt").string())),
            0);
  std::istringstream lines(read_file(s.work() / "out.txt"));
  std::size_t k = 0;
  int changed = 0;
  for (std::string line; std::getline(lines, line); ++k) {
    ASSERT_LT(k, obs.size());
    std::istringstream fields(line);
    int flag = -1;
    std::string x, y, z;
    fields >> flag >> x >> y >> z;
    const ag::env::Observation o = obs[k].cast<float>().cast<double>();
    const ag::env::TiltedReadings t = tilted_readings[k].cast<float>().cast<double>();
    const ag::env::Vec3 lib = ag::env::shield_action(o, altitude[k], command[k], {}, tilted ? &t : nullptr);
    EXPECT_EQ(flag, lib == command[k] ? 0 : 1) << "case " << k;
    changed += flag;
    const double c[3] = {std::strtod(x.c_str(), nullptr), std::strtod(y.c_str(), nullptr),
                         std::strtod(z.c_str(), nullptr)};
    for (int j = 0; j < 3; ++j) ASSERT_NEAR(c[j], lib(j), 1e-6) << "case " << k << ", component " << j;
  }
  EXPECT_EQ(k, obs.size());
  EXPECT_GT(changed, 0);  // some cases lie outside the envelope
  std::printf("the exported shield changed %d of %zu commands, as the library's did\n", changed, k);
}

TEST(ExportShield, IsTheLibrarysShield) { expect_exported_shield_is_the_librarys(Scratch(current_test_name()), false); }

TEST(ExportShield, WithTheTiltedRaysIsTheLibrarysShield) {
  expect_exported_shield_is_the_librarys(Scratch(current_test_name()), true);
}

// A short run of `algo` trained into work/<out>.
CliResult train_into(const Scratch& s, const std::string& out, std::vector<std::string> args) {
  args.insert(args.begin() + 1, {"--out", out});
  return s.run(args);
}

// The latency bench (bench/export/policy_latency.c, docs/deploy.md) builds
// against an exported policy and reports a time per decision.
TEST(ExportLatencyBench, BuildsAndReportsATimePerDecision) {
  const Scratch s(current_test_name());
  ASSERT_EQ(train_into(s, "run", train_args("dqn", "paper", {}, "300")).exit_code, 0);
  ASSERT_EQ(s.run({"export", "--run", "run", "--out", "policy_c"}).exit_code, 0);
  const fs::path dir = s.work() / "policy_c", exe = s.work() / "latency";
  const fs::path bench = fs::path(AEROGRAD_SOURCE_DIR) / "bench/export/policy_latency.c";
  ASSERT_EQ(shell("gcc " + kStrictFlags + " -I" + shell_quote(dir.string()) + " " +
                  shell_quote((dir / "policy.c").string()) + " " + shell_quote(bench.string()) + " -lm -o " +
                  shell_quote(exe.string()) + " 2>" + shell_quote((s.work() / "gcc.log").string())),
            0)
      << read_file(s.work() / "gcc.log");
  ASSERT_EQ(shell(shell_quote(exe.string()) + " 2000 >" + shell_quote((s.work() / "out.txt").string())), 0);
  const std::string out = read_file(s.work() / "out.txt");
  double ns = -1;
  ASSERT_EQ(std::sscanf(out.c_str(), "policy_act: %lf ns per decision", &ns), 1) << out;
  EXPECT_GT(ns, 0.0) << out;
  EXPECT_NE(out.find("2000 calls"), std::string::npos) << out;
  EXPECT_EQ(shell(shell_quote(exe.string()) + " 0 2>/dev/null"), 2);
}

// What a user's build does with the code: at -O2 and at -O3 the multiply-adds of
// the 128-wide layers become vector instructions (vfmadd...ps), outnumbering
// the scalar ones (vfmadd...ss) of the narrow output layer. Without the
// VECTOR_LOOP pragma, GCC 12 at -O3 unrolled the group loops completely and
// kept their sums as scalars: 8 vector and 136 scalar multiply-adds.
TEST(ExportVectorises, AtO2AndAtO3) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "counts x86-64 instructions";
#else
  const Scratch s(current_test_name());
  ASSERT_EQ(train_into(s, "run", train_args("sac", "paper", {}, "300")).exit_code, 0);
  ASSERT_EQ(s.run({"export", "--run", "run", "--out", "policy_c"}).exit_code, 0);
  const fs::path dir = s.work() / "policy_c";
  for (const std::string level : {"-O2", "-O3"}) {
    const fs::path as = s.work() / ("policy" + level + ".s");
    ASSERT_EQ(shell("gcc -std=c99 " + level + " -march=x86-64-v3 -S -I" + shell_quote(dir.string()) + " " +
                    shell_quote((dir / "policy.c").string()) + " -o " + shell_quote(as.string())),
              0);
    std::istringstream lines(read_file(as));
    long packed = 0, scalar = 0;
    for (std::string line; std::getline(lines, line);) {
      const auto at = line.find("vfmadd");
      if (at == std::string::npos) continue;
      const auto end = line.find_first_of(" \t", at);
      const std::string op = line.substr(at, end - at);
      if (op.size() > 2 && op.compare(op.size() - 2, 2, "ps") == 0) ++packed;
      if (op.size() > 2 && op.compare(op.size() - 2, 2, "ss") == 0) ++scalar;
    }
    EXPECT_GT(packed, scalar) << level << ": " << packed << " vector and " << scalar << " scalar multiply-adds";
    EXPECT_GT(packed, 0) << level;
  }
#endif
}

// Bad input: exit 2, a message naming the value, and nothing written.
TEST(ExportBadInput, RefusesWhatIsNotACompleteTrainedRun) {
  const Scratch s(current_test_name());
  ASSERT_EQ(s.run({"train", "--algo", "astar", "--eval-episodes", "1", "--out", "astar", "--quiet"}).exit_code, 0);
  ASSERT_EQ(train_into(s, "run", train_args("td3", "tuned", {}, "300")).exit_code, 0);
  fs::create_directories(s.work() / "half");
  fs::copy_file(s.work() / "run" / "config.json", s.work() / "half" / "config.json");
  ag::test::write_file(s.work() / "a_file", "x");
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> mention;
  };
  const std::vector<Case> cases = {
      {{"export", "--run", "missing", "--out", "out"}, {"missing", "not a run directory"}},
      {{"export", "--run", "astar", "--out", "out"}, {"astar", "no trained weights", "sac, td3, crossq, redq, droq, ppo, dqn"}},
      {{"export", "--run", "half", "--out", "out"}, {"half", "not a complete run"}},
      {{"export", "--run", "run", "--out", "out", "--prefix", "1policy"}, {"--prefix '1policy'", "C identifier"}},
      {{"export", "--run", "run", "--out", "out", "--prefix", "my-policy"}, {"my-policy", "C identifier"}},
      {{"export", "--run", "run", "--out", "a_file"}, {"a_file", "not a directory"}},
      {{"export", "--out", "out"}, {"--run"}},
  };
  for (const Case& c : cases) {
    const ag::test::TreeSnapshot before = ag::test::snapshot_tree(s.work());
    const CliResult r = s.run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args[2] << ": " << r.err;
    for (const auto& m : c.mention)
      EXPECT_NE(r.err.find(m), std::string::npos) << "stderr lacks '" << m << "': " << r.err;
    EXPECT_EQ(ag::test::tree_changes(before, ag::test::snapshot_tree(s.work())), "") << r.err;
  }
  // The same run exports with a valid prefix, named as asked.
  const CliResult ok = s.run({"export", "--run", "run", "--out", "out", "--prefix", "drone_policy"});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(s.work() / "out" / "drone_policy.h"));
  EXPECT_NE(read_file(s.work() / "out" / "drone_policy.h")
                .find("void drone_policy_act(const float obs[DRONE_POLICY_OBS_DIM]"),
            std::string::npos);
}

// The README's export lines, run as they are written, from a folder with
// build/apps/aerograd and a (short) run at the path they name.
TEST(ReadmeExport, TheCommandsRunAsWritten) {
  const Scratch s(current_test_name());
  const std::string readme = read_file(fs::path(AEROGRAD_SOURCE_DIR) / "README.md");
  const auto marker = readme.find("<!-- test: export");
  ASSERT_NE(marker, std::string::npos) << "README.md lacks the export block's marker";
  const auto begin = readme.find("```sh\n", marker);
  const auto end = readme.find("```", begin + 6);
  ASSERT_NE(begin, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  const std::string block = readme.substr(begin + 6, end - begin - 6);
  ASSERT_NE(block.find("aerograd export --run runs/sac_tuned_s42"), std::string::npos) << block;
  fs::create_directories(s.work() / "build" / "apps");
  fs::create_symlink(ag::test::kAerogradBinary, s.work() / "build" / "apps" / "aerograd");
  ASSERT_EQ(train_into(s, "runs/sac_tuned_s42", train_args("sac", "tuned", {}, "300")).exit_code, 0);
  ag::test::write_file(s.inputs() / "readme.sh", "set -eu\n" + block);
  ASSERT_EQ(
      shell("cd " + shell_quote(s.work().string()) + " && bash " + shell_quote((s.inputs() / "readme.sh").string()) +
            " >" + shell_quote((s.inputs() / "log").string()) + " 2>&1"),
      0)
      << block << read_file(s.inputs() / "log");
  const std::string object = read_file(s.work() / "policy.o");
  ASSERT_GT(object.size(), 4u);
  EXPECT_EQ(object.substr(0, 4),
            "\x7f"
            "ELF");
  EXPECT_NE(object.find("policy_act"), std::string::npos);  // the symbol table names it
}

}  // namespace
