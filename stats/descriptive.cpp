#include <aerograd/stats/descriptive.hpp>

#include <aerograd/stats/checks.hpp>

#include <boost/math/distributions/students_t.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ag::stats {

namespace {

// Unchecked kernels: the public functions check once, then call these.
double mean_of(std::span<const double> values) {
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

// Two passes (mean, then squared deviations) to avoid the cancellation of
// the sum-of-squares shortcut.
double variance_of(std::span<const double> values) {
  const double m = mean_of(values);
  double ss = 0.0;
  for (double v : values) ss += (v - m) * (v - m);
  return ss / static_cast<double>(values.size() - 1);
}

}  // namespace

double mean(std::span<const double> values) {
  detail::require_sample(values, 1, "values", "ag::stats::mean", "a mean");
  return mean_of(values);
}

double sample_variance(std::span<const double> values) {
  detail::require_sample(values, 2, "values", "ag::stats::sample_variance", "a sample variance");
  return variance_of(values);
}

double sample_sd(std::span<const double> values) {
  detail::require_sample(values, 2, "values", "ag::stats::sample_sd", "a sample standard deviation");
  return std::sqrt(variance_of(values));
}

double standard_error(std::span<const double> values) {
  detail::require_sample(values, 2, "values", "ag::stats::standard_error", "a sample standard deviation");
  return std::sqrt(variance_of(values) / static_cast<double>(values.size()));
}

double t_quantile(double probability, double df) {
  detail::require_open_unit(probability, "probability", "ag::stats::t_quantile");
  if (!(df > 0.0) || !std::isfinite(df)) {
    std::ostringstream msg;
    msg << "ag::stats::t_quantile: df = " << df << " is not allowed; degrees of freedom must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
  return boost::math::quantile(boost::math::students_t(df), probability);
}

MeanInterval mean_confidence_interval(std::span<const double> values, double confidence) {
  constexpr const char* where = "ag::stats::mean_confidence_interval";
  detail::require_sample(values, 2, "values", where, "a sample standard deviation");
  detail::require_open_unit(confidence, "confidence", where);
  const double n = static_cast<double>(values.size());
  const double m = mean_of(values);
  const double se = std::sqrt(variance_of(values) / n);
  const double t = boost::math::quantile(boost::math::students_t(n - 1.0), 0.5 + 0.5 * confidence);
  return {m, m - t * se, m + t * se, confidence};
}

Summary summarize(std::span<const double> values, double confidence) {
  const MeanInterval interval = mean_confidence_interval(values, confidence);
  const double sd = std::sqrt(variance_of(values));
  return {values.size(), interval.mean, sd, sd / std::sqrt(static_cast<double>(values.size())), interval};
}

}  // namespace ag::stats
