#include <aerograd/stats/hypothesis.hpp>

#include <aerograd/stats/checks.hpp>

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ag::stats {

namespace {

struct Moments {
  double n;
  double mean;
  double variance;  // sample variance, n - 1
};

Moments moments_of(std::span<const double> values) {
  const double n = static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values) sum += v;
  const double m = sum / n;
  double ss = 0.0;
  for (double v : values) ss += (v - m) * (v - m);
  return {n, m, ss / (n - 1.0)};
}

std::pair<Moments, Moments> checked_pair(std::span<const double> x, std::span<const double> y,
                                         std::string_view where) {
  detail::require_sample(x, 2, "first sample", where, "a sample variance");
  detail::require_sample(y, 2, "second sample", where, "a sample variance");
  return {moments_of(x), moments_of(y)};
}

double pooled_variance(const Moments& a, const Moments& b) {
  return ((a.n - 1.0) * a.variance + (b.n - 1.0) * b.variance) / (a.n + b.n - 2.0);
}

[[noreturn]] void throw_zero_variance(std::string_view where, std::string_view what) {
  std::ostringstream msg;
  msg << where << ": " << what << " is zero (every value in each sample is equal); "
      << "the statistic is undefined, samples must vary";
  throw std::invalid_argument(msg.str());
}

}  // namespace

