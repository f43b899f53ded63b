#pragma once
// Two-sample t-tests, Cohen's d, effect-size labels and one-way ANOVA.
// All p-values are two-sided (t-tests) or upper-tail (ANOVA's F) and come from
// Boost.Math's students_t and fisher_f distributions.
#include <span>
#include <string_view>
#include <vector>

namespace ag::stats {

struct TTest {
  double t;   // (mean(x) - mean(y)) / standard error of the difference
  double df;  // degrees of freedom (non-integer for Welch)
  double p;   // two-sided: P(|T| >= |t|)
};

// Two-sided p-value of a t statistic with df degrees of freedom.
double two_sided_t_p(double t, double df);

// One-sided (upper-tail) p-value P(T >= t) with df degrees of freedom: the p
// of the alternative "first mean > second mean" for a t of first minus second
// (pass -t for "first < second"). t may be infinite (p = 0 or 1).
double upper_t_p(double t, double df);

// Student's t-test with pooled variance, df = n1 + n2 - 2 (scipy's
// ttest_ind default). Needs >= 2 values per sample and a pooled variance > 0.
TTest student_t_test(std::span<const double> x, std::span<const double> y);

// Welch's t-test: unpooled standard error, Welch-Satterthwaite df
//   df = (v1 + v2)^2 / (v1^2/(n1-1) + v2^2/(n2-1)),  vi = si^2 / ni.
// Needs >= 2 values per sample and v1 + v2 > 0.
TTest welch_t_test(std::span<const double> x, std::span<const double> y);

// Welch's t-test from summary statistics (mean, sample sd, n of each
// sample), e.g. a paper's "mean ± sd over 5 seeds" against measured runs.
// Same formulas as welch_t_test; needs n >= 2 on each side, finite means,
// sds >= 0 and v1 + v2 > 0.
TTest welch_t_test_from_summary(double mean1, double sd1, double n1, double mean2, double sd2, double n2);

// sqrt(((n1-1) s1^2 + (n2-1) s2^2) / (n1 + n2 - 2)) with sample variances.
double pooled_sd(std::span<const double> x, std::span<const double> y);

// Cohen's d = (mean(x) - mean(y)) / pooled_sd(x, y); needs pooled_sd > 0.
double cohens_d(std::span<const double> x, std::span<const double> y);

// Cohen's conventional labels by |d|: < 0.2 negligible, < 0.5 small,
// < 0.8 medium, otherwise large.
enum class EffectSize { negligible, small, medium, large };
EffectSize effect_size_category(double d);
std::string_view to_string(EffectSize effect);

struct Anova {
  double f;
  double df_between;  // k - 1
  double df_within;   // N - k
  double p;           // P(F >= f) under F(df_between, df_within)
  double ss_between;
  double ss_within;
};

// One-way ANOVA over k >= 2 groups, each non-empty, with N - k >= 1 and a
// within-group sum of squares > 0 (otherwise F is undefined).
Anova one_way_anova(const std::vector<std::vector<double>>& groups);

}  // namespace ag::stats
