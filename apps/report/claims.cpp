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
using nlohmann::json;

// ---------------------------------------------------------------- the claims, as data

const std::vector<Claim>& paper_claims() {
  static const std::vector<Claim> claims = [] {
    auto claim = [](std::string id, std::string source, std::string text) {
      Claim c;
      c.id = std::move(id);
      c.source = std::move(source);
      c.text = std::move(text);
      return c;
    };
    auto main = [](const std::string& algo, Metric m) { return Sample{Source::main, algo, m, "", 8}; };
    auto ablation = [](const std::string& mode, Metric m) { return Sample{Source::ablation, "sac", m, mode, 8}; };
    auto retrained = [](const std::string& c) { return Sample{Source::retrained, "sac", Metric::success, c, 8}; };
    auto not_retrained = [](const std::string& c) {
      return Sample{Source::not_retrained, "sac", Metric::success, c, 8};
    };
    auto density = [](const std::string& algo, int k) { return Sample{Source::density, algo, Metric::success, "", k}; };
    auto mean_sd = [&](std::string id, std::string source, std::string text, Sample s, double mean, double sd,
                      double n) {
      Claim c = claim(std::move(id), std::move(source), std::move(text));
      c.kind = ClaimKind::mean_sd;
      c.sample = std::move(s);
      c.mean = mean;
      c.sd = sd;
      c.n = n;
      return c;
    };
    auto in_ci = [&](std::string id, std::string source, std::string text, Sample s, double value) {
      Claim c = claim(std::move(id), std::move(source), std::move(text));
      c.kind = ClaimKind::in_ci;
      c.sample = std::move(s);
      c.mean = value;
      return c;
    };
    auto family = [&](std::string id, std::string source, std::string text, ClaimKind kind,
                     std::vector<Comparison> comparisons, double bound = 0) {
      Claim c = claim(std::move(id), std::move(source), std::move(text));
      c.kind = kind;
      c.comparisons = std::move(comparisons);
      c.bound = bound;
      return c;
    };
    using paper::kTable7;
    std::vector<Claim> v;
    for (const auto& [algo, name] : std::vector<std::pair<std::string, std::string>>{
             {"sac", "SAC"}, {"ppo", "PPO"}, {"dqn", "DQN"}, {"astar", "A*+PID"}}) {
      const auto& t = kTable7.at(algo);
      char text[160];
      std::snprintf(text, sizeof text, "%s: %.1f ± %.1f %% success (5 seeds)", name.c_str(), t.success.mean,
                    t.success.sd);
      v.push_back(mean_sd("abstract." + algo + ".success", "abstract", text, main(algo, Metric::success),
                          t.success.mean, t.success.sd, 5));
      std::snprintf(text, sizeof text, "%s: %.1f ± %.1f %% battery used (5 seeds)", name.c_str(), t.battery.mean,
                    t.battery.sd);
      v.push_back(mean_sd("abstract." + algo + ".battery", "abstract", text, main(algo, Metric::battery),
                          t.battery.mean, t.battery.sd, 5));
    }
    {
      Claim c = claim("abstract.anova", "abstract, Table 6",
                      "One-way ANOVA over the success of SAC, PPO and DQN: F = 93.96, p < 0.001");
      c.kind = ClaimKind::anova;
      c.groups = {main("sac", Metric::success), main("ppo", Metric::success), main("dqn", Metric::success)};
      c.bound = 0.001;
      v.push_back(c);
    }
    const auto sr = Metric::success;
    const auto bat = Metric::battery;
    v.push_back(family("abstract.pairwise", "abstract, Table 6",
                       "All pairwise comparisons of success are significant after Bonferroni correction, in the "
                       "order SAC > PPO > DQN > A*+PID",
                       ClaimKind::pairs_bonferroni,
                       {{main("sac", sr), main("ppo", sr)},
                        {main("sac", sr), main("dqn", sr)},
                        {main("sac", sr), main("astar", sr)},
                        {main("ppo", sr), main("dqn", sr)},
                        {main("ppo", sr), main("astar", sr)},
                        {main("dqn", sr), main("astar", sr)}}));
    v.push_back(family("abstract.cohens_d", "abstract, Table 6",
                       "Cohen's d ≥ 3.6 for every pair of Table 6 (SAC–PPO 3.63, SAC–DQN 9.09, PPO–DQN 4.82)",
                       ClaimKind::min_effect,
                       {{main("sac", sr), main("ppo", sr)},
                        {main("sac", sr), main("dqn", sr)},
                        {main("ppo", sr), main("dqn", sr)}},
                       3.6));
    {
      std::vector<Comparison> parts;
      for (const auto& mode : ablation_modes()) {
        parts.push_back({ablation("full", sr), ablation(mode, sr), +1});
        parts.push_back({ablation("full", bat), ablation(mode, bat), -1});
      }
      v.push_back(family("abstract.ablation", "abstract, Table 8",
                         "Ablation confirms each reward component contributes independently: every reduced reward "
                         "gives lower success and higher battery use than the full reward",
                         ClaimKind::directional, parts));
    }
    {
      const auto& t = paper::kTable9.at("noise5_wind03");
      v.push_back(mean_sd("abstract.robustness", "abstract, Table 9",
                          "SAC maintains above 68.7 % success under combined sensor noise and wind without "
                          "retraining (Table 9: 68.7 ± 4.3, 3 seeds)",
                          not_retrained("noise5_wind03"), t.success.mean, t.success.sd, 3));
    }
    v.push_back(family("table7.pareto", "Table 7, section 4.1",
                       "SAC is best and Pareto-optimal: higher success and lower battery use than PPO, DQN and "
                       "A*+PID",
                       ClaimKind::directional,
                       {{main("sac", sr), main("ppo", sr), +1},
                        {main("sac", sr), main("dqn", sr), +1},
                        {main("sac", sr), main("astar", sr), +1},
                        {main("sac", bat), main("ppo", bat), -1},
                        {main("sac", bat), main("dqn", bat), -1},
                        {main("sac", bat), main("astar", bat), -1}}));
    v.push_back(family("table8.energy", "Table 8, conclusions",
                       "The energy-aware reward saves battery: 18.5 pp less than the conventional reward (24.2 % vs "
                       "42.7 %)",
                       ClaimKind::directional, {{ablation("full", bat), ablation("standard", bat), -1}}));
    for (const auto& mode : ablation_modes()) {
      const auto& t = paper::kTable8.at(mode);
      char text[200];
      std::snprintf(text, sizeof text, "Reward without %s: %+.1f pp success, %+.1f pp battery against the full reward (p %s)",
                    mode == "no_energy" ? "the energy penalty"
                    : mode == "no_bat_scale" ? "the battery-scaled goal bonus"
                                             : "either (the standard reward)",
                    t.delta_success, t.delta_battery, t.p);
      v.push_back(family("table8." + mode, "Table 8", text, ClaimKind::directional,
                         {{ablation("full", sr), ablation(mode, sr), +1},
                          {ablation("full", bat), ablation(mode, bat), -1}}));
    }
    {
      std::vector<Comparison> re, nre;
      for (const auto& c : robustness_conditions()) {
        re.push_back({retrained("clean"), retrained(c.name), +1});
        nre.push_back({not_retrained("clean"), not_retrained(c.name), +1});
      }
      v.push_back(family("table9.retrained", "Table 9",
                         "SAC's success drops under every condition (−3.8 to −13.5 pp), retrained under it",
                         ClaimKind::directional, re));
      v.push_back(family("table9.not_retrained", "Table 9, abstract",
                         "SAC's success drops under every condition (−3.8 to −13.5 pp), trained clean and not "
                         "retrained",
                         ClaimKind::directional, nre));
    }
    v.push_back(in_ci("density.sac16", "conclusions, Figure 5b", "SAC keeps 58.3 % success at 16 obstacles",
                      density("sac", 16), paper::kDensity.at("sac").at(16)));
    v.push_back(in_ci("density.dqn16", "conclusions, Figure 5b", "DQN keeps 32.8 % success at 16 obstacles",
                      density("dqn", 16), paper::kDensity.at("dqn").at(16)));
    v.push_back(family("density.sac_over_dqn", "conclusions, Figure 5b",
                       "At 16 obstacles SAC succeeds more often than DQN (58.3 % vs 32.8 %)", ClaimKind::directional,
                       {{density("sac", 16), density("dqn", 16), +1}}));
    v.push_back(family("density.trend", "Figure 5b",
                       "Success falls as obstacles are added: lower at 16 obstacles than at 4, for SAC and DQN",
                       ClaimKind::directional,
                       {{density("sac", 4), density("sac", 16), +1}, {density("dqn", 4), density("dqn", 16), +1}}));
    v.push_back(family("table10.steps", "Table 10, conclusions",
                       "SAC reaches 50 % success in the fewest steps: 72k vs PPO 118k and DQN 148k (2.06× faster "
                       "than DQN)",
                       ClaimKind::directional,
                       {{main("sac", Metric::steps_to_50), main("ppo", Metric::steps_to_50), -1},
                        {main("sac", Metric::steps_to_50), main("dqn", Metric::steps_to_50), -1}}));
    v.push_back(in_ci("table10.sac_steps", "Table 10", "SAC reaches 50 % success at 72,000 steps",
                      main("sac", Metric::steps_to_50), paper::kTable10.at("sac").steps));
    v.push_back(family("table10.auc", "Table 10",
                       "SAC has the largest normalised AUC of the success curve: 0.742 vs PPO 0.618, DQN 0.481",
                       ClaimKind::directional,
                       {{main("sac", Metric::auc), main("ppo", Metric::auc), +1},
                        {main("sac", Metric::auc), main("dqn", Metric::auc), +1}}));
    return v;
  }();
  return claims;
}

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
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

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
        runs = s.variant == "full" ? main_runs("sac") : select("ablation", "sac", [&](const Run& r) {
          return r.variant == s.variant;
        });
        break;
      case Source::retrained:
        runs = on_seeds(s.variant == "clean" ? main_runs("sac") : select("robustness", "sac", [&](const Run& r) {
          return r.variant == s.variant;
        }), robustness_seeds());
        break;
      case Source::not_retrained:
        runs = on_seeds(main_runs("sac"), robustness_seeds());
        condition = s.variant != "clean";
        break;
      case Source::density:
        runs = s.obstacles == 8 ? on_seeds(main_runs(s.algo), density_seeds())
                                : select("density", s.algo, [&](const Run& r) { return r.obstacles == s.obstacles; });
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
    return r.algo == algo && (!is_learned(algo) || r.preset == view_.preset);
  }
  template <class Keep>
  std::vector<const Run*> select(const std::string& group, const std::string& algo, Keep keep) const {
    std::vector<const Run*> out;
    for (const auto& r : view_.study->runs)
      if (r.group == group && matches(r, algo) && keep(r)) out.push_back(&r);
    return out;
  }
  std::vector<const Run*> main_runs(const std::string& algo) const {
    return select("main", algo, [](const Run&) { return true; });
  }
  static std::vector<const Run*> on_seeds(const std::vector<const Run*>& runs, const std::set<std::uint64_t>& seeds) {
    std::vector<const Run*> out;
    for (const Run* r : runs)
      if (seeds.count(r->seed)) out.push_back(r);
    return out;
  }
  // As the report's Table 9: the seeds of SAC's robustness runs, else its main seeds.
  std::set<std::uint64_t> robustness_seeds() const {
    std::set<std::uint64_t> s;
    for (const Run* r : select("robustness", "sac", [](const Run&) { return true; })) s.insert(r->seed);
    if (s.empty())
      for (const Run* r : main_runs("sac")) s.insert(r->seed);
    return s;
  }
  // As the report's density table: the seeds of any density run, else every main seed.
  std::set<std::uint64_t> density_seeds() const {
    std::set<std::uint64_t> s;
    for (const auto& r : view_.study->runs)
      if (r.group == "density") s.insert(r.seed);
    if (s.empty())
      for (const auto& r : view_.study->runs)
        if (r.group == "main") s.insert(r.seed);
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

enum class Verdict { reproduced, not_reproduced, reversed, untestable };
const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::reproduced: return "reproduced";
    case Verdict::not_reproduced: return "not reproduced";
    case Verdict::reversed: return "reversed";
    case Verdict::untestable: return "untestable";
  }
  return "";
}

