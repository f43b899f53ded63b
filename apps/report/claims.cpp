#include "report/claims.hpp"

#include "experiments.hpp"
#include "report/margins.hpp"
#include "report/paper.hpp"

#include <aerograd/stats/corrections.hpp>
#include <aerograd/stats/descriptive.hpp>
#include <aerograd/stats/equivalence.hpp>
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/permutation.hpp>
#include <aerograd/stats/power.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <stdexcept>

namespace ag::apps::report {

// ---------------------------------------------------------------- samples from a view

namespace {

// Below this mean success a method's battery use is that of failed flights.
constexpr double kBatteryMinSuccess = 50.0;
constexpr const char* kDash = "—";

std::string printf_string(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}
std::string f1(double v) { return std::isfinite(v) ? printf_string("%.1f", v) : kDash; }
std::string p_text(double p) {
  if (!std::isfinite(p)) return kDash;
  return p < 0.001 ? printf_string("%.2e", p) : printf_string("%.4f", p);
}
std::string value_text(double v, Metric m) {
  if (!std::isfinite(v)) return kDash;
  if (m == Metric::steps_to_50) return printf_string("%.0f", v);
  if (m == Metric::auc) return printf_string("%.3f", v);
  return printf_string("%.1f", v);
}

struct Values {
  std::vector<double> v;
  double success = kNaN;  // mean success of the runs the values come from (the battery rule)
  std::size_t runs = 0;   // runs the sample draws on (for steps: runs with a curve)
  std::string what;       // "SAC", "SAC no_energy", ...
};

class ViewData {
 public:
  explicit ViewData(const ClaimView& v) : view_(v) {}

  Values values(const Sample& s) const {
    Values out;
    out.what = describe_sample(s);
    std::vector<const Run*> runs;
    bool condition = false;
    switch (s.source) {
      case Source::main: runs = main_runs(s.algo); break;
      case Source::ablation:
        runs = s.variant == "full" ? main_runs("sac") : select(RunGroup::ablation, "sac", [&](const Run& r) {
          return r.rid.variant == s.variant;
        });
        break;
      case Source::retrained:
        runs = on_seeds(s.variant == "clean" ? main_runs("sac") : select(RunGroup::robustness, "sac", [&](const Run& r) {
          return r.rid.variant == s.variant;
        }), robustness_seeds());
        break;
      case Source::not_retrained:
        runs = on_seeds(main_runs("sac"), robustness_seeds());
        condition = s.variant != "clean";
        break;
      case Source::density:
        runs = s.obstacles == 8 ? on_seeds(main_runs(s.algo), density_seeds())
                                : select(RunGroup::density, s.algo, [&](const Run& r) { return r.rid.obstacles == s.obstacles; });
        break;
      case Source::transfer:
        runs = select(RunGroup::transfer, s.algo, [&](const Run& r) { return r.rid.variant == s.variant; });
        break;
      case Source::sample_efficiency:
        runs = select(RunGroup::sample_efficiency, s.algo, [](const Run&) { return true; });
        break;
    }
    std::vector<double> success;
    for (const Run* r : runs) {
      const Score* score = &r->eval;
      if (s.source == Source::transfer) {
        // eval.json is the quadrotor's; eval_point_mass.json the point mass's.
        const auto pm = r->conditions.find(kTransferPointMassEval);
        if (s.body != "quadrotor" && pm == r->conditions.end()) continue;
        if (s.body == "gap") {
          out.v.push_back(pm->second.success - r->eval.success);
          success.push_back(r->eval.success);
          ++out.runs;
          continue;
        }
        if (s.body == "point_mass") score = &pm->second;
      } else if (condition) {
        const auto it = r->conditions.find(s.variant);
        if (it == r->conditions.end()) continue;
        score = &it->second;
      }
      switch (s.metric) {
        case Metric::success: out.v.push_back(score->success); break;
        case Metric::battery: out.v.push_back(score->battery); break;
        case Metric::steps_to_50:
          if (r->curve.empty()) continue;
          if (const auto st = steps_to_threshold(r->curve, 0.5)) out.v.push_back(*st);
          break;
        case Metric::auc:
          if (r->curve.empty()) continue;
          if (const auto a = normalised_auc(r->curve)) out.v.push_back(*a);
          break;
      }
      success.push_back(score->success);
      ++out.runs;
    }
    if (!success.empty()) out.success = stats::mean(success);
    return out;
  }

  std::string label(const std::string& algo) const {
    return display(algo == "astar" ? std::string("astar") : algo);
  }

