// The study report on synthetic run directories whose per-episode outcomes
// are chosen here, so every expected table value is worked out by hand.
#include "commands.hpp"
#include "report.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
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
    eps.push_back({{"success", i < successes}, {"battery_used", battery}, {"return", ret}, {"crash", i >= successes}});
  return {{"episodes", eps}, {"layouts", json::array()}};
}

struct RunFiles {
  std::string algo;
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
  write_text(dir / "config.json", json({{"algo", r.algo}, {"seed", r.seed}}).dump(2));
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

json report_on(const fs::path& root, const fs::path& out, bool figures = false) {
  ag::apps::ReportOptions o;
  o.root = root;
  o.out = out;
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
  EXPECT_DOUBLE_EQ(d["algos"]["sac"]["16"]["mean"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(d["algos"]["sac"]["8"]["mean"].get<double>(), 75.0);  // main SAC on 42, 123: 80, 70
  EXPECT_EQ(d["algos"]["dqn"]["12"]["n"].get<int>(), 0);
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
  for (const char* name : {"learning_success", "learning_battery", "ablation", "trajectories", "robustness",
                           "sample_efficiency", "density"}) {
    const std::string png = slurp(figs / (std::string(name) + ".png"));
    ASSERT_GE(png.size(), 8u) << name;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
    EXPECT_TRUE(fs::exists(figs / (std::string(name) + ".gp"))) << name;
  }
  // The obstacle circles carry the layout's radius.
  EXPECT_NE(slurp(figs / "trajectory_success_obstacles.dat").find("1 1 0.6"), std::string::npos);
  EXPECT_NE(slurp(tmp.path() / "report" / "report.md").find("![trajectories](figures/trajectories.png)"),
            std::string::npos);
}

}  // namespace
