#pragma once
// Every number of the report, computed once: one typed struct per table
// (and per figure that plots what no table holds), filled from the loaded
// study by analyse(). The renderers (render.hpp) read these structs and
// nothing else, so report.md, report.json and the figures cannot disagree.
// The paper's values a table sets beside its own ride along in the rows
// (std::optional where the paper has none).
#include "crash_taxonomy.hpp"
#include "experiments.hpp"
#include "report/transfer.hpp"
#include "report/claims.hpp"
#include "report/load.hpp"
#include "report/paper.hpp"

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace ag::apps::report {

// Mean, sample sd and the 95% t interval of the mean over runs (NaN where
// undefined: no run; sd and interval need two).
struct Stat {
  std::size_t n = 0;
  double mean = kNaN, sd = kNaN, lower = kNaN, upper = kNaN;
};
Stat describe(const std::vector<double>& v);

// The head of the report: what was found, and what the study plan of
// experiments.hpp expected for the seeds seen.
struct Overview {
  std::size_t complete = 0;
  std::map<std::string, int> per_group;  // group name -> complete runs, in name order
  std::set<std::uint64_t> plan_seeds;
  std::vector<RunId> missing;            // planned and not found, in id order
  std::vector<std::string> incomplete;
  std::vector<Ignored> ignored;
};

struct ClaimsSection {
  ClaimsTable table;
  std::optional<std::string> compare_root;  // --compare's root, relative to this study's root
  std::string name, compare_name;           // --name, --compare-name ("" if not given)
};

// Table 5: per seed, success and battery of each method's main run.
struct PerSeedColumn {
  Method method;
  std::map<std::uint64_t, Score> runs;  // the main runs, by seed
  Stat success, crash, out_of_bounds, battery;
  std::map<std::uint64_t, std::pair<double, double>> paper_per_seed;  // Table 5: (success, battery) by seed
  std::optional<paper::MeanSd> paper_success, paper_battery;          // its mean ± sd (Table 7's)
};
struct PerSeedTable {
  std::set<std::uint64_t> seeds;     // of the main runs
  std::vector<std::uint64_t> rows;   // the seeds shown: ours and the paper's
  std::vector<PerSeedColumn> columns;
};

// Table 6: the pairwise tests, the ANOVAs and rliable's interval estimates.
struct MethodSample {
  Method method;
  std::vector<double> values;  // per-run success
};
struct PairTest {
  Method first, second;
  double delta = kNaN, t = kNaN, df = kNaN, p = kNaN, welch_t = kNaN, welch_df = kNaN, welch_p = kNaN, d = kNaN;
  double p_bonferroni = kNaN, p_holm = kNaN;
  double exact_p = kNaN;  // the exact permutation test's two-sided p (every split of the runs)
  std::string effect, undefined;  // undefined: why the test is (else "")
  std::optional<paper::PairClaim> paper;
};
struct Anova {
  std::string title;                // "the paper's methods at tuned", "all compared methods"
  bool paper_methods = false;       // the paper's F is set beside it
  std::vector<std::string> labels;  // the groups it used
  enum class State { computed, too_few_groups, undefined } state = State::too_few_groups;
  std::string undefined;  // State::undefined: why
  double f = kNaN, df_between = kNaN, df_within = kNaN, p = kNaN;
};
struct Interval {
  double point = kNaN, lower = kNaN, upper = kNaN;
};
struct IqmRow {
  Method method;
  std::size_t runs = 0;
  Interval iqm;
  std::vector<std::optional<Interval>> improvement;  // P(SAC column > method), one per column
};
// With n runs against n in every group an exact rank test has a floor: 2 / C(2n, n).
struct RankFloor {
  std::size_t n = 0;
  double splits = 0;  // C(2n, n)
};
struct StatisticsTable {
  std::vector<MethodSample> groups;  // methods with two or more main runs
  std::vector<std::string> too_few;  // labels of the methods with a single run
  std::vector<PairTest> pairs;
  std::size_t corrected = 0;         // the pairs with a defined test: Bonferroni's and Holm's family
  std::optional<RankFloor> rank_floor;
  // The paper's three methods: one ANOVA, or one per preset of the study.
  std::vector<std::pair<std::string, Anova>> anova_paper;  // (preset, its ANOVA); one entry, preset "", when not by preset
  bool anova_by_preset = false;
  Anova anova_all;
  std::vector<Method> sac_columns;  // the SAC methods of P(SAC > method)
  std::vector<IqmRow> iqm;
  std::size_t resamples = 0;
  std::uint64_t seed = 0;
};

// Table 7: every method's main runs.
struct MainRow {
  Method method;
  std::string type;  // "DRL (off-policy)", ...
  std::size_t runs = 0;
  Stat success, crash, out_of_bounds, battery, ret;
  std::optional<paper::MethodClaim> paper;
};
struct MainTable {
  std::vector<MainRow> rows;
};

// Table 8: SAC under each reward mode, one block per SAC method.
struct AblationRow {
  std::string mode;  // full (= the main SAC runs) | no_energy | no_bat_scale | standard
  std::size_t runs = 0;
  Stat success, crash, out_of_bounds, battery;
  double delta_success = kNaN, delta_battery = kNaN, p_success = kNaN, p_battery = kNaN;  // against full (Welch)
  paper::AblationClaim paper;
};
struct AblationBlock {
  Method sac;
  std::vector<AblationRow> rows;
};
struct AblationTable {
  std::vector<AblationBlock> blocks;
};

// Table 9: SAC under each condition, retrained and not, one block per SAC method.
struct RobustnessRow {
  Condition condition;  // clean first
  Stat retrained_success, retrained_crash, retrained_out_of_bounds, retrained_battery;
  Stat not_retrained_success, not_retrained_crash, not_retrained_out_of_bounds, not_retrained_battery;
  double retrained_drop = kNaN, not_retrained_drop = kNaN;
  paper::RobustnessClaim paper;
};
struct RobustnessBlock {
  Method sac;
  std::set<std::uint64_t> seeds;
  std::vector<RobustnessRow> rows;
};
struct RobustnessTable {
  std::vector<RobustnessBlock> blocks;
};

// Table 10: steps to 50% success and the normalised AUC of the main learning curves.
struct EfficiencyRun {
  std::optional<double> steps_to_50, auc;
};
struct EfficiencyRow {
  Method method;
  std::size_t runs = 0, reached = 0;  // runs with a curve; of them, those reaching 50%
  Stat steps, auc;
  std::map<std::string, EfficiencyRun> per_run;  // by run id
  double relative = kNaN;                        // DQN's mean steps / this method's
  double last_step = 0;                          // the longest curve's last step (the figure's scale)
  std::optional<paper::EfficiencyClaim> paper;
};
struct SampleEfficiencyTable {
  std::vector<EfficiencyRow> rows;
};

// Figure 5b: success against the number of obstacles.
struct DensityColumn {
  Method method;
  std::map<int, Stat> success, crash, out_of_bounds;  // by obstacle count
  std::map<int, double> paper;
};
struct DensityTable {
  std::set<std::uint64_t> seeds;
  std::vector<int> levels;
  std::vector<DensityColumn> columns;
};

// The figures' own data: the learning curves, the runs of the trade-off
// plot and the sample trajectories.
struct CurveBand {
  double step = 0, mean = 0, sd = 0;
  std::size_t runs = 0;
  double low = 0, high = 0;  // mean -/+ sd clipped to [0, 100]
};
struct RunCurve {
  std::string id;
  std::uint64_t seed = 0;
  std::vector<double> steps, success, battery;  // success in %
};
struct LearningCurves {
  Method method;
  std::vector<CurveBand> success, battery;  // over runs, at every step a run has a finite value
  std::vector<RunCurve> runs;
};
struct TradeoffRun {
  double battery = kNaN, success = kNaN, crash = kNaN;
  std::uint64_t seed = 0;
};
struct TradeoffMethod {
  Method method;
  std::vector<TradeoffRun> runs;
  Stat battery, success, crash;
};
struct PaperPoint {
  std::string label;
  paper::MeanSd battery, success;
};
struct SampleEpisode {
  std::string method_label, run_id;
  RecordedEpisode episode;
};
struct FigureData {
  std::vector<LearningCurves> learning;
  std::vector<TradeoffMethod> tradeoff;
  std::vector<PaperPoint> tradeoff_paper;
  std::optional<SampleEpisode> success, failure;  // the sample trajectories
};

// Why they crash (docs/safety.md): every evaluation episode of a learned
// method's main runs that ended by a crash or out of bounds and whose path
// was recorded (trajectories.csv), analysed by analyse_crash.
struct CrashRow {
  std::string method_key, run_id;
  int episode = 0;
  CrashAnalysis crash;
};
struct CrashMethod {
  Method method;
  int episodes = 0;  // evaluation episodes of its main runs
  int crashes = 0;   // of them, ended by a crash or out of bounds
  int recorded = 0;  // of those, with a recorded path (the rows)
  std::map<CrashCategory, int> categories;
  double median_speed = kNaN;  // m/s at contact, over the recorded ones
};
struct CrashTable {
  std::vector<CrashMethod> methods;  // the learned methods with main runs
  std::vector<CrashRow> rows;        // in method, run id, episode order
  bool any() const {
    for (const auto& m : methods)
      if (m.crashes > 0) return true;
    return false;
  }
};

// The runs list at the end.
struct RunRow {
  std::string id, group, algo, preset, method;
  std::uint64_t seed = 0;
  Score eval;
  std::map<std::string, Score> conditions;
  std::size_t curve_points = 0;
};

// The sample_efficiency group (the paper's future work): per method, how
// fast its curve rises and where its runs end.
struct FutureWorkRow {
  Method method;
  std::size_t runs = 0, reached_50 = 0, reached_80 = 0;  // runs with a curve; of them, those reaching 50 % / 80 %
  Stat steps_50, steps_80, auc;                          // over the runs that reached it / with a curve
  Stat success, crash, battery;                          // the final evaluations
  double last_step = 0;
};
struct FutureWorkTable {
  std::set<std::uint64_t> seeds;
  std::vector<FutureWorkRow> rows;
  std::vector<LearningCurves> curves;  // the figure's
};

struct Analysis {
  Overview overview;
  ClaimsSection claims;
  PerSeedTable per_seed;          // Table 5
  StatisticsTable statistics;     // Table 6
  MainTable main;                 // Table 7
  AblationTable ablation;         // Table 8
  RobustnessTable robustness;     // Table 9
  SampleEfficiencyTable efficiency;  // Table 10
  DensityTable density;           // Figure 5b
  CrashTable crashes;             // why they crash
  FigureData figures;
  std::vector<RunRow> runs;
  std::optional<TransferTable> transfer;  // the transfer group (transfer.hpp), when the study has one
  std::optional<FutureWorkTable> future_work;  // the sample_efficiency group, when the study has one
};

struct AnalysisOptions {
  std::size_t bootstrap_resamples = 50000;
  std::uint64_t bootstrap_seed = 2026;
};

// The crash table alone (aerograd crashes): the same as analyse()'s.
CrashTable crash_table(const Study& study);

// Throws std::runtime_error for a sample run whose recorded trajectories are
// malformed (naming the file).
Analysis analyse(const Study& study, ClaimsSection claims, const AnalysisOptions& options);

}  // namespace ag::apps::report
