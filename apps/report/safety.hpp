#pragma once
// The safety group's report (`aerograd safety-report ROOT`; docs/safety.md):
// each variant of experiments.hpp's safety group (SAC and PPO at tuned and
// tuned-lag, each with and without the shield) against A*+P on the same
// seeds: per run success, crashes (collisions and out of bounds: the
// evaluation's cost per episode), battery, return, and for a trained run the
// cost per training episode over its last 50,000 steps and its final
// multiplier; per variant the goal's one-sided tests (margins.hpp:
// kSafety*) and the comparison with the planner; the trade-off figure with
// crashes. The unit of replication is the run, as in the study report.
#include "report/analysis.hpp"
#include "report/render.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace ag::apps::report {

struct SafetyRun {
  std::string id;
  std::uint64_t seed = 0;
  double success = kNaN, crash = kNaN, battery = kNaN, ret = kNaN;  // %, % (collision + out of bounds), %, return
  double training_cost = kNaN;  // mean cost per training episode ending in the last 50,000 steps; NaN: not trained here
  double lambda = kNaN;         // the multiplier at the end of training; NaN: unconstrained, or not trained here
};

// A one-sided test of the goal, or a comparison with A*+P.
struct SafetyTest {
  double estimate = kNaN;  // the variant's mean minus what it is tested against
  double p = kNaN;         // one-sided (goal) or two-sided (comparison); NaN: untestable
  std::string test;        // "t", "Welch", "sign-flip", "permutation", "TOST", or "" when untestable
  bool shown = false;      // p < kAlpha
};

struct SafetyVariantResult {
  std::string key;    // the run id's name without the seed: "sac-tuned-lag_shield", "astar"
  std::string label;  // "SAC-Lag (tuned-lag) + shield"
  std::size_t colour = 0;  // its place in the group's order of variants: the figure's colour
  std::vector<SafetyRun> runs;  // by seed
  Stat success, crash, battery, ret, training_cost, lambda;
  // The goal (learned variants only): success > floor, crash < ceiling,
  // battery < fraction x A*+P's; met when all three are shown.
  SafetyTest success_floor, crash_ceiling, battery_fraction;
  bool goal_met = false;
  // Against A*+P: success within the success margin (TOST), and Welch's
  // two-sided differences (variant - planner) of success, crash and battery.
  SafetyTest success_equivalent, success_diff, crash_diff, battery_diff;
};

struct SafetyReport {
  std::vector<SafetyVariantResult> variants;  // the learned variants in the group's order, A*+P last
  std::vector<std::string> ignored;           // run directories under ROOT/safety that are not runs of the group
};

// Reads every complete run of ROOT/safety/ (load.hpp's rules). Throws
// std::runtime_error when there is none, or no A*+P run to compare with.
SafetyReport safety_report(const std::filesystem::path& root);

// The report's markdown, and its trade-off figure (battery against success
// and against crashes, one point per run and the variant's mean ± sd).
std::string safety_markdown(const SafetyReport& r);
Figure safety_tradeoff_figure(const SafetyReport& r);

// Writes OUT/safety.md and OUT/figures/safety_tradeoff.{gp,dat...}(.png when
// gnuplot draws it); OUT's other files are kept. Returns the markdown's path.
std::filesystem::path write_safety_report(const std::filesystem::path& root, const std::filesystem::path& out,
                                          bool draw_figures);

}  // namespace ag::apps::report