 private:
  bool matches(const Run& r, const std::string& algo) const {
    return r.rid.algo == algo && (!is_learned(algo) || r.preset == view_.preset);
  }
  template <class Keep>
  std::vector<const Run*> select(RunGroup group, const std::string& algo, Keep keep) const {
    std::vector<const Run*> out;
    for (const auto& r : view_.study->runs)
      if (r.rid.group == group && matches(r, algo) && keep(r)) out.push_back(&r);
    return out;
  }
  std::vector<const Run*> main_runs(const std::string& algo) const {
    return select(RunGroup::main, algo, [](const Run&) { return true; });
  }
  static std::vector<const Run*> on_seeds(const std::vector<const Run*>& runs, const std::set<std::uint64_t>& seeds) {
    std::vector<const Run*> out;
    for (const Run* r : runs)
      if (seeds.count(r->rid.seed)) out.push_back(r);
    return out;
  }
  // As the report's Table 9: the seeds of SAC's robustness runs, else its main seeds.
  std::set<std::uint64_t> robustness_seeds() const {
    std::set<std::uint64_t> s;
    for (const Run* r : select(RunGroup::robustness, "sac", [](const Run&) { return true; })) s.insert(r->rid.seed);
    if (s.empty())
      for (const Run* r : main_runs("sac")) s.insert(r->rid.seed);
    return s;
  }
  // As the report's density table: the seeds of any density run, else every main seed.
  std::set<std::uint64_t> density_seeds() const {
    std::set<std::uint64_t> s;
    for (const auto& r : view_.study->runs)
      if (r.rid.group == RunGroup::density) s.insert(r.rid.seed);
    if (s.empty())
      for (const auto& r : view_.study->runs)
        if (r.rid.group == RunGroup::main) s.insert(r.rid.seed);
    return s;
  }
  static std::string describe_sample(const Sample& s) {
    const std::string name = s.algo == "astar" ? "A*+P" : display(s.algo);
    switch (s.source) {
      case Source::main: return name;
      case Source::ablation: return name + " " + s.variant;
      case Source::retrained: return name + " " + s.variant + (s.variant == "clean" ? "" : " (retrained)");
      case Source::not_retrained: return name + " " + s.variant + (s.variant == "clean" ? "" : " (not retrained)");
      case Source::density: return name + " at " + std::to_string(s.obstacles) + " obstacles";
      case Source::transfer:
        return name + (s.variant == "dr" ? " (domain randomisation)" : "") +
               (s.body == "gap" ? " gap" : s.body == "point_mass" ? " on the point mass" : " on the quadrotor");
      case Source::sample_efficiency: return name;
    }
    return name;
  }

