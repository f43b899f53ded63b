#include <aerograd/stats/interval_estimates.hpp>

#include <aerograd/stats/checks.hpp>

#include <aerograd/random/rng.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ag::stats {

namespace {

// Sorts in place, then averages the kept middle in ascending order so the
// rounding is the same for any input order.
double trim_mean_in_place(std::vector<double>& values, double proportion_to_cut) {
  std::sort(values.begin(), values.end());
  const std::size_t cut =
      static_cast<std::size_t>(std::floor(proportion_to_cut * static_cast<double>(values.size())));
  double sum = 0.0;
  for (std::size_t i = cut; i < values.size() - cut; ++i) sum += values[i];
  return sum / static_cast<double>(values.size() - 2 * cut);
}

double probability_of_improvement_of(std::span<const double> x, std::span<const double> y) {
  double wins = 0.0;
  for (double a : x) {
    for (double b : y) {
      if (a > b) {
        wins += 1.0;
      } else if (a == b) {
        wins += 0.5;
      }
    }
  }
  return wins / (static_cast<double>(x.size()) * static_cast<double>(y.size()));
}

void check_tasks(const std::vector<std::vector<double>>& by_task, std::size_t minimum_runs,
                 std::string_view what, std::string_view where, std::string_view reason) {
  if (by_task.empty()) {
    throw std::invalid_argument(std::string(where) + ": " + std::string(what) +
                                " has no tasks; at least one task is needed");
  }
  for (std::size_t t = 0; t < by_task.size(); ++t) {
    detail::require_sample(by_task[t], minimum_runs, std::string(what) + " task " + std::to_string(t), where,
                           reason);
  }
}

void check_options(const BootstrapOptions& options, std::string_view where) {
  detail::require_open_unit(options.confidence, "confidence", where);
  if (options.resamples < 2) {
    std::ostringstream msg;
    msg << where << ": resamples = " << options.resamples << "; at least 2 are needed for an interval";
    throw std::invalid_argument(msg.str());
  }
}

IntervalEstimate percentile_interval(double point, std::vector<double>& replicates, double confidence) {
  std::sort(replicates.begin(), replicates.end());
  const double tail = 0.5 * (1.0 - confidence);
  return {point, percentile_of_sorted(replicates, tail), percentile_of_sorted(replicates, 1.0 - tail)};
}

// Fills `out` with a with-replacement draw of runs.size() values from runs.
void resample_into(std::span<const double> runs, Rng& rng, std::vector<double>& out) {
  out.resize(runs.size());
  for (double& value : out) value = runs[rng.uniform_int(runs.size())];
}

}  // namespace

double trim_mean(std::span<const double> values, double proportion_to_cut) {
  constexpr const char* where = "ag::stats::trim_mean";
  detail::require_sample(values, 1, "values", where, "a mean");
  if (!(proportion_to_cut >= 0.0 && proportion_to_cut < 0.5)) {
    std::ostringstream msg;
    msg << where << ": proportion_to_cut = " << proportion_to_cut << " is outside [0, 0.5)";
    throw std::invalid_argument(msg.str());
  }
  std::vector<double> copy(values.begin(), values.end());
  return trim_mean_in_place(copy, proportion_to_cut);
}

double iqm(std::span<const double> values) {
  detail::require_sample(values, 1, "values", "ag::stats::iqm", "a mean");
  std::vector<double> copy(values.begin(), values.end());
  return trim_mean_in_place(copy, 0.25);
}

double iqm(const std::vector<std::vector<double>>& scores_by_task) {
  check_tasks(scores_by_task, 1, "scores", "ag::stats::iqm", "a mean");
  std::vector<double> pooled;
  for (const auto& task : scores_by_task) pooled.insert(pooled.end(), task.begin(), task.end());
  return trim_mean_in_place(pooled, 0.25);
}

double percentile_of_sorted(std::span<const double> sorted, double q) {
  constexpr const char* where = "ag::stats::percentile_of_sorted";
  detail::require_sample(sorted, 1, "values", where, "a percentile");
  if (!(q >= 0.0 && q <= 1.0)) {
    std::ostringstream msg;
    msg << where << ": q = " << q << " is outside [0, 1]";
    throw std::invalid_argument(msg.str());
  }
  const double position = q * static_cast<double>(sorted.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(position));
  if (below + 1 >= sorted.size()) return sorted.back();
  const double fraction = position - static_cast<double>(below);
  return sorted[below] + fraction * (sorted[below + 1] - sorted[below]);
}