struct Result {
  Verdict verdict = Verdict::untestable;
  std::string reason, measured, test;
  std::vector<double> p, p_adjusted;
  json parts = json::array();
};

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
    r.parts.push_back({{"comparison", name},
                       {"first", num(p.a.v.empty() ? kNaN : stats::mean(p.a.v))},
                       {"second", num(p.b.v.empty() ? kNaN : stats::mean(p.b.v))},
                       {"first_runs", p.a.v.size()},
                       {"second_runs", p.b.v.size()},
                       {"p", num(effect || !p.why.empty() ? kNaN : p.t.p)},
                       {"p_adjusted", num(p.p_adj)},
                       {"cohens_d", num(p.d)},
                       {"verdict", to_string(p.v)},
                       {"reason", p.why}});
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

std::string cell(const std::string& s) {
  std::string out;
  for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
  return out;
}

}  // namespace

std::vector<ClaimView> claim_views(const Study& study, const std::string& suffix) {
  std::vector<ClaimView> views;
  for (const auto& p : study.presets) views.push_back({&study, p, "at " + p + suffix});
  if (views.empty()) views.push_back({&study, "", "this study" + suffix});
  return views;
}

ClaimsOutput claims_table(const std::vector<ClaimView>& views) {
  ClaimsOutput out;
  std::vector<ViewData> data;
  for (const auto& v : views) data.emplace_back(v);
  std::string md = "| Claim (where) |";
  std::string rule = "| --- |";
  std::string short_md = "| Claim |";
  std::string short_rule = "| --- |";
  for (const auto& v : views) {
    md += " measured " + v.label + " | test, p " + v.label + " | verdict " + v.label + " |";
    rule += " --- | --- | --- |";
    short_md += " " + v.label + " |";
    short_rule += " --- |";
  }
  md += "\n" + rule + "\n";
  short_md += "\n" + short_rule + "\n";
  json rows = json::array();
  std::map<std::string, std::map<std::string, int>> tally;  // view -> verdict -> count
  for (const auto& c : paper_claims()) {
    md += "| " + cell(c.text) + " (" + c.source + ") |";
    short_md += "| " + cell(c.text) + " |";
    json results = json::array();
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Result r = evaluate(c, data[i]);
      ++tally[views[i].label][to_string(r.verdict)];
      const std::string verdict = std::string("**") + to_string(r.verdict) + "**";
      md.append(" ").append(cell(r.measured)).append(" | ").append(cell(r.test)).append(" | ").append(verdict);
      if (!r.reason.empty()) md.append(": ").append(cell(r.reason));
      md.append(" |");
      short_md.append(" ").append(verdict);
      if (!r.measured.empty() && r.measured != kDash) short_md.append(": ").append(cell(r.measured));
      short_md.append(" |");
      json p = json::array(), pa = json::array();
      for (double x : r.p) p.push_back(num(x));
      for (double x : r.p_adjusted) pa.push_back(num(x));
      results.push_back({{"view", views[i].label},
                         {"verdict", to_string(r.verdict)},
                         {"reason", r.reason},
                         {"measured", r.measured},
                         {"test", r.test},
                         {"p", p},
                         {"p_adjusted", pa},
                         {"parts", r.parts}});
    }
    md += "\n";
    short_md += "\n";
    rows.push_back({{"id", c.id}, {"source", c.source}, {"claim", c.text}, {"results", results}});
  }
  std::string counts;
  json tally_json = json::object();
  for (const auto& v : views) {
    std::string line;
    for (const auto verdict : {Verdict::reproduced, Verdict::not_reproduced, Verdict::reversed, Verdict::untestable}) {
      const int k = tally[v.label][to_string(verdict)];
      tally_json[v.label][to_string(verdict)] = k;
      line += (line.empty() ? "" : ", ") + std::to_string(k) + " " + to_string(verdict);
    }
    counts += "- " + v.label + ": " + line + "\n";
  }
  out.markdown = md + "\n" + counts;
  out.short_markdown = short_md;
  json views_json = json::array();
  for (const auto& v : views) views_json.push_back({{"label", v.label}, {"preset", v.preset}});
  out.json = {{"views", views_json}, {"rows", rows}, {"tally", tally_json}};
  return out;
}

}  // namespace ag::apps::report
