#include "report/report.hpp"

#include "algorithms.hpp"
#include "experiments.hpp"
#include "report/claims.hpp"
#include "report/paper.hpp"
#include "report/load.hpp"
#include "run_id.hpp"
#include "run_files.hpp"

#include <aerograd/stats/corrections.hpp>
#include <aerograd/stats/descriptive.hpp>
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/interval_estimates.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <sys/wait.h>
#include <unistd.h>

namespace ag::apps {
namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------- curves

namespace {

void check_curve(const std::vector<CurvePoint>& curve, const char* where) {
  if (curve.empty()) throw std::invalid_argument(std::string(where) + ": the curve is empty; need at least one point");
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (!(curve[i].step > curve[i - 1].step))
      throw std::invalid_argument(std::string(where) + ": step " + fmt(curve[i].step) + " after " +
                                  fmt(curve[i - 1].step) + "; steps must strictly increase");
}

}  // namespace

std::optional<double> steps_to_threshold(const std::vector<CurvePoint>& curve, double threshold) {
  check_curve(curve, "steps_to_threshold");
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (curve[i].success_rate < threshold) continue;
    if (i == 0) return curve[0].step;
    const CurvePoint& a = curve[i - 1];
    const CurvePoint& b = curve[i];
    // a is below the threshold and b at or above it, so b - a > 0.
    return a.step + (threshold - a.success_rate) / (b.success_rate - a.success_rate) * (b.step - a.step);
  }
  return std::nullopt;
}

std::optional<double> normalised_auc(const std::vector<CurvePoint>& curve) {
  check_curve(curve, "normalised_auc");
  if (curve.size() < 2 || !(curve.back().step > 0)) return std::nullopt;
  double area = 0;
  for (std::size_t i = 1; i < curve.size(); ++i)
    area += (curve[i].step - curve[i - 1].step) * (curve[i].success_rate + curve[i - 1].success_rate) / 2;
  return area / curve.back().step;
}

std::vector<CurvePoint> read_curve_csv(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(file.string() + ": empty; expected a header line");
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) header.push_back(cell);
  }
  auto column = [&](const std::string& name, bool required) -> int {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      if (required) throw std::runtime_error(file.string() + ": header has no '" + name + "' column");
      return -1;
    }
    return static_cast<int>(it - header.begin());
  };
  const int c_step = column("step", true), c_success = column("success_rate", true);
  const int c_battery = column("battery_used", false);
  std::vector<CurvePoint> curve;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() != header.size())
      throw std::runtime_error(file.string() + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                               " fields; the header has " + std::to_string(header.size()));
    auto number = [&](int c) {
      const std::string& s = cells[static_cast<std::size_t>(c)];
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0' || !std::isfinite(v))
        throw std::runtime_error(file.string() + ":" + std::to_string(line_no) + ": '" + s + "' in column " +
                                 header[static_cast<std::size_t>(c)] + " is not a finite number");
      return v;
    };
    CurvePoint p;
    p.step = number(c_step);
    p.success_rate = number(c_success);
    p.battery_used = c_battery >= 0 ? number(c_battery) : std::numeric_limits<double>::quiet_NaN();
    if (!curve.empty() && !(p.step > curve.back().step))
      throw std::runtime_error(file.string() + ":" + std::to_string(line_no) + ": step " + fmt(p.step) +
                               " does not increase");
    curve.push_back(p);
  }
  return curve;
}

