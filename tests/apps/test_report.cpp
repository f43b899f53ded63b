// The study report on synthetic run directories whose per-episode outcomes
// are chosen here, so every expected table value is worked out by hand.
#include "algorithms.hpp"
#include "archive.hpp"
#include "commands.hpp"
#include "report/analysis.hpp"
#include "report/report.hpp"
#include "report/safety.hpp"

#include <aerograd/stats/corrections.hpp>
#include <aerograd/stats/equivalence.hpp>
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/permutation.hpp>
#include <aerograd/stats/power.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <numbers>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ag::apps::CurvePoint;

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

// An evaluation of `episodes` episodes, the first `successes` of them successful,
// each using `battery` % and returning `ret`.
json eval_json(int successes, int episodes, double battery, double ret) {
  json eps = json::array();
  for (int i = 0; i < episodes; ++i)
    eps.push_back({{"success", i < successes},
                   {"battery_used", battery},
                   {"return", ret},
                   {"crash", i >= successes},
                   {"out_of_bounds", false}});
  return {{"episodes", eps}, {"layouts", json::array()}};
}

struct RunFiles {
  std::string algo;
  std::string preset;  // config.json's "preset" when not empty
  std::uint64_t seed = 42;
  int successes = 0, episodes = 10;
  double battery = 20, ret = 0;
  std::vector<std::pair<double, double>> curve;              // step, success_rate
  std::map<std::string, int> condition_successes;            // eval_<cond>.json, 10 episodes
  bool complete = true;
};