double two_sided_t_p(double t, double df) {
  if (std::isnan(t) || !(df > 0.0) || !std::isfinite(df)) {
    std::ostringstream msg;
    msg << "ag::stats::two_sided_t_p: t = " << t << ", df = " << df
        << " is not allowed; t must not be NaN and df must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
  // The complement keeps precision in the far tail, where 1 - cdf would
  // round to zero.
  return 2.0 * boost::math::cdf(boost::math::complement(boost::math::students_t(df), std::fabs(t)));
}

double upper_t_p(double t, double df) {
  if (std::isnan(t) || !(df > 0.0) || !std::isfinite(df)) {
    std::ostringstream msg;
    msg << "ag::stats::upper_t_p: t = " << t << ", df = " << df
        << " is not allowed; t must not be NaN and df must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
  if (std::isinf(t)) return t > 0 ? 0.0 : 1.0;
  const boost::math::students_t dist(df);
  // Each tail from its own side, so that tiny p-values keep their precision.
  return t >= 0 ? boost::math::cdf(boost::math::complement(dist, t)) : 1.0 - boost::math::cdf(dist, t);
}

TTest welch_t_test_from_summary(double mean1, double sd1, double n1, double mean2, double sd2, double n2) {
  constexpr const char* where = "ag::stats::welch_t_test_from_summary";
  auto check = [&](double mean, double sd, double n, const char* which) {
    if (!std::isfinite(mean) || !std::isfinite(sd) || !(sd >= 0.0) || !std::isfinite(n) || !(n >= 2.0)) {
      std::ostringstream msg;
      msg << where << ": " << which << " sample has mean " << mean << ", sd " << sd << ", n " << n
          << "; need a finite mean, a finite sd >= 0 and n >= 2";
      throw std::invalid_argument(msg.str());
    }
  };
  check(mean1, sd1, n1, "first");
  check(mean2, sd2, n2, "second");
  const double va = sd1 * sd1 / n1;
  const double vb = sd2 * sd2 / n2;
  if (!(va + vb > 0.0)) throw_zero_variance(where, "the variance of the mean difference");
  const double t = (mean1 - mean2) / std::sqrt(va + vb);
  const double df = (va + vb) * (va + vb) / (va * va / (n1 - 1.0) + vb * vb / (n2 - 1.0));
  return {t, df, two_sided_t_p(t, df)};
}

TTest student_t_test(std::span<const double> x, std::span<const double> y) {
  constexpr const char* where = "ag::stats::student_t_test";
  const auto [a, b] = checked_pair(x, y, where);
  const double sp2 = pooled_variance(a, b);
  if (!(sp2 > 0.0)) throw_zero_variance(where, "the pooled variance");
  const double t = (a.mean - b.mean) / std::sqrt(sp2 * (1.0 / a.n + 1.0 / b.n));
  const double df = a.n + b.n - 2.0;
  return {t, df, two_sided_t_p(t, df)};
}

TTest welch_t_test(std::span<const double> x, std::span<const double> y) {
  constexpr const char* where = "ag::stats::welch_t_test";
  const auto [a, b] = checked_pair(x, y, where);
  const double va = a.variance / a.n;
  const double vb = b.variance / b.n;
  if (!(va + vb > 0.0)) throw_zero_variance(where, "the variance of the mean difference");
  const double t = (a.mean - b.mean) / std::sqrt(va + vb);
  const double df = (va + vb) * (va + vb) / (va * va / (a.n - 1.0) + vb * vb / (b.n - 1.0));
  return {t, df, two_sided_t_p(t, df)};
}

double pooled_sd(std::span<const double> x, std::span<const double> y) {
  const auto [a, b] = checked_pair(x, y, "ag::stats::pooled_sd");
  return std::sqrt(pooled_variance(a, b));
}

double cohens_d(std::span<const double> x, std::span<const double> y) {
  constexpr const char* where = "ag::stats::cohens_d";
  const auto [a, b] = checked_pair(x, y, where);
  const double sp2 = pooled_variance(a, b);
  if (!(sp2 > 0.0)) throw_zero_variance(where, "the pooled standard deviation");
  return (a.mean - b.mean) / std::sqrt(sp2);
}

EffectSize effect_size_category(double d) {
  if (std::isnan(d)) {
    throw std::invalid_argument("ag::stats::effect_size_category: d is NaN; a number is needed");
  }
  const double magnitude = std::fabs(d);
  if (magnitude < 0.2) return EffectSize::negligible;
  if (magnitude < 0.5) return EffectSize::small;
  if (magnitude < 0.8) return EffectSize::medium;
  return EffectSize::large;
}

std::string_view to_string(EffectSize effect) {
  switch (effect) {
    case EffectSize::negligible: return "negligible";
    case EffectSize::small: return "small";
    case EffectSize::medium: return "medium";
    case EffectSize::large: return "large";
  }
  return "unknown";
}

Anova one_way_anova(const std::vector<std::vector<double>>& groups) {
  constexpr const char* where = "ag::stats::one_way_anova";
  if (groups.size() < 2) {
    std::ostringstream msg;
    msg << where << ": " << groups.size() << " group(s) given; at least 2 are needed";
    throw std::invalid_argument(msg.str());
  }
  std::size_t total = 0;
  double grand_sum = 0.0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::string what = "group " + std::to_string(g);
    detail::require_sample(groups[g], 1, what, where, "a group mean");
    total += groups[g].size();
    for (double v : groups[g]) grand_sum += v;
  }
  const double k = static_cast<double>(groups.size());
  const double n = static_cast<double>(total);
  if (total <= groups.size()) {
    std::ostringstream msg;
    msg << where << ": " << total << " values in " << groups.size()
        << " groups leave no within-group degrees of freedom; more values than groups are needed";
    throw std::invalid_argument(msg.str());
  }
  const double grand_mean = grand_sum / n;
  double ss_between = 0.0;
  double ss_within = 0.0;
  for (const auto& group : groups) {
    double sum = 0.0;
    for (double v : group) sum += v;
    const double m = sum / static_cast<double>(group.size());
    ss_between += static_cast<double>(group.size()) * (m - grand_mean) * (m - grand_mean);
    for (double v : group) ss_within += (v - m) * (v - m);
  }
  if (!(ss_within > 0.0)) throw_zero_variance(where, "the within-group sum of squares");
  const double df_between = k - 1.0;
  const double df_within = n - k;
  const double f = (ss_between / df_between) / (ss_within / df_within);
  const double p =
      boost::math::cdf(boost::math::complement(boost::math::fisher_f(df_between, df_within), f));
  return {f, df_between, df_within, p, ss_between, ss_within};
}

}  // namespace ag::stats
