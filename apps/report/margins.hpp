#pragma once
// The equivalence margins of the claims table: how far a measured value may lie
// from a value the paper claims and still reproduce it (TOST, docs/statistics.md,
// "Equivalence margins"). One margin per kind of measurement, declared once, in
// this file, and committed before the held-out study (results/tuned-heldout) was
// run, so that no margin was chosen after seeing what it decides. Changing a
// margin changes every verdict it enters: it needs a new held-out study.
#include "report/paper.hpp"

namespace ag::apps::report::margins {

// The level of every test of the claims table: each one-sided test of TOST
// (so the 90 % interval of the difference), each test of a difference or a
// direction (after Holm over a claim's comparisons).
inline constexpr double kAlpha = 0.05;
// The power the "seeds needed" column is computed for.
inline constexpr double kPower = 0.80;

struct Margin {
  Metric metric;
  double value;    // absolute (in the metric's unit), or a fraction of the claimed value
  bool relative;   // true: value × the claimed value
  const char* unit;
};

// The rule behind each: half the smallest gap the paper claims between two
// methods on the same measure (Tables 7 and 10), rounded down, so that the
// equivalence regions of two claimed methods never overlap and one measurement
// can never reproduce two different claims.
inline constexpr Margin kMargins[] = {
    // Table 7 success: 82.2, 71.7, 57.8, 43.5; smallest gap SAC–PPO 10.5 pp.
    {Metric::success, 5.0, false, "pp"},
    // Table 7 battery: 24.2, 29.2, 36.1, 48.9; smallest gap SAC–PPO 5.0 pp.
    {Metric::battery, 2.5, false, "pp"},
    // Table 10 steps to 50 %: 72k, 118k, 148k; the regions ±r of 118k and 148k
    // are disjoint for r < 30/266 = 0.113.
    {Metric::steps_to_50, 0.10, true, "of the claimed value"},
    // Table 10 AUC: 0.742, 0.618, 0.481; smallest gap SAC–PPO 0.124.
    {Metric::auc, 0.06, false, ""},
};

// The safety group's claims (issue: a learned policy that Pareto-dominates
// the map-based planner; docs/safety.md), committed before the safety
// group's held-out runs (seeds 5001-5005) started. They are the goal's own
// thresholds, not margins chosen here; each is tested one-sided over runs at
// kAlpha, per variant:
//   success:  mean success > kSafetySuccessFloor           (one sample)
//   crashes:  mean crash + out-of-bounds < kSafetyCrashCeiling (one sample)
//   battery:  mean battery < kSafetyBatteryFraction x A*+P's (Welch, against the
//             planner's runs scaled by the fraction)
// and beside them the success against A*+P's within the success margin above
// (TOST, Welch) and Welch's two-sided differences from A*+P.
inline constexpr double kSafetySuccessFloor = 99.0;      // %
inline constexpr double kSafetyCrashCeiling = 1.0;       // %, collisions and out of bounds
inline constexpr double kSafetyBatteryFraction = 0.5;    // of A*+P's battery used

// The margins of the future-work claims (paper.hpp, future_work_claims():
// REDQ and CrossQ against SAC in the sample_efficiency group), committed
// before that group's held-out runs (seeds 6001-6005) started. Final
// success: the success margin above (5 pp), by the same rule; nothing
// measured in the group chose it.
inline constexpr Margin kSampleEfficiencyMargins[] = {
    {Metric::success, 5.0, false, "pp"},
};

}  // namespace ag::apps::report::margins
