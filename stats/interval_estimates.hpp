#pragma once
// Interval estimates for few runs, following rliable ("Deep RL at the edge of
// the statistical precipice"): the interquartile mean with a percentile
// bootstrap confidence interval (stratified over tasks), and the probability
// of improvement P(X > Y) with its own bootstrap interval. Resampling draws
// from ag::Rng, so the same seed gives the same interval on every machine.
//
// Scores are one number per run (episodes of a run averaged first). A
// multi-task input is a list of tasks, each holding that task's run scores.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ag::stats {

// scipy.stats.trim_mean: sort, cut floor(proportion_to_cut * n) values from
// each end, average the rest. proportion_to_cut in [0, 0.5).
double trim_mean(std::span<const double> values, double proportion_to_cut);

// Interquartile mean = trim_mean(values, 0.25): with 5 values the mean of the
// middle 3, with 8 the mean of the middle 4.
double iqm(std::span<const double> values);

// IQM of all scores of all tasks pooled together (rliable's aggregate IQM).
double iqm(const std::vector<std::vector<double>>& scores_by_task);

// Linear-interpolation percentile of already sorted values (numpy's default):
// position q * (n - 1), q in [0, 1].
double percentile_of_sorted(std::span<const double> sorted, double q);

struct BootstrapOptions {
  std::size_t resamples = 50000;  // rliable's default
  double confidence = 0.95;
  std::uint64_t seed = 0;
};

struct IntervalEstimate {
  double point;
  double lower;
  double upper;
};

// Percentile bootstrap of the IQM. Each resample draws, for every task
// independently, as many runs as the task has, with replacement, from that
// task's own runs (stratified), and takes the IQM of the pooled draw. With one
// task this is the plain bootstrap over runs. Needs >= 2 runs per task.
IntervalEstimate iqm_bootstrap_ci(std::span<const double> runs, const BootstrapOptions& options = {});
IntervalEstimate iqm_bootstrap_ci(const std::vector<std::vector<double>>& runs_by_task,
                                  const BootstrapOptions& options = {});

// P(X > Y) = (#{x > y} + 0.5 #{x = y}) / (n m) over all pairs, i.e. the
// Mann-Whitney U of x divided by n m. Multi-task: the mean over tasks.
double probability_of_improvement(std::span<const double> x, std::span<const double> y);
double probability_of_improvement(const std::vector<std::vector<double>>& x_by_task,
                                  const std::vector<std::vector<double>>& y_by_task);

// Percentile bootstrap of P(X > Y): per task, x's runs and y's runs are
// resampled independently, each from its own runs. Needs >= 2 runs each.
IntervalEstimate probability_of_improvement_ci(std::span<const double> x, std::span<const double> y,
                                               const BootstrapOptions& options = {});
IntervalEstimate probability_of_improvement_ci(const std::vector<std::vector<double>>& x_by_task,
                                               const std::vector<std::vector<double>>& y_by_task,
                                               const BootstrapOptions& options = {});

}  // namespace ag::stats
