#pragma once
// The study report: reads every complete run directory under a study's root
// (run ids as in experiments.hpp), turns each run's evaluation episodes into
// one score per run, and writes report.md, report.json and figures/ (gnuplot
// scripts, the data they plot, and the PNGs). See docs/report.md.
//
// Deterministic: the same run directories give byte-identical report.md and
// report.json (no timestamps; the bootstrap intervals are seeded).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ag::apps {

// One row of a run's curve.csv (success_rate in [0, 1], battery_used in %).
struct CurvePoint {
  double step = 0;
  double success_rate = 0;
  double battery_used = 0;
};

// The training step at which a learning curve first reaches `threshold`: the
// first point with success_rate >= threshold, interpolated linearly between it
// and the point before it (the first point itself if the curve starts there).
// nullopt if the curve never reaches it. Throws std::invalid_argument for an
// empty curve or steps that do not strictly increase.
std::optional<double> steps_to_threshold(const std::vector<CurvePoint>& curve, double threshold = 0.5);

// Trapezoid area under success_rate over step, divided by the last step, so a
// curve that starts at step 0 gives a value in [0, 1]. nullopt with fewer than
// two points or a last step <= 0. Throws like steps_to_threshold.
std::optional<double> normalised_auc(const std::vector<CurvePoint>& curve);

// Reads curve.csv (header naming at least step and success_rate); throws
// std::runtime_error naming the file and line for anything malformed.
std::vector<CurvePoint> read_curve_csv(const std::filesystem::path& file);

struct ReportOptions {
  std::filesystem::path root;
  std::filesystem::path out;  // empty: root / "report"
  bool draw_figures = true;   // off: data and scripts only, no gnuplot call
  std::size_t bootstrap_resamples = 50000;
  std::uint64_t bootstrap_seed = 2026;
  // Another study root whose claims go beside this one's in the claims table
  // (e.g. the paper-preset study beside the tuned one); empty: none. Recorded
  // in report.json relative to root, so that the report can be redone.
  std::filesystem::path compare;
};

struct ReportOutput {
  std::filesystem::path markdown;
  std::filesystem::path json;
  std::filesystem::path claims;                // claims.md, the claims table's short form
  std::vector<std::filesystem::path> figures;  // the PNGs drawn
  std::vector<std::string> figures_not_drawn;  // names of the figures gnuplot did not draw (absent, failed, or off)
  std::string summary;                         // a few lines for the terminal
};

// Throws std::runtime_error when root does not exist or holds no complete run,
// or when a complete run's files are malformed (naming the file).
ReportOutput write_report(const ReportOptions& options);

}  // namespace ag::apps