namespace {

using namespace report;

// ---------------------------------------------------------------- statistics helpers

// The methods of the pairwise comparisons (the random policy is a sanity check, not a contender).
const std::vector<std::string> kCompared = {"sac", "td3", "ppo", "dqn", "astar"};
const std::vector<std::string> kLearners = {"sac", "td3", "ppo", "dqn"};
const std::vector<std::string> kModes = {"full", "no_energy", "no_bat_scale", "standard"};

std::string method_type(const std::string& algo) {
  if (algo == "sac" || algo == "td3") return "DRL (off-policy)";
  if (algo == "ppo") return "DRL (on-policy)";
  if (algo == "dqn") return "DRL (discrete)";
  if (algo == "astar") return "Classical (map-based)";
  return "baseline";
}

// Mean, sample sd and the t interval of the mean over runs.
struct Stat {
  std::size_t n = 0;
  double mean = kNaN, sd = kNaN, lower = kNaN, upper = kNaN;
};

Stat describe(const std::vector<double>& v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  s.mean = stats::mean(v);
  if (v.size() >= 2) {
    s.sd = stats::sample_sd(v);
    const auto ci = stats::mean_confidence_interval(v, 0.95);
    s.lower = ci.lower;
    s.upper = ci.upper;
  }
  return s;
}

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json to_json(const Stat& s) {
  return {{"n", s.n}, {"mean", num(s.mean)}, {"sd", num(s.sd)}, {"ci95", json::array({num(s.lower), num(s.upper)})}};
}

std::string printf_string(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

constexpr const char* kDash = "—";

std::string f1(double v) { return std::isfinite(v) ? printf_string("%.1f", v) : kDash; }
std::string f3(double v) { return std::isfinite(v) ? printf_string("%.3f", v) : kDash; }
std::string signed1(double v) { return std::isfinite(v) ? printf_string("%+.1f", v) : kDash; }
std::string p_text(double p) {
  if (!std::isfinite(p)) return kDash;
  return p < 0.001 ? printf_string("%.2e", p) : printf_string("%.4f", p);
}
std::string steps_text(double v) { return std::isfinite(v) ? printf_string("%.0f", v) : kDash; }

// "mean ± sd" over runs; the mean alone for one run; a dash for none.
std::string pm(const Stat& s, std::string (*f)(double) = f1) {
  if (s.n == 0) return kDash;
  if (s.n == 1) return f(s.mean) + " (1 run)";
  return f(s.mean) + " ± " + f(s.sd);
}
std::string pm(const paper::MeanSd& m) { return f1(m.mean) + " ± " + f1(m.sd); }

std::string with_paper(const std::string& measured, const std::string& claimed) {
  return claimed.empty() ? measured : measured + " (" + claimed + ")";
}

class MarkdownTable {
 public:
  explicit MarkdownTable(std::vector<std::string> header) : header_(std::move(header)) {}
  void row(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }
  bool empty() const { return rows_.empty(); }
  std::string str() const {
    std::string s = line(header_);
    std::vector<std::string> rule(header_.size(), "---");
    s += line(rule);
    for (const auto& r : rows_) s += line(r);
    return s;
  }

 private:
  static std::string line(const std::vector<std::string>& cells) {
    std::string s = "|";
    for (const auto& c : cells) s += " " + c + " |";
    return s + "\n";
  }
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// ---------------------------------------------------------------- the report

class Report {
 public:
  Report(const Study& study, const ReportOptions& options, const fs::path& figures_dir)
      : study_(study), options_(options), figures_dir_(figures_dir) {}

  void set_claims(ClaimsOutput claims, json compare) {
    claims_ = std::move(claims);
    compare_ = std::move(compare);
  }

  void build() {
    section_header();
    claims();
    table5();
    table6();
    table7();
    table8();
    table9();
    table10();
    density();
    figures();
    runs_list();
  }

  std::string markdown() const { return md_; }
  json data() const { return json_; }
  const std::vector<fs::path>& figures_drawn() const { return drawn_; }
  const std::vector<std::string>& figures_not_drawn() const { return not_drawn_; }
  std::string summary() const { return summary_; }

 private:
  // ---- selections
  std::vector<const Run*> select(const std::function<bool(const Run&)>& keep) const {
    std::vector<const Run*> out;
    for (const auto& r : study_.runs)
      if (keep(r)) out.push_back(&r);
    return out;
  }
  // The main runs of a method (its key).
  std::vector<const Run*> main_runs(const std::string& key) const {
    return select([&](const Run& r) { return r.group == "main" && r.method == key; });
  }
  // The study's methods of these algorithms, in the study's order; an
  // algorithm without a run gets a placeholder method (key = algo) when
  // `placeholders` (so a table keeps the paper's column).
  std::vector<Method> methods_of(const std::vector<std::string>& algos, bool placeholders = false) const {
    std::vector<Method> out;
    for (const auto& a : algos) {
      bool found = false;
      for (const auto& m : study_.methods)
        if (m.algo == a) {
          out.push_back(m);
          found = true;
        }
      if (!found && placeholders) out.push_back({a, a, "", display(a)});
    }
    return out;
  }
  std::string label(const std::string& key) const {
    for (const auto& m : study_.methods)
      if (m.key == key) return m.label;
    return display(key);
  }
  std::string algo_of(const std::string& key) const {
    for (const auto& m : study_.methods)
      if (m.key == key) return m.algo;
    return key;
  }
  // The method of `algo` at the preset of method `like` (or the only one of that algorithm).
  std::optional<Method> counterpart(const std::string& algo, const Method& like) const {
    const auto ms = methods_of({algo});
    for (const auto& m : ms)
      if (m.preset == like.preset) return m;
    if (ms.size() == 1) return ms.front();
    return std::nullopt;
  }
  static std::vector<double> scores(const std::vector<const Run*>& runs, double Score::*field) {
    std::vector<double> v;
    for (const Run* r : runs) v.push_back(r->eval.*field);
    return v;
  }
  static std::vector<double> condition_scores(const std::vector<const Run*>& runs, const std::string& cond,
                                              double Score::*field) {
    std::vector<double> v;
    for (const Run* r : runs) {
      const auto it = r->conditions.find(cond);
      if (it != r->conditions.end()) v.push_back(it->second.*field);
    }
    return v;
  }
  std::set<std::uint64_t> seeds_of(const std::string& group) const {
    std::set<std::uint64_t> s;
    for (const auto& r : study_.runs)
      if (r.group == group) s.insert(r.seed);
    return s;
  }
  static std::vector<const Run*> on_seeds(const std::vector<const Run*>& runs, const std::set<std::uint64_t>& seeds) {
    std::vector<const Run*> out;
    for (const Run* r : runs)
      if (seeds.count(r->seed)) out.push_back(r);
    return out;
  }
  static json seeds_json(const std::set<std::uint64_t>& seeds) { return json(std::vector<std::uint64_t>(seeds.begin(), seeds.end())); }
  static std::string seeds_text(const std::set<std::uint64_t>& seeds) {
    std::string s;
    for (auto x : seeds) s += (s.empty() ? "" : ", ") + std::to_string(x);
    return s.empty() ? "none" : s;
  }

  void note(const std::string& text) { md_ += "\n" + text + "\n"; }

  // ---- header: what was found and what is missing
  void section_header() {
    md_ += "# Study report\n\n";
    md_ += "Every number below is computed from the run directories found under the study root. The unit of "
           "replication is the run: each run's evaluation episodes are averaged into one score (success %, "
           "battery %, return) and every statistic is over runs (seeds), never over episodes. Cells read "
           "`measured (paper)`; the paper's values are the claims of its Tables 5-10. A dash means no run could "
           "fill the cell.\n\n";
    std::map<std::string, int> per_group;
    for (const auto& r : study_.runs) ++per_group[r.group];
    std::string found;
    for (const auto& [g, n] : per_group) found += (found.empty() ? "" : ", ") + g + " " + std::to_string(n);
    md_ += "Complete runs: " + std::to_string(study_.runs.size()) + " (" + found + ").\n";

    // The expected runs are the study plan for the seeds seen in any run.
    std::set<std::uint64_t> seeds;
    for (const auto& r : study_.runs) seeds.insert(r.seed);
    StudyOptions plan_options;
    plan_options.seeds.assign(seeds.begin(), seeds.end());
    std::vector<std::string> presets;
    for (const auto& p : study_.presets)
      if (std::find(preset_names().begin(), preset_names().end(), p) != preset_names().end()) presets.push_back(p);
    if (!presets.empty()) plan_options.presets = presets;
    plan_options.preset_in_ids = study_.preset_in_ids;
    std::set<std::string> found_ids;
    for (const auto& r : study_.runs) found_ids.insert(r.id);
    std::vector<RunId> missing_runs;
    for (const auto& planned : plan_experiment("all", plan_options))
      if (!found_ids.count(planned.id)) missing_runs.push_back(planned.run);
    std::sort(missing_runs.begin(), missing_runs.end(),
              [](const RunId& a, const RunId& b) { return a.str() < b.str(); });
    std::vector<std::string> missing;
    for (const auto& r : missing_runs) missing.push_back(r.str());
    json_["missing"] = missing;
    json_["plan_seeds"] = seeds_json(seeds);
    if (missing.empty()) {
      md_ += "\nMissing runs: none (the full study plan of experiments.hpp for seeds " + seeds_text(seeds) + ").\n";
    } else {
      std::map<std::string, std::vector<std::string>> by_group;  // by the group's name, as before
      for (const auto& r : missing_runs) by_group[std::string(to_string(r.group))].push_back(r.name());
      md_ += "\nMissing runs (the study plan of experiments.hpp for seeds " + seeds_text(seeds) + "): " +
             std::to_string(missing.size()) + ".\n\n";
      for (const auto& [g, ids] : by_group) {
        std::string list;
        for (const auto& id : ids) list += (list.empty() ? "" : ", ") + id;
        md_ += "- " + g + " (" + std::to_string(ids.size()) + "): " + list + "\n";
      }
    }
    json_["incomplete"] = study_.incomplete;
    if (!study_.incomplete.empty()) {
      std::string list;
      for (const auto& id : study_.incomplete) list += (list.empty() ? "" : ", ") + id;
      md_ += "\nIncomplete runs (a config.json but no COMPLETE file; not used): " + list + "\n";
    }
    json ignored = json::array();
    for (const auto& i : study_.ignored) ignored.push_back({{"id", i.id}, {"reason", i.reason}});
    json_["ignored"] = ignored;
    if (!study_.ignored.empty()) {
      md_ += "\nIgnored complete directories:\n\n";
      for (const auto& i : study_.ignored) md_ += "- " + i.id + ": " + i.reason + "\n";
    }
  }

  // ---- the claims table
  void claims() {
    md_ += "\n## The paper's claims\n\n";
    md_ += "Each claim of the paper beside what this study measured, the test, its p-value (Holm- or "
           "Bonferroni-adjusted over the claim's comparisons where it has several) and a verdict: reproduced, not "
           "reproduced, reversed or untestable (docs/report.md, \"The claims table\", gives the rules).";
    if (compare_.is_object())
      md_ += " The columns of the compared study (" + compare_.value("root", std::string()) +
             ", relative to this study's root) come from its own runs.";
    md_ += "\n\n" + claims_.markdown;
    json j = claims_.json;
    j["compare"] = compare_;
    json_["claims"] = j;
  }

  // ---- Table 5
  void table5() {
    md_ += "\n## Table 5: per-seed evaluation (main)\n\n";
    const auto seeds = seeds_of("main");
    std::vector<Method> methods = methods_of({"sac", "ppo", "dqn"}, true);
    for (const auto& m : methods_of({"td3", "astar"}))
      if (!main_runs(m.key).empty()) methods.push_back(m);
    std::vector<std::string> header = {"Seed"};
    for (const auto& m : methods) {
      header.push_back(m.label + " SR %");
      header.push_back(m.label + " Bat %");
    }
    MarkdownTable t(header);
    json methods_json = json::object();
    for (const auto& m : methods) {
      const auto runs = main_runs(m.key);
      json per_seed = json::object();
      for (const Run* r : runs)
        per_seed[std::to_string(r->seed)] = {{"success", r->eval.success}, {"battery", r->eval.battery}};
      methods_json[m.key] = {{"per_seed", per_seed},
                             {"success", to_json(describe(scores(runs, &Score::success)))},
                             {"battery", to_json(describe(scores(runs, &Score::battery)))}};
    }
    std::set<std::uint64_t> all_seeds = seeds;
    for (const auto& [m, per] : paper::kTable5PerSeed)
      for (const auto& [seed, v] : per) all_seeds.insert(seed);
    for (auto seed : all_seeds) {
      std::vector<std::string> row = {std::to_string(seed)};
      for (const auto& m : methods) {
        std::string sr = kDash, bat = kDash, psr, pbat;
        for (const Run* r : main_runs(m.key))
          if (r->seed == seed) {
            sr = f1(r->eval.success);
            bat = f1(r->eval.battery);
          }
        const auto pm_it = paper::kTable5PerSeed.find(m.algo);
        if (pm_it != paper::kTable5PerSeed.end()) {
          const auto s_it = pm_it->second.find(seed);
          if (s_it != pm_it->second.end()) {
            psr = f1(s_it->second.first);
            pbat = f1(s_it->second.second);
          }
        }
        row.push_back(with_paper(sr, psr));
        row.push_back(with_paper(bat, pbat));
      }
      t.row(row);
    }
    std::vector<std::string> mean_row = {"Mean ± sd"};
    for (const auto& m : methods) {
      const auto runs = main_runs(m.key);
      const auto claim = paper::kTable7.find(m.algo);
      const bool has = claim != paper::kTable7.end() && m.algo != "astar";
      mean_row.push_back(with_paper(pm(describe(scores(runs, &Score::success))), has ? pm(claim->second.success) : ""));
      mean_row.push_back(with_paper(pm(describe(scores(runs, &Score::battery))), has ? pm(claim->second.battery) : ""));
    }
    t.row(mean_row);
    md_ += t.str();
    note("Seeds of the paper without a run of ours show a dash; the paper's Table 5 has no TD3 or A*+P columns.");
    json_["table5"] = {{"seeds", seeds_json(seeds)}, {"methods", methods_json}};
  }

  // With n runs against n, the most extreme of the C(2n, n) rank splits gives an
  // exact two-sided p of 2 / C(2n, n): the floor of any rank test.
  template <class Groups>
  static std::string rank_floor_note(const Groups& groups) {
    if (groups.empty()) return "";
    const std::size_t n = groups.front().values.size();
    for (const auto& g : groups)
      if (g.values.size() != n) return "";
    double splits = 1;
    for (std::size_t k = 1; k <= n; ++k) splits = splits * static_cast<double>(n + k) / static_cast<double>(k);
    return " With " + std::to_string(n) + " runs against " + std::to_string(n) +
           " an exact rank test cannot give a two-sided p below 2/" + printf_string("%.0f", splits) + " = " +
           printf_string("%.4f", 2 / splits) + ": p-values far below that rest on the t-test's normality assumption.";
  }

  // ---- Table 6
  void table6() {
    md_ += "\n## Table 6: pairwise comparisons of success (main)\n\n";
    struct Group {
      std::string name;
      std::vector<double> values;
    };
    std::vector<Group> groups;
    std::vector<std::string> too_few;
    for (const auto& m : methods_of(kCompared)) {
      const auto v = scores(main_runs(m.key), &Score::success);
      if (v.size() >= 2)
        groups.push_back({m.key, v});
      else if (!v.empty())
        too_few.push_back(m.label);
    }
    json t6 = json::object();
    struct Pair {
      std::string a, b;
      double delta = kNaN, t = kNaN, df = kNaN, p = kNaN, wt = kNaN, wdf = kNaN, wp = kNaN, d = kNaN;
      double p_bonf = kNaN, p_holm = kNaN;
      std::string effect, undefined;
    };
    std::vector<Pair> pairs;
    for (std::size_t i = 0; i < groups.size(); ++i)
      for (std::size_t j = i + 1; j < groups.size(); ++j) {
        Pair p;
        p.a = groups[i].name;
        p.b = groups[j].name;
        p.delta = stats::mean(groups[i].values) - stats::mean(groups[j].values);
        try {
          const auto st = stats::student_t_test(groups[i].values, groups[j].values);
          const auto wt = stats::welch_t_test(groups[i].values, groups[j].values);
          p.t = st.t;
          p.df = st.df;
          p.p = st.p;
          p.wt = wt.t;
          p.wdf = wt.df;
          p.wp = wt.p;
          p.d = stats::cohens_d(groups[i].values, groups[j].values);
          p.effect = std::string(stats::to_string(stats::effect_size_category(p.d)));
        } catch (const std::invalid_argument& e) {
          p.undefined = e.what();
        }
        pairs.push_back(p);
      }
    // The family is every pair whose test is defined; the paper's was 3 pairs.
    std::vector<double> raw;
    for (const auto& p : pairs)
      if (p.undefined.empty()) raw.push_back(p.p);
    if (!raw.empty()) {
      const auto bonf = stats::bonferroni(raw);
      const auto holm = stats::holm(raw);
      std::size_t k = 0;
      for (auto& p : pairs)
        if (p.undefined.empty()) {
          p.p_bonf = bonf.adjusted_p[k];
          p.p_holm = holm.adjusted_p[k];
          ++k;
        }
    }
    MarkdownTable t({"Comparison", "Δ SR (pp)", "Student t (df)", "p", "Welch t", "Welch df", "Welch p",
                     "p Bonferroni", "p Holm", "Cohen's d", "Effect", "Paper (Δ, t, p, d)"});
    json pairs_json = json::array();
    for (const auto& p : pairs) {
      const auto claim = paper::kTable6.find({algo_of(p.a), algo_of(p.b)});
      std::string paper_cell;
      if (claim != paper::kTable6.end())
        paper_cell = f1(claim->second.delta) + ", " + f3(claim->second.t) + ", " + claim->second.p + ", " +
                     f3(claim->second.d);
      const std::string und = p.undefined.empty() ? "" : "undefined¹";
      t.row({label(p.a) + " vs " + label(p.b), signed1(p.delta),
             p.undefined.empty() ? f3(p.t) + " (" + printf_string("%.0f", p.df) + ")" : und, p_text(p.p), f3(p.wt),
             std::isfinite(p.wdf) ? printf_string("%.2f", p.wdf) : kDash, p_text(p.wp), p_text(p.p_bonf),
             p_text(p.p_holm), f3(p.d), p.effect.empty() ? kDash : p.effect, paper_cell.empty() ? kDash : paper_cell});
      pairs_json.push_back({{"first", p.a},
                            {"second", p.b},
                            {"delta_success", num(p.delta)},
                            {"student", {{"t", num(p.t)}, {"df", num(p.df)}, {"p", num(p.p)}}},
                            {"welch", {{"t", num(p.wt)}, {"df", num(p.wdf)}, {"p", num(p.wp)}}},
                            {"p_bonferroni", num(p.p_bonf)},
                            {"p_holm", num(p.p_holm)},
                            {"cohens_d", num(p.d)},
                            {"effect", p.effect},
                            {"undefined", p.undefined}});
    }
    t6["pairs"] = pairs_json;
    t6["comparisons"] = raw.size();
    if (pairs.empty()) {
      md_ += "No comparison: fewer than two methods have two or more main runs.\n";
    } else {
      md_ += t.str();
      const std::string m = std::to_string(raw.size());
      note((raw.empty() ? std::string("No pair has a defined test, so nothing is corrected.")
                        : "Bonferroni and Holm adjust the Student p-values over all " + m +
                              " pairs compared here (alpha = 0.05, Bonferroni threshold 0.05/" + m + " = " +
                              printf_string("%.4f", 0.05 / static_cast<double>(raw.size())) + ").") +
           " The paper corrected over its " + std::to_string(paper::kPaperPairs) +
           " pairs of learned agents only (alpha = 0.0167), although A*+P was also compared." + rank_floor_note(groups));
      // One line per distinct reason, naming its pairs.
      std::map<std::string, std::string> pairs_by_reason;
      for (const auto& p : pairs)
        if (!p.undefined.empty()) {
          auto& list = pairs_by_reason[p.undefined];
          list += (list.empty() ? "" : ", ") + label(p.a) + " vs " + label(p.b);
        }
      for (const auto& [reason, list] : pairs_by_reason) md_ += "\n¹ " + list + ": " + reason + "\n";
    }
    if (!too_few.empty()) {
      std::string list;
      for (const auto& n : too_few) list += (list.empty() ? "" : ", ") + n;
      note("Left out of the tests (a single run, no variance): " + list + ".");
    }

    // One-way ANOVA: over the paper's three learners, and over every compared method.
    auto anova = [&](const std::vector<std::string>& names, const std::string& label) {
      std::vector<std::vector<double>> g;
      std::string used;
      for (const auto& grp : groups)
        if (std::find(names.begin(), names.end(), grp.name) != names.end()) {
          g.push_back(grp.values);
          used += (used.empty() ? "" : ", ") + this->label(grp.name);
        }
      json a = {{"methods", used}};
      if (g.size() < 2) {
        md_ += "- ANOVA (" + label + "): fewer than two groups with two or more runs.\n";
        a["undefined"] = "fewer than two groups";
        return a;
      }
      try {
        const auto r = stats::one_way_anova(g);
        a["f"] = r.f;
        a["df_between"] = r.df_between;
        a["df_within"] = r.df_within;
        a["p"] = r.p;
        md_ += "- ANOVA (" + label + ": " + used + "): F(" + printf_string("%.0f", r.df_between) + ", " +
               printf_string("%.0f", r.df_within) + ") = " + printf_string("%.2f", r.f) + ", p = " + p_text(r.p) +
               (label.rfind("the paper's methods", 0) == 0 ? " (paper: F = " + printf_string("%.2f", paper::kAnovaF) + ", p < 0.001)"
                                               : std::string()) +
               "\n";
      } catch (const std::invalid_argument& e) {
        a["undefined"] = e.what();
        md_ += "- ANOVA (" + label + ": " + used + "): undefined: " + e.what() + "\n";
      }
      return a;
    };
    md_ += "\n";
    // The paper's three methods at each preset of the study (A*+P has none).
    std::vector<std::string> presets = study_.presets;
    if (presets.empty()) presets.push_back("");
    json by_preset = json::object();
    for (const auto& preset : presets) {
      std::vector<std::string> keys;
      for (const auto& m : methods_of({"sac", "ppo", "dqn"}))
        if (m.preset == preset || methods_of({m.algo}).size() == 1) keys.push_back(m.key);
      if (presets.size() == 1)
        t6["anova_paper_methods"] = anova(keys, "the paper's methods");
      else
        by_preset[preset] = anova(keys, "the paper's methods at " + preset);
    }
    if (presets.size() > 1) t6["anova_paper_methods_by_preset"] = by_preset;
    std::vector<std::string> compared;
    for (const auto& m : methods_of(kCompared)) compared.push_back(m.key);
    t6["anova_all"] = anova(compared, "all compared methods");

    // rliable's view: IQM with a bootstrap CI, and P(SAC > X).
    md_ += "\nInterval estimates (rliable): interquartile mean of the per-run success with a percentile bootstrap "
           "95% CI over runs (" +
           std::to_string(options_.bootstrap_resamples) + " resamples, seeded), and the probability of improvement.\n\n";
    // P(SAC > method) for each SAC method (one with a single preset).
    std::vector<const Group*> sacs;
    for (const auto& g : groups)
      if (algo_of(g.name) == "sac") sacs.push_back(&g);
    std::vector<std::string> iqm_header = {"Method", "runs", "IQM SR %", "95% CI"};
    for (const Group* sac : sacs) {
      iqm_header.push_back("P(" + label(sac->name) + " > method)");
      iqm_header.push_back("95% CI of P");
    }
    if (sacs.empty()) {
      iqm_header.push_back("P(SAC > method)");
      iqm_header.push_back("95% CI of P");
    }
    MarkdownTable iqm_table(iqm_header);
    json iqm_json = json::object(), poi_json = json::object();
    for (std::size_t k = 0; k < groups.size(); ++k) {
      const auto& g = groups[k];
      stats::BootstrapOptions bo;
      bo.resamples = options_.bootstrap_resamples;
      bo.seed = options_.bootstrap_seed + k;
      const auto iqm = stats::iqm_bootstrap_ci(g.values, bo);
      iqm_json[g.name] = {{"point", iqm.point}, {"lower", iqm.lower}, {"upper", iqm.upper}};
      std::vector<std::string> row = {label(g.name), std::to_string(g.values.size()), f1(iqm.point),
                                      "[" + f1(iqm.lower) + ", " + f1(iqm.upper) + "]"};
      for (std::size_t j = 0; j < std::max<std::size_t>(sacs.size(), 1); ++j) {
        std::string poi = kDash, poi_ci = kDash;
        const Group* sac = j < sacs.size() ? sacs[j] : nullptr;
        if (sac && sac != &g) {
          bo.seed = options_.bootstrap_seed + 100 * (j + 1) + k;
          const auto p = stats::probability_of_improvement_ci(sac->values, g.values, bo);
          poi_json[sac->name + ">" + g.name] = {{"point", p.point}, {"lower", p.lower}, {"upper", p.upper}};
          poi = printf_string("%.2f", p.point);
          poi_ci = "[" + printf_string("%.2f", p.lower) + ", " + printf_string("%.2f", p.upper) + "]";
        }
        row.push_back(poi);
        row.push_back(poi_ci);
      }
      iqm_table.row(row);
    }
    t6["iqm"] = iqm_json;
    t6["probability_of_improvement"] = poi_json;
    t6["bootstrap"] = {{"resamples", options_.bootstrap_resamples}, {"seed", options_.bootstrap_seed}};
    if (!iqm_table.empty()) {
      md_ += iqm_table.str();
      note("With few runs the bootstrap distribution has few atoms; for fully separated samples P(X > Y) is 1 in "
           "every resample and its interval is [1, 1] (the samples are separated, not the probability certain).");
    }
    json_["table6"] = t6;
  }

  // ---- Table 7
  void table7() {
    md_ += "\n## Table 7: all methods (main)\n\n";
    MarkdownTable t({"Method", "Type", "runs", "SR %", "95% CI of SR", "Battery %", "Return"});
    json methods = json::object();
    for (const auto& method : methods_of(kMethods, true)) {
      const std::string& m = method.key;
      const auto runs = main_runs(m);
      if (runs.empty() && !paper::kTable7.count(method.algo)) continue;
      const Stat sr = describe(scores(runs, &Score::success));
      const Stat bat = describe(scores(runs, &Score::battery));
      const Stat ret = describe(scores(runs, &Score::ret));
      const auto claim = paper::kTable7.find(method.algo);
      const bool has = claim != paper::kTable7.end();
      t.row({method.label, method_type(method.algo), std::to_string(runs.size()),
             with_paper(pm(sr), has ? pm(claim->second.success) : ""),
             sr.n >= 2 ? "[" + f1(sr.lower) + ", " + f1(sr.upper) + "]" : kDash,
             with_paper(pm(bat), has ? pm(claim->second.battery) : ""),
             with_paper(pm(ret), has ? pm(claim->second.ret) : "")});
      methods[m] = {{"success", to_json(sr)}, {"battery", to_json(bat)}, {"return", to_json(ret)}};
      if (!runs.empty()) {
        summary_ += "  " + method.label + ": success " + pm(sr) + " %, battery " + pm(bat) + " %, return " + pm(ret) +
                    " (" + std::to_string(runs.size()) + " runs)\n";
      }
    }
    md_ += t.str();
    note("Battery % is the battery used, averaged over all evaluation episodes of a run (successful or not). The "
         "paper's A*+PID row is our A*+P (A* with a proportional velocity controller).");
    json_["table7"] = {{"methods", methods}};
  }

  // ---- Table 8
  std::vector<const Run*> ablation_runs(const std::string& mode, const std::string& key) const {
    if (mode == "full") return main_runs(key);
    return select([&](const Run& r) { return r.group == "ablation" && r.method == key && r.variant == mode; });
  }

  // The SAC methods of Tables 8 and 9 (SAC alone when the study has none).
  std::vector<Method> sac_methods() const { return methods_of({"sac"}, true); }

  // "### SAC (tuned)" before a table of one of several SAC methods.
  void method_heading(const std::vector<Method>& all, const Method& m) {
    if (all.size() > 1) md_ += "### " + m.label + "\n\n";
  }
  // Table 8/9's JSON: the object itself with one SAC method, else {"methods": {key: object}}.
  static void put_per_method(json& slot, const std::vector<Method>& all, const Method& m, json object) {
    if (all.size() == 1)
      slot = std::move(object);
    else
      slot["methods"][m.key] = std::move(object);
  }

  void table8() {
    md_ += "\n## Table 8: reward ablation (SAC)\n\n";
    const auto sacs = sac_methods();
    for (const auto& sac : sacs) {
      method_heading(sacs, sac);
      MarkdownTable t({"Reward mode", "runs", "SR %", "Battery %", "Δ SR vs full (pp)", "Δ Bat vs full (pp)",
                       "Welch p (SR)", "Welch p (Bat)"});
      json modes = json::object();
      const auto full = ablation_runs("full", sac.key);
      const auto full_sr = scores(full, &Score::success), full_bat = scores(full, &Score::battery);
      for (const auto& mode : kModes) {
        const auto runs = ablation_runs(mode, sac.key);
        const auto sr = scores(runs, &Score::success), bat = scores(runs, &Score::battery);
        const Stat s_sr = describe(sr), s_bat = describe(bat);
        const double d_sr = mode == "full" || sr.empty() || full_sr.empty() ? kNaN : s_sr.mean - stats::mean(full_sr);
        const double d_bat =
            mode == "full" || bat.empty() || full_bat.empty() ? kNaN : s_bat.mean - stats::mean(full_bat);
        const double p_sr = mode == "full" ? kNaN : welch_p(sr, full_sr);
        const double p_bat = mode == "full" ? kNaN : welch_p(bat, full_bat);
        const auto& c = paper::kTable8.at(mode);
        const bool is_full = mode == "full";
        t.row({mode + (is_full ? " (= main " + sac.label + ")" : ""), std::to_string(runs.size()),
               with_paper(pm(s_sr), pm(c.success)), with_paper(pm(s_bat), pm(c.battery)),
               is_full ? kDash : with_paper(signed1(d_sr), signed1(c.delta_success)),
               is_full ? kDash : with_paper(signed1(d_bat), signed1(c.delta_battery)),
               is_full ? kDash : with_paper(p_text(p_sr), std::string("p ") + c.p), is_full ? kDash : p_text(p_bat)});
        modes[mode] = {{"success", to_json(s_sr)},     {"battery", to_json(s_bat)},
                       {"delta_success", num(d_sr)},   {"delta_battery", num(d_bat)},
                       {"welch_p_success", num(p_sr)}, {"welch_p_battery", num(p_bat)}};
      }
      md_ += t.str();
      put_per_method(json_["table8"], sacs, sac, {{"modes", modes}});
      if (sacs.size() > 1) md_ += "\n";
    }
    note("Full = the main SAC runs (all their seeds). Welch's t-test of each mode against full; a dash for p means "
         "fewer than two runs on a side or zero variance in both.");
  }

  static double welch_p(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() < 2 || b.size() < 2) return kNaN;
    try {
      return stats::welch_t_test(a, b).p;
    } catch (const std::invalid_argument&) {
      return kNaN;
    }
  }

  // ---- Table 9
  // The seeds of a SAC method's robustness runs; its main seeds if it has none.
  std::set<std::uint64_t> robustness_seeds(const std::string& key) const {
    std::set<std::uint64_t> s;
    for (const auto& r : study_.runs)
      if (r.group == "robustness" && r.method == key) s.insert(r.seed);
    if (s.empty())
      for (const Run* r : main_runs(key)) s.insert(r->seed);
    return s;
  }
  std::vector<const Run*> retrained_runs(const std::string& key, const std::string& condition) const {
    return on_seeds(select([&](const Run& r) {
                      return r.group == "robustness" && r.method == key && r.variant == condition;
                    }),
                    robustness_seeds(key));
  }

  void table9() {
    md_ += "\n## Table 9: robustness of SAC\n\n";
    const auto sacs = sac_methods();
    std::string seeds_line;
    for (const auto& sac : sacs) {
    method_heading(sacs, sac);
    const auto seeds = robustness_seeds(sac.key);
    seeds_line += (seeds_line.empty() ? "" : "; ") + (sacs.size() > 1 ? sac.label + ": " : std::string()) +
                  seeds_text(seeds);
    const auto clean = on_seeds(main_runs(sac.key), seeds);
    MarkdownTable t({"Condition", "σ noise", "σ wind", "retrained SR %", "retrained Bat %", "retrained drop (pp)",
                     "not retrained SR %", "not retrained Bat %", "not retrained drop (pp)"});
    json conds = json::object();
    const Stat clean_sr = describe(scores(clean, &Score::success));
    const Stat clean_bat = describe(scores(clean, &Score::battery));
    std::vector<Condition> all = {{"clean", 0.0, 0.0}};
    for (const auto& c : robustness_conditions()) all.push_back(c);
    for (const auto& c : all) {
      Stat r_sr, r_bat, n_sr, n_bat;
      if (c.name == "clean") {
        r_sr = n_sr = clean_sr;
        r_bat = n_bat = clean_bat;
      } else {
        const auto retrained = retrained_runs(sac.key, c.name);
        r_sr = describe(scores(retrained, &Score::success));
        r_bat = describe(scores(retrained, &Score::battery));
        n_sr = describe(condition_scores(clean, c.name, &Score::success));
        n_bat = describe(condition_scores(clean, c.name, &Score::battery));
      }
      const double r_drop = c.name == "clean" ? kNaN : r_sr.mean - clean_sr.mean;
      const double n_drop = c.name == "clean" ? kNaN : n_sr.mean - clean_sr.mean;
      const auto& claim = paper::kTable9.at(c.name);
      const bool is_clean = c.name == "clean";
      t.row({c.name, printf_string("%.2f", c.noise), printf_string("%.2f", c.wind), with_paper(pm(r_sr), pm(claim.success)),
             with_paper(pm(r_bat), f1(claim.battery)), is_clean ? kDash : with_paper(signed1(r_drop), signed1(claim.drop)),
             with_paper(pm(n_sr), pm(claim.success)), with_paper(pm(n_bat), f1(claim.battery)),
             is_clean ? kDash : with_paper(signed1(n_drop), signed1(claim.drop))});
      conds[c.name] = {{"noise", c.noise},
                       {"wind", c.wind},
                       {"retrained", {{"success", to_json(r_sr)}, {"battery", to_json(r_bat)}, {"drop", num(r_drop)}}},
                       {"not_retrained", {{"success", to_json(n_sr)}, {"battery", to_json(n_bat)}, {"drop", num(n_drop)}}}};
    }
    md_ += t.str();
    put_per_method(json_["table9"], sacs, sac, {{"seeds", seeds_json(seeds)}, {"conditions", conds}});
    if (sacs.size() > 1) md_ += "\n";
    }
    note("Seeds: " + seeds_line +
         " (those of the robustness runs; all main SAC seeds if there are none). Retrained: SAC trained and "
         "evaluated under the condition (robustness/ runs; clean = the main SAC runs of these seeds). Not "
         "retrained: the clean-trained main SAC runs of these seeds evaluated under the condition (their "
         "eval_<condition>.json). Drop = condition mean − clean mean. The paper gives one value per condition "
         "(it says \"without retraining\" in its abstract), shown beside both.");
  }

  // ---- Table 10
  struct Efficiency {
    std::size_t runs = 0, reached = 0;
    Stat steps, auc;
  };
  std::map<std::string, Efficiency> efficiency_;

  void table10() {
    md_ += "\n## Table 10: sample efficiency (main learning curves)\n\n";
    json algos = json::object();
    const auto learners = methods_of(kLearners, true);
    for (const auto& method : learners) {
      const std::string& a = method.key;
      Efficiency e;
      std::vector<double> steps, aucs;
      json per_run = json::object();
      for (const Run* r : main_runs(a)) {
        if (r->curve.empty()) continue;
        ++e.runs;
        const auto s = steps_to_threshold(r->curve, 0.5);
        const auto auc = normalised_auc(r->curve);
        if (s) steps.push_back(*s);
        if (auc) aucs.push_back(*auc);
        per_run[r->id] = {{"steps_to_50", s ? json(*s) : json(nullptr)}, {"auc", auc ? json(*auc) : json(nullptr)}};
      }
      e.reached = steps.size();
      e.steps = describe(steps);
      e.auc = describe(aucs);
      efficiency_[a] = e;
      algos[a] = {{"runs", e.runs},       {"reached", e.reached}, {"steps_to_50", to_json(e.steps)},
                  {"auc", to_json(e.auc)}, {"per_run", per_run}};
    }
    MarkdownTable t({"Algorithm", "runs with a curve", "reached 50%", "steps to 50% SR", "AUC (normalised)",
                     "relative efficiency vs DQN"});
    for (const auto& method : learners) {
      const std::string& a = method.key;
      const auto& e = efficiency_[a];
      // DQN at the same preset (or the study's only DQN).
      const auto dqn = counterpart("dqn", method);
      const double dqn_steps = dqn ? efficiency_[dqn->key].steps.mean : kNaN;
      const double rel = e.reached > 0 && std::isfinite(dqn_steps) ? dqn_steps / e.steps.mean : kNaN;
      algos[a]["relative_to_dqn"] = num(rel);
      const auto claim = paper::kTable10.find(method.algo);
      const bool has = claim != paper::kTable10.end();
      t.row({method.label, std::to_string(e.runs), std::to_string(e.reached) + " of " + std::to_string(e.runs),
             with_paper(e.reached == 0 ? std::string(e.runs ? "not reached" : kDash) : pm(e.steps, steps_text),
                        has ? steps_text(claim->second.steps) : ""),
             with_paper(pm(e.auc, f3), has ? f3(claim->second.auc) : ""),
             method.algo == "dqn" ? kDash
                        : with_paper(std::isfinite(rel) ? printf_string("%.2f×", rel) : std::string(kDash),
                                     has ? printf_string("%.2f×", claim->second.relative) : "")});
    }
    md_ += t.str();
    note("Steps to 50%: per run, the first learning-curve point with success_rate ≥ 0.5, linearly interpolated "
         "with the point before it; the mean (± sd) is over the runs that reached it. AUC: per run, the trapezoid "
         "area under success_rate (0-1) against training steps divided by the last step; mean ± sd over runs. "
         "Relative efficiency = DQN's mean steps to 50% / the algorithm's (> 1: faster than DQN); a dash when "
         "either never reached 50%.");
    json_["table10"] = {{"algos", algos}};
  }

  // ---- density
  std::set<std::uint64_t> density_seeds() const {
    auto s = seeds_of("density");
    if (s.empty())
      for (const auto& r : study_.runs)
        if (r.group == "main") s.insert(r.seed);
    return s;
  }
  std::vector<const Run*> density_runs(const std::string& key, int k) const {
    if (k == 8) return on_seeds(main_runs(key), density_seeds());
    return select([&](const Run& r) { return r.group == "density" && r.method == key && r.obstacles == k; });
  }

  void density() {
    md_ += "\n## Obstacle density (Figure 5b)\n\n";
    const auto methods = methods_of({"sac", "dqn", "astar"}, true);
    std::vector<std::string> header = {"Obstacles"};
    for (const auto& m : methods) header.push_back(m.label + " SR %");
    MarkdownTable t(header);
    json j = json::object();
    for (int k : density_levels()) {
      std::vector<std::string> row = {std::to_string(k) + (k == 8 ? " (main)" : "")};
      for (const auto& m : methods) {
        const std::string& a = m.key;
        const Stat s = describe(scores(density_runs(a, k), &Score::success));
        std::string claimed;
        const auto pa = paper::kDensity.find(m.algo);
        if (pa != paper::kDensity.end() && pa->second.count(k)) claimed = f1(pa->second.at(k));
        row.push_back(with_paper(pm(s), claimed));
        j[a][std::to_string(k)] = to_json(s);
      }
      t.row(row);
    }
    md_ += t.str();
    note("Seeds: " + seeds_text(density_seeds()) +
         ". 8 obstacles = the main runs of these seeds. The paper states only the 16-obstacle values.");
    json_["density"] = {{"seeds", seeds_json(density_seeds())}, {"algos", j}};
  }

  // ---- figures
  struct Figure {
    std::string name, caption;
    std::string script;                                      // gnuplot commands after the terminal lines
    std::vector<std::pair<std::string, std::string>> data;  // file name, contents
    int width = 900, height = 560;
  };

  static std::string gp_quote(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  }

  static std::string terminal(const std::string& name, int width, int height) {
    const std::string size = std::to_string(width) + "," + std::to_string(height);
    return "if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {\n  set terminal pngcairo size " + size +
           " noenhanced font \"Sans,11\"\n} else {\n  set terminal png size " + size + " noenhanced\n}\nset output " +
           gp_quote(name + ".png") + "\n";
  }

  // One colour per method: the algorithm's colour at the study's first
  // preset, a second palette for a second preset.
  std::string colour(const std::string& key) const {
    static const std::map<std::string, const char*> first = {{"sac", "#1f77b4"}, {"td3", "#9467bd"},
                                                             {"ppo", "#2ca02c"}, {"dqn", "#d62728"},
                                                             {"astar", "#4d4d4d"}, {"random", "#bcbd22"}};
    static const std::map<std::string, const char*> second = {{"sac", "#17becf"}, {"td3", "#e377c2"},
                                                              {"ppo", "#8c564b"}, {"dqn", "#ff7f0e"}};
    const std::string algo = algo_of(key);
    const auto ms = methods_of({algo});
    const bool later = ms.size() > 1 && ms.front().key != key;
    const auto& table = later && second.count(algo) ? second : first;
    const auto it = table.find(algo);
    return it == table.end() ? "#000000" : it->second;
  }

  static std::string dat(double v) { return std::isfinite(v) ? fmt(v) : "NaN"; }
  static double clip(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

  // Mean and sd over runs of a per-step curve value at every step any run
  // has, with the ±1 sd band clipped to [0, 100].
  static std::string curve_data(const std::vector<const Run*>& runs, bool battery) {
    std::map<double, std::vector<double>> at;
    for (const Run* r : runs)
      for (const auto& p : r->curve) {
        const double v = battery ? p.battery_used : 100.0 * p.success_rate;
        if (std::isfinite(v)) at[p.step].push_back(v);
      }
    std::string s = "# step mean sd runs band_low band_high (mean -/+ sd clipped to [0, 100])\n";
    for (const auto& [step, v] : at) {
      const double sd = v.size() >= 2 ? stats::sample_sd(v) : 0.0;
      const double m = stats::mean(v);
      s += fmt(step) + " " + fmt(m) + " " + fmt(sd) + " " + std::to_string(v.size()) + " " +
           fmt(clip(m - sd, 0, 100)) + " " + fmt(clip(m + sd, 0, 100)) + "\n";
    }
    return s;
  }

  // Every run's curve, one block per run (a blank line between runs).
  static std::string seed_curves(const std::vector<const Run*>& runs, bool battery) {
    std::string s = "# step value seed; one block per run\n";
    for (const Run* r : runs) {
      s += "# " + r->id + "\n";
      for (const auto& p : r->curve) {
        const double v = battery ? p.battery_used : 100.0 * p.success_rate;
        s += fmt(p.step) + " " + dat(v) + " " + std::to_string(r->seed) + "\n";
      }
      s += "\n";
    }
    return s;
  }

  std::vector<Figure> learning_figures() const {
    std::vector<Figure> figs;
    for (bool battery : {false, true}) {
      Figure f;
      f.name = battery ? "learning_battery" : "learning_success";
      f.caption = battery ? "Battery used (%) at the learning-curve evaluations: one thin line per seed, the mean "
                            "over seeds thick, band ±1 sd clipped to [0, 100]"
                          : "Learning curves: success rate (%) against training steps, one thin line per seed, the "
                            "mean over seeds thick, band ±1 sd clipped to [0, 100]";
      std::string bands, seeds, lines;
      for (const auto& m : methods_of(kLearners)) {
        const auto runs = select([&](const Run& r) { return r.group == "main" && r.method == m.key && !r.curve.empty(); });
        if (runs.empty()) continue;
        const std::string file = f.name + "_" + m.key + ".dat";
        const std::string seed_file = f.name + "_" + m.key + "_seeds.dat";
        f.data.push_back({file, curve_data(runs, battery)});
        f.data.push_back({seed_file, seed_curves(runs, battery)});
        const std::string col = gp_quote(colour(m.key));
        bands += (bands.empty() ? "" : ", ") + gp_quote(file) +
                 " using ($1/1000):5:6 with filledcurves fill transparent solid 0.15 noborder lc rgb " + col +
                 " notitle";
        seeds += ", " + gp_quote(seed_file) + " using ($1/1000):2 with lines lw 0.8 lc rgb " + col + " notitle";
        lines += ", " + gp_quote(file) + " using ($1/1000):2 with lines lw 3 lc rgb " + col + " title " +
                 gp_quote(m.label + " (" + std::to_string(runs.size()) + " seeds)");
      }
      if (f.data.empty()) continue;
      f.script = "set title " + gp_quote(battery ? "Battery used at the learning-curve evaluations" : "Learning curves") +
                 "\nset xlabel \"training steps (thousands)\"\nset ylabel " +
                 gp_quote(battery ? "battery used (%)" : "success rate (%)") +
                 "\nset grid\nset key outside right top\nset yrange [-2:102]\nplot " + bands + seeds + lines + "\n";
      f.width = 1000;
      figs.push_back(f);
    }
    return figs;
  }

  // Battery used against success, one point per main run, the method means
  // with ±1 sd in both directions, and the paper's claimed means.
  std::optional<Figure> tradeoff_figure() const {
    Figure f;
    f.name = "tradeoff";
    f.caption = "Energy/success trade-off (main runs): battery used against success, one small point per run, the "
                "method's mean ± 1 sd as a large point with error bars, the paper's claimed means as open squares";
    std::string plots;
    std::string claims = "# label battery_mean battery_sd success_mean success_sd (the paper's Table 7)\n";
    int claim_rows = 0;
    for (const auto& m : methods_of(kMethods)) {
      const auto runs = main_runs(m.key);
      if (runs.empty()) continue;
      std::string d = "# battery success seed\n";
      for (const Run* r : runs) d += dat(r->eval.battery) + " " + dat(r->eval.success) + " " + std::to_string(r->seed) + "\n";
      const Stat b = describe(scores(runs, &Score::battery)), sr = describe(scores(runs, &Score::success));
      const std::string mean = "# battery_mean battery_sd success_mean success_sd runs\n" + dat(b.mean) + " " +
                               dat(b.n >= 2 ? b.sd : 0.0) + " " + dat(sr.mean) + " " + dat(sr.n >= 2 ? sr.sd : 0.0) +
                               " " + std::to_string(runs.size()) + "\n";
      f.data.push_back({"tradeoff_" + m.key + "_runs.dat", d});
      f.data.push_back({"tradeoff_" + m.key + "_mean.dat", mean});
      const std::string col = gp_quote(colour(m.key));
      plots += std::string(plots.empty() ? "" : ", ") + gp_quote("tradeoff_" + m.key + "_runs.dat") +
               " using 1:2 with points pt 7 ps 0.9 lc rgb " + col + " notitle, " +
               gp_quote("tradeoff_" + m.key + "_mean.dat") + " using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb " +
               col + " title " + gp_quote(m.label + " (" + std::to_string(runs.size()) + " runs)");
    }
    if (f.data.empty()) return std::nullopt;
    for (const auto& algo : {"sac", "ppo", "dqn", "astar"}) {
      const auto& c = paper::kTable7.at(algo);
      claims += gp_quote(std::string("paper ") + display(algo)) + " " + dat(c.battery.mean) + " " + dat(c.battery.sd) +
                " " + dat(c.success.mean) + " " + dat(c.success.sd) + "\n";
      ++claim_rows;
    }
    f.data.push_back({"tradeoff_paper.dat", claims});
    plots += ", \"tradeoff_paper.dat\" using 2:4 with points pt 4 ps 2 lw 2 lc rgb \"#000000\" title \"the paper's "
             "claimed means\", \"tradeoff_paper.dat\" using 2:4:1 with labels offset 0,1.3 font \",9\" notitle";
    f.script = "set title \"Energy/success trade-off (main runs)\"\nset xlabel \"battery used (%, mean over the "
               "evaluation episodes of a run)\"\nset ylabel \"success rate (%)\"\nset grid\nset key outside right top\n"
               "set xrange [0:*]\nset yrange [-5:108]\nplot " + plots + "\n";
    f.width = 1050;
    f.height = 620;
    return f;
  }

  // One row per (SAC method, mode) or (SAC method, condition): "mode" with one SAC method, "tuned: mode" with several.
  std::string row_label(const std::vector<Method>& all, const Method& m, const std::string& name) const {
    return all.size() > 1 ? (m.preset.empty() ? m.key : m.preset) + ": " + name : name;
  }

  std::optional<Figure> ablation_figure() const {
    std::string d = "# mode success_mean success_sd battery_mean battery_sd runs\n";
    int rows = 0;
    const auto sacs = sac_methods();
    for (const auto& sac : sacs)
      for (const auto& mode : kModes) {
        const auto runs = ablation_runs(mode, sac.key);
        if (runs.empty()) continue;
        const Stat sr = describe(scores(runs, &Score::success)), bat = describe(scores(runs, &Score::battery));
        d += gp_quote(row_label(sacs, sac, mode)) + " " + dat(sr.mean) + " " + dat(sr.n >= 2 ? sr.sd : 0.0) + " " +
             dat(bat.mean) + " " + dat(bat.n >= 2 ? bat.sd : 0.0) + " " + std::to_string(runs.size()) + "\n";
        ++rows;
      }
    if (rows == 0) return std::nullopt;
    Figure f;
    f.name = "ablation";
    f.caption = "Reward ablation (SAC): success and battery used per reward mode, mean ± 1 sd over seeds";
    f.data.push_back({"ablation.dat", d});
    f.script = "set title \"Reward ablation (SAC)\"\nset xlabel \"reward mode\"\nset ylabel \"% (success rate; "
               "battery used)\"\nset yrange [0:105]\nset grid ytics\n"
               "set style data histograms\nset style histogram errorbars gap 2 lw 1.5\n"
               "set style fill solid 0.7 border -1\nset key top right\n" +
               std::string(rows > 4 ? "set xtics rotate by -25\n" : "") +
               "plot \"ablation.dat\" using 2:3:xtic(1) title \"success (%)\" lc rgb \"#1f77b4\", "
               "\"\" using 4:5 title \"battery used (%)\" lc rgb \"#ff7f0e\"\n";
    f.width = rows > 4 ? 1100 : 900;
    return f;
  }

  std::optional<Figure> robustness_figure() const {
    std::string d = "# condition retrained_mean retrained_sd not_retrained_mean not_retrained_sd\n";
    bool any = false;
    int rows = 0;
    std::string seeds_line;
    const auto sacs = sac_methods();
    for (const auto& sac : sacs) {
      const auto seeds = robustness_seeds(sac.key);
      const std::string part = (sacs.size() > 1 ? row_label(sacs, sac, "") : std::string()) + seeds_text(seeds);
      seeds_line += (seeds_line.empty() ? "" : "; ") + part;
      const auto clean = on_seeds(main_runs(sac.key), seeds);
      std::vector<std::string> names = {"clean"};
      for (const auto& c : robustness_conditions()) names.push_back(c.name);
      for (const auto& name : names) {
        std::vector<double> r, n;
        if (name == "clean") {
          r = n = scores(clean, &Score::success);
        } else {
          r = scores(retrained_runs(sac.key, name), &Score::success);
          n = condition_scores(clean, name, &Score::success);
        }
        const Stat sr = describe(r), sn = describe(n);
        any = any || sr.n > 0 || sn.n > 0;
        d += gp_quote(row_label(sacs, sac, name)) + " " + dat(sr.mean) + " " +
             dat(sr.n >= 2 ? sr.sd : (sr.n ? 0.0 : kNaN)) + " " + dat(sn.mean) + " " +
             dat(sn.n >= 2 ? sn.sd : (sn.n ? 0.0 : kNaN)) + "\n";
        ++rows;
      }
    }
    if (!any) return std::nullopt;
    Figure f;
    f.name = "robustness";
    f.caption = "Robustness of SAC: success under each condition, retrained vs clean-trained (not retrained), mean ± 1 sd";
    f.data.push_back({"robustness.dat", d});
    f.script = "set title \"Robustness of SAC (seeds " + seeds_line +
               ")\"\nset xlabel \"condition (noise5: sensor noise 0.05; noise10: 0.10; wind05: wind 0.5; "
               "noise5_wind03: both)\"\nset ylabel \"success rate (%)\"\nset yrange [0:105]\nset grid ytics\n"
               "set style data histograms\nset style histogram errorbars gap 2 lw 1.5\n"
               "set style fill solid 0.7 border -1\nset key top right\n" +
               std::string(rows > 5 ? "set xtics rotate by -25\n" : "") +
               "plot \"robustness.dat\" using 2:3:xtic(1) title \"retrained\" lc rgb \"#1f77b4\", "
               "\"\" using 4:5 title \"not retrained\" lc rgb \"#ff7f0e\"\n";
    f.width = rows > 5 ? 1100 : 900;
    return f;
  }

  std::optional<Figure> efficiency_figure() const {
    // One bar per learner with a curve, at x = 0, 1, ...; a method that never
    // reached 50% gets no bar but a label saying so.
    std::string steps = "# x label steps_to_50_mean sd reached runs\n", auc = "# x label auc_mean sd runs\n";
    std::string never = "# x label (methods with no run reaching 50%)\n";
    int x = 0, n_never = 0;
    double top = 0, last_step = 0;
    std::string xtics;
    for (const auto& m : methods_of(kLearners)) {
      const auto it = efficiency_.find(m.key);
      if (it == efficiency_.end() || it->second.runs == 0) continue;
      const auto& e = it->second;
      for (const Run* r : main_runs(m.key))
        if (!r->curve.empty()) last_step = std::max(last_step, r->curve.back().step);
      const std::string name = m.label + " (" + std::to_string(e.reached) + "/" + std::to_string(e.runs) + ")";
      xtics += std::string(xtics.empty() ? "" : ", ") + gp_quote(m.label) + " " + std::to_string(x);
      if (e.reached > 0) {
        const double sd = e.steps.n >= 2 ? e.steps.sd : 0.0;
        steps += std::to_string(x) + " " + gp_quote(name) + " " + dat(e.steps.mean) + " " + dat(sd) + " " +
                 std::to_string(e.reached) + " " + std::to_string(e.runs) + "\n";
        top = std::max(top, e.steps.mean + sd);
      } else {
        never += std::to_string(x) + " " + gp_quote("never reached 50% (0/" + std::to_string(e.runs) + " runs)") + "\n";
        ++n_never;
      }
      auc += std::to_string(x) + " " + gp_quote(m.label) + " " + dat(e.auc.mean) + " " +
             dat(e.auc.n >= 2 ? e.auc.sd : 0.0) + " " + std::to_string(e.runs) + "\n";
      ++x;
    }
    if (x == 0) return std::nullopt;
    const double ymax = std::max(top, last_step) * 1.05;
    Figure f;
    f.name = "sample_efficiency";
    f.caption = "Sample efficiency: (a) steps to 50% success, mean ± sd over the runs that reached it (reached/runs "
                "in the label; methods that never reached it marked as such); (b) normalised AUC of the success "
                "curve, mean ± sd";
    f.data.push_back({"efficiency_steps.dat", steps});
    f.data.push_back({"efficiency_never.dat", never});
    f.data.push_back({"efficiency_auc.dat", auc});
    std::string s = "set multiplot layout 1,2\nset style fill solid 0.7 border -1\nset boxwidth 0.6\nset grid ytics\n"
                    "unset key\nset xrange [-0.6:" + dat(x - 0.4) + "]\nset xtics (" + xtics + ")" +
                    (x > 4 ? " rotate by -30" : "") + "\nset bmargin " + (x > 4 ? "6" : "4") + "\n";
    s += "set title \"(a) training steps to 50% success\"\nset xlabel \"method\"\nset ylabel \"training steps\"\n"
         "set yrange [0:" + dat(ymax > 0 ? ymax : 1.0) + "]\n";
    std::string plot_a;
    if (x - n_never > 0)
      plot_a = "\"efficiency_steps.dat\" using 1:3 with boxes lc rgb \"#1f77b4\", \"efficiency_steps.dat\" using "
               "1:3:4 with yerrorbars ps 0 lw 1.5 lc rgb \"#000000\", \"efficiency_steps.dat\" using 1:(0):(sprintf(\"%d/%d "
               "runs\", $5, $6)) with labels offset 0,0.8 font \",9\" tc rgb \"#ffffff\"";
    if (n_never > 0)
      plot_a += std::string(plot_a.empty() ? "" : ", ") + "\"efficiency_never.dat\" using 1:(" + dat(ymax * 0.04) +
                "):2 with labels rotate by 90 left font \",10\" tc rgb \"#d62728\"";
    s += "plot " + plot_a + "\n";
    s += "set title \"(b) normalised AUC of the success curve\"\nset ylabel \"AUC (0-1)\"\nset yrange [0:1.05]\n"
         "plot \"efficiency_auc.dat\" using 1:3 with boxes lc rgb \"#2ca02c\", \"efficiency_auc.dat\" using 1:3:4 "
         "with yerrorbars ps 0 lw 1.5 lc rgb \"#000000\"\nunset multiplot\n";
    f.script = s;
    f.width = 1200;
    return f;
  }

  std::optional<Figure> density_figure() const {
    Figure f;
    f.name = "density";
    f.caption = "Obstacle density: success (%) against the number of obstacles, mean ± 1 sd over seeds";
    std::string plots;
    for (const auto& m : methods_of({"sac", "dqn", "astar"})) {
      std::string d = "# obstacles mean sd runs\n";
      int rows = 0;
      for (int k : density_levels()) {
        const Stat s = describe(scores(density_runs(m.key, k), &Score::success));
        if (s.n == 0) continue;
        d += std::to_string(k) + " " + dat(s.mean) + " " + dat(s.n >= 2 ? s.sd : 0.0) + " " + std::to_string(s.n) + "\n";
        ++rows;
      }
      if (rows == 0) continue;
      const std::string file = "density_" + m.key + ".dat";
      f.data.push_back({file, d});
      plots += (plots.empty() ? "" : ", ") + gp_quote(file) + " using 1:2:3 with yerrorlines lw 2 pt 7 lc rgb " +
               gp_quote(colour(m.key)) + " title " + gp_quote(m.label);
    }
    if (f.data.empty()) return std::nullopt;
    f.script = "set title \"Obstacle density\"\nset xlabel \"obstacles in the arena\"\nset ylabel \"success rate (%)\"\n"
               "set xrange [2:18]\nset xtics (4, 8, 12, 16)\nset yrange [-3:103]\nset grid\nset key outside right top\nplot " +
               plots + "\n";
    return f;
  }

  // The recorded evaluation episodes of a run: layouts and outcomes from
  // eval.json, paths from trajectories.csv.
  struct Episode {
    const Run* run = nullptr;
    int episode = 0;
    bool success = false;
    std::string ending;  // success | crash | out of bounds | battery depleted | truncated
    json layout;
    std::vector<std::array<double, 3>> xyz;
  };

  static std::string ending_of(const json& outcome) {
    auto flag = [&](const char* k) { return outcome.is_object() && outcome.value(k, false); };
    if (flag("success")) return "success";
    if (flag("crash")) return "crash";
    if (flag("out_of_bounds")) return "out of bounds";
    if (flag("depleted")) return "battery depleted";
    if (flag("truncated")) return "truncated (step limit)";
    return "failure";
  }

  static std::vector<Episode> recorded_episodes(const Run& run) {
    std::vector<Episode> out;
    const json eval = read_json(run.dir / "eval.json");
    if (!eval.contains("layouts") || !eval.at("layouts").is_array() || eval.at("layouts").empty()) return out;
    const fs::path traj_file = run.dir / "trajectories.csv";
    std::map<int, std::vector<std::array<double, 3>>> paths;
    std::ifstream in(traj_file);
    if (!in) throw std::runtime_error(traj_file.string() + ": cannot open (eval.json lists recorded layouts)");
    std::string line;
    std::getline(in, line);  // header episode,step,x,y,z
    int line_no = 1;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty()) continue;
      int episode = 0;
      long step = 0;
      double x = 0, y = 0, z = 0;
      if (std::sscanf(line.c_str(), "%d,%ld,%lf,%lf,%lf", &episode, &step, &x, &y, &z) != 5)
        throw std::runtime_error(traj_file.string() + ":" + std::to_string(line_no) +
                                 ": expected episode,step,x,y,z numbers");
      paths[episode].push_back({x, y, z});
    }
    const json& episodes = eval.at("episodes");
    for (const auto& l : eval.at("layouts")) {
      Episode e;
      e.run = &run;
      e.episode = l.value("episode", -1);
      e.success = l.value("success", false);
      const bool has_outcome = e.episode >= 0 && static_cast<std::size_t>(e.episode) < episodes.size();
      e.ending = has_outcome ? ending_of(episodes.at(static_cast<std::size_t>(e.episode)))
                             : (e.success ? "success" : "failure");
      e.layout = l;
      e.xyz = paths[e.episode];
      if (!e.xyz.empty()) out.push_back(std::move(e));
    }
    return out;
  }

  std::optional<Figure> trajectory_figure() const {
    // SAC's episodes first (the paper shows SAC); other methods only when SAC
    // has no recorded episode of that outcome. The panel title names the run
    // and how the episode ended.
    std::optional<Episode> success, failure;
    for (const auto& m : methods_of(kMethods)) {
      for (const Run* r : main_runs(m.key))
        for (auto& e : recorded_episodes(*r)) {
          if (e.success && !success) success = e;
          if (!e.success && !failure) failure = e;
        }
      if (success && failure) break;
    }
    if (!success && !failure) return std::nullopt;
    Figure f;
    f.name = "trajectories";
    f.caption = "Sample evaluation trajectories: top, seen from above (x, y); bottom, from the side (x, altitude z); "
                "the path coloured by altitude, obstacles as circles of their radius, start (open circle) and goal "
                "(star); the titles say how each episode ended";
    std::string s = "set multiplot layout 2,2 columnsfirst\nset size ratio -1\nset grid\nset key bottom right "
                    "font \",9\"\nset palette defined (-5 \"#3b0f70\", 0 \"#1b9e77\", 5 \"#d95f02\")\n"
                    "set cbrange [-5:5]\nset cblabel \"altitude z (m)\"\n";
    int panel = 0;
    for (const auto* e : {success ? &*success : nullptr, failure ? &*failure : nullptr}) {
      const std::string tag = panel == 0 ? "success" : "failure";
      ++panel;
      if (!e) {
        s += "set title \"no " + tag + " recorded\"\nset xrange [-5:5]\nset yrange [-5:5]\nplot NaN notitle\nplot NaN notitle\n";
        continue;
      }
      // Obstacles are spheres: circles of their radius seen from above (x, y) and from the side (x, z).
      std::string obstacles = "# x y radius\n", obstacles_side = "# x z radius\n";
      const double radius = e->layout.value("obstacle_radius", 0.6);
      for (const auto& o : e->layout.value("obstacles", json::array())) {
        obstacles += fmt(o.at(0).get<double>()) + " " + fmt(o.at(1).get<double>()) + " " + fmt(radius) + "\n";
        obstacles_side += fmt(o.at(0).get<double>()) + " " + fmt(o.size() > 2 ? o.at(2).get<double>() : 0.0) + " " +
                          fmt(radius) + "\n";
      }
      std::string path = "# x y z\n";
      for (const auto& p : e->xyz) path += fmt(p[0]) + " " + fmt(p[1]) + " " + fmt(p[2]) + "\n";
      const auto start = e->layout.at("start"), goal = e->layout.at("goal");
      auto coord = [](const json& v, std::size_t i) { return v.size() > i ? fmt(v.at(i).get<double>()) : "0"; };
      const std::string ends = "# x y z\n" + coord(start, 0) + " " + coord(start, 1) + " " + coord(start, 2) + "\n" +
                               coord(goal, 0) + " " + coord(goal, 1) + " " + coord(goal, 2) + "\n";
      const std::string ob = "trajectory_" + tag + "_obstacles.dat", pa = "trajectory_" + tag + "_path.dat",
                        en = "trajectory_" + tag + "_ends.dat", ob_side = "trajectory_" + tag + "_obstacles_side.dat";
      f.data.push_back({ob, obstacles});
      f.data.push_back({ob_side, obstacles_side});
      f.data.push_back({pa, path});
      f.data.push_back({en, ends});
      const std::string title = label(e->run->method) + ", " + e->ending + ": " + e->run->id + ", episode " +
                                std::to_string(e->episode);
      for (const bool side : {false, true}) {
        const std::string v = side ? "1:3" : "1:2";  // x-y from above, x-z from the side
        s += "set title " + gp_quote(title + (side ? " (side view)" : " (from above)")) +
             "\nset xrange [-5:5]\nset yrange [-5:5]\nset xlabel \"x (m)\"\nset ylabel " +
             gp_quote(side ? "altitude z (m)" : "y (m)") + "\nplot " + gp_quote(side ? ob_side : ob) +
             " using 1:2:3 with circles fill transparent solid 0.3 lc rgb \"#7f7f7f\" title \"obstacle\", " + gp_quote(pa) +
             " using " + v + ":3 with lines lw 2.5 lc palette title \"path\", " + gp_quote(en) + " every ::0::0 using " +
             v + " with points pt 6 ps 2.5 lw 2 lc rgb \"#000000\" title \"start\", " + gp_quote(en) + " every ::1::1 using " +
             v + " with points pt 3 ps 2.5 lw 2 lc rgb \"#000000\" title \"goal\"\n";
      }
    }
    s += "unset multiplot\n";
    f.script = s;
    f.width = 1200;
    f.height = 1150;
    return f;
  }

  // Runs gnuplot on figures/<script> in figures/, its output appended to figures/gnuplot.log.
  bool run_gnuplot(const std::string& script) const {
    const fs::path log = figures_dir_ / "gnuplot.log";
    const pid_t pid = ::fork();
    if (pid < 0) return false;
    if (pid == 0) {
      if (::chdir(figures_dir_.c_str()) != 0) ::_exit(126);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::close(fd);
      }
      ::execlp("gnuplot", "gnuplot", script.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    int status = 0;
    if (::waitpid(pid, &status, 0) < 0) return false;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }

  void figures() {
    md_ += "\n## Figures\n\n";
    std::vector<Figure> figs;
    if (auto t = tradeoff_figure()) figs.push_back(*t);
    for (auto& l : learning_figures()) figs.push_back(l);
    for (auto maybe : {ablation_figure(), trajectory_figure(), robustness_figure(), efficiency_figure(), density_figure()})
      if (maybe) figs.push_back(*maybe);
    fs::create_directories(figures_dir_);
    fs::remove(figures_dir_ / "gnuplot.log");
    json list = json::array();
    bool gnuplot_missing = false;
    for (const auto& f : figs) {
      for (const auto& [file, text] : f.data) write_file_atomic(figures_dir_ / file, text);
      write_file_atomic(figures_dir_ / (f.name + ".gp"), terminal(f.name, f.width, f.height) + f.script);
      const fs::path png = figures_dir_ / (f.name + ".png");
      bool drawn = false;
      if (options_.draw_figures && !gnuplot_missing) {
        fs::remove(png);
        const bool ok = run_gnuplot(f.name + ".gp");
        drawn = ok && fs::exists(png) && fs::file_size(png) > 0;
        if (!ok && !fs::exists(png) && !gnuplot_available()) gnuplot_missing = true;
      }
      if (drawn)
        drawn_.push_back(png);
      else
        not_drawn_.push_back(f.name);
      // The same text whether or not gnuplot drew the PNG here, so that the
      // report does not depend on the machine.
      md_ += "### " + f.caption + "\n\n";
      md_ += "![" + f.name + "](figures/" + f.name + ".png)\n\n";
      list.push_back({{"name", f.name}, {"png", "figures/" + f.name + ".png"}, {"script", "figures/" + f.name + ".gp"}});
    }
    if (figs.empty()) md_ += "No figure: no run has the data any figure needs.\n";
    md_ += "Each figure's gnuplot script (.gp) and data (.dat) are in figures/; `gnuplot NAME.gp` run there redraws it.\n";
    json_["figures"] = list;
  }

  static bool gnuplot_available() {
    const char* path = std::getenv("PATH");
    if (!path) return false;
    std::stringstream ss(path);
    std::string dir;
    while (std::getline(ss, dir, ':'))
      if (!dir.empty() && ::access((fs::path(dir) / "gnuplot").c_str(), X_OK) == 0) return true;
    return false;
  }

  // ---- all runs
  void runs_list() {
    md_ += "\n## Runs\n\n";
    MarkdownTable t({"Run", "algo", "preset", "seed", "episodes", "SR %", "Battery %", "Return"});
    json runs = json::array();
    for (const auto& r : study_.runs) {
      t.row({r.id, r.algo, r.preset.empty() ? kDash : r.preset, std::to_string(r.seed), std::to_string(r.eval.episodes), f1(r.eval.success),
             f1(r.eval.battery), f1(r.eval.ret)});
      json conds = json::object();
      for (const auto& [c, s] : r.conditions)
        conds[c] = {{"success", s.success}, {"battery", s.battery}, {"return", s.ret}, {"episodes", s.episodes}};
      runs.push_back({{"id", r.id},
                      {"group", r.group},
                      {"algo", r.algo},
                      {"preset", r.preset},
                      {"method", r.method},
                      {"seed", r.seed},
                      {"episodes", r.eval.episodes},
                      {"success", r.eval.success},
                      {"battery", r.eval.battery},
                      {"return", r.eval.ret},
                      {"curve_points", r.curve.size()},
                      {"conditions", conds}});
    }
    md_ += t.str();
    json_["runs"] = runs;
  }

  const Study& study_;
  const ReportOptions& options_;
  fs::path figures_dir_;
  std::string md_;
  json json_ = json::object();
  std::vector<fs::path> drawn_;
  std::vector<std::string> not_drawn_;
  std::string summary_;
  ClaimsOutput claims_;
  json compare_;
};

json paper_json() {
  json j;
  for (const auto& [m, per] : paper::kTable5PerSeed)
    for (const auto& [seed, v] : per) j["table5"][m][std::to_string(seed)] = {{"success", v.first}, {"battery", v.second}};
  for (const auto& [m, c] : paper::kTable7)
    j["table7"][m] = {{"success", {c.success.mean, c.success.sd}}, {"battery", {c.battery.mean, c.battery.sd}},
                      {"return", {c.ret.mean, c.ret.sd}}};
  for (const auto& [pair, c] : paper::kTable6)
    j["table6"][pair.first + "-" + pair.second] = {{"delta", c.delta}, {"t", c.t}, {"cohens_d", c.d}, {"p", c.p}};
  j["table6"]["anova_f"] = paper::kAnovaF;
  j["table6"]["corrected_pairs"] = paper::kPaperPairs;
  for (const auto& [m, c] : paper::kTable8)
    j["table8"][m] = {{"success", {c.success.mean, c.success.sd}}, {"battery", {c.battery.mean, c.battery.sd}},
                      {"delta_success", c.delta_success}, {"delta_battery", c.delta_battery}, {"p", c.p}};
  for (const auto& [m, c] : paper::kTable9)
    j["table9"][m] = {{"success", {c.success.mean, c.success.sd}}, {"battery", c.battery}, {"drop", c.drop}};
  for (const auto& [m, c] : paper::kTable10)
    j["table10"][m] = {{"steps_to_50", c.steps}, {"auc", c.auc}, {"relative_to_dqn", c.relative}};
  for (const auto& [m, per] : paper::kDensity)
    for (const auto& [k, v] : per) j["density"][m][std::to_string(k)] = v;
  return j;
}

}  // namespace

ReportOutput write_report(const ReportOptions& options) {
  if (options.bootstrap_resamples < 2)
    throw std::invalid_argument("bootstrap_resamples = " + std::to_string(options.bootstrap_resamples) +
                                ": need at least 2");
  const Study study = load_study(options.root);
  std::optional<Study> other;
  json compare = nullptr;
  std::vector<ClaimView> views = claim_views(study);
  if (!options.compare.empty()) {
    other = load_study(options.compare);
    const fs::path here = fs::weakly_canonical(fs::absolute(options.root));
    const fs::path there = fs::weakly_canonical(fs::absolute(options.compare));
    if (here == there)
      throw std::invalid_argument("report: --compare '" + options.compare.string() + "' is the study root itself");
    compare = {{"root", there.lexically_relative(here).generic_string()}};
    std::set<std::string> labels;
    for (const auto& v : views) labels.insert(v.label);
    bool clash = false;
    for (const auto& v : claim_views(*other)) clash = clash || labels.count(v.label);
    for (const auto& v : claim_views(*other, clash ? " (compared)" : "")) views.push_back(v);
  }
  const ClaimsOutput claims = claims_table(views);
  const fs::path out = options.out.empty() ? options.root / "report" : options.out;
  fs::create_directories(out);
  Report report(study, options, out / "figures");
  report.set_claims(claims, compare);
  report.build();
  json data = report.data();
  data["paper"] = paper_json();
  ReportOutput result;
  result.markdown = out / "report.md";
  result.json = out / "report.json";
  write_file_atomic(result.markdown, report.markdown());
  write_json_atomic(result.json, data);
  result.claims = out / "claims.md";
  std::string short_form = "# The paper's claims, short form\n\nFrom report.md's claims table (the tests, p-values "
                           "and reasons are there).\n\n" + claims.short_markdown;
  write_file_atomic(result.claims, short_form);
  result.figures = report.figures_drawn();
  result.figures_not_drawn = report.figures_not_drawn();
  result.summary = report.summary();
  return result;
}

}  // namespace ag::apps