void write_run(const fs::path& root, const std::string& id, const RunFiles& r) {
  const fs::path dir = root / id;
  fs::create_directories(dir);
  json config = {{"algo", r.algo}, {"seed", r.seed}};
  if (!r.preset.empty()) config["preset"] = r.preset;
  write_text(dir / "config.json", config.dump(2));
  write_text(dir / "eval.json", eval_json(r.successes, r.episodes, r.battery, r.ret).dump(2));
  for (const auto& [cond, k] : r.condition_successes)
    write_text(dir / ("eval_" + cond + ".json"), eval_json(k, 10, r.battery + 1, r.ret).dump(2));
  if (!r.curve.empty()) {
    std::string csv = "step,success_rate,battery_used,mean_return,crash_rate,mean_length\n";
    for (const auto& [step, rate] : r.curve)
      csv += std::to_string(static_cast<long>(step)) + "," + std::to_string(rate) + ",30,0,0,100\n";
    write_text(dir / "curve.csv", csv);
  }
  if (r.complete) write_text(dir / "COMPLETE", "complete\n");
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("aerograd_test_report_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

const std::vector<std::uint64_t> kSeeds = {42, 123, 456, 789, 1011};

// The synthetic study: 10 episodes per run, so success % = 10 x successes.
//   SAC   8 7 9 8 6 -> 80 70 90 80 60   mean 76, var 130
//   PPO   6 5 7 6 6 -> 60 50 70 60 60   mean 60, var 50
//   DQN   4 3 5 4 4 -> 40 30 50 40 40   mean 40, var 50
//   A*+P  3 5 4 5 3 -> 30 50 40 50 30   mean 40, var 100
// SAC battery 20..24 by seed index (mean 22, sd sqrt(2.5)).
void write_study(const fs::path& root) {
  const std::map<std::string, std::vector<int>> successes = {
      {"sac", {8, 7, 9, 8, 6}}, {"ppo", {6, 5, 7, 6, 6}}, {"dqn", {4, 3, 5, 4, 4}}, {"astar", {3, 5, 4, 5, 3}}};
  for (const auto& [algo, ks] : successes)
    for (std::size_t i = 0; i < kSeeds.size(); ++i) {
      RunFiles r;
      r.algo = algo;
      r.seed = kSeeds[i];
      r.successes = ks[i];
      r.battery = 20.0 + static_cast<double>(i);
      r.ret = 100.0 + static_cast<double>(i);
      if (algo == "sac") {
        // Without retraining under noise5: 5 5 6 on the robustness seeds; 10 on
        // the others, which Table 9 must leave out.
        r.condition_successes["noise5"] = i < 3 ? (i == 2 ? 6 : 5) : 10;
        if (i == 0) r.curve = {{0, 0}, {1000, 0.2}, {2000, 0.4}, {3000, 0.6}, {4000, 0.8}};
        if (i == 1) r.curve = {{0, 0}, {1000, 0.5}, {2000, 0.5}, {3000, 1.0}, {4000, 1.0}};
        if (i == 2) r.curve = {{0, 0}, {1000, 0.1}, {2000, 0.1}, {3000, 0.2}, {4000, 0.3}};
      }
      if (algo == "dqn" && i == 0) r.curve = {{0, 0}, {1000, 0}, {2000, 0.25}, {3000, 0.25}, {4000, 0.75}};
      write_run(root, "main/" + algo + "_s" + std::to_string(kSeeds[i]), r);
    }
  // Ablation no_energy: 7 6 8 7 5 -> mean 66 (full - 10), var 130; battery 30..34.
  const std::vector<int> no_energy = {7, 6, 8, 7, 5};
  for (std::size_t i = 0; i < kSeeds.size(); ++i) {
    RunFiles r;
    r.algo = "sac";
    r.seed = kSeeds[i];
    r.successes = no_energy[i];
    r.battery = 30.0 + static_cast<double>(i);
    write_run(root, "ablation/sac_no_energy_s" + std::to_string(kSeeds[i]), r);
  }
  // Robustness, retrained under noise5 on the first three seeds: 6 7 8 -> mean 70.
  for (std::size_t i = 0; i < 3; ++i) {
    RunFiles r;
    r.algo = "sac";
    r.seed = kSeeds[i];
    r.successes = 6 + static_cast<int>(i);
    write_run(root, "robustness/sac_noise5_s" + std::to_string(kSeeds[i]), r);
  }
  // Density: SAC with 16 obstacles on seeds 42, 123: 3 and 5 -> mean 40.
  for (std::size_t i = 0; i < 2; ++i) {
    RunFiles r;
    r.algo = "sac";
    r.seed = kSeeds[i];
    r.successes = i == 0 ? 3 : 5;
    write_run(root, "density/sac_o16_s" + std::to_string(kSeeds[i]), r);
  }
}

// Two-sided p of Student's t with an even df, from the closed form
// P(|T| < t) = sin(th) (1 + cos^2/2 + 1*3 cos^4/(2*4) + ... up to cos^(df-2)),
// th = atan(t / sqrt(df)) (Abramowitz & Stegun 26.7.3).
double two_sided_p_even_df(double t, int df) {
  const double th = std::atan(std::abs(t) / std::sqrt(static_cast<double>(df)));
  const double c2 = std::cos(th) * std::cos(th);
  double term = 1, sum = 1;
  for (int k = 2; k <= df - 2; k += 2) {
    term *= c2 * (k - 1) / k;
    sum += term;
  }
  return 1 - std::sin(th) * sum;
}

json report_on(const fs::path& root, const fs::path& out, bool figures = false, const fs::path& compare = {}) {
  ag::apps::ReportOptions o;
  o.root = root;
  o.out = out;
  o.compare = compare;
  o.draw_figures = figures;
  o.bootstrap_resamples = 2000;
  const auto r = ag::apps::write_report(o);
  EXPECT_EQ(r.markdown, out / "report.md");
  std::ifstream in(r.json);
  return json::parse(in);
}

const json& pair_row(const json& report, const std::string& a, const std::string& b) {
  for (const auto& p : report["table6"]["pairs"])
    if (p["first"] == a && p["second"] == b) return p;
  static const json none;
  ADD_FAILURE() << "no pair " << a << " vs " << b;
  return none;
}

// ------------------------------------------------------------ curve measures

TEST(ReportCurves, StepsToFiftyInterpolatesBetweenTheTwoPointsAroundTheCrossing) {
  // 0.4 at 2000 and 0.6 at 3000: 0.5 is halfway, at 2500.
  const std::vector<CurvePoint> c = {{0, 0, 0}, {1000, 0.2, 0}, {2000, 0.4, 0}, {3000, 0.6, 0}, {4000, 0.8, 0}};
  ASSERT_TRUE(ag::apps::steps_to_threshold(c).has_value());
  EXPECT_DOUBLE_EQ(*ag::apps::steps_to_threshold(c), 2500.0);
  // 0.1 at 1000 and 0.9 at 2000: (0.5 - 0.1) / 0.8 = half of the way, 1500.
  EXPECT_DOUBLE_EQ(*ag::apps::steps_to_threshold({{0, 0, 0}, {1000, 0.1, 0}, {2000, 0.9, 0}}), 1500.0);
  // A point exactly at 0.5 is the crossing; a curve starting above it crosses at its first step.
  EXPECT_DOUBLE_EQ(*ag::apps::steps_to_threshold({{0, 0, 0}, {1000, 0.5, 0}, {2000, 1, 0}}), 1000.0);
  EXPECT_DOUBLE_EQ(*ag::apps::steps_to_threshold({{500, 0.7, 0}, {1000, 0.2, 0}}), 500.0);
}

TEST(ReportCurves, StepsToFiftyIsNotReachedBelowTheThreshold) {
  EXPECT_FALSE(ag::apps::steps_to_threshold({{0, 0, 0}, {1000, 0.49, 0}, {2000, 0.3, 0}}).has_value());
}

TEST(ReportCurves, NormalisedAucIsTheTrapezoidAreaOverTheLastStep) {
  // Trapezoids of width 1000: (0+0.2)/2 + (0.2+0.4)/2 + (0.4+0.6)/2 + (0.6+0.8)/2 = 1.6 -> 1600 / 4000.
  const std::vector<CurvePoint> c = {{0, 0, 0}, {1000, 0.2, 0}, {2000, 0.4, 0}, {3000, 0.6, 0}, {4000, 0.8, 0}};
  EXPECT_DOUBLE_EQ(*ag::apps::normalised_auc(c), 0.4);
  // Uneven widths: 1000 * (0 + 1)/2 + 3000 * 1 = 3500 over 4000.
  EXPECT_DOUBLE_EQ(*ag::apps::normalised_auc({{0, 0, 0}, {1000, 1, 0}, {4000, 1, 0}}), 0.875);
  EXPECT_FALSE(ag::apps::normalised_auc({{0, 0.5, 0}}).has_value());
}

TEST(ReportCurves, RejectsEmptyAndNonIncreasingCurves) {
  EXPECT_THROW(ag::apps::steps_to_threshold({}), std::invalid_argument);
  EXPECT_THROW(ag::apps::normalised_auc({{0, 0, 0}, {1000, 0.1, 0}, {1000, 0.2, 0}}), std::invalid_argument);
}

TEST(ReportCurves, ReadsCurveCsvByColumnNameAndNamesTheBadLine) {
  TempDir tmp("curve_csv");
  write_text(tmp.path() / "curve.csv", "step,success_rate,battery_used\n0,0,1\n1000,0.25,2\n");
  const auto c = ag::apps::read_curve_csv(tmp.path() / "curve.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[1].step, 1000);
  EXPECT_EQ(c[1].success_rate, 0.25);
  EXPECT_EQ(c[1].battery_used, 2);
  write_text(tmp.path() / "bad.csv", "step,success_rate\n0,0\n1000,abc\n");
  try {
    ag::apps::read_curve_csv(tmp.path() / "bad.csv");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------ the tables

class ReportStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir("study");
    write_study(tmp_->path() / "root");
    report_ = new json(report_on(tmp_->path() / "root", tmp_->path() / "out"));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete tmp_;
  }
  static TempDir* tmp_;
  static json* report_;
};
TempDir* ReportStudy::tmp_ = nullptr;
json* ReportStudy::report_ = nullptr;

TEST_F(ReportStudy, Table5HasPerSeedScoresAndTheirMeanAndSd) {
  const json& sac = (*report_)["table5"]["methods"]["sac"];
  EXPECT_DOUBLE_EQ(sac["per_seed"]["123"]["success"].get<double>(), 70.0);
  EXPECT_DOUBLE_EQ(sac["per_seed"]["1011"]["battery"].get<double>(), 24.0);
  EXPECT_DOUBLE_EQ(sac["success"]["mean"].get<double>(), 76.0);
  EXPECT_NEAR(sac["success"]["sd"].get<double>(), std::sqrt(130.0), 1e-12);
  EXPECT_NEAR(sac["battery"]["sd"].get<double>(), std::sqrt(2.5), 1e-12);  // 20..24: var 10/4
  // Every failed episode of the synthetic runs is a crash: SAC crashes 20 30 10 20 40 %.
  EXPECT_DOUBLE_EQ(sac["per_seed"]["123"]["crash"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(sac["per_seed"]["123"]["out_of_bounds"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(sac["crash"]["mean"].get<double>(), 24.0);
  EXPECT_NEAR(sac["crash"]["sd"].get<double>(), std::sqrt(130.0), 1e-12);
  const json& main_sac = (*report_)["table7"]["methods"]["sac"];
  EXPECT_DOUBLE_EQ(main_sac["crash"]["mean"].get<double>(), 24.0);
  EXPECT_DOUBLE_EQ(main_sac["out_of_bounds"]["mean"].get<double>(), 0.0);
  // In the markdown, beside success in Tables 5 and 7 and the runs list.
  const std::string md = slurp(tmp_->path() / "out" / "report.md");
  EXPECT_NE(md.find("| Seed | SAC SR % | SAC Crash % | SAC OOB % | SAC Bat % |"), std::string::npos);
  EXPECT_NE(md.find("| SR % | 95% CI of SR | Crash % | OOB % | Battery % |"), std::string::npos);
  EXPECT_NE(md.find("| 76.0 ± 11.4 (82.2 ± 2.7) | [61.8, 90.2] | 24.0 ± 11.4 | 0.0 ± 0.0 |"), std::string::npos);
  EXPECT_NE(md.find("| Run | algo | preset | seed | episodes | SR % | Crash % | OOB % |"), std::string::npos);
}

TEST_F(ReportStudy, Table6StudentWelchAndCohensDMatchTheFormulas) {
  // SAC vs PPO: sp^2 = (4*130 + 4*50)/8 = 90; se = sqrt(90 * 2/5) = 6; t = 16/6.
  const json& sp = pair_row(*report_, "sac", "ppo");
  EXPECT_NEAR(sp["delta_success"].get<double>(), 16.0, 1e-12);
  EXPECT_NEAR(sp["student"]["t"].get<double>(), 16.0 / 6.0, 1e-12);
  EXPECT_EQ(sp["student"]["df"].get<double>(), 8.0);
  EXPECT_NEAR(sp["student"]["p"].get<double>(), two_sided_p_even_df(16.0 / 6.0, 8), 1e-9);
  EXPECT_NEAR(sp["cohens_d"].get<double>(), 16.0 / std::sqrt(90.0), 1e-12);
  // Welch: v = 130/5 = 26 and 50/5 = 10; same t, df = 36^2 / (26^2/4 + 10^2/4) = 1296/194.
  EXPECT_NEAR(sp["welch"]["t"].get<double>(), 16.0 / 6.0, 1e-12);
  EXPECT_NEAR(sp["welch"]["df"].get<double>(), 1296.0 / 194.0, 1e-9);
  EXPECT_EQ(sp["effect"], "large");  // d = 1.69
  // The exact permutation test over the C(10, 5) = 252 splits of the two methods' runs.
  const std::vector<double> sac{80, 70, 90, 80, 60}, ppo{60, 50, 70, 60, 60};
  EXPECT_DOUBLE_EQ(sp["exact_p"].get<double>(), ag::stats::permutation_test(sac, ppo).p_two_sided);
  // SAC vs DQN: t = 36/6 = 6.
  const json& sd = pair_row(*report_, "sac", "dqn");
  EXPECT_NEAR(sd["student"]["t"].get<double>(), 6.0, 1e-12);
  EXPECT_NEAR(sd["student"]["p"].get<double>(), two_sided_p_even_df(6.0, 8), 1e-9);
  // DQN vs A*+P: equal means, t = 0, p = 1.
  const json& da = pair_row(*report_, "dqn", "astar");
  EXPECT_NEAR(da["student"]["t"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(da["student"]["p"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(da["effect"], "negligible");
}

TEST_F(ReportStudy, Table6CorrectsOverAllSixPairs) {
  // SAC, PPO, DQN and A*+P: 4 methods, 6 pairs.
  EXPECT_EQ((*report_)["table6"]["comparisons"].get<int>(), 6);
  ASSERT_EQ((*report_)["table6"]["pairs"].size(), 6u);
  const json& sp = pair_row(*report_, "sac", "ppo");
  const double p = sp["student"]["p"].get<double>();
  EXPECT_NEAR(sp["p_bonferroni"].get<double>(), std::min(1.0, 6 * p), 1e-15);
  // The smallest p of the family (SAC vs DQN, t = 6, and SAC vs A*+P, t = 36/sqrt(115*0.4))
  // gets Holm's factor 6; SAC vs A*+P: sp^2 = (520 + 400)/8 = 115.
  const double p_sd = pair_row(*report_, "sac", "dqn")["student"]["p"].get<double>();
  const double t_sa = 36.0 / std::sqrt(115.0 * 0.4);
  EXPECT_NEAR(pair_row(*report_, "sac", "astar")["student"]["t"].get<double>(), t_sa, 1e-12);
  const double p_sa = two_sided_p_even_df(t_sa, 8);
  const double smallest = std::min(p_sd, p_sa);
  const json& first = p_sd < p_sa ? pair_row(*report_, "sac", "dqn") : pair_row(*report_, "sac", "astar");
  EXPECT_NEAR(first["p_holm"].get<double>(), 6 * smallest, 1e-9);
}

TEST_F(ReportStudy, Table6AnovaOverThePapersThreeMethods) {
  // Means 76, 60, 40, grand mean 176/3; SSB = 5 * sum (mean - grand)^2; SSW = 520 + 200 + 200 = 920.
  const double g = 176.0 / 3.0;
  const double ssb = 5 * ((76 - g) * (76 - g) + (60 - g) * (60 - g) + (40 - g) * (40 - g));
  const double f = (ssb / 2) / (920.0 / 12);
  const json& a = (*report_)["table6"]["anova_paper_methods"];
  EXPECT_NEAR(a["f"].get<double>(), f, 1e-9);
  EXPECT_EQ(a["df_between"].get<double>(), 2.0);
  EXPECT_EQ(a["df_within"].get<double>(), 12.0);
  // Over all four methods: df 3 and 16.
  EXPECT_EQ((*report_)["table6"]["anova_all"]["df_within"].get<double>(), 16.0);
}

TEST_F(ReportStudy, Table6IqmAndProbabilityOfImprovement) {
  // SAC sorted 60 70 80 80 90: the middle three average 230/3.
  const json& iqm = (*report_)["table6"]["iqm"]["sac"];
  EXPECT_NEAR(iqm["point"].get<double>(), 230.0 / 3.0, 1e-12);
  EXPECT_LE(iqm["lower"].get<double>(), iqm["point"].get<double>());
  EXPECT_GE(iqm["upper"].get<double>(), iqm["point"].get<double>());
  // P(SAC > PPO): SAC 80 beats all 5 PPO runs, 70 beats 4 and ties 1 (4.5), 90: 5, 80: 5,
  // 60 beats 1 and ties 3 (2.5): 22 / 25.
  EXPECT_NEAR((*report_)["table6"]["probability_of_improvement"]["sac>ppo"]["point"].get<double>(), 0.88, 1e-12);
}

TEST_F(ReportStudy, Table7HasTheConfidenceIntervalOfTheSuccessMean) {
  // 76 +- t_{0.975,4} * sqrt(130)/sqrt(5), t_{0.975,4} = 2.776445 (tables).
  const json& ci = (*report_)["table7"]["methods"]["sac"]["success"]["ci95"];
  const double half = 2.776445 * std::sqrt(130.0 / 5.0);
  EXPECT_NEAR(ci[0].get<double>(), 76 - half, 1e-5);
  EXPECT_NEAR(ci[1].get<double>(), 76 + half, 1e-5);
  EXPECT_DOUBLE_EQ((*report_)["table7"]["methods"]["astar"]["success"]["mean"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ((*report_)["table7"]["methods"]["sac"]["return"]["mean"].get<double>(), 102.0);
}

TEST_F(ReportStudy, Table8ComparesEachModeWithTheMainSacRuns) {
  const json& m = (*report_)["table8"]["modes"];
  EXPECT_DOUBLE_EQ(m["full"]["success"]["mean"].get<double>(), 76.0);
  EXPECT_NEAR(m["no_energy"]["delta_success"].get<double>(), -10.0, 1e-12);
  EXPECT_NEAR(m["no_energy"]["delta_battery"].get<double>(), 10.0, 1e-12);  // 32 - 22
  // Equal variances 130 and n = 5: Welch t = -10 / sqrt(52), df = 52^2 / (2 * 26^2 / 4) = 8.
  EXPECT_NEAR(m["no_energy"]["welch_p_success"].get<double>(), two_sided_p_even_df(10.0 / std::sqrt(52.0), 8), 1e-9);
  EXPECT_EQ(m["standard"]["success"]["n"].get<int>(), 0);
  EXPECT_TRUE(m["standard"]["delta_success"].is_null());
}

TEST_F(ReportStudy, Table9UsesTheRobustnessSeedsForBothViews) {
  const json& t = (*report_)["table9"];
  EXPECT_EQ(t["seeds"], json::array({42, 123, 456}));
  // Clean = main SAC on 42, 123, 456: 80 70 90 -> 80.
  EXPECT_DOUBLE_EQ(t["conditions"]["clean"]["retrained"]["success"]["mean"].get<double>(), 80.0);
  // Retrained noise5: 60 70 80 -> 70, drop -10.
  EXPECT_DOUBLE_EQ(t["conditions"]["noise5"]["retrained"]["success"]["mean"].get<double>(), 70.0);
  EXPECT_NEAR(t["conditions"]["noise5"]["retrained"]["drop"].get<double>(), -10.0, 1e-12);
  // Not retrained: 50 50 60 on those seeds (the 100s of seeds 789, 1011 left out) -> 160/3.
  EXPECT_NEAR(t["conditions"]["noise5"]["not_retrained"]["success"]["mean"].get<double>(), 160.0 / 3.0, 1e-12);
  EXPECT_NEAR(t["conditions"]["noise5"]["not_retrained"]["drop"].get<double>(), 160.0 / 3.0 - 80.0, 1e-12);
  EXPECT_EQ(t["conditions"]["noise10"]["retrained"]["success"]["n"].get<int>(), 0);
}

TEST_F(ReportStudy, Table10StepsToFiftyAucAndRelativeEfficiency) {
  const json& sac = (*report_)["table10"]["algos"]["sac"];
  EXPECT_EQ(sac["runs"].get<int>(), 3);
  EXPECT_EQ(sac["reached"].get<int>(), 2);
  // 2500 (crossing between 0.4 and 0.6) and 1000 (exactly 0.5 at 1000): mean 1750.
  EXPECT_DOUBLE_EQ(sac["steps_to_50"]["mean"].get<double>(), 1750.0);
  // AUCs 1600/4000, 2500/4000, 550/4000.
  EXPECT_NEAR(sac["auc"]["mean"].get<double>(), (0.4 + 0.625 + 0.1375) / 3, 1e-12);
  EXPECT_TRUE(sac["per_run"]["main/sac_s456"]["steps_to_50"].is_null());
  // DQN: 0.25 at 3000, 0.75 at 4000 -> 3500; SAC is 3500 / 1750 = 2x faster.
  EXPECT_DOUBLE_EQ((*report_)["table10"]["algos"]["dqn"]["steps_to_50"]["mean"].get<double>(), 3500.0);
  EXPECT_DOUBLE_EQ(sac["relative_to_dqn"].get<double>(), 2.0);
}

TEST_F(ReportStudy, DensityUsesTheDensitySeedsForTheMainLevel) {
  const json& d = (*report_)["density"];
  EXPECT_EQ(d["seeds"], json::array({42, 123}));
  EXPECT_DOUBLE_EQ(d["algos"]["sac"]["16"]["success"]["mean"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(d["algos"]["sac"]["16"]["crash"]["mean"].get<double>(), 60.0);  // every failure a crash
  EXPECT_DOUBLE_EQ(d["algos"]["sac"]["16"]["out_of_bounds"]["mean"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(d["algos"]["sac"]["8"]["success"]["mean"].get<double>(), 75.0);  // main SAC on 42, 123: 80, 70
  EXPECT_EQ(d["algos"]["dqn"]["12"]["success"]["n"].get<int>(), 0);
}

TEST_F(ReportStudy, MarkdownSetsMeasuredBesidePaperAndListsWhatIsMissing) {
  const std::string md = slurp(tmp_->path() / "out" / "report.md");
  EXPECT_NE(md.find("| Mean ± sd | 76.0 ± 11.4 (82.2 ± 2.7) |"), std::string::npos);
  EXPECT_NE(md.find("Missing runs"), std::string::npos);
  const auto& missing = (*report_)["missing"];
  EXPECT_NE(std::find(missing.begin(), missing.end(), "main/td3_s42"), missing.end());
  EXPECT_NE(std::find(missing.begin(), missing.end(), "ablation/sac_standard_s1011"), missing.end());
  EXPECT_EQ(std::find(missing.begin(), missing.end(), "main/sac_s42"), missing.end());
}

// ------------------------------------------------------------ robustness of the tool

TEST(Report, SameRunsGiveByteIdenticalReports) {
  TempDir tmp("determinism");
  write_study(tmp.path() / "root");
  report_on(tmp.path() / "root", tmp.path() / "a");
  report_on(tmp.path() / "root", tmp.path() / "b");
  EXPECT_EQ(slurp(tmp.path() / "a" / "report.md"), slurp(tmp.path() / "b" / "report.md"));
  EXPECT_EQ(slurp(tmp.path() / "a" / "report.json"), slurp(tmp.path() / "b" / "report.json"));
  EXPECT_FALSE(slurp(tmp.path() / "a" / "report.md").empty());
}

TEST(Report, PartialStudyReportsWhatIsThereAndWhatIsMissing) {
  TempDir tmp("partial");
  RunFiles r;
  r.algo = "astar";
  r.successes = 4;
  write_run(tmp.path(), "main/astar_s42", r);
  r.seed = 123;
  r.successes = 6;
  write_run(tmp.path(), "main/astar_s123", r);
  RunFiles unfinished;
  unfinished.algo = "sac";
  unfinished.complete = false;
  write_run(tmp.path(), "main/sac_s42", unfinished);
  RunFiles odd;
  odd.algo = "sac";
  write_run(tmp.path(), "scratch/try1", odd);
  const json j = report_on(tmp.path(), tmp.path() / "report");
  EXPECT_DOUBLE_EQ(j["table7"]["methods"]["astar"]["success"]["mean"].get<double>(), 50.0);
  EXPECT_EQ(j["table7"]["methods"]["sac"]["success"]["n"].get<int>(), 0);
  EXPECT_EQ(j["incomplete"], json::array({"main/sac_s42"}));
  ASSERT_EQ(j["ignored"].size(), 1u);
  EXPECT_EQ(j["ignored"][0]["id"], "scratch/try1");
  const auto& missing = j["missing"];
  EXPECT_NE(std::find(missing.begin(), missing.end(), "main/sac_s42"), missing.end());
  const std::string md = slurp(tmp.path() / "report" / "report.md");
  EXPECT_NE(md.find("Missing runs"), std::string::npos);
  EXPECT_NE(md.find("main/sac_s42"), std::string::npos);  // the incomplete line
}

TEST(Report, MissingOrEmptyRootIsAClearError) {
  TempDir tmp("errors");
  ag::apps::ReportOptions o;
  o.root = tmp.path() / "no_such_study";
  try {
    ag::apps::write_report(o);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_study"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  o.root = tmp.path();
  try {
    ag::apps::write_report(o);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no complete run"), std::string::npos) << e.what();
  }
  // Through the command line, the same error reaches main() (which exits 2).
  CLI::App app;
  ag::apps::register_report(app);
  // CLI11 takes the arguments of a vector in reverse order.
  std::vector<std::string> args = {(tmp.path() / "no_such_study").string(), "report"};
  EXPECT_THROW(app.parse(args), std::runtime_error);
}

TEST(Report, MalformedEvalJsonNamesTheFile) {
  TempDir tmp("malformed");
  RunFiles r;
  r.algo = "astar";
  write_run(tmp.path(), "main/astar_s42", r);
  write_text(tmp.path() / "main/astar_s42/eval.json", R"({"episodes": [{"success": 1}]})");
  try {
    report_on(tmp.path(), tmp.path() / "report");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("eval.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("success"), std::string::npos) << e.what();
  }
}

TEST(Report, FiguresAreValidPngsWhenGnuplotIsPresent) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot not installed";
  TempDir tmp("figures");
  write_study(tmp.path() / "root");
  // One recorded SAC episode of each outcome for the trajectory figure.
  const fs::path sac = tmp.path() / "root" / "main" / "sac_s42";
  json eval = json::parse(slurp(sac / "eval.json"));
  for (int e = 0; e < 2; ++e)
    eval["layouts"].push_back({{"episode", e},
                               {"obstacles", json::array({json::array({1.0, 1.0, 0.0}), json::array({-2.0, 0.5, 1.0})})},
                               {"obstacle_radius", 0.6},
                               {"start", json::array({-3.0, -3.0, 0.0})},
                               {"goal", json::array({3.0, 3.0, 0.0})},
                               {"success", e == 0}});
  write_text(sac / "eval.json", eval.dump());
  write_text(sac / "trajectories.csv",
             "episode,step,x,y,z\n0,0,-3,-3,0\n0,1,0,0,0\n0,2,3,3,0\n1,0,-3,-3,0\n1,1,0.5,0.5,0\n");
  report_on(tmp.path() / "root", tmp.path() / "report", true);
  const fs::path figs = tmp.path() / "report" / "figures";
  for (const char* name : {"tradeoff", "learning_success", "learning_battery", "ablation", "trajectories",
                           "robustness", "sample_efficiency", "density"}) {
    const std::string png = slurp(figs / (std::string(name) + ".png"));
    ASSERT_GE(png.size(), 8u) << name;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
    EXPECT_TRUE(fs::exists(figs / (std::string(name) + ".gp"))) << name;
  }
  // gnuplot's log is kept only when gnuplot said something.
  if (fs::exists(figs / "gnuplot.log")) EXPECT_GT(fs::file_size(figs / "gnuplot.log"), 0u) << "an empty gnuplot.log";
  // The obstacle circles carry the layout's radius.
  EXPECT_NE(slurp(figs / "trajectory_success_obstacles.dat").find("1 1 0.6"), std::string::npos);
  EXPECT_NE(slurp(tmp.path() / "report" / "report.md").find("![trajectories](figures/trajectories.png)"),
            std::string::npos);
}

// ------------------------------------------------------------ the claims table

const json& claim_row(const json& report, const std::string& id) {
  for (const auto& c : report["claims"]["rows"])
    if (c["id"] == id) return c;
  static const json none;
  ADD_FAILURE() << "no claim " << id;
  return none;
}

TEST_F(ReportStudy, ClaimsTableHasOneViewForAStudyWithoutPresets) {
  const json& views = (*report_)["claims"]["views"];
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0]["label"], "this study");
  EXPECT_TRUE((*report_)["claims"]["compare"].is_null());
  // Every claim has a verdict in words for the view.
  for (const auto& c : (*report_)["claims"]["rows"]) {
    ASSERT_EQ(c["results"].size(), 1u) << c["id"];
    const std::string v = c["results"][0]["verdict"];
    EXPECT_TRUE(v == "reproduced" || v == "not reproduced" || v == "reversed" || v == "inconclusive" ||
                v == "untestable")
        << c["id"] << v;
  }
}

TEST_F(ReportStudy, MeanSdClaimIsTostAgainstTheSummaryAndNoDifferenceIsInconclusive) {
  // SAC 76 ± sqrt(130) over 5 runs against the paper's 82.2 ± 2.7 over 5:
  // t = -6.2 / sqrt(26 + 1.458) = -1.18, df = 4.45: p ≈ 0.3, no difference
  // shown; TOST within ±5 pp fails too (its 90 % interval is about ±11 wide).
  const json& r = claim_row(*report_, "abstract.sac.success")["results"][0];
  const double p = ag::stats::welch_t_test_from_summary(76.0, std::sqrt(130.0), 5, 82.2, 2.7, 5).p;
  const auto tost = ag::stats::tost_welch_from_summary(76.0, std::sqrt(130.0), 5, 82.2, 2.7, 5, 5.0);
  const json& e = r["equivalence"];
  EXPECT_NEAR(e["p_difference"].get<double>(), p, 1e-12);
  EXPECT_NEAR(e["p_tost"].get<double>(), tost.p, 1e-12);
  EXPECT_DOUBLE_EQ(e["margin"].get<double>(), 5.0);
  EXPECT_NEAR(e["ci90"][0].get<double>(), tost.lower, 1e-12);
  EXPECT_GT(p, 0.2);
  EXPECT_GT(tost.p, 0.05);
  EXPECT_EQ(r["verdict"], "inconclusive");
  // The runs of ours (the paper's 5 fixed) that would show the 6.2 pp difference with 80 % power.
  ag::stats::PowerDesign design{std::sqrt(130.0), ag::stats::PowerDesign::Other::fixed_sample, 2.7, 5};
  const auto runs = ag::stats::runs_for_power(
      [&](double k) { return ag::stats::power_t_test(design, k, 6.2, 0.025); }, 0.8, 10000);
  ASSERT_TRUE(runs);
  EXPECT_EQ(r["runs_for_power"]["runs"].get<std::size_t>(), *runs);
  EXPECT_EQ(r["runs_for_power"]["to_show"], "the difference");
  EXPECT_NE(r["reason"].get<std::string>().find(std::to_string(*runs) + " runs of ours"), std::string::npos)
      << r["reason"];
  // PPO 60 ± sqrt(50) against 71.7 ± 3.1: t = -11.7 / sqrt(10 + 1.922) = -3.39, df = 5.5: p ≈ 0.017, a
  // significant difference: not reproduced, ours lower, and no power figure.
  const json& ppo = claim_row(*report_, "abstract.ppo.success")["results"][0];
  EXPECT_EQ(ppo["verdict"], "not reproduced");
  EXPECT_NE(ppo["reason"].get<std::string>().find("ours lower by 11.7"), std::string::npos) << ppo["reason"];
  EXPECT_LT(ppo["equivalence"]["p_difference"].get<double>(), 0.05);
  EXPECT_TRUE(ppo["runs_for_power"].is_null());
}

TEST_F(ReportStudy, BatteryClaimOfAMethodThatMostlyFailsIsUntestable) {
  // DQN succeeds in 40 % of its episodes: its battery use is that of failed flights.
  const json& r = claim_row(*report_, "abstract.dqn.battery")["results"][0];
  EXPECT_EQ(r["verdict"], "untestable");
  EXPECT_NE(r["reason"].get<std::string>().find("DQN succeeds in 40.0 % of episodes"), std::string::npos)
      << r["reason"];
  EXPECT_TRUE(r["p"].empty());
  EXPECT_FALSE(r.contains("equivalence") && r["equivalence"]["p_tost"].is_number());
  // SAC (76 %) is testable.
  EXPECT_NE(claim_row(*report_, "abstract.sac.battery")["results"][0]["verdict"], "untestable");
}

TEST_F(ReportStudy, AnovaClaimUsesTheTablesAnova) {
  const json& r = claim_row(*report_, "abstract.anova")["results"][0];
  const double p = (*report_)["table6"]["anova_paper_methods"]["p"].get<double>();
  EXPECT_DOUBLE_EQ(r["p"][0].get<double>(), p);
  // F = 21.2 on (2, 12) degrees of freedom: p ≈ 1.2e-4 < 0.001.
  EXPECT_LT(p, 0.001);
  EXPECT_EQ(r["verdict"], "reproduced");
}

TEST_F(ReportStudy, PairwiseClaimIsStudentWithBonferroniOverItsSixPairs) {
  const json& r = claim_row(*report_, "abstract.pairwise")["results"][0];
  const json& parts = r["parts"];
  ASSERT_EQ(parts.size(), 6u);
  // SAC vs DQN: Student t = 6 on 8 df (Table 6's), times 6.
  EXPECT_EQ(parts[1]["comparison"], "SAC > DQN");
  EXPECT_EQ(parts[1]["test"], "Student");
  EXPECT_NEAR(parts[1]["p_adjusted"].get<double>(), std::min(1.0, 6 * two_sided_p_even_df(6.0, 8)), 1e-12);
  EXPECT_EQ(parts[1]["verdict"], "reproduced");
  // DQN vs A*+P: equal means (40, 40), so nothing is shown: inconclusive, and
  // no number of runs finds a difference that was not measured.
  EXPECT_EQ(parts[5]["comparison"], "DQN > A*+P");
  EXPECT_NEAR(parts[5]["p"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(parts[5]["verdict"], "inconclusive");
  EXPECT_TRUE(parts[5]["runs_for_power"].is_null());
  // Nothing reversed, something unresolved: the claim is inconclusive, not "not reproduced".
  for (const auto& p : parts) EXPECT_NE(p["verdict"], "reversed") << p["comparison"];
  EXPECT_EQ(r["verdict"], "inconclusive");
}

TEST_F(ReportStudy, DirectionalClaimCorrectsItsTestableComparisonsWithHolm) {
  const json& r = claim_row(*report_, "table7.pareto")["results"][0];
  const json& parts = r["parts"];
  ASSERT_EQ(parts.size(), 6u);
  // Battery against DQN and A*+P (both 40 % success): untestable; against PPO: equal batteries, p = 1.
  EXPECT_EQ(parts[4]["verdict"], "untestable");
  EXPECT_EQ(parts[5]["verdict"], "untestable");
  EXPECT_NEAR(parts[3]["p"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(parts[3]["verdict"], "inconclusive");
  // Holm over the 4 testable comparisons: the largest raw p (battery, 1) stays 1; the family's adjusted values
  // are the library's Holm over those 4.
  std::vector<double> raw;
  for (const auto& p : parts)
    if (!p["p"].is_null()) raw.push_back(p["p"].get<double>());
  ASSERT_EQ(raw.size(), 4u);
  const auto holm = ag::stats::holm(raw);
  std::size_t k = 0;
  for (const auto& p : parts) {
    if (!p["p"].is_null()) {
      EXPECT_DOUBLE_EQ(p["p_adjusted"].get<double>(), holm.adjusted_p[k++]);
    }
  }
  EXPECT_EQ(r["verdict"], "inconclusive");
  EXPECT_NE(r["reason"].get<std::string>().find("2 of 6 untestable"), std::string::npos) << r["reason"];
}

TEST_F(ReportStudy, SingleNumberClaimIsTostAgainstTheValue) {
  // SAC at 16 obstacles: 30 and 50, mean 40, sd 14.14: against the claimed
  // 58.3 the one-sample t is -18.3 / 10 on 1 df (p = 0.32), TOST within ±5 pp
  // fails: inconclusive (the old rule, "inside our 95 % interval", called it reproduced).
  const json& r = claim_row(*report_, "density.sac16")["results"][0];
  EXPECT_EQ(r["verdict"], "inconclusive");
  const std::vector<double> runs{30.0, 50.0};
  const auto tost = ag::stats::tost_one_sample(runs, 58.3, 5.0);
  EXPECT_NEAR(r["equivalence"]["p_tost"].get<double>(), tost.p, 1e-12);
  EXPECT_NEAR(r["equivalence"]["p_difference"].get<double>(), ag::stats::two_sided_t_p(-1.83, 1.0), 1e-12);
  EXPECT_NE(r["measured"].get<std::string>().find("40.0 ± 14.1 % success (2 runs); difference -18.3"),
            std::string::npos)
      << r["measured"];
  // DQN has no 16-obstacle run.
  const json& d = claim_row(*report_, "density.dqn16")["results"][0];
  EXPECT_EQ(d["verdict"], "untestable");
  EXPECT_NE(d["reason"].get<std::string>().find("no DQN at 16 obstacles runs"), std::string::npos) << d["reason"];
}

TEST_F(ReportStudy, EffectSizeClaimTestsEachPairsDAgainstTheBound) {
  // SAC vs PPO: d = 16 / sqrt(90) = 1.69 against 3.6, by the non-central t,
  // Holm over the three pairs on each side.
  const json& r = claim_row(*report_, "abstract.cohens_d")["results"][0];
  EXPECT_NEAR(r["parts"][0]["cohens_d"].get<double>(), 16.0 / std::sqrt(90.0), 1e-12);
  const std::map<std::string, std::vector<double>> v = {{"sac", {80, 70, 90, 80, 60}},
                                                        {"ppo", {60, 50, 70, 60, 60}},
                                                        {"dqn", {40, 30, 50, 40, 40}}};
  std::vector<double> above, below;
  for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{{"sac", "ppo"}, {"sac", "dqn"}, {"ppo", "dqn"}}) {
    const auto t = ag::stats::effect_size_bound_test(v.at(a), v.at(b), 3.6);
    above.push_back(t.p_above);
    below.push_back(t.p_below);
  }
  const auto holm_above = ag::stats::holm(above).adjusted_p, holm_below = ag::stats::holm(below).adjusted_p;
  bool any_below = false;
  for (std::size_t k = 0; k < 3; ++k) {
    const json& part = r["parts"][k];
    EXPECT_NEAR(part["p_adjusted"].get<double>(), holm_above[k], 1e-12);
    const std::string expected = holm_above[k] < 0.05 ? "reproduced" : holm_below[k] < 0.05 ? "not reproduced" : "inconclusive";
    EXPECT_EQ(part["verdict"], expected) << part["comparison"];
    any_below = any_below || expected == "not reproduced";
  }
  // SAC–PPO's 1.69 with 5 runs a side is shown below 3.6.
  EXPECT_EQ(r["parts"][0]["verdict"], "not reproduced");
  EXPECT_TRUE(any_below);
  EXPECT_EQ(r["verdict"], "not reproduced");
}

TEST_F(ReportStudy, ClaimsAreInTheMarkdownAndTheShortForm) {
  const std::string md = slurp(tmp_->path() / "out" / "report.md");
  EXPECT_NE(md.find("## The paper's claims"), std::string::npos);
  EXPECT_NE(md.find("| Claim (where) | measured this study | test, p this study | verdict this study | runs for 80 % "
                    "power this study |"),
            std::string::npos);
  const std::string short_form = slurp(tmp_->path() / "out" / "claims.md");
  EXPECT_NE(short_form.find("| Claim | this study |"), std::string::npos);
  EXPECT_NE(short_form.find("SAC: 82.2 ± 2.7 % success (5 seeds) | **inconclusive**: 76.0 ± 11.4 % success (5 runs); "
                            "difference -6.2, 90 % CI of the difference ["),
            std::string::npos)
      << short_form;
}

// report.md and report.json are rendered from the same tables: each
// Table 7 row of the markdown prints the JSON's mean ± sd, each claim's
// verdict and measurement is in both, and every figure the JSON lists has
// its section in the markdown.
TEST_F(ReportStudy, MarkdownAndJsonShowTheSameNumbers) {
  const std::string md = slurp(tmp_->path() / "out" / "report.md");
  const json& j = *report_;
  const auto table7 = md.find("## Table 7");
  ASSERT_NE(table7, std::string::npos);
  auto line_of = [&](const std::string& start) {  // the row of Table 7 that starts so
    const auto at = md.find("\n" + start, table7);
    return at == std::string::npos ? std::string() : md.substr(at + 1, md.find('\n', at + 1) - at - 1);
  };
  auto pm = [](const json& stat) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f ± %.1f", stat["mean"].get<double>(), stat["sd"].get<double>());
    return std::string(buf);
  };
  const std::map<std::string, std::string> labels = {{"sac", "SAC"}, {"ppo", "PPO"}, {"dqn", "DQN"}, {"astar", "A*+P"}};
  for (const auto& [key, label] : labels) {
    const json& m = j["table7"]["methods"][key];
    const std::string row = line_of("| " + label + " |");
    ASSERT_FALSE(row.empty()) << label;
    for (const char* field : {"success", "battery", "return"})
      EXPECT_NE(row.find(pm(m[field])), std::string::npos) << label << " " << field << ": " << row;
  }
  for (const auto& claim : j["claims"]["rows"]) {
    const json& r = claim["results"][0];
    EXPECT_NE(md.find("**" + r["verdict"].get<std::string>() + "**"), std::string::npos);
    const std::string measured = r["measured"].get<std::string>();
    EXPECT_NE(md.find(measured), std::string::npos) << claim["id"] << ": " << measured;
  }
  ASSERT_FALSE(j["figures"].empty());
  for (const auto& f : j["figures"])
    EXPECT_NE(md.find("](" + f["png"].get<std::string>() + ")"), std::string::npos) << f["name"];
}

// ------------------------------------------------------------ several presets in one study

// SAC at paper (40 %, 60 %) and at tuned (90 %, 100 %), A*+P (100 %), seeds 42 and 123.
void write_two_preset_study(const fs::path& root) {
  for (std::size_t i = 0; i < 2; ++i) {
    const std::uint64_t seed = kSeeds[i];
    RunFiles r;
    r.algo = "sac";
    r.seed = seed;
    r.preset = "paper";
    r.successes = i == 0 ? 4 : 6;
    write_run(root, "main/sac-paper_s" + std::to_string(seed), r);
    r.preset = "tuned";
    r.successes = i == 0 ? 9 : 10;
    r.battery = 15 + static_cast<double>(i);
    write_run(root, "main/sac-tuned_s" + std::to_string(seed), r);
    RunFiles a;
    a.algo = "astar";
    a.seed = seed;
    a.preset = "none";
    a.successes = 10;
    write_run(root, "main/astar_s" + std::to_string(seed), a);
  }
}

TEST(Report, SeveralPresetsAreSeveralMethodsLabelledByPreset) {
  TempDir tmp("presets");
  write_two_preset_study(tmp.path() / "root");
  // An id that names another preset than its config.json is not used.
  RunFiles odd;
  odd.algo = "sac";
  odd.preset = "paper";
  odd.seed = 456;
  write_run(tmp.path() / "root", "main/sac-tuned_s456", odd);
  const json j = report_on(tmp.path() / "root", tmp.path() / "out");
  const json& t7 = j["table7"]["methods"];
  EXPECT_DOUBLE_EQ(t7["sac-paper"]["success"]["mean"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(t7["sac-tuned"]["success"]["mean"].get<double>(), 95.0);
  EXPECT_DOUBLE_EQ(t7["astar"]["success"]["mean"].get<double>(), 100.0);
  EXPECT_FALSE(t7.contains("sac"));
  ASSERT_EQ(j["ignored"].size(), 1u);
  EXPECT_NE(j["ignored"][0]["reason"].get<std::string>().find("preset 'paper', the id says 'tuned'"),
            std::string::npos);
  const std::string md = slurp(tmp.path() / "out" / "report.md");
  EXPECT_NE(md.find("| SAC (paper) | DRL (off-policy) | 2 | 50.0 ± 14.1 (82.2 ± 2.7) |"), std::string::npos) << md;
  EXPECT_NE(md.find("SAC (tuned) vs A*+P"), std::string::npos);
  // The missing runs are those of the two-preset plan.
  const auto& missing = j["missing"];
  EXPECT_NE(std::find(missing.begin(), missing.end(), "main/ppo-tuned_s42"), missing.end());
  EXPECT_EQ(std::find(missing.begin(), missing.end(), "main/sac-tuned_s42"), missing.end());
  EXPECT_EQ(std::find(missing.begin(), missing.end(), "main/astar_s42"), missing.end());
  // One claims view per preset, A*+P in both.
  const json& views = j["claims"]["views"];
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[0]["label"], "at paper");
  EXPECT_EQ(views[1]["label"], "at tuned");
  const json& sac = claim_row(j, "abstract.sac.success")["results"];
  EXPECT_NE(sac[0]["measured"].get<std::string>().find("50.0 ± 14.1"), std::string::npos) << sac[0]["measured"];
  EXPECT_NE(sac[1]["measured"].get<std::string>().find("95.0 ± 7.1"), std::string::npos) << sac[1]["measured"];
  const json& astar = claim_row(j, "abstract.astar.success")["results"];
  EXPECT_EQ(astar[0]["measured"], astar[1]["measured"]);
}

TEST(Report, CompareSetsTheOtherStudysClaimsBesideAndRecordsItsRelativeRoot) {
  TempDir tmp("compare");
  write_study(tmp.path() / "one");
  write_two_preset_study(tmp.path() / "two");
  const json j = report_on(tmp.path() / "one", tmp.path() / "out", false, tmp.path() / "two");
  EXPECT_EQ(j["claims"]["compare"]["root"], "../two");
  const json& views = j["claims"]["views"];
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[0]["label"], "this study");
  EXPECT_EQ(views[2]["label"], "at tuned");
  const std::string md = slurp(tmp.path() / "out" / "report.md");
  EXPECT_NE(md.find("| verdict this study | runs for 80 % power this study | measured at paper |"), std::string::npos);
  EXPECT_NE(md.find("(../two, relative to this study's root)"), std::string::npos);
  // Only the claims table changes: the tables are this study's.
  const json alone = report_on(tmp.path() / "one", tmp.path() / "alone");
  EXPECT_EQ(j["table7"], alone["table7"]);
  ag::apps::ReportOptions o;
  o.root = tmp.path() / "one";
  o.out = tmp.path() / "self";
  o.compare = tmp.path() / "one";
  EXPECT_THROW(ag::apps::write_report(o), std::invalid_argument);
}

TEST(Report, NamesTheColumnsOfBothStudiesAndRecordsTheNames) {
  TempDir tmp("names");
  write_study(tmp.path() / "one");
  write_study(tmp.path() / "two");
  ag::apps::ReportOptions o;
  o.root = tmp.path() / "one";
  o.out = tmp.path() / "out";
  o.compare = tmp.path() / "two";
  o.name = "held-out seeds";
  o.compare_name = "study seeds, seen in selection";
  o.draw_figures = false;
  o.bootstrap_resamples = 2000;
  const auto r = ag::apps::write_report(o);
  const json j = json::parse(slurp(r.json));
  ASSERT_EQ(j["claims"]["views"].size(), 2u);
  EXPECT_EQ(j["claims"]["views"][0]["label"], "this study (held-out seeds)");
  EXPECT_EQ(j["claims"]["views"][1]["label"], "this study (study seeds, seen in selection)");
  EXPECT_EQ(j["claims"]["name"], "held-out seeds");
  EXPECT_EQ(j["claims"]["compare"]["name"], "study seeds, seen in selection");
  // Without names, equal labels get " (compared)".
  o.name.clear();
  o.compare_name.clear();
  o.out = tmp.path() / "plain";
  const json plain = json::parse(slurp(ag::apps::write_report(o).json));
  EXPECT_EQ(plain["claims"]["views"][1]["label"], "this study (compared)");
  // Refused before anything is written: a name that makes the columns clash,
  // a name with a newline, a compare name without --compare.
  auto refused = [&](ag::apps::ReportOptions bad, const std::string& fragment) {
    bad.out = tmp.path() / "refused";
    try {
      ag::apps::write_report(bad);
      ADD_FAILURE() << "not refused: " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(tmp.path() / "refused")) << fragment;
  };
  auto clash = o;
  clash.name = "x";
  clash.compare_name = "x";
  refused(clash, "give --compare-name another name");
  auto newline = o;
  newline.name = "two\nlines";
  refused(newline, "control character");
  auto alone = o;
  alone.compare.clear();
  alone.compare_name = "seen";
  refused(alone, "needs --compare");
}

// ------------------------------------------------------------ verdicts, one case of each

// A study whose runs are chosen to give each verdict its clearest case.
//   SAC main (100 episodes a run): 81 82 83 82 83 % (mean 82.2, sd 0.84)
//     against the paper's 82.2 ± 2.7: TOST within ±5 pp, reproduced;
//     evaluated under noise5_wind03 without retraining: 9 9 10 9 10 of 10
//     (mean 94) against "above 68.7": reproduced, one-sided;
//   SAC standard reward: battery 10 11 10 11 10 against the main runs'
//     20..24: "the energy-aware reward saves battery" is reversed;
//   SAC at 16 obstacles: 0 % on each of 3 seeds against the claimed 58.3:
//     every run equal, so exact sign-flip tests;
//   SAC at 4 obstacles: 95 % on each of 3 seeds against the 0 % at 16: two
//     constant samples, the exact permutation test.
void write_verdict_study(const fs::path& root) {
  const std::vector<int> sac = {81, 82, 83, 82, 83};
  for (std::size_t i = 0; i < kSeeds.size(); ++i) {
    RunFiles r;
    r.algo = "sac";
    r.seed = kSeeds[i];
    r.episodes = 100;
    r.successes = sac[i];
    r.battery = 20.0 + static_cast<double>(i);
    r.condition_successes["noise5_wind03"] = i == 2 || i == 4 ? 10 : 9;
    write_run(root, "main/sac_s" + std::to_string(kSeeds[i]), r);
    RunFiles standard = r;
    standard.condition_successes.clear();
    standard.battery = 10.0 + static_cast<double>(i % 2);
    write_run(root, "ablation/sac_standard_s" + std::to_string(kSeeds[i]), standard);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    RunFiles zero;
    zero.algo = "sac";
    zero.seed = kSeeds[i];
    zero.episodes = 40;
    zero.successes = 0;
    write_run(root, "density/sac_o16_s" + std::to_string(kSeeds[i]), zero);
    RunFiles four = zero;
    four.successes = 38;
    write_run(root, "density/sac_o4_s" + std::to_string(kSeeds[i]), four);
  }
}

class VerdictStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir("verdicts");
    write_verdict_study(tmp_->path() / "root");
    report_ = new json(report_on(tmp_->path() / "root", tmp_->path() / "out"));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete tmp_;
  }
  static TempDir* tmp_;
  static json* report_;
};
TempDir* VerdictStudy::tmp_ = nullptr;
json* VerdictStudy::report_ = nullptr;

TEST_F(VerdictStudy, AValueWithinItsMarginIsReproducedByEquivalence) {
  const json& r = claim_row(*report_, "abstract.sac.success")["results"][0];
  const auto tost = ag::stats::tost_welch_from_summary(82.2, std::sqrt(0.7), 5, 82.2, 2.7, 5, 5.0);
  EXPECT_TRUE(tost.equivalent);
  EXPECT_NEAR(r["equivalence"]["p_tost"].get<double>(), tost.p, 1e-12);
  EXPECT_LT(tost.upper, 5.0);
  EXPECT_GT(tost.lower, -5.0);
  EXPECT_EQ(r["verdict"], "reproduced");
  EXPECT_NE(r["reason"].get<std::string>().find("equivalent within ±5.0 pp"), std::string::npos) << r["reason"];
}

TEST_F(VerdictStudy, ADirectionSignificantTheOtherWayIsReversed) {
  // Full reward battery 20..24 against the standard reward's 10, 11, 10, 11, 10: the claim says full < standard.
  const json& r = claim_row(*report_, "table8.energy")["results"][0];
  ASSERT_EQ(r["parts"].size(), 1u);
  EXPECT_EQ(r["parts"][0]["test"], "Welch");
  EXPECT_LT(r["parts"][0]["p"].get<double>(), 0.05);
  EXPECT_EQ(r["verdict"], "reversed");
}

TEST_F(VerdictStudy, TwoConstantSamplesAreTestedExactlyNotByALimitOfT) {
  // SAC 95.0 on every seed at 4 obstacles against 0 on every seed at 16: a
  // t-test has no standard error (the old rule took the limit, p = 0); the
  // exact permutation test over the C(6, 3) = 20 splits gives p = 2/20, so
  // with 3 runs a side the drop is not shown.
  const json& r = claim_row(*report_, "density.trend")["results"][0];
  const json& sac = r["parts"][0];  // SAC at 4 > SAC at 16: 95 every seed against 0 every seed
  EXPECT_EQ(sac["test"], "exact permutation");
  EXPECT_DOUBLE_EQ(sac["p"].get<double>(), 0.1);
  EXPECT_EQ(sac["verdict"], "inconclusive");
  // Both constant: no spread for a t-based power; the exact test needs 4 runs
  // a side before its smallest p, 2 / C(8, 4) = 0.029, is below 0.05.
  EXPECT_EQ(sac["runs_for_power"]["runs"].get<std::size_t>(), 4u);
  const json& cross = claim_row(*report_, "density.sac_over_dqn")["results"][0];
  EXPECT_EQ(cross["verdict"], "untestable");  // DQN has no 16-obstacle run
}

TEST_F(VerdictStudy, AConstantSampleAgainstAValueUsesTheExactSignFlipTest) {
  // SAC at 16 obstacles: 0 on each of 3 seeds against the claimed 58.3. Of the
  // 2^3 sign patterns only the observed one is as far below: p = 2/8 two-sided.
  const json& r = claim_row(*report_, "density.sac16")["results"][0];
  EXPECT_DOUBLE_EQ(r["equivalence"]["p_difference"].get<double>(), 0.25);
  EXPECT_EQ(r["verdict"], "inconclusive");
  EXPECT_NE(r["test"].get<std::string>().find("exact sign-flip"), std::string::npos) << r["test"];
  // Six runs would let the exact test reach 2/64 < 0.05.
  EXPECT_EQ(r["runs_for_power"]["runs"].get<std::size_t>(), 6u);
}

TEST_F(VerdictStudy, AFloorIsShownExceededOneSided) {
  const json& r = claim_row(*report_, "abstract.robustness")["results"][0];
  // 90 90 100 90 100: mean 94, variance 30; t = 25.3 / sqrt(30 / 5) on 4 df.
  const double t = (94.0 - 68.7) / std::sqrt(30.0 / 5);
  EXPECT_NEAR(r["p"][0].get<double>(), ag::stats::upper_t_p(t, 4), 1e-12);
  EXPECT_EQ(r["verdict"], "reproduced");
}

TEST_F(VerdictStudy, TheTallyCountsEveryVerdict) {
  const json& tally = (*report_)["claims"]["tally"]["this study"];
  int total = 0;
  for (const char* v : {"reproduced", "not reproduced", "reversed", "inconclusive", "untestable"}) {
    ASSERT_TRUE(tally.contains(v)) << v;
    total += tally[v].get<int>();
  }
  EXPECT_EQ(total, static_cast<int>((*report_)["claims"]["rows"].size()));
  EXPECT_GE(tally["reproduced"].get<int>(), 1);
  EXPECT_GE(tally["reversed"].get<int>(), 1);
  EXPECT_GE(tally["inconclusive"].get<int>(), 1);
  EXPECT_GE(tally["untestable"].get<int>(), 1);
}

// ------------------------------------------------------------ the deployment claims (transfer runs)

// A transfer run: `quad` of 40 episodes successful on the quadrotor
// (eval.json), `pm` of 40 on the point mass (eval_point_mass.json).
void write_transfer_run(const fs::path& root, const std::string& id, std::uint64_t seed, int pm, int quad) {
  RunFiles r;
  r.algo = id.substr(id.find('/') + 1, 3);
  r.preset = "tuned";
  r.seed = seed;
  r.episodes = 40;
  r.successes = quad;
  write_run(root, id, r);
  write_text(root / id / "eval_point_mass.json", eval_json(pm, 40, 20, 0).dump(2));
}

// SAC's gaps 17.5 20.0 15.0 17.5 17.5 pp (mean 17.5, sd 1.768): the 90 % t
// interval 17.5 ± 2.1318 × 1.768 / √5 = [15.81, 19.19] lies inside 15–20, so
// the gap claim is reproduced. SAC with domain randomisation: gaps 0 2.5 0
// −2.5 0 (mean 0, sd 1.768), t = −8 / 0.7906 = −10.1 against the nearer end
// 8: not reproduced. The ordering: SAC 95 92.5 97.5 95 95 % on the point mass
// against DQN's 50 52.5 47.5 50 50, and on the quadrotor SAC 77.5 72.5 82.5
// 77.5 77.5 against DQN 40 42.5 37.5 40 40: the one ordered pair keeps its
// order (Welch, p < 1e-6 both), reproduced.
void write_transfer_study(const fs::path& root) {
  const std::vector<int> sac_pm = {38, 37, 39, 38, 38}, sac_quad = {31, 29, 33, 31, 31};
  const std::vector<int> dqn_pm = {20, 21, 19, 20, 20}, dqn_quad = {16, 17, 15, 16, 16};
  const std::vector<int> dr_pm = {38, 38, 38, 38, 38}, dr_quad = {38, 37, 38, 39, 38};
  for (std::size_t i = 0; i < 5; ++i) {
    const std::uint64_t seed = 3001 + i;
    write_transfer_run(root, "transfer/sac_s" + std::to_string(seed), seed, sac_pm[i], sac_quad[i]);
    write_transfer_run(root, "transfer/dqn_s" + std::to_string(seed), seed, dqn_pm[i], dqn_quad[i]);
    write_transfer_run(root, "transfer/sac_dr_s" + std::to_string(5001 + i), 5001 + i, dr_pm[i], dr_quad[i]);
  }
}

class TransferVerdicts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir("transfer_verdicts");
    write_transfer_study(tmp_->path() / "root");
    report_ = new json(report_on(tmp_->path() / "root", tmp_->path() / "out"));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete tmp_;
  }
  static TempDir* tmp_;
  static json* report_;
};
TempDir* TransferVerdicts::tmp_ = nullptr;
json* TransferVerdicts::report_ = nullptr;

TEST_F(TransferVerdicts, AStudyOfTransferRunsAloneIsTestedOnTheDeploymentClaimsOnly) {
  std::vector<std::string> ids;
  for (const auto& row : (*report_)["claims"]["rows"]) ids.push_back(row["id"]);
  EXPECT_EQ(ids, (std::vector<std::string>{"4.4.ordering", "4.5.gap", "4.5.gap_dr"}));
  EXPECT_EQ((*report_)["claims"]["views"][0]["label"], "at tuned");
  // Expected: the transfer plan of its seeds (the evaluated policies on
  // 3001-3005 with A*+P, SAC retrained on 5001-5005), so TD3, PPO and A*+P are missing.
  std::vector<std::string> missing = (*report_)["missing"];
  EXPECT_EQ(missing.size(), 15u);
  EXPECT_NE(std::find(missing.begin(), missing.end(), "transfer/astar_s3001"), missing.end());
  EXPECT_EQ(std::find(missing.begin(), missing.end(), "main/sac_s3001"), missing.end());
}

TEST_F(TransferVerdicts, AGapWhoseIntervalLiesInsideTheClaimedRangeIsReproduced) {
  const json& r = claim_row(*report_, "4.5.gap")["results"][0];
  const double se = std::sqrt(6.25 * 2 / 4) / std::sqrt(5.0);  // sd 1.768 over 5 runs
  const double t95 = 2.1318;                                    // t(0.95, 4 df), from the tables
  EXPECT_NEAR(r["equivalence"]["difference"].get<double>(), 0.0, 1e-9);  // 17.5 − the midpoint 17.5
  EXPECT_NEAR(r["equivalence"]["margin"].get<double>(), 2.5, 1e-12);
  EXPECT_NEAR(r["equivalence"]["ci90"][0].get<double>(), -t95 * se, 1e-3);
  EXPECT_NEAR(r["equivalence"]["ci90"][1].get<double>(), t95 * se, 1e-3);
  EXPECT_EQ(r["verdict"], "reproduced");
  EXPECT_NE(r["measured"].get<std::string>().find("17.5 ± 1.8 pp (5 runs); 90 % CI [15.8, 19.2]"), std::string::npos)
      << r["measured"];
}

TEST_F(TransferVerdicts, AGapSignificantlyOutsideTheClaimedRangeIsNotReproduced) {
  const json& r = claim_row(*report_, "4.5.gap_dr")["results"][0];
  const double se = std::sqrt(6.25 * 2 / 4) / std::sqrt(5.0);
  EXPECT_NEAR(r["equivalence"]["p_difference"].get<double>(), ag::stats::two_sided_t_p(-8.0 / se, 4), 1e-12);
  EXPECT_LT(r["equivalence"]["p_difference"].get<double>(), 0.05);
  EXPECT_EQ(r["verdict"], "not reproduced");
  EXPECT_NE(r["reason"].get<std::string>().find("below the claimed range by 8.0 pp"), std::string::npos) << r["reason"];
}

TEST_F(TransferVerdicts, AnOrderKeptOnTheQuadrotorIsReproducedPairByPair) {
  const json& r = claim_row(*report_, "4.4.ordering")["results"][0];
  ASSERT_EQ(r["parts"].size(), 1u);  // SAC and DQN, the only pair with runs
  EXPECT_EQ(r["parts"][0]["comparison"], "SAC on the quadrotor > DQN on the quadrotor");
  EXPECT_EQ(r["parts"][0]["test"], "Welch");
  EXPECT_NEAR(r["parts"][0]["p"].get<double>(),
              ag::stats::welch_t_test(std::vector<double>{77.5, 72.5, 82.5, 77.5, 77.5},
                                      std::vector<double>{40, 42.5, 37.5, 40, 40}).p,
              1e-12);
  EXPECT_EQ(r["verdict"], "reproduced");
  EXPECT_NE(r["test"].get<std::string>().find("ordered on the point mass"), std::string::npos) << r["test"];
}

TEST(TransferVerdictRules, NoPairOrderedOnThePointMassLeavesNoOrderToKeep) {
  TempDir tmp("transfer_unordered");
  // SAC and DQN alike on the point mass (95 92.5 97.5 95 95 against 95 97.5
  // 92.5 95 95): no order to keep, whatever the quadrotor does.
  const std::vector<int> sac = {38, 37, 39, 38, 38}, dqn = {38, 39, 37, 38, 38};
  for (std::size_t i = 0; i < 5; ++i) {
    write_transfer_run(tmp.path() / "root", "transfer/sac_s" + std::to_string(3001 + i), 3001 + i, sac[i], 10);
    write_transfer_run(tmp.path() / "root", "transfer/dqn_s" + std::to_string(3001 + i), 3001 + i, dqn[i], 30);
  }
  const json report = report_on(tmp.path() / "root", tmp.path() / "out");
  const json& r = claim_row(report, "4.4.ordering")["results"][0];
  EXPECT_EQ(r["verdict"], "untestable");
  EXPECT_NE(r["reason"].get<std::string>().find("no order to keep"), std::string::npos) << r["reason"];
  // No domain-randomised run: that claim is untestable too.
  EXPECT_EQ(claim_row(report, "4.5.gap_dr")["results"][0]["verdict"], "untestable");
}

TEST_F(ReportStudy, AStudyWithoutTransferRunsHasNoDeploymentClaims) {
  for (const auto& row : (*report_)["claims"]["rows"])
    EXPECT_EQ(row["id"].get<std::string>().rfind("4.", 0), std::string::npos) << row["id"];
  EXPECT_FALSE(report_->contains("transfer"));
}

// ------------------------------------------------------------ archives and committed studies

// What differs between a committed report directory and one redone from the
// same runs: report.md, report.json, claims.md and every figure's .dat and .gp
// (the set of them too). PNGs are not compared (they depend on gnuplot's build).
// True when a and b hold the same keys, strings, integers and booleans, and
// floating-point numbers within a few units in the last place.
bool same_json_up_to_last_bits(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number_float() || b.is_number_float()) {
    if (!a.is_number() || !b.is_number()) return false;
    const double x = a.get<double>(), y = b.get<double>();
    return x == y || std::abs(x - y) <= 1e-13 * std::max(std::abs(x), std::abs(y));
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      if (!b.contains(it.key()) || !same_json_up_to_last_bits(it.value(), b.at(it.key()))) return false;
    return true;
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!same_json_up_to_last_bits(a[i], b[i])) return false;
    return true;
  }
  return a == b;
}

std::vector<std::string> report_differences(const fs::path& committed, const fs::path& redone) {
  std::vector<std::string> diffs;
  for (const char* f : {"report.md", "report.json", "claims.md"}) {
    if (!fs::exists(committed / f)) {
      diffs.push_back(std::string(f) + ": not committed");
      continue;
    }
    if (slurp(committed / f) == slurp(redone / f)) continue;
#if defined(__clang__)
    // The committed reports are made by the GCC build, which redoes them byte
    // for byte. A clang build (the sanitizer build) rounds a few p-values
    // differently in their last bit; report.json writes every double in full,
    // so there it is compared number by number. report.md and claims.md, which
    // print those numbers rounded, still have to match byte for byte.
    if (std::string(f) == "report.json" &&
        same_json_up_to_last_bits(nlohmann::json::parse(slurp(committed / f)), nlohmann::json::parse(slurp(redone / f))))
      continue;
#endif
    diffs.push_back(std::string(f) + ": differs");
  }
  auto figure_files = [](const fs::path& dir) {
    std::set<std::string> names;
    if (fs::is_directory(dir))
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string ext = e.path().extension().string();
        if (ext == ".dat" || ext == ".gp") names.insert(e.path().filename().string());
      }
    return names;
  };
  const auto a = figure_files(committed / "figures"), b = figure_files(redone / "figures");
  for (const auto& n : a)
    if (!b.count(n))
      diffs.push_back("figures/" + n + ": committed but not redone");
    else if (slurp(committed / "figures" / n) != slurp(redone / "figures" / n))
      diffs.push_back("figures/" + n + ": differs");
  for (const auto& n : b)
    if (!a.count(n)) diffs.push_back("figures/" + n + ": redone but not committed");
  return diffs;
}

bool holds_runs(const fs::path& dir) {
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file() && it->path().filename() == "COMPLETE") return true;
  return false;
}

// Redoes the report of a committed study directory (runs and report in one
// directory, as `aerograd archive` + `aerograd report DEST --out DEST` make
// it) into `out`, with the options its report.json records.
void redo_report(const fs::path& study, const fs::path& out) {
  const json committed = json::parse(slurp(study / "report.json"));
  ag::apps::ReportOptions o;
  o.root = study;
  o.out = out;
  o.draw_figures = false;
  o.bootstrap_resamples = committed["table6"]["bootstrap"]["resamples"].get<std::size_t>();
  o.bootstrap_seed = committed["table6"]["bootstrap"]["seed"].get<std::uint64_t>();
  const json& compare = committed["claims"]["compare"];
  if (compare.is_object()) {
    o.compare = study / compare["root"].get<std::string>();
    o.compare_name = compare.value("name", std::string());
  }
  o.name = committed["claims"].value("name", std::string());
  ag::apps::write_report(o);
}

TEST(Archive, KeepsEachCompleteRunsRawDataAndNothingElse) {
  TempDir tmp("archive");
  write_study(tmp.path() / "root");
  const fs::path run = tmp.path() / "root" / "main" / "sac_s42";
  write_text(run / "episodes.csv", "episode,end_step\n0,10\n");
  write_text(run / "trajectories.csv", "episode,step,x,y,z\n0,0,1,2,3\n");
  write_text(run / "weights.safetensors", "weights");
  write_text(run / "checkpoint.agck", "checkpoint");
  write_text(run / "trajectories_noise5.csv", "episode,step,x,y,z\n");
  write_text(tmp.path() / "root" / "plan" / "main.sac_s42.json", "{}");
  write_text(tmp.path() / "root" / "jobs.txt", "aerograd run ...\n");
  RunFiles unfinished;
  unfinished.algo = "sac";
  unfinished.seed = 7;
  unfinished.complete = false;
  write_run(tmp.path() / "root", "main/sac_s7", unfinished);
  const auto r = ag::apps::archive_study(tmp.path() / "root", tmp.path() / "dest");
  EXPECT_EQ(r.runs.size(), 30u);  // 20 main, 5 ablation, 3 robustness, 2 density
  EXPECT_EQ(r.incomplete, std::vector<std::string>({"main/sac_s7"}));
  const fs::path a = tmp.path() / "dest" / "main" / "sac_s42";
  for (const char* f : {"config.json", "eval.json", "eval_noise5.json", "curve.csv", "episodes.csv", "trajectories.csv",
                        "COMPLETE"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    EXPECT_EQ(slurp(a / f), slurp(run / f)) << f;
  }
  for (const char* f : {"weights.safetensors", "checkpoint.agck", "trajectories_noise5.csv"})
    EXPECT_FALSE(fs::exists(a / f)) << f;
  EXPECT_FALSE(fs::exists(tmp.path() / "dest" / "plan"));
  EXPECT_FALSE(fs::exists(tmp.path() / "dest" / "jobs.txt"));
  EXPECT_FALSE(fs::exists(tmp.path() / "dest" / "main" / "sac_s7"));
  // Only the two directories remain: the root and the archive (no temporary left).
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(tmp.path())) entries += e.is_directory() ? 1 : 0;
  EXPECT_EQ(entries, 2u);
  // The archive reports exactly as the root it came from.
  report_on(tmp.path() / "root", tmp.path() / "from_root");
  report_on(tmp.path() / "dest", tmp.path() / "from_archive");
  json from_root = json::parse(slurp(tmp.path() / "from_root" / "report.json"));
  json from_archive = json::parse(slurp(tmp.path() / "from_archive" / "report.json"));
  EXPECT_EQ(from_root["incomplete"], json::array({"main/sac_s7"}));
  from_root.erase("incomplete");
  from_archive.erase("incomplete");
  EXPECT_EQ(from_root, from_archive);
}

TEST(Archive, RefusesADestinationThatIsNotEmptyOrInsideTheRootAndWritesNothing) {
  TempDir tmp("archive_refuse");
  write_study(tmp.path() / "root");
  write_text(tmp.path() / "dest" / "notes.txt", "mine\n");
  try {
    ag::apps::archive_study(tmp.path() / "root", tmp.path() / "dest");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find((tmp.path() / "dest").string() + "' exists and is not an empty directory"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(slurp(tmp.path() / "dest" / "notes.txt"), "mine\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path() / "dest"), fs::directory_iterator()), 1);
  EXPECT_THROW(ag::apps::archive_study(tmp.path() / "root", tmp.path() / "root" / "archive"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(tmp.path() / "root" / "archive"));
  EXPECT_THROW(ag::apps::archive_study(tmp.path() / "nothing", tmp.path() / "new"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(tmp.path() / "new"));
  // Trajectories of the main runs only, on request.
  const fs::path robust = tmp.path() / "root" / "robustness" / "sac_noise5_s42";
  write_text(robust / "trajectories.csv", "episode,step,x,y,z\n");
  write_text(tmp.path() / "root" / "main" / "sac_s42" / "trajectories.csv", "episode,step,x,y,z\n");
  ag::apps::archive_study(tmp.path() / "root", tmp.path() / "slim", true);
  EXPECT_TRUE(fs::exists(tmp.path() / "slim" / "main" / "sac_s42" / "trajectories.csv"));
  EXPECT_FALSE(fs::exists(tmp.path() / "slim" / "robustness" / "sac_noise5_s42" / "trajectories.csv"));
  EXPECT_TRUE(fs::exists(tmp.path() / "slim" / "robustness" / "sac_noise5_s42" / "eval.json"));
  // An empty destination is fine.
  fs::create_directories(tmp.path() / "empty");
  EXPECT_NO_THROW(ag::apps::archive_study(tmp.path() / "root", tmp.path() / "empty"));
  EXPECT_TRUE(fs::exists(tmp.path() / "empty" / "main" / "sac_s42" / "COMPLETE"));
  // Through the command line the refusal reaches main() (exit code 2).
  CLI::App app;
  ag::apps::register_archive(app);
  std::vector<std::string> args = {(tmp.path() / "dest").string(), (tmp.path() / "root").string(), "archive"};
  EXPECT_THROW(app.parse(args), std::invalid_argument);
}

TEST(Archive, AnArchivedStudyWithItsReportIsRedoneByteForByteAndATamperedFileIsFound) {
  TempDir tmp("archive_redo");
  write_study(tmp.path() / "root");
  write_two_preset_study(tmp.path() / "other");
  ag::apps::archive_study(tmp.path() / "root", tmp.path() / "results" / "study");
  ag::apps::archive_study(tmp.path() / "other", tmp.path() / "results" / "other");
  // As committed: the report written into the archive, compared with the other study.
  report_on(tmp.path() / "results" / "study", tmp.path() / "results" / "study", false,
            tmp.path() / "results" / "other");
  const fs::path study = tmp.path() / "results" / "study";
  ASSERT_TRUE(holds_runs(study));
  redo_report(study, tmp.path() / "redo");
  EXPECT_EQ(report_differences(study, tmp.path() / "redo"), std::vector<std::string>{});
  // Each kind of change is found.
  write_text(study / "figures" / "density_sac.dat", slurp(study / "figures" / "density_sac.dat") + "1 2 3 4\n");
  write_text(study / "figures" / "stale.gp", "plot x\n");
  write_text(study / "claims.md", slurp(study / "claims.md") + " ");
  const auto diffs = report_differences(study, tmp.path() / "redo");
  EXPECT_EQ(diffs, std::vector<std::string>({"claims.md: differs", "figures/density_sac.dat: differs",
                                             "figures/stale.gp: committed but not redone"}));
}

// Every committed study under results/ that holds its runs: the report redone
// from those runs into a temporary directory is byte for byte the committed
// one. results/paper-main, results/tuned-main and results/tuning/* carry only
// their reports (their runs were made elsewhere and are lost), so there is
// nothing to redo them from: they are skipped, and named as skipped.
TEST(CommittedResults, EveryStudyWithRunsReportsByteForByteAsCommitted) {
  const fs::path results = fs::path(AEROGRAD_SOURCE_DIR) / "results";
  ASSERT_TRUE(fs::is_directory(results)) << results;
  TempDir tmp("committed");
  std::vector<std::string> checked, skipped;
  std::vector<fs::path> studies;
  for (auto it = fs::recursive_directory_iterator(results); it != fs::recursive_directory_iterator(); ++it)
    if (it->is_directory() && fs::exists(it->path() / "report.json")) {
      studies.push_back(it->path());
      it.disable_recursion_pending();
    }
  std::sort(studies.begin(), studies.end());
  ASSERT_FALSE(studies.empty());
  for (const auto& study : studies) {
    const std::string name = study.lexically_relative(results).generic_string();
    if (!holds_runs(study)) {
      skipped.push_back(name);
      continue;
    }
    std::string flat = name;
    std::replace(flat.begin(), flat.end(), '/', '.');
    redo_report(study, tmp.path() / flat);
    EXPECT_EQ(report_differences(study, tmp.path() / flat), std::vector<std::string>{}) << name;
    checked.push_back(name);
  }
  // The transfer study (docs/quadrotor.md) is one of them: its report, the
  // deployment claims' verdicts among it, is the tool's too.
  if (fs::exists(results / "transfer" / "report.json"))
    EXPECT_NE(std::find(checked.begin(), checked.end(), "transfer"), checked.end());
  // So is the sample_efficiency study (the paper's future work), with its runs.
  if (fs::exists(results / "sample-efficiency" / "report.json"))
    EXPECT_NE(std::find(checked.begin(), checked.end(), "sample-efficiency"), checked.end());
  std::string list;
  for (const auto& s : skipped) list += " " + s;
  std::printf("checked %zu studies; skipped (no runs committed):%s\n", checked.size(), list.c_str());
  if (checked.empty()) GTEST_SKIP() << "no committed study holds its runs; skipped:" << list;
}

// The README quotes the held-out study's claims table: the table in the README
// is the committed claims.md's, row for row, so a regenerated report that changes
// a verdict fails here until the README says so too.
TEST(CommittedResults, TheReadmeClaimsTableIsTheHeldOutStudysClaimsMd) {
  const fs::path source = fs::path(AEROGRAD_SOURCE_DIR);
  auto table_of = [](const std::string& text) {
    std::vector<std::string> rows;
    std::istringstream in(text);
    std::string line;
    bool inside = false;
    while (std::getline(in, line)) {
      if (line.rfind("| Claim |", 0) == 0) inside = true;
      if (inside && line.rfind("|", 0) != 0) break;
      if (inside) rows.push_back(line);
    }
    return rows;
  };
  const auto committed = table_of(slurp(source / "results" / "tuned-heldout" / "claims.md"));
  const auto readme = table_of(slurp(source / "README.md"));
  ASSERT_GT(committed.size(), 2u) << "results/tuned-heldout/claims.md holds no claims table";
  EXPECT_EQ(readme, committed);
}

// The README's section on the paper's future work quotes the sample-efficiency
// study's claims table, row for row.
TEST(CommittedResults, TheReadmeFutureWorkTableIsTheSampleEfficiencyStudysClaimsMd) {
  const fs::path source = fs::path(AEROGRAD_SOURCE_DIR);
  if (!fs::exists(source / "results" / "sample-efficiency" / "claims.md")) GTEST_SKIP();
  auto table_after = [](const std::string& text, const std::string& marker) {
    std::vector<std::string> rows;
    std::istringstream in(text);
    std::string line;
    bool found = marker.empty(), inside = false;
    while (std::getline(in, line)) {
      if (!found) {
        found = line.rfind(marker, 0) == 0;
        continue;
      }
      if (line.rfind("| Claim |", 0) == 0) inside = true;
      if (inside && line.rfind("|", 0) != 0) break;
      if (inside) rows.push_back(line);
    }
    return rows;
  };
  const auto committed = table_after(slurp(source / "results" / "sample-efficiency" / "claims.md"), "");
  const auto readme = table_after(slurp(source / "README.md"), "### The paper's future work");
  ASSERT_GT(committed.size(), 2u) << "results/sample-efficiency/claims.md holds no claims table";
  EXPECT_EQ(readme, committed);
}

// docs/safety.md's held-out crash tables count results/tuned-heldout-paths/
// crashes.csv; the committed CSV is what the crash analysis makes of the
// committed evaluations next to it, crash for crash, and every one of the
// held-out study's crashes is in it.
// results/sample-efficiency answers the paper's future-work question as the
// docs say: SAC, REDQ and CrossQ on the same held-out seeds, none of them a
// selection seed (42, 123), every run at the group's budget, each run's raw
// files committed, and the claims table holding the six future-work claims.
TEST(CommittedResults, TheSampleEfficiencyStudyIsTheGroupOnHeldOutSeeds) {
  const fs::path study = fs::path(AEROGRAD_SOURCE_DIR) / "results" / "sample-efficiency";
  if (!fs::exists(study / "report.json")) GTEST_SKIP() << "no results/sample-efficiency";
  const nlohmann::json report = nlohmann::json::parse(slurp(study / "report.json"));
  const auto& group = report.at("sample_efficiency");
  const std::set<std::uint64_t> seeds = group.at("seeds").get<std::set<std::uint64_t>>();
  EXPECT_EQ(seeds, (std::set<std::uint64_t>{6001, 6002, 6003, 6004, 6005}));
  std::vector<std::string> methods;
  for (const auto& m : group.at("methods")) {
    methods.push_back(m.at("method").get<std::string>());
    EXPECT_EQ(m.at("runs").get<int>(), 5) << m.dump();
  }
  EXPECT_EQ(methods, (std::vector<std::string>{"sac", "redq", "crossq"}));
  for (const std::string algo : {"sac", "redq", "crossq"})
    for (const std::uint64_t seed : seeds) {
      const fs::path run = study / "sample_efficiency" / (algo + "_s" + std::to_string(seed));
      for (const char* file : {"config.json", "curve.csv", "episodes.csv", "eval.json", "COMPLETE"})
        EXPECT_TRUE(fs::exists(run / file)) << run / file;
      const nlohmann::json config = nlohmann::json::parse(slurp(run / "config.json"));
      EXPECT_EQ(config.at("steps").get<long>(), 50'000) << run;
      EXPECT_EQ(config.at("eval_every").get<long>(), 2'500) << run;
      EXPECT_EQ(config.at("preset").get<std::string>(), "tuned") << run;
      EXPECT_EQ(config.at("algo_config"), ag::apps::preset_config(algo, "tuned")) << run;
    }
  const std::string claims = slurp(study / "claims.md");
  for (const char* text : {"REDQ reaches 50 % success", "REDQ's learning curve lies above SAC's",
                           "REDQ ends the budget at SAC's final success", "CrossQ reaches 50 % success",
                           "CrossQ's learning curve lies above SAC's", "CrossQ ends the budget at SAC's final success"})
    EXPECT_NE(claims.find(text), std::string::npos) << text;
}

TEST(CommittedResults, TheHeldOutCrashesCsvIsTheAnalysisOfTheCommittedPaths) {
  const fs::path paths = fs::path(AEROGRAD_SOURCE_DIR) / "results" / "tuned-heldout-paths";
  namespace report = ag::apps::report;
  const report::CrashTable t = report::crash_table(report::load_study(paths));
  std::vector<std::string> csv;
  std::istringstream in(slurp(paths / "crashes.csv"));
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) csv.push_back(line);
  ASSERT_EQ(csv.size(), t.rows.size());
  int crashes = 0, recorded = 0;
  for (const auto& m : t.methods) {
    crashes += m.crashes;
    recorded += m.recorded;
  }
  EXPECT_EQ(recorded, crashes) << "every crash has its path";
  for (std::size_t i = 0; i < csv.size(); ++i) {
    const auto& r = t.rows[i];
    const std::string start = r.method_key + "," + r.run_id + "," + std::to_string(r.episode) + ",";
    const std::string category = "," + std::string(ag::apps::to_string(r.crash.category)) + ",";
    const std::string end = std::string(",") + (r.crash.tilted_in_time() ? "1" : "0");
    EXPECT_EQ(csv[i].rfind(start, 0), 0u) << csv[i];
    EXPECT_NE(csv[i].find(category), std::string::npos) << csv[i] << " is not " << category;
    EXPECT_TRUE(csv[i].size() >= end.size() && csv[i].compare(csv[i].size() - end.size(), end.size(), end) == 0)
        << csv[i] << " does not end " << end;
  }
  // The evaluations are the held-out runs' own, episode for episode.
  const fs::path heldout = fs::path(AEROGRAD_SOURCE_DIR) / "results" / "tuned-heldout" / "main";
  int compared = 0;
  for (const auto& e : fs::directory_iterator(paths / "main")) {
    const json again = json::parse(slurp(e.path() / "eval.json"));
    const json committed = json::parse(slurp(heldout / e.path().filename() / "eval.json"));
    EXPECT_EQ(again.at("episodes"), committed.at("episodes")) << e.path().filename();
    EXPECT_EQ(again.at("summary"), committed.at("summary")) << e.path().filename();
    ++compared;
  }
  EXPECT_EQ(compared, 40);
}

}  // namespace

namespace {

// The safety group's report on constructed runs: five runs that never fail
// and use 10-14 % battery against a planner at 30 % meet the goal (the
// exact one-sided tests: 1/32 for the sign-flip tests of five runs, 1/252
// for five against five); runs at 90 % success do not; A*+P is required.
TEST(SafetyReport, GoalVerdictsOnConstructedRuns) {
  TempDir tmp("safety");
  const fs::path root = tmp.path();
  for (int seed = 1; seed <= 5; ++seed) {
    write_run(root, "safety/astar_s" + std::to_string(seed), {.algo = "astar", .seed = std::uint64_t(seed),
                                                              .successes = 10, .battery = 30, .ret = 250});
    write_run(root, "safety/sac-tuned-lag_s" + std::to_string(seed),
              {.algo = "sac", .preset = "tuned-lag", .seed = std::uint64_t(seed), .successes = 10,
               .battery = 9.0 + seed, .ret = 260});
    write_run(root, "safety/ppo-tuned_s" + std::to_string(seed),
              {.algo = "ppo", .preset = "tuned", .seed = std::uint64_t(seed), .successes = 9, .battery = 12, .ret = 200});
  }
  write_run(root, "safety/not-a-run", {.algo = "sac"});
  const ag::apps::report::SafetyReport r = ag::apps::report::safety_report(root);
  ASSERT_EQ(r.variants.size(), 3u);
  EXPECT_EQ(r.variants[0].key, "sac-tuned-lag");
  EXPECT_EQ(r.variants[1].key, "ppo-tuned");
  EXPECT_EQ(r.variants[2].key, "astar");
  const auto& lag = r.variants[0];
  EXPECT_EQ(lag.label, "SAC-Lag (tuned-lag)");
  EXPECT_DOUBLE_EQ(lag.battery.mean, 12.0);
  EXPECT_TRUE(lag.success_floor.shown);
  EXPECT_EQ(lag.success_floor.test, "sign-flip");
  EXPECT_NEAR(lag.success_floor.p, 1.0 / 32, 1e-12);
  EXPECT_NEAR(lag.crash_ceiling.p, 1.0 / 32, 1e-12);
  EXPECT_NEAR(lag.battery_fraction.p, 1.0 / 252, 1e-12);
  EXPECT_TRUE(lag.goal_met);
  const auto& plain = r.variants[1];
  EXPECT_DOUBLE_EQ(plain.success.mean, 90.0);
  EXPECT_DOUBLE_EQ(plain.crash.mean, 10.0);
  EXPECT_FALSE(plain.success_floor.shown);
  EXPECT_FALSE(plain.crash_ceiling.shown);
  EXPECT_TRUE(plain.battery_fraction.shown);  // 12 against 15
  EXPECT_FALSE(plain.goal_met);
  EXPECT_NEAR(plain.success_diff.estimate, -10.0, 1e-12);
  ASSERT_EQ(r.ignored.size(), 1u);
  EXPECT_NE(r.ignored[0].find("safety/not-a-run"), std::string::npos);
  const std::string md = ag::apps::report::safety_markdown(r);
  EXPECT_NE(md.find("| SAC-Lag (tuned-lag) | **shown** (p 0.0312, sign-flip) | **shown** (p 0.0312, sign-flip) | "
                    "**shown** (p 0.0040, permutation) | **met** |"),
            std::string::npos)
      << md;
  for (int seed = 1; seed <= 5; ++seed) fs::remove_all(root / "safety" / ("astar_s" + std::to_string(seed)));
  EXPECT_THROW(ag::apps::report::safety_report(root), std::runtime_error);
}

// results/safety: the report redone from its committed runs is the committed
// safety.md, and the figure's data and script, byte for byte.
TEST(CommittedResults, TheSafetyReportIsTheToolsOnTheCommittedRuns) {
  const fs::path committed = fs::path(AEROGRAD_SOURCE_DIR) / "results" / "safety";
  ASSERT_TRUE(fs::exists(committed / "safety.md")) << committed;
  TempDir tmp("safety_committed");
  ag::apps::report::write_safety_report(committed, tmp.path(), /*draw_figures=*/false);
  EXPECT_EQ(slurp(tmp.path() / "safety.md"), slurp(committed / "safety.md"));
  int compared = 0;
  for (const auto& e : fs::directory_iterator(committed / "figures")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("safety_", 0) != 0 || e.path().extension() == ".png") continue;
    EXPECT_EQ(slurp(tmp.path() / "figures" / name), slurp(e.path())) << name;
    ++compared;
  }
  for (const auto& e : fs::directory_iterator(tmp.path() / "figures"))
    EXPECT_TRUE(fs::exists(committed / "figures" / e.path().filename())) << e.path().filename() << " not committed";
  EXPECT_GT(compared, 2);
}

}  // namespace
