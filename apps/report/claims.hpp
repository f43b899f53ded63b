#pragma once
// The claims table: each claim of the paper (paper_claims(), paper.hpp)
// tested against what a study measured, per view of the study: the
// measurement, the test, its p-value and a verdict in words. This fills one
// typed struct (ClaimsTable); the markdown and the JSON render it
// (render.hpp). The rules are in docs/report.md ("The claims table").
#include "report/load.hpp"
#include "report/paper.hpp"

#include <array>
#include <string>
#include <vector>

namespace ag::apps::report {

// One column group of the claims table: the runs of a study at one preset
// (A*+P, which has none, belongs to every view).
struct ClaimView {
  const Study* study = nullptr;
  std::string preset;  // "" for a study whose runs name no preset
  std::string label;   // "at paper", "at tuned", "this study"
};

// The views of a study, one per preset; `suffix` is appended to each label.
std::vector<ClaimView> claim_views(const Study& study, const std::string& suffix = "");

enum class Verdict { reproduced, not_reproduced, reversed, untestable };
inline constexpr std::array<Verdict, 4> kVerdicts = {Verdict::reproduced, Verdict::not_reproduced, Verdict::reversed,
                                                     Verdict::untestable};
const char* to_string(Verdict v);

// One comparison of a claim of several (a family): NaN where it has no value.
struct ClaimPart {
  std::string comparison;  // "SAC > PPO"
  double first = kNaN, second = kNaN;  // the two means
  std::size_t first_runs = 0, second_runs = 0;
  double p = kNaN, p_adjusted = kNaN, cohens_d = kNaN;
  Verdict verdict = Verdict::untestable;
  std::string reason;  // why untestable, or ""
};

// A claim against one view. `measured` and `test` are the cells' words,
// the same in the markdown and the JSON.
struct ClaimResult {
  Verdict verdict = Verdict::untestable;
  std::string reason, measured, test;
  std::vector<double> p, p_adjusted;
  std::vector<ClaimPart> parts;
};

struct ClaimRow {
  const Claim* claim = nullptr;
  std::vector<ClaimResult> results;  // one per view
};

struct ClaimsTable {
  std::vector<ClaimView> views;
  std::vector<ClaimRow> rows;  // paper_claims()'s order
  // How many claims each view gives each verdict: tally[view][Verdict].
  std::vector<std::array<int, 4>> tally;
};

ClaimsTable claims_table(const std::vector<ClaimView>& views);

}  // namespace ag::apps::report