IntervalEstimate iqm_bootstrap_ci(std::span<const double> runs, const BootstrapOptions& options) {
  return iqm_bootstrap_ci(std::vector<std::vector<double>>{std::vector<double>(runs.begin(), runs.end())},
                          options);
}

IntervalEstimate iqm_bootstrap_ci(const std::vector<std::vector<double>>& runs_by_task,
                                  const BootstrapOptions& options) {
  constexpr const char* where = "ag::stats::iqm_bootstrap_ci";
  check_tasks(runs_by_task, 2, "runs", where, "a bootstrap from one run has no spread");
  check_options(options, where);
  const double point = iqm(runs_by_task);
  Rng rng(options.seed);
  std::vector<double> pooled;
  std::vector<double> draw;
  std::vector<double> replicates(options.resamples);
  for (double& replicate : replicates) {
    pooled.clear();
    for (const auto& task : runs_by_task) {
      resample_into(task, rng, draw);
      pooled.insert(pooled.end(), draw.begin(), draw.end());
    }
    replicate = trim_mean_in_place(pooled, 0.25);
  }
  return percentile_interval(point, replicates, options.confidence);
}

double probability_of_improvement(std::span<const double> x, std::span<const double> y) {
  constexpr const char* where = "ag::stats::probability_of_improvement";
  detail::require_sample(x, 1, "x", where, "a comparison");
  detail::require_sample(y, 1, "y", where, "a comparison");
  return probability_of_improvement_of(x, y);
}

double probability_of_improvement(const std::vector<std::vector<double>>& x_by_task,
                                  const std::vector<std::vector<double>>& y_by_task) {
  constexpr const char* where = "ag::stats::probability_of_improvement";
  check_tasks(x_by_task, 1, "x", where, "a comparison");
  check_tasks(y_by_task, 1, "y", where, "a comparison");
  if (x_by_task.size() != y_by_task.size()) {
    std::ostringstream msg;
    msg << where << ": x has " << x_by_task.size() << " tasks and y has " << y_by_task.size()
        << "; both must cover the same tasks";
    throw std::invalid_argument(msg.str());
  }
  double sum = 0.0;
  for (std::size_t t = 0; t < x_by_task.size(); ++t) sum += probability_of_improvement_of(x_by_task[t], y_by_task[t]);
  return sum / static_cast<double>(x_by_task.size());
}

IntervalEstimate probability_of_improvement_ci(std::span<const double> x, std::span<const double> y,
                                               const BootstrapOptions& options) {
  return probability_of_improvement_ci(std::vector<std::vector<double>>{std::vector<double>(x.begin(), x.end())},
                                       std::vector<std::vector<double>>{std::vector<double>(y.begin(), y.end())},
                                       options);
}

IntervalEstimate probability_of_improvement_ci(const std::vector<std::vector<double>>& x_by_task,
                                               const std::vector<std::vector<double>>& y_by_task,
                                               const BootstrapOptions& options) {
  constexpr const char* where = "ag::stats::probability_of_improvement_ci";
  check_tasks(x_by_task, 2, "x", where, "a bootstrap from one run has no spread");
  check_tasks(y_by_task, 2, "y", where, "a bootstrap from one run has no spread");
  check_options(options, where);
  const double point = probability_of_improvement(x_by_task, y_by_task);
  Rng rng(options.seed);
  std::vector<double> x_draw;
  std::vector<double> y_draw;
  std::vector<double> replicates(options.resamples);
  for (double& replicate : replicates) {
    double sum = 0.0;
    for (std::size_t t = 0; t < x_by_task.size(); ++t) {
      resample_into(x_by_task[t], rng, x_draw);
      resample_into(y_by_task[t], rng, y_draw);
      sum += probability_of_improvement_of(x_draw, y_draw);
    }
    replicate = sum / static_cast<double>(x_by_task.size());
  }
  return percentile_interval(point, replicates, options.confidence);
}

}  // namespace ag::stats