  const ClaimView& view_;
};

const char* metric_unit(Metric m) {
  switch (m) {
    case Metric::success: return "% success";
    case Metric::battery: return "% battery";
    case Metric::steps_to_50: return "steps to 50 %";
    case Metric::auc: return "AUC";
  }
  return "";
}

// Why a sample cannot carry a claim ("" if it can).
std::string untestable_reason(const Values& x, const Sample& s, std::size_t need) {
  if (s.metric == Metric::steps_to_50 && x.v.size() < need && x.v.size() < x.runs)
    return x.what + " reaches 50 % success in " + std::to_string(x.v.size()) + " of " + std::to_string(x.runs) +
           " runs";
  if (x.v.size() < need)
    return x.v.empty() ? "no " + x.what + " runs in the study"
                       : x.what + " has " + std::to_string(x.v.size()) + " run(s); the test needs " +
                             std::to_string(need);
  if (s.metric == Metric::battery && std::isfinite(x.success) && x.success < kBatteryMinSuccess)
    return x.what + " succeeds in " + f1(x.success) + " % of episodes, so its battery use measures failures";
  return "";
}

using Result = ClaimResult;
using margins::kAlpha;

// ---------------------------------------------------------------- the tests

bool varies(const std::vector<double>& v) {
  return v.size() >= 2 && std::any_of(v.begin(), v.end(), [&](double x) { return x != v.front(); });
}

double sd_of(const std::vector<double>& v) { return v.size() >= 2 ? stats::sample_sd(v) : 0.0; }

// The margin of a claimed value (margins.hpp).
double margin_for(Metric m, double claimed) {
  for (const auto& mg : margins::kMargins)
    if (mg.metric == m) return mg.relative ? mg.value * std::fabs(claimed) : mg.value;
  throw std::logic_error("no equivalence margin for this metric in margins.hpp");
}

std::string margin_text(Metric m, double margin) {
  for (const auto& mg : margins::kMargins)
    if (mg.metric == m && mg.relative)
      return "±" + value_text(margin, m) + " (" + printf_string("%.0f", 100 * mg.value) + " % of the claim)";
  return "±" + value_text(margin, m) + (m == Metric::success || m == Metric::battery ? " pp" : "");
}

// The smallest n whose exact test can reach p < alpha, given the smallest p
// that n runs can give (a constant sample: no spread to power a t-test with).
RunsNeeded exact_runs(const std::function<double(std::uint64_t)>& smallest_p, double alpha, const std::string& what) {
  RunsNeeded r;
  r.to_show = what;
  for (std::uint64_t n = 2; n <= 24; ++n)
    if (smallest_p(n) < alpha) {
      r.runs = n;
      return r;
    }
  r.beyond = 24;
  return r;
}

RunsNeeded runs_for(const std::function<double(double)>& power, const std::string& what) {
  constexpr std::size_t kMaxRuns = 10000;
  RunsNeeded r;
  r.to_show = what;
  try {
    r.runs = stats::runs_for_power(power, margins::kPower, kMaxRuns);
  } catch (const std::exception&) {  // a design without spread: no t-based power
    r.runs.reset();
  }
  if (!r.runs) r.beyond = kMaxRuns;
  return r;
}

// Two run samples, two-sided: Welch's (or Student's) t-test where both vary,
// else the exact permutation test (a sample whose runs all scored the same
// makes the t statistic's standard error rest on the other side alone, or
// on nothing).
struct TwoSided {
  double p = kNaN;
  std::string test;
};
TwoSided two_sided(const std::vector<double>& a, const std::vector<double>& b, bool student) {
  if (varies(a) && varies(b)) {
    const auto t = student ? stats::student_t_test(a, b) : stats::welch_t_test(a, b);
    return {t.p, student ? "Student" : "Welch"};
  }
  return {stats::permutation_test(a, b).p_two_sided, "exact permutation"};
}

// Runs per side for a two-sided test at level alpha to find the measured
// difference in its direction.
RunsNeeded runs_two_sample(const std::vector<double>& a, const std::vector<double>& b, double alpha,
                           const std::string& what) {
  const double diff = stats::mean(a) - stats::mean(b);
  if (!varies(a) && !varies(b)) {
    if (diff == 0) return {std::nullopt, 0, what};
    return exact_runs([](std::uint64_t n) { return stats::smallest_two_sided_p(n); }, alpha, what);
  }
  const stats::PowerDesign d{sd_of(a), stats::PowerDesign::Other::same_size, sd_of(b), 0};
  if (diff == 0) return {std::nullopt, 0, what};
  return runs_for([&](double n) { return stats::power_t_test(d, n, std::fabs(diff), alpha / 2); }, what);
}

std::string runs_text(const RunsNeeded& r) {
  if (r.to_show.empty()) return "";
  const std::string per = r.per.empty() ? "" : " " + r.per;
  if (r.runs) return std::to_string(*r.runs) + " runs" + per + " would show " + r.to_show + " with 80 % power";
  if (r.beyond) return "more than " + std::to_string(r.beyond) + " runs" + per + " would be needed to show " + r.to_show;
  return "no difference was measured, so no number of runs would show " + r.to_show;
}

void set_inconclusive(Result& r, const std::string& why, RunsNeeded needed) {
  r.verdict = Verdict::inconclusive;
  r.runs_needed = std::move(needed);
  const std::string runs = runs_text(r.runs_needed);
  r.reason = runs.empty() ? why : why + "; " + runs;
}

// ---------------------------------------------------------------- value claims

// A claimed value (a mean ± sd over n seeds, or a single number): reproduced
// only when TOST shows ours within the margin; not reproduced when the
// difference is significant; otherwise inconclusive.
Result eval_value(const Claim& c, const ViewData& data) {
  Result r;
  const Values x = data.values(c.sample);
  const Metric metric = c.sample.metric;
  const bool summary = c.kind == ClaimKind::mean_sd;
  const double margin = margin_for(metric, c.mean);
  r.margin = margin;
  const std::string claimed = summary ? value_text(c.mean, metric) + " ± " + value_text(c.sd, metric) + " (n = " +
                                            printf_string("%.0f", c.n) + ")"
                                      : value_text(c.mean, metric);
  r.test = "TOST against the claimed " + claimed + ", margin " + margin_text(metric, margin);
  if (x.v.empty()) {
    r.measured = kDash;
  } else {
    const double m = stats::mean(x.v);
    r.measured = value_text(m, metric) + (x.v.size() >= 2 ? " ± " + value_text(stats::sample_sd(x.v), metric) : "") +
                 " " + metric_unit(metric) + " (" + std::to_string(x.v.size()) + " run" +
                 (x.v.size() == 1 ? "" : "s") + ")";
  }
  r.reason = untestable_reason(x, c.sample, 2);
  if (!r.reason.empty()) return r;

  const double m = stats::mean(x.v), sd = sd_of(x.v);
  const double n = static_cast<double>(x.v.size());
  r.difference = m - c.mean;
  bool exact = false;
  stats::PowerDesign design{sd, stats::PowerDesign::Other::value, 0, 0};
  if (summary) {
    // The paper's sd > 0 carries the test even where our runs all agree.
    const auto e = stats::tost_welch_from_summary(m, sd, n, c.mean, c.sd, c.n, margin, kAlpha);
    r.p_equivalence = e.p;
    r.lower = e.lower;
    r.upper = e.upper;
    r.p_difference = stats::welch_t_test_from_summary(m, sd, n, c.mean, c.sd, c.n).p;
    design = {sd, stats::PowerDesign::Other::fixed_sample, c.sd, c.n};
  } else if (sd > 0) {
    const auto e = stats::tost_one_sample(x.v, c.mean, margin, kAlpha);
    r.p_equivalence = e.p;
    r.lower = e.lower;
    r.upper = e.upper;
    r.p_difference = stats::two_sided_t_p(e.difference / e.standard_error, e.df);
  } else {
    // Every run scored the same: the exact sign-flip test of the deviations.
    exact = true;
    r.p_equivalence = std::max(stats::sign_flip_test(x.v, c.mean - margin).p_greater,
                               stats::sign_flip_test(x.v, c.mean + margin).p_less);
    r.p_difference = stats::sign_flip_test(x.v, c.mean).p_two_sided;
  }
  const std::string diff_text = (std::isfinite(r.lower) ? ", 90 % CI of the difference [" +
                                                              value_text(r.lower, metric) + ", " +
                                                              value_text(r.upper, metric) + "]"
                                                        : std::string(", every run equal"));
  r.measured += "; difference " + printf_string(metric == Metric::auc ? "%+.3f" : "%+.1f", r.difference) + diff_text;
  r.test += std::string(exact ? " (exact sign-flip tests: every run scored the same)" : "") +
            ": p = " + p_text(r.p_equivalence) + "; difference " +
            (summary ? "(Welch)" : exact ? "(exact)" : "(t)") + ": p = " + p_text(r.p_difference);
  if (r.p_equivalence < kAlpha) {
    r.verdict = Verdict::reproduced;
    r.reason = "equivalent within " + margin_text(metric, margin);
  } else if (r.p_difference < kAlpha) {
    r.verdict = Verdict::not_reproduced;
    r.reason = std::string("ours ") + (r.difference > 0 ? "higher" : "lower") + " by " +
               value_text(std::fabs(r.difference), metric) + ", a significant difference";
  } else {
    const std::string why = "neither equivalence within " + margin_text(metric, margin) +
                            " nor a difference is shown with " + std::to_string(x.v.size()) + " runs";
    const bool inside = std::fabs(r.difference) < margin;
    RunsNeeded needed =
        exact ? exact_runs([inside](std::uint64_t k) { return (inside ? 1.0 : 2.0) / std::ldexp(1.0, int(k)); },
                           kAlpha, inside ? "equivalence" : "the difference")
        : inside ? runs_for([&](double k) { return stats::power_tost(design, k, r.difference, margin, kAlpha); },
                            "equivalence")
                 : runs_for([&](double k) { return stats::power_t_test(design, k, std::fabs(r.difference), kAlpha / 2); },
                            "the difference");
    // The paper's side stays at its n; a one-sample claim has one side.
    needed.per = summary ? "of ours (the paper's " + printf_string("%.0f", c.n) + " fixed)" : "";
    set_inconclusive(r, why, std::move(needed));
  }
  return r;
}

// "Above a value": reproduced when our mean is significantly above it
// (one-sided), not reproduced when significantly below, else inconclusive.
Result eval_at_least(const Claim& c, const ViewData& data) {
  Result r;
  const Values x = data.values(c.sample);
  const Metric metric = c.sample.metric;
  r.test = "one-sided test of our mean against " + value_text(c.mean, metric);
  r.measured = x.v.empty() ? std::string(kDash)
                           : value_text(stats::mean(x.v), metric) +
                                 (x.v.size() >= 2 ? " ± " + value_text(stats::sample_sd(x.v), metric) : "") + " " +
                                 metric_unit(metric) + " (" + std::to_string(x.v.size()) + " runs)";
  r.reason = untestable_reason(x, c.sample, 2);
  if (!r.reason.empty()) return r;
  const double m = stats::mean(x.v), sd = sd_of(x.v), n = static_cast<double>(x.v.size());
  r.difference = m - c.mean;
  double above, below;
  if (sd > 0) {
    const double t = r.difference / (sd / std::sqrt(n));
    above = stats::upper_t_p(t, n - 1);
    below = stats::upper_t_p(-t, n - 1);
    r.test += " (t)";
  } else {
    const auto f = stats::sign_flip_test(x.v, c.mean);
    above = f.p_greater;
    below = f.p_less;
    r.test += " (exact sign-flip: every run scored the same)";
  }
  r.p = {above, below};
  r.test += ": p(above) = " + p_text(above) + ", p(below) = " + p_text(below);
  if (above < kAlpha) {
    r.verdict = Verdict::reproduced;
    r.reason = "significantly above " + value_text(c.mean, metric) + " (by " + value_text(r.difference, metric) + ")";
  } else if (below < kAlpha) {
    r.verdict = Verdict::not_reproduced;
    r.reason = "significantly below " + value_text(c.mean, metric) + " (by " + value_text(-r.difference, metric) + ")";
  } else {
    const std::string why = "neither above nor below " + value_text(c.mean, metric) + " is shown with " +
                            std::to_string(x.v.size()) + " runs";
    const std::string what = r.difference >= 0 ? "it above" : "it below";
    const stats::PowerDesign design{sd, stats::PowerDesign::Other::value, 0, 0};
    RunsNeeded needed =
        sd == 0 ? exact_runs([](std::uint64_t k) { return 1.0 / std::ldexp(1.0, int(k)); }, kAlpha, what)
        : r.difference == 0
            ? RunsNeeded{std::nullopt, 0, what}
            : runs_for([&](double k) { return stats::power_t_test(design, k, std::fabs(r.difference), kAlpha); }, what);
    needed.per = "";
    set_inconclusive(r, why, std::move(needed));
  }
  return r;
}

// ---------------------------------------------------------------- ANOVA

Result eval_anova(const Claim& c, const ViewData& data) {
  Result r;
  r.test = "one-way ANOVA";
  std::vector<std::vector<double>> groups;
  std::vector<double> means;
  std::string means_text;
  for (const auto& s : c.groups) {
    const Values x = data.values(s);
    const std::string why = untestable_reason(x, s, 2);
    if (!why.empty()) {
      r.reason = why;
      r.measured = kDash;
      return r;
    }
    groups.push_back(x.v);
    means.push_back(stats::mean(x.v));
    means_text += (means_text.empty() ? "" : ", ") + x.what + " " + f1(means.back());
  }
  try {
    const auto a = stats::one_way_anova(groups);
    r.measured = "F(" + printf_string("%.0f", a.df_between) + ", " + printf_string("%.0f", a.df_within) + ") = " +
                 printf_string("%.2f", a.f) + " (means " + means_text + ")";
    r.p = {a.p};
    r.test += ": p = " + p_text(a.p);
    if (a.p < c.bound) {
      r.verdict = Verdict::reproduced;
      r.reason = "p < " + printf_string("%g", c.bound);
    } else {
      const double sd = std::sqrt(a.ss_within / a.df_within);
      RunsNeeded needed = runs_for([&](double k) { return stats::power_anova(means, sd, k, c.bound); },
                                   "a difference at p < " + printf_string("%g", c.bound));
      needed.per = "per group";
      set_inconclusive(r, "p ≥ " + printf_string("%g", c.bound) + ": no difference shown at the claimed level", needed);
    }
  } catch (const std::invalid_argument& e) {
    r.measured = "means " + means_text;
    r.reason = std::string("ANOVA undefined: ") + e.what();
  }
  return r;
}

// ---------------------------------------------------------------- families

// The claim's comparisons. Directional ones: each two-sided (Welch, or the
// paper's Student for its pairs; the exact permutation test where a sample
// does not vary), the family corrected (Holm; Bonferroni for the paper's
// pairs); a comparison is reproduced when significant in the claimed
// direction, reversed when significant the other way, else inconclusive.
// min_effect: each pair's d shown above the bound (reproduced) or below it
// (not reproduced) by the non-central t, Holm over each side. The claim:
// reproduced if every comparison is; reversed if every one is; not
// reproduced if any is reversed or shown below; untestable if nothing could
// be tested (or only the reproduced ones could); otherwise inconclusive.
Result eval_family(const Claim& c, const ViewData& data) {
  Result r;
  const bool student = c.kind == ClaimKind::pairs_bonferroni;
  const bool effect = c.kind == ClaimKind::min_effect;
  struct Part {
    Values a, b;
    std::string why, test;
    double p = kNaN, p_below = kNaN, d = kNaN, p_adj = kNaN, p_below_adj = kNaN;
  };
  std::vector<Part> parts;
  std::vector<double> raw, raw_below;
  for (const auto& cmp : c.comparisons) {
    Part p;
    p.a = data.values(cmp.a);
    p.b = data.values(cmp.b);
    p.why = untestable_reason(p.a, cmp.a, 2);
    if (p.why.empty()) p.why = untestable_reason(p.b, cmp.b, 2);
    if (p.why.empty()) {
      if (effect) {
        // d in the claimed direction: the samples swapped for "a < b".
        const auto& hi = cmp.direction > 0 ? p.a.v : p.b.v;
        const auto& lo = cmp.direction > 0 ? p.b.v : p.a.v;
        try {
          const auto t = stats::effect_size_bound_test(hi, lo, c.bound);
          p.d = t.d;
          p.p = t.p_above;
          p.p_below = t.p_below;
          p.test = "non-central t";
          raw.push_back(p.p);
          raw_below.push_back(p.p_below);
        } catch (const std::invalid_argument&) {
          p.why = "Cohen's d undefined: no variance in either sample";
        }
      } else {
        const auto t = two_sided(p.a.v, p.b.v, student);
        p.p = t.p;
        p.test = t.test;
        raw.push_back(p.p);
      }
    }
    parts.push_back(p);
  }
  if (!raw.empty()) {
    const auto adj = student ? stats::bonferroni(raw) : stats::holm(raw);
    std::vector<double> adj_below;
    if (effect) adj_below = stats::holm(raw_below).adjusted_p;
    std::size_t k = 0;
    for (auto& p : parts)
      if (p.why.empty()) {
        p.p_adj = adj.adjusted_p[k];
        if (effect) p.p_below_adj = adj_below[k];
        ++k;
      }
  }
  const std::size_t m = std::max<std::size_t>(raw.size(), 1);
  const std::string family = raw.size() > 1 ? " over " + std::to_string(raw.size()) : "";
  r.test = effect ? "Cohen's d in the claimed direction against " + printf_string("%.1f", c.bound) +
                        " (non-central t, one-sided each way, Holm" + family + ")"
                  : std::string(student ? "Student's t-test (two-sided, the paper's), Bonferroni"
                                        : "Welch's t-test (two-sided), Holm") +
                        family + "; the exact permutation test where a sample does not vary";
  std::string measured, ps;
  int reproduced = 0, reversed = 0, below = 0, untestable = 0, open = 0;
  std::string untestable_list;
  RunsNeeded most;  // the inconclusive comparison needing the most runs
  auto more = [](const RunsNeeded& x, const RunsNeeded& y) {  // x needs more runs than y
    if (!y.known()) return x.known();
    if (x.beyond) return !y.beyond || x.beyond > y.beyond;
    return !y.beyond && x.runs && y.runs && *x.runs > *y.runs;
  };
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto& p = parts[i];
    const auto& cmp = c.comparisons[i];
    const char* rel = cmp.direction > 0 ? ">" : "<";
    const std::string name = p.a.what + " " + rel + " " + p.b.what;
    const std::string ma = p.a.v.empty() ? kDash : value_text(stats::mean(p.a.v), cmp.a.metric);
    const std::string mb = p.b.v.empty() ? kDash : value_text(stats::mean(p.b.v), cmp.b.metric);
    measured += (measured.empty() ? "" : "; ") + p.a.what + " " + ma + " vs " + p.b.what + " " + mb;
    ClaimPart part;
    part.comparison = name;
    part.first = p.a.v.empty() ? kNaN : stats::mean(p.a.v);
    part.second = p.b.v.empty() ? kNaN : stats::mean(p.b.v);
    part.first_runs = p.a.v.size();
    part.second_runs = p.b.v.size();
    part.test = p.test;
    part.p = p.p;
    part.p_adjusted = p.p_adj;
    part.cohens_d = p.d;
    part.reason = p.why;
    if (!p.why.empty()) {
      part.verdict = Verdict::untestable;
      ++untestable;
      if (untestable_list.find(p.why) == std::string::npos)  // each reason once
        untestable_list += (untestable_list.empty() ? "" : "; ") + p.why;
      ps += std::string(ps.empty() ? "" : ", ") + kDash;
    } else if (effect) {
      measured += " (d = " + printf_string("%.2f", p.d) + ")";
      ps += (ps.empty() ? "" : ", ") + p_text(p.p_adj);
      r.p.push_back(p.p);
      r.p_adjusted.push_back(p.p_adj);
      if (p.p_adj < kAlpha) {
        part.verdict = Verdict::reproduced;
        ++reproduced;
      } else if (p.p_below_adj < kAlpha) {
        part.verdict = Verdict::not_reproduced;
        ++below;
      } else {
        part.verdict = Verdict::inconclusive;
        ++open;
        const int to = p.d >= c.bound ? +1 : -1;
        const double dd = p.d;
        part.runs_needed = runs_for([&](double k) {
          return stats::power_effect_bound(dd, c.bound, to, k, kAlpha / static_cast<double>(m));
        }, to > 0 ? "d above " + printf_string("%.1f", c.bound) : "d below " + printf_string("%.1f", c.bound));
      }
    } else {
      ps += (ps.empty() ? "" : ", ") + p_text(p.p_adj);
      r.p.push_back(p.p);
      r.p_adjusted.push_back(p.p_adj);
      const double diff = stats::mean(p.a.v) - stats::mean(p.b.v);
      const bool significant = p.p_adj < kAlpha;
      if (significant && diff * cmp.direction > 0) {
        part.verdict = Verdict::reproduced;
        ++reproduced;
      } else if (significant && diff * cmp.direction < 0) {
        part.verdict = Verdict::reversed;
        ++reversed;
      } else {
        part.verdict = Verdict::inconclusive;
        ++open;
        part.runs_needed = runs_two_sample(p.a.v, p.b.v, kAlpha / static_cast<double>(m),
                                           diff * cmp.direction >= 0 ? "the claimed direction" : "the reverse");
      }
    }
    if (part.verdict == Verdict::inconclusive && more(part.runs_needed, most)) most = part.runs_needed;
    r.parts.push_back(std::move(part));
  }
  r.measured = measured;
  if (!ps.empty()) r.test += ": p = " + ps;
  const int n = static_cast<int>(parts.size());
  auto count = [&](int k, const char* what) { return std::to_string(k) + " of " + std::to_string(n) + " " + what; };
  std::string tally;
  auto add = [&](int k, const char* what) {
    if (k > 0) tally += (tally.empty() ? "" : ", ") + count(k, what);
  };
  add(reproduced, "reproduced");
  add(reversed, "reversed");
  add(below, "shown below the bound");
  add(open, "inconclusive");
  add(untestable, "untestable");
  const std::string listed = untestable > 0 ? " (" + untestable_list + ")" : "";
  if (untestable == n) {
    r.verdict = Verdict::untestable;
    r.reason = untestable_list;
  } else if (reproduced == n) {
    r.verdict = Verdict::reproduced;
    r.reason = n > 1 ? "all " + std::to_string(n) + " in the claimed direction" : "significant in the claimed direction";
    if (effect) r.reason = n > 1 ? "all " + std::to_string(n) + " shown above the bound" : "shown above the bound";
  } else if (reversed == n) {
    r.verdict = Verdict::reversed;
    r.reason = n > 1 ? "all " + std::to_string(n) + " significant the other way" : "significant the other way";
  } else if (reversed + below > 0) {
    r.verdict = Verdict::not_reproduced;
    r.reason = tally + listed;
  } else if (open == 0) {  // only reproduced and untestable ones
    r.verdict = Verdict::untestable;
    r.reason = count(reproduced, "reproduced") + "; the rest untestable: " + untestable_list;
  } else {
    set_inconclusive(r, (n > 1 ? tally : std::string("not significant")) + listed, most);
    if (n > 1) r.reason += " (the comparison needing the most)";
  }
  return r;
}

// ---------------------------------------------------------------- future-work claims

// Two run samples equal within a margin (margins::kSampleEfficiencyMargins):
// reproduced when TOST (Welch) shows the difference inside ±margin; not
// reproduced when Welch's two-sided test finds a difference; otherwise
// inconclusive, with the runs per side that would show equivalence (or the
// difference) at 80 % power.
Result eval_equivalent(const Claim& c, const ViewData& data) {
  Result r;
  const Comparison& cmp = c.comparisons.at(0);
  const Metric metric = cmp.a.metric;
  double margin = kNaN;
  for (const auto& mg : margins::kSampleEfficiencyMargins)
    if (mg.metric == metric) margin = mg.value;
  if (!std::isfinite(margin)) throw std::logic_error("no sample-efficiency margin for this metric in margins.hpp");
  r.margin = margin;
  const Values a = data.values(cmp.a), b = data.values(cmp.b);
  auto summary = [metric](const Values& x) {
    if (x.v.empty()) return x.what + " " + kDash;
    return x.what + " " + value_text(stats::mean(x.v), metric) +
           (x.v.size() >= 2 ? " ± " + value_text(stats::sample_sd(x.v), metric) : "") + " (" +
           std::to_string(x.v.size()) + " runs)";
  };
  r.measured = summary(a) + " vs " + summary(b);
  r.test = "TOST (Welch) of " + a.what + " − " + b.what + ", margin ±" + value_text(margin, metric) +
           (metric == Metric::success || metric == Metric::battery ? " pp" : "");
  r.reason = untestable_reason(a, cmp.a, 2);
  if (r.reason.empty()) r.reason = untestable_reason(b, cmp.b, 2);
  if (!r.reason.empty()) return r;
  if (!varies(a.v) && !varies(b.v)) {
    r.reason = "neither sample varies: no t-based test";
    return r;
  }
  const auto e = stats::tost_welch(a.v, b.v, margin, kAlpha);
  r.difference = e.difference;
  r.lower = e.lower;
  r.upper = e.upper;
  r.p_equivalence = e.p;
  r.p_difference = stats::welch_t_test(a.v, b.v).p;
  r.measured += "; difference " + printf_string("%+.1f", r.difference) + ", 90 % CI [" + value_text(r.lower, metric) +
                ", " + value_text(r.upper, metric) + "]";
  r.test += ": p = " + p_text(r.p_equivalence) + "; difference (Welch): p = " + p_text(r.p_difference);
  if (r.p_equivalence < kAlpha) {
    r.verdict = Verdict::reproduced;
    r.reason = "equivalent within ±" + value_text(margin, metric) + " pp";
  } else if (r.p_difference < kAlpha) {
    r.verdict = Verdict::not_reproduced;
    r.reason = a.what + (r.difference > 0 ? " higher" : " lower") + " by " + value_text(std::fabs(r.difference), metric) +
               ", a significant difference";
  } else {
    const bool inside = std::fabs(r.difference) < margin;
    const stats::PowerDesign design{sd_of(a.v), stats::PowerDesign::Other::same_size, sd_of(b.v), 0};
    RunsNeeded needed =
        inside ? runs_for([&](double k) { return stats::power_tost(design, k, r.difference, margin, kAlpha); },
                          "equivalence")
               : runs_two_sample(a.v, b.v, kAlpha, "the difference");
    set_inconclusive(r,
                     "neither equivalence within ±" + value_text(margin, metric) + " pp nor a difference is shown with " +
                         std::to_string(a.v.size()) + " and " + std::to_string(b.v.size()) + " runs",
                     std::move(needed));
  }
  return r;
}

// ---------------------------------------------------------------- deployment claims

// A claimed interval [low, high] of a value (the paper's estimated gap):
// reproduced only when ours is shown inside it, which is TOST against the
// interval's midpoint with half its width as the margin (the 90 % interval of
// our mean inside [low, high]); not reproduced when ours differs
// significantly (two-sided, alpha) from the nearer end, outside it;
// otherwise inconclusive. The claimed interval is the equivalence region: no
// margin of margins.hpp enters (docs/statistics.md, "Verdicts").
Result eval_range(const Claim& c, const ViewData& data) {
  Result r;
  const Values x = data.values(c.sample);
  const double centre = (c.low + c.high) / 2, half = (c.high - c.low) / 2;
  r.margin = half;
  r.test = "TOST against the claimed " + f1(c.low) + "–" + f1(c.high) + " pp (its midpoint " + f1(centre) + " ± " +
           f1(half) + ")";
  r.measured = x.v.empty() ? std::string(kDash)
                           : f1(stats::mean(x.v)) + (x.v.size() >= 2 ? " ± " + f1(stats::sample_sd(x.v)) : "") +
                                 " pp (" + std::to_string(x.v.size()) + " run" + (x.v.size() == 1 ? "" : "s") + ")";
  r.reason = untestable_reason(x, c.sample, 2);
  if (!r.reason.empty()) return r;
  const double m = stats::mean(x.v), sd = sd_of(x.v);
  const double nearer = m < centre ? c.low : c.high;
  // As a value claim's: the difference from the claimed midpoint, its 90 %
  // interval, the margin half the range.
  r.difference = m - centre;
  bool exact = false;
  if (sd > 0) {
    const auto e = stats::tost_one_sample(x.v, centre, half, kAlpha);
    r.p_equivalence = e.p;
    r.lower = e.lower;
    r.upper = e.upper;
    r.p_difference = stats::two_sided_t_p((m - nearer) / e.standard_error, e.df);
  } else {
    exact = true;  // every run the same: the exact sign-flip tests
    r.p_equivalence = std::max(stats::sign_flip_test(x.v, c.low).p_greater, stats::sign_flip_test(x.v, c.high).p_less);
    r.p_difference = stats::sign_flip_test(x.v, nearer).p_two_sided;
  }
  r.measured += std::isfinite(r.lower) ? "; 90 % CI [" + f1(centre + r.lower) + ", " + f1(centre + r.upper) + "]"
                                       : std::string("; every run equal");
  r.test += std::string(exact ? " (exact sign-flip tests: every run the same)" : "") + ": p = " +
            p_text(r.p_equivalence) + "; against the nearer end " + f1(nearer) + (exact ? " (exact)" : " (t)") +
            ": p = " + p_text(r.p_difference);
  const bool inside = m > c.low && m < c.high;
  if (r.p_equivalence < kAlpha) {
    r.verdict = Verdict::reproduced;
    r.reason = "shown inside " + f1(c.low) + "–" + f1(c.high) + " pp";
  } else if (!inside && r.p_difference < kAlpha) {
    r.verdict = Verdict::not_reproduced;
    r.reason = std::string("ours ") + (m < c.low ? "below" : "above") + " the claimed range by " +
               f1(std::fabs(m - nearer)) + " pp, a significant difference";
  } else {
    const std::string why = "neither inside " + f1(c.low) + "–" + f1(c.high) + " pp nor outside it is shown with " +
                            std::to_string(x.v.size()) + " runs";
    const stats::PowerDesign design{sd, stats::PowerDesign::Other::value, 0, 0};
    RunsNeeded needed =
        exact ? exact_runs([inside](std::uint64_t k) { return (inside ? 1.0 : 2.0) / std::ldexp(1.0, int(k)); },
                           kAlpha, inside ? "it inside the range" : "it outside the range")
        : inside ? runs_for([&](double k) { return stats::power_tost(design, k, m - centre, half, kAlpha); },
                            "it inside the range")
        : m == nearer
            ? RunsNeeded{std::nullopt, 0, "it outside the range"}
            : runs_for([&](double k) { return stats::power_t_test(design, k, std::fabs(m - nearer), kAlpha / 2); },
                       "it outside the range");
    needed.per = "";
    set_inconclusive(r, why, std::move(needed));
  }
  return r;
}

// The order of c.groups on one body kept on another: every pair of groups
// whose success differs significantly on the first (two-sided, Holm over the
// pairs) is one directional comparison on c.body, and the claim is the
// family of those comparisons (eval_family: reproduced when every one is
// significant the same way, not reproduced when one is significant the other
// way). No pair ordered on the first body: untestable, nothing to keep.
Result eval_ordering(const Claim& c, const ViewData& data) {
  struct Group {
    Sample sample;
    Values values;
  };
  std::vector<Group> groups;
  for (const auto& s : c.groups) {
    Values v = data.values(s);
    if (untestable_reason(v, s, 2).empty()) groups.push_back({s, std::move(v)});
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<double> raw;
  for (std::size_t i = 0; i < groups.size(); ++i)
    for (std::size_t j = i + 1; j < groups.size(); ++j) {
      pairs.emplace_back(i, j);
      raw.push_back(two_sided(groups[i].values.v, groups[j].values.v, false).p);
    }
  Claim kept;
  kept.kind = ClaimKind::directional;
  std::string order;
  if (!raw.empty()) {
    const auto adj = stats::holm(raw).adjusted_p;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (adj[k] >= kAlpha) continue;
      const Group& a = groups[pairs[k].first];
      const Group& b = groups[pairs[k].second];
      const bool a_higher = stats::mean(a.values.v) > stats::mean(b.values.v);
      Sample sa = a.sample, sb = b.sample;
      sa.body = sb.body = c.body;
      kept.comparisons.push_back({a_higher ? sa : sb, a_higher ? sb : sa, +1});
      order += std::string(order.empty() ? "" : ", ") + (a_higher ? a : b).values.what + " > " +
               (a_higher ? b : a).values.what;
    }
  }
  if (kept.comparisons.empty()) {
    Result r;
    r.test = "the pairs ordered on the first body (Welch, Holm over " + std::to_string(pairs.size()) +
             "), each tested on the " + c.body;
    r.measured = kDash;
    r.reason = groups.size() < 2 ? "fewer than two methods with 2 or more runs"
                                 : "no pair of methods is ordered significantly on the first body: no order to keep";
    return r;
  }
  Result r = eval_family(kept, data);
  r.test = "ordered on the point mass (Welch or exact permutation, Holm over " + std::to_string(pairs.size()) +
           " pairs): " + order + "; on the " + c.body + ": " + r.test;
  return r;
}

Result evaluate(const Claim& c, const ViewData& data) {
  switch (c.kind) {
    case ClaimKind::mean_sd:
    case ClaimKind::single_value: return eval_value(c, data);
    case ClaimKind::at_least: return eval_at_least(c, data);
    case ClaimKind::anova: return eval_anova(c, data);
    case ClaimKind::pairs_bonferroni:
    case ClaimKind::min_effect:
    case ClaimKind::directional: return eval_family(c, data);
    case ClaimKind::range: return eval_range(c, data);
    case ClaimKind::ordering: return eval_ordering(c, data);
    case ClaimKind::equivalent: return eval_equivalent(c, data);
  }
  return {};
}

}  // namespace

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::reproduced: return "reproduced";
    case Verdict::not_reproduced: return "not reproduced";
    case Verdict::reversed: return "reversed";
    case Verdict::inconclusive: return "inconclusive";
    case Verdict::untestable: return "untestable";
  }
  return "";
}

