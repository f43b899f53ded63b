#pragma once
// A run's learning curve (curve.csv) and the two numbers Table 10 takes from
// it. Apart from the rest of the report because the tests and the claims
// use them on their own.
#include <filesystem>
#include <optional>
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

}  // namespace ag::apps
