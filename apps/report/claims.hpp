#pragma once
// The claims table: each claim of the paper (its abstract's numbers and each
// table's headline), what a study measured, the test, its p-value and a
// verdict in words. The claims are data (paper_claims()); the rules that turn
// a measurement into a verdict are in docs/report.md ("The claims table").
#include "report/load.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace ag::apps::report {

enum class Metric { success, battery, steps_to_50, auc };

// Where a sample of per-run values comes from.
enum class Source {
  main,           // the main runs of the algorithm
  ablation,       // SAC under a reward mode (variant; "full" = the main SAC runs)
  retrained,      // SAC trained and evaluated under a condition (variant; "clean" = main SAC), robustness seeds
  not_retrained,  // the clean-trained main SAC runs evaluated under a condition (variant), robustness seeds
  density,        // the algorithm with `obstacles` obstacles (8 = the main runs), density seeds
};

struct Sample {
  Source source = Source::main;
  std::string algo;
  Metric metric = Metric::success;
  std::string variant;
  int obstacles = 8;
};

// "a > b" (direction +1) or "a < b" (direction -1) is claimed.
struct Comparison {
  Sample a, b;
  int direction = +1;
};

enum class ClaimKind {
  mean_sd,           // a claimed mean ± sd over n runs against our runs: Welch from summary statistics
  in_ci,             // a claimed single number: inside our 95% t interval of the mean?
  anova,             // one-way ANOVA over groups: p below a claimed bound?
  pairs_bonferroni,  // every pair significant in the claimed direction (Student, Bonferroni), as the paper tested
  min_effect,        // Cohen's d of every pair, in the claimed direction, at least a bound (no test)
  directional,       // every comparison significant in the claimed direction (Welch, Holm over the claim's family)
};

struct Claim {
  std::string id;      // short stable name, e.g. "abstract.sac.success"
  std::string source;  // where the paper says it: "abstract", "Table 8", ...
  std::string text;    // what the paper claims, in its words or close to them
  ClaimKind kind = ClaimKind::mean_sd;
  Sample sample;                        // mean_sd, in_ci
  double mean = 0, sd = 0, n = 0;       // mean_sd (n runs); in_ci uses mean
  std::vector<Sample> groups;           // anova
  double bound = 0;                     // anova: p below it; min_effect: d at least it
  std::vector<Comparison> comparisons;  // pairs_bonferroni, min_effect, directional
};

const std::vector<Claim>& paper_claims();

// One column group of the claims table: the runs of a study at one preset
// (A*+P, which has none, belongs to every view).
struct ClaimView {
  const Study* study = nullptr;
  std::string preset;  // "" for a study whose runs name no preset
  std::string label;   // "at paper", "at tuned", "this study"
};

// The views of a study, one per preset; `suffix` is appended to each label.
std::vector<ClaimView> claim_views(const Study& study, const std::string& suffix = "");

struct ClaimsOutput {
  std::string markdown;        // the full table (a section of report.md)
  std::string short_markdown;  // one cell per view: measured value and verdict (claims.md)
  nlohmann::json json;         // report.json's "claims"
};

ClaimsOutput claims_table(const std::vector<ClaimView>& views);

}  // namespace ag::apps::report
