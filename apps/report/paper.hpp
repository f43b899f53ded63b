#pragma once
// The paper, as data: its numbers, copied once from its Tables 5-10 and
// conclusions (the tables set each measured value beside them), and its
// claims, each a record naming where the paper says it, its words, the kind
// of test and the samples it compares (paper_claims(), in paper.cpp; the
// claims table, claims.hpp, tests them). The rules that turn a measurement
// into a verdict are in docs/report.md ("The claims table").
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace ag::apps::report {

// The paper's numbers (its Tables 5-10 and the conclusions), copied so
// that every table sets the measured value beside the claimed one.
namespace paper {

struct MeanSd {
  double mean, sd;
};

// Table 5: per-seed success % and battery %.
inline const std::map<std::string, std::map<std::uint64_t, std::pair<double, double>>> kTable5PerSeed = {
    {"sac", {{42, {84.2, 22.1}}, {123, {79.1, 26.4}}, {456, {85.8, 22.8}}, {789, {80.7, 25.7}}, {1011, {81.3, 23.9}}}},
    {"ppo", {{42, {73.8, 27.1}}, {123, {68.1, 31.8}}, {456, {75.2, 28.4}}, {789, {72.4, 30.2}}, {1011, {68.9, 28.5}}}},
    {"dqn", {{42, {60.1, 33.4}}, {123, {54.3, 39.1}}, {456, {60.8, 34.8}}, {789, {57.2, 37.2}}, {1011, {56.8, 35.9}}}},
};

// Tables 5 and 7: success %, battery %, return (mean ± sd over seeds).
struct MethodClaim {
  MeanSd success, battery, ret;
};
inline const std::map<std::string, MethodClaim> kTable7 = {
    {"sac", {{82.2, 2.7}, {24.2, 1.8}, {186.2, 8.8}}},
    {"ppo", {{71.7, 3.1}, {29.2, 1.8}, {153.8, 7.6}}},
    {"dqn", {{57.8, 2.6}, {36.1, 2.2}, {107.4, 7.9}}},
    {"astar", {{43.5, 5.2}, {48.9, 4.7}, {-12.3, 41.1}}},
};

// Table 6 (Student t, Bonferroni over 3 pairs at alpha 0.0167).
struct PairClaim {
  double delta, t, d;
  const char* p;
};
inline const std::map<std::pair<std::string, std::string>, PairClaim> kTable6 = {
    {{"sac", "ppo"}, {10.5, 5.734, 3.627, "< 0.001"}},
    {{"sac", "dqn"}, {24.4, 14.376, 9.092, "< 0.001"}},
    {{"ppo", "dqn"}, {13.9, 7.628, 4.824, "< 0.001"}},
};
inline constexpr double kAnovaF = 93.96;
inline constexpr int kPaperPairs = 3;

// Table 8: reward modes.
struct AblationClaim {
  MeanSd success, battery;
  double delta_success, delta_battery;
  const char* p;
};
inline const std::map<std::string, AblationClaim> kTable8 = {
    {"full", {{82.2, 2.7}, {24.2, 1.8}, 0.0, 0.0, "—"}},
    {"no_energy", {{79.1, 2.9}, {38.2, 1.6}, -3.1, 14.0, "< 0.05"}},
    {"no_bat_scale", {{76.9, 2.7}, {31.3, 1.6}, -5.3, 7.1, "< 0.01"}},
    {"standard", {{71.1, 3.0}, {42.7, 1.9}, -11.1, 18.5, "< 0.001"}},
};

// Table 9: SAC under each condition (3 seeds); battery without sd.
struct RobustnessClaim {
  MeanSd success;
  double battery, drop;
};
inline const std::map<std::string, RobustnessClaim> kTable9 = {
    {"clean", {{82.2, 2.7}, 24.2, 0.0}},         {"noise5", {{78.4, 3.2}, 25.9, -3.8}},
    {"noise10", {{72.5, 3.9}, 27.5, -9.5}},      {"wind05", {{74.1, 3.6}, 28.4, -8.1}},
    {"noise5_wind03", {{68.7, 4.3}, 30.2, -13.5}},
};

// Table 10: steps to 50% success, normalised AUC, speed-up vs DQN.
struct EfficiencyClaim {
  double steps, auc, relative;
};
inline const std::map<std::string, EfficiencyClaim> kTable10 = {
    {"sac", {72000, 0.742, 2.06}}, {"ppo", {118000, 0.618, 1.25}}, {"dqn", {148000, 0.481, 1.0}}};

// 4.5 and the conclusions: the estimated sim-to-real gap in pp of success,
// without and with domain randomisation.
struct GapRange {
  double low, high;
};
inline constexpr GapRange kGapWithoutRandomisation = {15.0, 20.0};
inline constexpr GapRange kGapWithRandomisation = {8.0, 12.0};

// Conclusions / Figure 5b: success % at 16 obstacles.
inline const std::map<std::string, std::map<int, double>> kDensity = {{"sac", {{16, 58.3}}}, {"dqn", {{16, 32.8}}}};

}  // namespace paper

// ---------------------------------------------------------------- the claims

enum class Metric { success, battery, steps_to_50, auc };
const char* to_string(Metric m);  // "success", "battery", "steps_to_50", "auc"

// Where a sample of per-run values comes from.
enum class Source {
  main,           // the main runs of the algorithm
  ablation,       // SAC under a reward mode (variant; "full" = the main SAC runs)
  retrained,      // SAC trained and evaluated under a condition (variant; "clean" = main SAC), robustness seeds
  not_retrained,  // the clean-trained main SAC runs evaluated under a condition (variant), robustness seeds
  density,        // the algorithm with `obstacles` obstacles (8 = the main runs), density seeds
  transfer,       // the transfer group's runs of the algorithm (variant: "" or "dr"), on `body`
  sample_efficiency,  // the sample_efficiency group's runs of the algorithm
};

struct Sample {
  Source source = Source::main;
  std::string algo;
  Metric metric = Metric::success;
  std::string variant;
  int obstacles = 8;
  // Source::transfer: "point_mass", "quadrotor", or "gap" (point mass − quadrotor,
  // per run, in pp of success; docs/quadrotor.md).
  std::string body;
};

// "a > b" (direction +1) or "a < b" (direction -1) is claimed.
struct Comparison {
  Sample a, b;
  int direction = +1;
};

// How a claim is tested (docs/statistics.md, "Verdicts"; margins.hpp holds the margins).
enum class ClaimKind {
  mean_sd,           // a claimed mean ± sd over n runs: equivalence (TOST) against the summary, within the margin
  single_value,      // a claimed single number: equivalence (TOST, one sample) within the margin
  at_least,          // "above a value": our mean significantly above it (one-sided, one sample)
  anova,             // one-way ANOVA over groups: p below a claimed bound?
  pairs_bonferroni,  // every pair significant in the claimed direction (Student, Bonferroni), as the paper tested
  min_effect,        // Cohen's d of every pair, in the claimed direction, shown above a bound (non-central t, Holm)
  directional,       // every comparison significant in the claimed direction (Welch, Holm over the claim's family)
  range,             // a claimed interval [low, high] of a value: the 90 % interval of ours inside it (TOST against both ends)
  ordering,          // the order of `groups` on one body kept on another: every pair ordered on the first
                     // (Welch, Holm) significant the same way on the second (`body`)
  equivalent,        // two run samples (comparisons[0].a, .b) equal within a margin: two-sample TOST (Welch)
                     // with margins::kSampleEfficiencyMargins
};

struct Claim {
  std::string id;      // short stable name, e.g. "abstract.sac.success"
  std::string source;  // where the paper says it: "abstract", "Table 8", ...
  std::string text;    // what the paper claims, in its words or close to them
  ClaimKind kind = ClaimKind::mean_sd;
  Sample sample;                        // mean_sd, single_value, at_least
  double mean = 0, sd = 0, n = 0;       // mean_sd (n runs); single_value and at_least use mean
  std::vector<Sample> groups;           // anova
  double bound = 0;                     // anova: p below it; min_effect: d at least it
  double low = 0, high = 0;             // range: the claimed interval
  std::string body;                     // ordering: the body the order must be kept on
  std::vector<Comparison> comparisons;  // pairs_bonferroni, min_effect, directional
};

// Every claim of the paper the report tests, in the order of the claims table.
const std::vector<Claim>& paper_claims();
// The paper's deployment claims (4.4, 4.5), tested on a study's transfer
// group (docs/quadrotor.md): the claims table holds them when a study of it
// has transfer runs, and holds only them when no study of it has other runs.
const std::vector<Claim>& deployment_claims();
// The paper's future work (limitations 1: "TD3/REDQ under energy-aware
// reward") asked of the sample_efficiency group: REDQ and CrossQ against SAC
// at one budget, each with its own paper's claim (fewer samples for SAC's
// performance). The claims table holds them when a study has
// sample_efficiency runs, and only them when it has no other runs.
const std::vector<Claim>& future_work_claims();

}  // namespace ag::apps::report
