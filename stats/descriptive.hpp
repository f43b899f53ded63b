#pragma once
// Descriptive statistics of one sample (one score per run: average a run's
// evaluation episodes first, see docs/statistics.md).
#include <cstddef>
#include <span>

namespace ag::stats {

// Arithmetic mean; needs at least one finite value.
double mean(std::span<const double> values);

// Sample variance and standard deviation with the n - 1 denominator; need at
// least two values.
double sample_variance(std::span<const double> values);
double sample_sd(std::span<const double> values);

// Standard error of the mean: sample_sd / sqrt(n).
double standard_error(std::span<const double> values);

// Quantile of Student's t distribution: the t with P(T <= t) = probability,
// probability in (0, 1), df > 0 (non-integer df allowed, as Welch needs).
double t_quantile(double probability, double df);

struct MeanInterval {
  double mean;
  double lower;
  double upper;
  double confidence;
};

// mean +- t_{(1+confidence)/2, n-1} * standard_error.
MeanInterval mean_confidence_interval(std::span<const double> values, double confidence = 0.95);

struct Summary {
  std::size_t n;
  double mean;
  double sd;
  double standard_error;
  MeanInterval interval;
};

Summary summarize(std::span<const double> values, double confidence = 0.95);

}  // namespace ag::stats
