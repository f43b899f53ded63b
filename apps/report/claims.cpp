#include "report/claims.hpp"

#include "experiments.hpp"
#include "report/paper.hpp"

#include <aerograd/stats/corrections.hpp>
#include <aerograd/stats/descriptive.hpp>
#include <aerograd/stats/hypothesis.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

namespace ag::apps::report {

// ---------------------------------------------------------------- samples from a view

namespace {

constexpr double kAlpha = 0.05;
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
  if (p == 0) return "0";  // both samples constant and different (t infinite)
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
    }
    std::vector<double> success;
    for (const Run* r : runs) {
      const Score* score = &r->eval;
      if (condition) {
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

// A two-sample t-test where both samples may be constant: equal constant
// samples give t = 0, p = 1; different ones t = ±inf, p = 0 (the limit).
stats::TTest t_test(const std::vector<double>& a, const std::vector<double>& b, bool welch) {
  try {
    return welch ? stats::welch_t_test(a, b) : stats::student_t_test(a, b);
  } catch (const std::invalid_argument&) {
    const double d = stats::mean(a) - stats::mean(b);
    const double df = welch ? 1.0 : static_cast<double>(a.size() + b.size() - 2);
    if (d == 0) return {0.0, df, 1.0};
    return {d > 0 ? INFINITY : -INFINITY, df, 0.0};
  }
}

Result eval_mean_sd(const Claim& c, const ViewData& data) {
  Result r;
  const Values x = data.values(c.sample);
  const std::string unit = metric_unit(c.sample.metric);
  r.test = "Welch's t-test against the paper's mean ± sd (n = " + printf_string("%.0f", c.n) + ")";
  if (!x.v.empty()) {
    const double m = stats::mean(x.v);
    r.measured = f1(m) + (x.v.size() >= 2 ? " ± " + f1(stats::sample_sd(x.v)) : std::string()) + " " + unit + " (" +
                 std::to_string(x.v.size()) + " runs)";
  } else {
    r.measured = kDash;
  }
  r.reason = untestable_reason(x, c.sample, 2);
  if (!r.reason.empty()) return r;
  const double m = stats::mean(x.v), sd = stats::sample_sd(x.v);
  stats::TTest t;
  try {
    t = stats::welch_t_test_from_summary(m, sd, static_cast<double>(x.v.size()), c.mean, c.sd, c.n);
  } catch (const std::invalid_argument& e) {
    r.reason = e.what();
    return r;
  }
  r.p = {t.p};
  r.test += ": p = " + p_text(t.p);
  if (t.p >= kAlpha) {
    r.verdict = Verdict::reproduced;
    r.reason = "the difference (" + printf_string("%+.1f", m - c.mean) + ") is not significant at 0.05 with " +
               std::to_string(x.v.size()) + " runs";
  } else {
    r.verdict = Verdict::not_reproduced;
    r.reason = std::string("ours ") + (m > c.mean ? "higher" : "lower") + " by " + f1(std::fabs(m - c.mean));
  }
  return r;
}

Result eval_in_ci(const Claim& c, const ViewData& data) {
  Result r;
  const Values x = data.values(c.sample);
  r.test = "is the claimed value inside our 95 % t interval of the mean?";
  r.reason = untestable_reason(x, c.sample, 2);
  if (x.v.empty()) {
    r.measured = kDash;
    return r;
  }
  const double m = stats::mean(x.v);
  r.measured = value_text(m, c.sample.metric) + " " + metric_unit(c.sample.metric);
  if (!r.reason.empty()) {
    r.measured += " (" + std::to_string(x.v.size()) + " run(s))";
    return r;
  }
  const auto ci = stats::mean_confidence_interval(x.v, 0.95);
  r.measured += ", 95 % CI [" + value_text(ci.lower, c.sample.metric) + ", " + value_text(ci.upper, c.sample.metric) +
                "] (" + std::to_string(x.v.size()) + " runs)";
  if (c.mean >= ci.lower && c.mean <= ci.upper) {
    r.verdict = Verdict::reproduced;
    r.reason = "the claimed " + value_text(c.mean, c.sample.metric) + " lies inside";
  } else {
    r.verdict = Verdict::not_reproduced;
    r.reason = std::string("ours ") + (m > c.mean ? "higher" : "lower") + ": the claimed " +
               value_text(c.mean, c.sample.metric) + " lies outside";
  }
  return r;
}

Result eval_anova(const Claim& c, const ViewData& data) {
  Result r;
  r.test = "one-way ANOVA";
  std::vector<std::vector<double>> groups;
  std::string means;
  for (const auto& s : c.groups) {
    const Values x = data.values(s);
    const std::string why = untestable_reason(x, s, 2);
    if (!why.empty()) {
      r.reason = why;
      r.measured = kDash;
      return r;
    }
    groups.push_back(x.v);
    means += (means.empty() ? "" : ", ") + x.what + " " + f1(stats::mean(x.v));
  }
  try {
    const auto a = stats::one_way_anova(groups);
    r.measured = "F(" + printf_string("%.0f", a.df_between) + ", " + printf_string("%.0f", a.df_within) + ") = " +
                 printf_string("%.2f", a.f) + " (means " + means + ")";
    r.p = {a.p};
    r.test += ": p = " + p_text(a.p);
    const bool below = a.p < c.bound;
    r.verdict = below ? Verdict::reproduced : Verdict::not_reproduced;
    r.reason = std::string("p ") + (below ? "<" : "≥") + " " + printf_string("%g", c.bound);
  } catch (const std::invalid_argument& e) {
    r.measured = "means " + means;
    r.reason = std::string("ANOVA undefined: ") + e.what();
  }
  return r;
}

// The claim's comparisons, each tested two-sided, the family corrected
// (Holm for Welch; Bonferroni for the paper's Student pairs); a comparison
// is reproduced when significant in the claimed direction, reversed when
// significant the other way. The claim: reproduced if every comparison is,
// reversed if every one is reversed, untestable if none (or only the
// reproduced ones) could be tested, otherwise not reproduced.
Result eval_family(const Claim& c, const ViewData& data) {
  Result r;
  const bool student = c.kind == ClaimKind::pairs_bonferroni;
  const bool effect = c.kind == ClaimKind::min_effect;
  struct Part {
    Values a, b;
    std::string why;
    stats::TTest t{};
    double d = kNaN, p_adj = kNaN;
    Verdict v = Verdict::untestable;
  };
  std::vector<Part> parts;
  std::vector<double> raw;
  for (const auto& cmp : c.comparisons) {
    Part p;
    p.a = data.values(cmp.a);
    p.b = data.values(cmp.b);
    p.why = untestable_reason(p.a, cmp.a, 2);
    if (p.why.empty()) p.why = untestable_reason(p.b, cmp.b, 2);
    if (p.why.empty()) {
      if (effect) {
        try {
          p.d = stats::cohens_d(p.a.v, p.b.v) * cmp.direction;
        } catch (const std::invalid_argument&) {
          p.why = "Cohen's d undefined: no variance in either sample";
        }
      } else {
        p.t = t_test(p.a.v, p.b.v, !student);
        raw.push_back(p.t.p);
      }
    }
    parts.push_back(p);
  }
  if (!raw.empty()) {
    const auto adj = student ? stats::bonferroni(raw) : stats::holm(raw);
    std::size_t k = 0;
    for (auto& p : parts)
      if (p.why.empty() && !effect) p.p_adj = adj.adjusted_p[k++];
  }
  const std::string m = std::to_string(raw.size());
  r.test = effect ? "Cohen's d (pooled sd) in the claimed direction, against " + printf_string("%.1f", c.bound) +
                        " (no test)"
                  : std::string(student ? "Student's t-test (two-sided, the paper's), Bonferroni" : "Welch's t-test "
                                                                                                       "(two-sided), Holm") +
                        (raw.size() > 1 ? " over " + m : "");
  std::string measured, ps;
  int reproduced = 0, reversed = 0, untestable = 0, flat = 0;
  std::string untestable_list;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto& p = parts[i];
    const auto& cmp = c.comparisons[i];
    const char* rel = cmp.direction > 0 ? ">" : "<";
    const std::string name = p.a.what + " " + rel + " " + p.b.what;
    const std::string ma = p.a.v.empty() ? kDash : value_text(stats::mean(p.a.v), cmp.a.metric);
    const std::string mb = p.b.v.empty() ? kDash : value_text(stats::mean(p.b.v), cmp.b.metric);
    measured += (measured.empty() ? "" : "; ") + p.a.what + " " + ma + " vs " + p.b.what + " " + mb;
    if (!p.why.empty()) {
      p.v = Verdict::untestable;
      ++untestable;
      if (untestable_list.find(p.why) == std::string::npos)  // each reason once
        untestable_list += (untestable_list.empty() ? "" : "; ") + p.why;
      if (!effect) ps += std::string(ps.empty() ? "" : ", ") + kDash;
    } else if (effect) {
      measured += " (d = " + printf_string("%.2f", p.d) + ")";
      if (p.d >= c.bound) {
        p.v = Verdict::reproduced;
        ++reproduced;
      } else if (p.d <= -c.bound) {
        p.v = Verdict::reversed;
        ++reversed;
      } else {
        p.v = Verdict::not_reproduced;
        ++flat;
      }
    } else {
      ps += (ps.empty() ? "" : ", ") + p_text(p.p_adj);
      r.p.push_back(p.t.p);
      r.p_adjusted.push_back(p.p_adj);
      const double diff = stats::mean(p.a.v) - stats::mean(p.b.v);
      const bool significant = p.p_adj < kAlpha;
      if (significant && diff * cmp.direction > 0) {
        p.v = Verdict::reproduced;
        ++reproduced;
      } else if (significant && diff * cmp.direction < 0) {
        p.v = Verdict::reversed;
        ++reversed;
      } else {
        p.v = Verdict::not_reproduced;
        ++flat;
      }
    }
    ClaimPart part;
    part.comparison = name;
    part.first = p.a.v.empty() ? kNaN : stats::mean(p.a.v);
    part.second = p.b.v.empty() ? kNaN : stats::mean(p.b.v);
    part.first_runs = p.a.v.size();
    part.second_runs = p.b.v.size();
    part.p = effect || !p.why.empty() ? kNaN : p.t.p;
    part.p_adjusted = p.p_adj;
    part.cohens_d = p.d;
    part.verdict = p.v;
    part.reason = p.why;
    r.parts.push_back(std::move(part));
  }
  r.measured = measured;
  if (!effect && !ps.empty()) r.test += ": p = " + ps;
  const int n = static_cast<int>(parts.size());
  auto count = [&](int k, const char* what) { return std::to_string(k) + " of " + std::to_string(n) + " " + what; };
  if (untestable == n) {
    r.verdict = Verdict::untestable;
    r.reason = untestable_list;
  } else if (reproduced == n) {
    r.verdict = Verdict::reproduced;
    r.reason = n > 1 ? "all " + std::to_string(n) + " in the claimed direction" : "significant in the claimed direction";
  } else if (reversed == n) {
    r.verdict = Verdict::reversed;
    r.reason = n > 1 ? "all " + std::to_string(n) + " significant the other way" : "significant the other way";
  } else if (reproduced + untestable == n) {
    r.verdict = Verdict::untestable;
    r.reason = count(reproduced, "reproduced") + "; the rest untestable: " + untestable_list;
  } else {
    r.verdict = Verdict::not_reproduced;
    std::string parts_text;
    auto add = [&](int k, const char* what) {
      if (k > 0) parts_text += (parts_text.empty() ? "" : ", ") + count(k, what);
    };
    add(reproduced, "reproduced");
    add(reversed, "reversed");
    add(flat, effect ? "below the bound" : "not significant");
    add(untestable, "untestable");
    r.reason = n > 1 ? parts_text : (flat ? std::string(effect ? "below the bound" : "not significant") : parts_text);
    if (untestable > 0) r.reason += " (" + untestable_list + ")";
  }
  return r;
}

Result evaluate(const Claim& c, const ViewData& data) {
  switch (c.kind) {
    case ClaimKind::mean_sd: return eval_mean_sd(c, data);
    case ClaimKind::in_ci: return eval_in_ci(c, data);
    case ClaimKind::anova: return eval_anova(c, data);
    case ClaimKind::pairs_bonferroni:
    case ClaimKind::min_effect:
    case ClaimKind::directional: return eval_family(c, data);
  }
  return {};
}

}  // namespace

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::reproduced: return "reproduced";
    case Verdict::not_reproduced: return "not reproduced";
    case Verdict::reversed: return "reversed";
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
  out.tally.assign(views.size(), {0, 0, 0, 0});
  std::vector<ViewData> data;
  for (const auto& v : views) data.emplace_back(v);
  for (const auto& c : paper_claims()) {
    ClaimRow row;
    row.claim = &c;
    for (std::size_t i = 0; i < views.size(); ++i) {
      row.results.push_back(evaluate(c, data[i]));
      ++out.tally[i][static_cast<std::size_t>(row.results.back().verdict)];
    }
    out.rows.push_back(std::move(row));
  }
  return out;
}

}  // namespace ag::apps::report