std::vector<ClaimView> claim_views(const Study& study, const std::string& suffix) {
  std::vector<ClaimView> views;
  for (const auto& p : study.presets) views.push_back({&study, p, "at " + p + suffix});
  if (views.empty()) views.push_back({&study, "", "this study" + suffix});
  return views;
}

ClaimsTable claims_table(const std::vector<ClaimView>& views) {
  ClaimsTable out;
  out.views = views;
  out.tally.assign(views.size(), {0, 0, 0, 0, 0});
  std::vector<ViewData> data;
  for (const auto& v : views) data.emplace_back(v);
  // The paper's claims, its deployment claims where a study has transfer
  // runs and its future work where it has sample_efficiency runs; a study of
  // only such runs is tested on their claims only.
  bool transfer = false, future = false, other = false;
  for (const auto& v : views)
    for (const auto& r : v.study->runs)
      (r.rid.group == RunGroup::transfer ? transfer : r.rid.group == RunGroup::sample_efficiency ? future : other) = true;
  std::vector<const Claim*> claims;
  if (other || (!transfer && !future))
    for (const auto& c : paper_claims()) claims.push_back(&c);
  if (transfer)
    for (const auto& c : deployment_claims()) claims.push_back(&c);
  if (future)
    for (const auto& c : future_work_claims()) claims.push_back(&c);
  for (const Claim* claim : claims) {
    const Claim& c = *claim;
    ClaimRow row;
    row.claim = &c;
    for (std::size_t i = 0; i < views.size(); ++i) {
      try {
        row.results.push_back(evaluate(c, data[i]));
      } catch (const std::invalid_argument& e) {  // e.g. more runs than an exact test enumerates
        Result r;
        r.measured = kDash;
        r.reason = std::string("the test cannot be computed: ") + e.what();
        row.results.push_back(std::move(r));
      }
      ++out.tally[i][static_cast<std::size_t>(row.results.back().verdict)];
    }
    out.rows.push_back(std::move(row));
  }
  return out;
}

}  // namespace ag::apps::report
