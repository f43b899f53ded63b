#include "report.hpp"

#include "experiments.hpp"
#include "run_files.hpp"

#include <stats/corrections.hpp>
#include <stats/descriptive.hpp>
#include <stats/hypothesis.hpp>
#include <stats/interval_estimates.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <regex>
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

// ---------------------------------------------------------------- the runs

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One run's evaluation averaged over its episodes: the unit of replication.
struct Score {
  int episodes = 0;
  double success = kNaN;  // % of episodes
  double battery = kNaN;  // % of the battery used, mean over all episodes
  double ret = kNaN;      // mean episode return
};

struct Run {
  std::string id;     // path relative to the root
  std::string group;  // main | ablation | robustness | density
  std::string algo;
  std::string variant;  // ablation: reward mode; robustness: condition
  int obstacles = 8;
  std::uint64_t seed = 0;
  fs::path dir;
  Score eval;
  std::map<std::string, Score> conditions;  // eval_<cond>.json
  std::vector<CurvePoint> curve;
};

struct Ignored {
  std::string id, reason;
};

struct Study {
  std::vector<Run> runs;  // sorted by id
  std::vector<Ignored> ignored;
  std::vector<std::string> incomplete;  // a config.json but no COMPLETE
};

Score read_score(const fs::path& file) {
  const json j = read_json(file);
  if (!j.contains("episodes") || !j.at("episodes").is_array() || j.at("episodes").empty())
    throw std::runtime_error(file.string() + ": needs a non-empty 'episodes' array");
  std::vector<double> success, battery, ret;
  std::size_t i = 0;
  for (const auto& e : j.at("episodes")) {
    auto bad = [&](const char* key, const char* want) {
      return std::runtime_error(file.string() + ": episodes[" + std::to_string(i) + "]." + key + " must be " + want);
    };
    if (!e.is_object() || !e.contains("success") || !e.at("success").is_boolean()) throw bad("success", "a boolean");
    if (!e.contains("battery_used") || !e.at("battery_used").is_number()) throw bad("battery_used", "a number");
    if (!e.contains("return") || !e.at("return").is_number()) throw bad("return", "a number");
    success.push_back(e.at("success").get<bool>() ? 100.0 : 0.0);
    battery.push_back(e.at("battery_used").get<double>());
    ret.push_back(e.at("return").get<double>());
    ++i;
  }
  Score s;
  s.episodes = static_cast<int>(success.size());
  try {
    s.success = stats::mean(success);
    s.battery = stats::mean(battery);
    s.ret = stats::mean(ret);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  return s;
}

// The id patterns of experiments.hpp. Returns false (with a reason) for a
// directory that is not one of the study's runs.
bool classify(Run& run, std::string& reason) {
  std::smatch m;
  static const std::regex main_re("^main/([a-z0-9]+)_s([0-9]+)$");
  static const std::regex ablation_re("^ablation/sac_(no_energy|no_bat_scale|standard)_s([0-9]+)$");
  static const std::regex density_re("^density/(sac|dqn|astar)_o([0-9]+)_s([0-9]+)$");
  std::string conditions;
  for (const auto& c : robustness_conditions()) conditions += (conditions.empty() ? "" : "|") + c.name;
  const std::regex robustness_re("^robustness/sac_(" + conditions + ")_s([0-9]+)$");
  std::string seed_text;
  if (std::regex_match(run.id, m, main_re)) {
    run.group = "main";
    run.algo = m[1];
    seed_text = m[2];
  } else if (std::regex_match(run.id, m, ablation_re)) {
    run.group = "ablation";
    run.algo = "sac";
    run.variant = m[1];
    seed_text = m[2];
  } else if (std::regex_match(run.id, m, robustness_re)) {
    run.group = "robustness";
    run.algo = "sac";
    run.variant = m[1];
    seed_text = m[2];
  } else if (std::regex_match(run.id, m, density_re)) {
    run.group = "density";
    run.algo = m[1];
    run.obstacles = std::stoi(m[2]);
    seed_text = m[3];
  } else {
    reason = "not a run id of the study (main/ALGO_sSEED, ablation/sac_MODE_sSEED, robustness/sac_COND_sSEED, "
             "density/ALGO_oK_sSEED)";
    return false;
  }
  run.seed = std::stoull(seed_text);
  const json config = read_json(run.dir / "config.json");
  const std::string algo = config.value("algo", std::string());
  if (algo != run.algo) {
    reason = "config.json says algo '" + algo + "', the id says '" + run.algo + "'";
    return false;
  }
  if (!config.contains("seed") || !config.at("seed").is_number_unsigned() ||
      config.at("seed").get<std::uint64_t>() != run.seed) {
    reason = "config.json's seed " + (config.contains("seed") ? config.at("seed").dump() : std::string("(none)")) +
             " differs from the id's " + seed_text;
    return false;
  }
  return true;
}

Study load_study(const fs::path& root) {
  if (!fs::exists(root)) throw std::runtime_error("report: study root '" + root.string() + "' does not exist");
  if (!fs::is_directory(root)) throw std::runtime_error("report: study root '" + root.string() + "' is not a directory");
  std::vector<fs::path> complete;
  std::set<std::string> incomplete;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_directory()) continue;
    const fs::path dir = it->path();
    if (run_is_complete(dir)) {
      complete.push_back(dir);
      it.disable_recursion_pending();
    } else if (fs::exists(dir / "config.json")) {
      incomplete.insert(dir.lexically_relative(root).generic_string());
    }
  }
  if (complete.empty())
    throw std::runtime_error("report: no complete run directory (one holding a " + std::string(kCompleteMarker) +
                             " file) under '" + root.string() + "'");
  Study study;
  study.incomplete.assign(incomplete.begin(), incomplete.end());
  for (const auto& dir : complete) {
    Run run;
    run.dir = dir;
    run.id = dir.lexically_relative(root).generic_string();
    std::string reason;
    if (!classify(run, reason)) {
      study.ignored.push_back({run.id, reason});
      continue;
    }
    run.eval = read_score(dir / "eval.json");
    for (const auto& c : robustness_conditions()) {
      const fs::path f = dir / ("eval_" + c.name + ".json");
      if (fs::exists(f)) run.conditions[c.name] = read_score(f);
    }
    if (fs::exists(dir / "curve.csv")) run.curve = read_curve_csv(dir / "curve.csv");
    study.runs.push_back(std::move(run));
  }
  std::sort(study.runs.begin(), study.runs.end(), [](const Run& a, const Run& b) { return a.id < b.id; });
  std::sort(study.ignored.begin(), study.ignored.end(), [](const Ignored& a, const Ignored& b) { return a.id < b.id; });
  return study;
}

// ---------------------------------------------------------------- the paper's claims

// The paper's numbers (paper.txt, Tables 5-10 and the conclusions), copied so
// that every table sets the measured value beside the claimed one.
namespace paper {

struct MeanSd {
  double mean, sd;
};

// Table 5: per-seed success % and battery %.
const std::map<std::string, std::map<std::uint64_t, std::pair<double, double>>> kTable5PerSeed = {
    {"sac", {{42, {84.2, 22.1}}, {123, {79.1, 26.4}}, {456, {85.8, 22.8}}, {789, {80.7, 25.7}}, {1011, {81.3, 23.9}}}},
    {"ppo", {{42, {73.8, 27.1}}, {123, {68.1, 31.8}}, {456, {75.2, 28.4}}, {789, {72.4, 30.2}}, {1011, {68.9, 28.5}}}},
    {"dqn", {{42, {60.1, 33.4}}, {123, {54.3, 39.1}}, {456, {60.8, 34.8}}, {789, {57.2, 37.2}}, {1011, {56.8, 35.9}}}},
};

// Tables 5 and 7: success %, battery %, return (mean ± sd over seeds).
struct MethodClaim {
  MeanSd success, battery, ret;
};
const std::map<std::string, MethodClaim> kTable7 = {
    {"sac", {{82.2, 2.7}, {24.2, 1.8}, {186.2, 8.8}}},
    {"ppo", {{71.7, 3.1}, {29.2, 1.8}, {153.8, 7.6}}},
    {"dqn", {{57.8, 2.6}, {36.1, 2.2}, {107.4, 7.9}}},
    {"astar", {{43.5, 5.2}, {48.9, 4.7}, {-12.3, 41.1}}},
};

// Table 6 (Student t, Bonferroni over 3 pairs at alpha 0.0167).
struct PairClaim {
  double delta, t, d;
  const char* p;
};
const std::map<std::pair<std::string, std::string>, PairClaim> kTable6 = {
    {{"sac", "ppo"}, {10.5, 5.734, 3.627, "< 0.001"}},
    {{"sac", "dqn"}, {24.4, 14.376, 9.092, "< 0.001"}},
    {{"ppo", "dqn"}, {13.9, 7.628, 4.824, "< 0.001"}},
};
constexpr double kAnovaF = 93.96;
constexpr int kPaperPairs = 3;

// Table 8: reward modes.
struct AblationClaim {
  MeanSd success, battery;
  double delta_success, delta_battery;
  const char* p;
};
const std::map<std::string, AblationClaim> kTable8 = {
    {"full", {{82.2, 2.7}, {24.2, 1.8}, 0.0, 0.0, "—"}},
    {"no_energy", {{79.1, 2.9}, {38.2, 1.6}, -3.1, 14.0, "< 0.05"}},
    {"no_bat_scale", {{76.9, 2.7}, {31.3, 1.6}, -5.3, 7.1, "< 0.01"}},
    {"standard", {{71.1, 3.0}, {42.7, 1.9}, -11.1, 18.5, "< 0.001"}},
};

// Table 9: SAC under each condition (3 seeds); battery without sd.
struct RobustnessClaim {
  MeanSd success;
  double battery, drop;
};
const std::map<std::string, RobustnessClaim> kTable9 = {
    {"clean", {{82.2, 2.7}, 24.2, 0.0}},         {"noise5", {{78.4, 3.2}, 25.9, -3.8}},
    {"noise10", {{72.5, 3.9}, 27.5, -9.5}},      {"wind05", {{74.1, 3.6}, 28.4, -8.1}},
    {"noise5_wind03", {{68.7, 4.3}, 30.2, -13.5}},
};

// Table 10: steps to 50% success, normalised AUC, speed-up vs DQN.
struct EfficiencyClaim {
  double steps, auc, relative;
};
const std::map<std::string, EfficiencyClaim> kTable10 = {
    {"sac", {72000, 0.742, 2.06}}, {"ppo", {118000, 0.618, 1.25}}, {"dqn", {148000, 0.481, 1.0}}};

// Conclusions / Figure 5b: success % at 16 obstacles.
const std::map<std::string, std::map<int, double>> kDensity = {{"sac", {{16, 58.3}}}, {"dqn", {{16, 32.8}}}};

}  // namespace paper

// ---------------------------------------------------------------- statistics helpers

const std::vector<std::string> kMethods = {"sac", "td3", "ppo", "dqn", "astar", "random"};
// The methods of the pairwise comparisons (the random policy is a sanity check, not a contender).
const std::vector<std::string> kCompared = {"sac", "td3", "ppo", "dqn", "astar"};
const std::vector<std::string> kLearners = {"sac", "td3", "ppo", "dqn"};
const std::vector<std::string> kModes = {"full", "no_energy", "no_bat_scale", "standard"};

std::string display(const std::string& algo) {
  static const std::map<std::string, std::string> names = {{"sac", "SAC"},     {"td3", "TD3"},     {"ppo", "PPO"},
                                                           {"dqn", "DQN"},     {"astar", "A*+P"}, {"random", "Random"}};
  const auto it = names.find(algo);
  return it == names.end() ? algo : it->second;
}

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

  void build() {
    section_header();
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
  std::string summary() const { return summary_; }

 private:
  // ---- selections
  std::vector<const Run*> select(const std::function<bool(const Run&)>& keep) const {
    std::vector<const Run*> out;
    for (const auto& r : study_.runs)
      if (keep(r)) out.push_back(&r);
    return out;
  }
  std::vector<const Run*> main_runs(const std::string& algo) const {
    return select([&](const Run& r) { return r.group == "main" && r.algo == algo; });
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
    std::set<std::string> found_ids;
    for (const auto& r : study_.runs) found_ids.insert(r.id);
    std::vector<std::string> missing;
    for (const auto& planned : plan_experiment("all", plan_options))
      if (!found_ids.count(planned.id)) missing.push_back(planned.id);
    std::sort(missing.begin(), missing.end());
    json_["missing"] = missing;
    json_["plan_seeds"] = seeds_json(seeds);
    if (missing.empty()) {
      md_ += "\nMissing runs: none (the full study plan of experiments.hpp for seeds " + seeds_text(seeds) + ").\n";
    } else {
      std::map<std::string, std::vector<std::string>> by_group;
      for (const auto& id : missing) by_group[id.substr(0, id.find('/'))].push_back(id);
      md_ += "\nMissing runs (the study plan of experiments.hpp for seeds " + seeds_text(seeds) + "): " +
             std::to_string(missing.size()) + ".\n\n";
      for (const auto& [g, ids] : by_group) {
        std::string list;
        for (const auto& id : ids) list += (list.empty() ? "" : ", ") + id.substr(id.find('/') + 1);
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

  // ---- Table 5
  void table5() {
    md_ += "\n## Table 5: per-seed evaluation (main)\n\n";
    const auto seeds = seeds_of("main");
    std::vector<std::string> methods = {"sac", "ppo", "dqn"};
    for (const char* extra : {"td3", "astar"})
      if (!main_runs(extra).empty()) methods.push_back(extra);
    std::vector<std::string> header = {"Seed"};
    for (const auto& m : methods) {
      header.push_back(display(m) + " SR %");
      header.push_back(display(m) + " Bat %");
    }
    MarkdownTable t(header);
    json methods_json = json::object();
    for (const auto& m : methods) {
      const auto runs = main_runs(m);
      json per_seed = json::object();
      for (const Run* r : runs)
        per_seed[std::to_string(r->seed)] = {{"success", r->eval.success}, {"battery", r->eval.battery}};
      methods_json[m] = {{"per_seed", per_seed},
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
        for (const Run* r : main_runs(m))
          if (r->seed == seed) {
            sr = f1(r->eval.success);
            bat = f1(r->eval.battery);
          }
        const auto pm_it = paper::kTable5PerSeed.find(m);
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
      const auto runs = main_runs(m);
      const auto claim = paper::kTable7.find(m);
      const bool has = claim != paper::kTable7.end() && m != "astar";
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
    for (const auto& m : kCompared) {
      const auto v = scores(main_runs(m), &Score::success);
      if (v.size() >= 2)
        groups.push_back({m, v});
      else if (!v.empty())
        too_few.push_back(display(m));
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
      const auto claim = paper::kTable6.find({p.a, p.b});
      std::string paper_cell;
      if (claim != paper::kTable6.end())
        paper_cell = f1(claim->second.delta) + ", " + f3(claim->second.t) + ", " + claim->second.p + ", " +
                     f3(claim->second.d);
      const std::string und = p.undefined.empty() ? "" : "undefined¹";
      t.row({display(p.a) + " vs " + display(p.b), signed1(p.delta),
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
          list += (list.empty() ? "" : ", ") + display(p.a) + " vs " + display(p.b);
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
          used += (used.empty() ? "" : ", ") + display(grp.name);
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
               (label == "the paper's methods" ? " (paper: F = " + printf_string("%.2f", paper::kAnovaF) + ", p < 0.001)"
                                               : std::string()) +
               "\n";
      } catch (const std::invalid_argument& e) {
        a["undefined"] = e.what();
        md_ += "- ANOVA (" + label + ": " + used + "): undefined: " + e.what() + "\n";
      }
      return a;
    };
    md_ += "\n";
    t6["anova_paper_methods"] = anova({"sac", "ppo", "dqn"}, "the paper's methods");
    t6["anova_all"] = anova(kCompared, "all compared methods");

    // rliable's view: IQM with a bootstrap CI, and P(SAC > X).
    md_ += "\nInterval estimates (rliable): interquartile mean of the per-run success with a percentile bootstrap "
           "95% CI over runs (" +
           std::to_string(options_.bootstrap_resamples) + " resamples, seeded), and the probability of improvement.\n\n";
    MarkdownTable iqm_table({"Method", "runs", "IQM SR %", "95% CI", "P(SAC > method)", "95% CI of P"});
    json iqm_json = json::object(), poi_json = json::object();
    const Group* sac = nullptr;
    for (const auto& g : groups)
      if (g.name == "sac") sac = &g;
    for (std::size_t k = 0; k < groups.size(); ++k) {
      const auto& g = groups[k];
      stats::BootstrapOptions bo;
      bo.resamples = options_.bootstrap_resamples;
      bo.seed = options_.bootstrap_seed + k;
      const auto iqm = stats::iqm_bootstrap_ci(g.values, bo);
      iqm_json[g.name] = {{"point", iqm.point}, {"lower", iqm.lower}, {"upper", iqm.upper}};
      std::string poi = kDash, poi_ci = kDash;
      if (sac && g.name != "sac") {
        bo.seed = options_.bootstrap_seed + 100 + k;
        const auto p = stats::probability_of_improvement_ci(sac->values, g.values, bo);
        poi_json["sac>" + g.name] = {{"point", p.point}, {"lower", p.lower}, {"upper", p.upper}};
        poi = printf_string("%.2f", p.point);
        poi_ci = "[" + printf_string("%.2f", p.lower) + ", " + printf_string("%.2f", p.upper) + "]";
      }
      iqm_table.row({display(g.name), std::to_string(g.values.size()), f1(iqm.point),
                     "[" + f1(iqm.lower) + ", " + f1(iqm.upper) + "]", poi, poi_ci});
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
    for (const auto& m : kMethods) {
      const auto runs = main_runs(m);
      if (runs.empty() && !paper::kTable7.count(m)) continue;
      const Stat sr = describe(scores(runs, &Score::success));
      const Stat bat = describe(scores(runs, &Score::battery));
      const Stat ret = describe(scores(runs, &Score::ret));
      const auto claim = paper::kTable7.find(m);
      const bool has = claim != paper::kTable7.end();
      t.row({display(m), method_type(m), std::to_string(runs.size()), with_paper(pm(sr), has ? pm(claim->second.success) : ""),
             sr.n >= 2 ? "[" + f1(sr.lower) + ", " + f1(sr.upper) + "]" : kDash,
             with_paper(pm(bat), has ? pm(claim->second.battery) : ""),
             with_paper(pm(ret), has ? pm(claim->second.ret) : "")});
      methods[m] = {{"success", to_json(sr)}, {"battery", to_json(bat)}, {"return", to_json(ret)}};
      if (!runs.empty()) {
        summary_ += "  " + display(m) + ": success " + pm(sr) + " %, battery " + pm(bat) + " %, return " + pm(ret) +
                    " (" + std::to_string(runs.size()) + " runs)\n";
      }
    }
    md_ += t.str();
    note("Battery % is the battery used, averaged over all evaluation episodes of a run (successful or not). The "
         "paper's A*+PID row is our A*+P (A* with a proportional velocity controller).");
    json_["table7"] = {{"methods", methods}};
  }

  // ---- Table 8
  std::vector<const Run*> ablation_runs(const std::string& mode) const {
    if (mode == "full") return main_runs("sac");
    return select([&](const Run& r) { return r.group == "ablation" && r.variant == mode; });
  }

  void table8() {
    md_ += "\n## Table 8: reward ablation (SAC)\n\n";
    MarkdownTable t({"Reward mode", "runs", "SR %", "Battery %", "Δ SR vs full (pp)", "Δ Bat vs full (pp)",
                     "Welch p (SR)", "Welch p (Bat)"});
    json modes = json::object();
    const auto full = ablation_runs("full");
    const auto full_sr = scores(full, &Score::success), full_bat = scores(full, &Score::battery);
    auto welch_p = [](const std::vector<double>& a, const std::vector<double>& b) {
      if (a.size() < 2 || b.size() < 2) return kNaN;
      try {
        return stats::welch_t_test(a, b).p;
      } catch (const std::invalid_argument&) {
        return kNaN;
      }
    };
    for (const auto& mode : kModes) {
      const auto runs = ablation_runs(mode);
      const auto sr = scores(runs, &Score::success), bat = scores(runs, &Score::battery);
      const Stat s_sr = describe(sr), s_bat = describe(bat);
      const double d_sr = mode == "full" || sr.empty() || full_sr.empty() ? kNaN : s_sr.mean - stats::mean(full_sr);
      const double d_bat = mode == "full" || bat.empty() || full_bat.empty() ? kNaN : s_bat.mean - stats::mean(full_bat);
      const double p_sr = mode == "full" ? kNaN : welch_p(sr, full_sr);
      const double p_bat = mode == "full" ? kNaN : welch_p(bat, full_bat);
      const auto& c = paper::kTable8.at(mode);
      const bool is_full = mode == "full";
      t.row({mode + (is_full ? " (= main SAC)" : ""), std::to_string(runs.size()), with_paper(pm(s_sr), pm(c.success)),
             with_paper(pm(s_bat), pm(c.battery)), is_full ? kDash : with_paper(signed1(d_sr), signed1(c.delta_success)),
             is_full ? kDash : with_paper(signed1(d_bat), signed1(c.delta_battery)),
             is_full ? kDash : with_paper(p_text(p_sr), std::string("p ") + c.p), is_full ? kDash : p_text(p_bat)});
      modes[mode] = {{"success", to_json(s_sr)},  {"battery", to_json(s_bat)},     {"delta_success", num(d_sr)},
                     {"delta_battery", num(d_bat)}, {"welch_p_success", num(p_sr)}, {"welch_p_battery", num(p_bat)}};
    }
    md_ += t.str();
    note("Full = the main SAC runs (all their seeds). Welch's t-test of each mode against full; a dash for p means "
         "fewer than two runs on a side or zero variance in both.");
    json_["table8"] = {{"modes", modes}};
  }

  // ---- Table 9
  std::set<std::uint64_t> robustness_seeds() const {
    auto s = seeds_of("robustness");
    if (s.empty())
      for (const Run* r : main_runs("sac")) s.insert(r->seed);
    return s;
  }

  void table9() {
    md_ += "\n## Table 9: robustness of SAC\n\n";
    const auto seeds = robustness_seeds();
    const auto clean = on_seeds(main_runs("sac"), seeds);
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
        const auto retrained = on_seeds(
            select([&](const Run& r) { return r.group == "robustness" && r.variant == c.name; }), seeds);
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
    note("Seeds: " + seeds_text(seeds) +
         " (those of the robustness runs; all main SAC seeds if there are none). Retrained: SAC trained and "
         "evaluated under the condition (robustness/ runs; clean = the main SAC runs of these seeds). Not "
         "retrained: the clean-trained main SAC runs of these seeds evaluated under the condition (their "
         "eval_<condition>.json). Drop = condition mean − clean mean. The paper gives one value per condition "
         "(it says \"without retraining\" in its abstract), shown beside both.");
    json_["table9"] = {{"seeds", seeds_json(seeds)}, {"conditions", conds}};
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
    for (const auto& a : kLearners) {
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
    const double dqn_steps = efficiency_["dqn"].steps.mean;
    MarkdownTable t({"Algorithm", "runs with a curve", "reached 50%", "steps to 50% SR", "AUC (normalised)",
                     "relative efficiency vs DQN"});
    for (const auto& a : kLearners) {
      const auto& e = efficiency_[a];
      const double rel = e.reached > 0 && std::isfinite(dqn_steps) ? dqn_steps / e.steps.mean : kNaN;
      algos[a]["relative_to_dqn"] = num(rel);
      const auto claim = paper::kTable10.find(a);
      const bool has = claim != paper::kTable10.end();
      t.row({display(a), std::to_string(e.runs), std::to_string(e.reached) + " of " + std::to_string(e.runs),
             with_paper(e.reached == 0 ? std::string(e.runs ? "not reached" : kDash) : pm(e.steps, steps_text),
                        has ? steps_text(claim->second.steps) : ""),
             with_paper(pm(e.auc, f3), has ? f3(claim->second.auc) : ""),
             a == "dqn" ? kDash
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
  std::vector<const Run*> density_runs(const std::string& algo, int k) const {
    if (k == 8) return on_seeds(main_runs(algo), density_seeds());
    return select([&](const Run& r) { return r.group == "density" && r.algo == algo && r.obstacles == k; });
  }

  void density() {
    md_ += "\n## Obstacle density (Figure 5b)\n\n";
    const std::vector<std::string> algos = {"sac", "dqn", "astar"};
    MarkdownTable t({"Obstacles", "SAC SR %", "DQN SR %", "A*+P SR %"});
    json j = json::object();
    for (int k : density_levels()) {
      std::vector<std::string> row = {std::to_string(k) + (k == 8 ? " (main)" : "")};
      for (const auto& a : algos) {
        const Stat s = describe(scores(density_runs(a, k), &Score::success));
        std::string claimed;
        const auto pa = paper::kDensity.find(a);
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
    std::string title;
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

  static const char* colour(const std::string& algo) {
    static const std::map<std::string, const char*> c = {{"sac", "#1f77b4"}, {"td3", "#9467bd"}, {"ppo", "#2ca02c"},
                                                         {"dqn", "#d62728"}, {"astar", "#7f7f7f"}, {"random", "#bcbd22"}};
    const auto it = c.find(algo);
    return it == c.end() ? "#000000" : it->second;
  }

  static std::string dat(double v) { return std::isfinite(v) ? fmt(v) : "NaN"; }

  // Mean and sd over runs of a per-step curve value, at every step any run has.
  static std::string curve_data(const std::vector<const Run*>& runs, bool battery) {
    std::map<double, std::vector<double>> at;
    for (const Run* r : runs)
      for (const auto& p : r->curve) {
        const double v = battery ? p.battery_used : 100.0 * p.success_rate;
        if (std::isfinite(v)) at[p.step].push_back(v);
      }
    std::string s = "# step mean sd runs\n";
    for (const auto& [step, v] : at) {
      const double sd = v.size() >= 2 ? stats::sample_sd(v) : 0.0;
      s += fmt(step) + " " + fmt(stats::mean(v)) + " " + fmt(sd) + " " + std::to_string(v.size()) + "\n";
    }
    return s;
  }

  std::vector<Figure> learning_figures() const {
    std::vector<Figure> figs;
    for (bool battery : {false, true}) {
      Figure f;
      f.name = battery ? "learning_battery" : "learning_success";
      f.caption = battery ? "Battery used (%) at the learning-curve evaluations: mean over seeds, band ±1 sd"
                          : "Learning curves: success rate (%) against training steps, mean over seeds, band ±1 sd";
      std::string bands, lines;
      for (const auto& a : kLearners) {
        const auto runs = select([&](const Run& r) { return r.group == "main" && r.algo == a && !r.curve.empty(); });
        if (runs.empty()) continue;
        const std::string file = f.name + "_" + a + ".dat";
        f.data.push_back({file, curve_data(runs, battery)});
        const std::string col = gp_quote(colour(a));
        bands += (bands.empty() ? "" : ", ") + gp_quote(file) +
                 " using ($1/1000):($2-$3):($2+$3) with filledcurves fill transparent solid 0.2 noborder lc rgb " + col +
                 " notitle";
        lines += ", " + gp_quote(file) + " using ($1/1000):2 with lines lw 2 lc rgb " + col + " title " +
                 gp_quote(display(a) + " (" + std::to_string(runs.size()) + " seeds)");
      }
      if (f.data.empty()) continue;
      f.script = "set title " + gp_quote(battery ? "Battery used during training" : "Learning curves") +
                 "\nset xlabel \"training steps (thousands)\"\nset ylabel " +
                 gp_quote(battery ? "battery used (%)" : "success rate (%)") + "\nset grid\nset key " +
                 (battery ? "top right" : "top left") + "\n" + (battery ? "set yrange [0:*]\n" : "set yrange [-3:103]\n") +
                 "plot " + bands + lines + "\n";
      figs.push_back(f);
    }
    return figs;
  }

  std::optional<Figure> ablation_figure() const {
    std::string d = "# mode success_mean success_sd battery_mean battery_sd runs\n";
    int rows = 0;
    for (const auto& mode : kModes) {
      const auto runs = ablation_runs(mode);
      if (runs.empty()) continue;
      const Stat sr = describe(scores(runs, &Score::success)), bat = describe(scores(runs, &Score::battery));
      d += gp_quote(mode) + " " + dat(sr.mean) + " " + dat(sr.n >= 2 ? sr.sd : 0.0) + " " + dat(bat.mean) + " " +
           dat(bat.n >= 2 ? bat.sd : 0.0) + " " + std::to_string(runs.size()) + "\n";
      ++rows;
    }
    if (rows == 0) return std::nullopt;
    Figure f;
    f.name = "ablation";
    f.caption = "Reward ablation (SAC): success and battery used per reward mode, mean ± 1 sd over seeds";
    f.data.push_back({"ablation.dat", d});
    f.script = "set title \"Reward ablation (SAC)\"\nset ylabel \"%\"\nset yrange [0:105]\nset grid ytics\n"
               "set style data histograms\nset style histogram errorbars gap 2 lw 1.5\n"
               "set style fill solid 0.7 border -1\nset key top right\n"
               "plot \"ablation.dat\" using 2:3:xtic(1) title \"success (%)\" lc rgb \"#1f77b4\", "
               "\"\" using 4:5 title \"battery used (%)\" lc rgb \"#ff7f0e\"\n";
    return f;
  }

  std::optional<Figure> robustness_figure() const {
    const auto seeds = robustness_seeds();
    const auto clean = on_seeds(main_runs("sac"), seeds);
    std::string d = "# condition retrained_mean retrained_sd not_retrained_mean not_retrained_sd\n";
    bool any = false;
    std::vector<std::string> names = {"clean"};
    for (const auto& c : robustness_conditions()) names.push_back(c.name);
    for (const auto& name : names) {
      std::vector<double> r, n;
      if (name == "clean") {
        r = n = scores(clean, &Score::success);
      } else {
        r = scores(on_seeds(select([&](const Run& x) { return x.group == "robustness" && x.variant == name; }), seeds),
                   &Score::success);
        n = condition_scores(clean, name, &Score::success);
      }
      const Stat sr = describe(r), sn = describe(n);
      any = any || sr.n > 0 || sn.n > 0;
      d += gp_quote(name) + " " + dat(sr.mean) + " " + dat(sr.n >= 2 ? sr.sd : (sr.n ? 0.0 : kNaN)) + " " +
           dat(sn.mean) + " " + dat(sn.n >= 2 ? sn.sd : (sn.n ? 0.0 : kNaN)) + "\n";
    }
    if (!any) return std::nullopt;
    Figure f;
    f.name = "robustness";
    f.caption = "Robustness of SAC: success under each condition, retrained vs clean-trained (not retrained), mean ± 1 sd";
    f.data.push_back({"robustness.dat", d});
    f.script = "set title \"Robustness of SAC (seeds " + seeds_text(seeds) +
               ")\"\nset ylabel \"success rate (%)\"\nset yrange [0:105]\nset grid ytics\n"
               "set style data histograms\nset style histogram errorbars gap 2 lw 1.5\n"
               "set style fill solid 0.7 border -1\nset key top right\n"
               "plot \"robustness.dat\" using 2:3:xtic(1) title \"retrained\" lc rgb \"#1f77b4\", "
               "\"\" using 4:5 title \"not retrained\" lc rgb \"#ff7f0e\"\n";
    return f;
  }

  std::optional<Figure> efficiency_figure() const {
    std::string steps = "# algo steps_to_50_mean sd reached runs\n", auc = "# algo auc_mean sd runs\n";
    int n_steps = 0, n_auc = 0;
    for (const auto& a : kLearners) {
      const auto it = efficiency_.find(a);
      if (it == efficiency_.end() || it->second.runs == 0) continue;
      const auto& e = it->second;
      if (e.reached > 0) {
        steps += gp_quote(display(a) + " (" + std::to_string(e.reached) + "/" + std::to_string(e.runs) + ")") + " " +
                 dat(e.steps.mean) + " " + dat(e.steps.n >= 2 ? e.steps.sd : 0.0) + "\n";
        ++n_steps;
      }
      if (e.auc.n > 0) {
        auc += gp_quote(display(a)) + " " + dat(e.auc.mean) + " " + dat(e.auc.n >= 2 ? e.auc.sd : 0.0) + "\n";
        ++n_auc;
      }
    }
    if (n_auc == 0) return std::nullopt;
    Figure f;
    f.name = "sample_efficiency";
    f.caption = "Sample efficiency: (a) steps to 50% success, mean ± sd over the runs that reached it (reached/runs "
                "in the label); (b) normalised AUC of the success curve, mean ± sd";
    f.data.push_back({"efficiency_steps.dat", steps});
    f.data.push_back({"efficiency_auc.dat", auc});
    std::string s = "set multiplot layout 1,2\nset style data histograms\nset style histogram errorbars gap 2 lw 1.5\n"
                    "set style fill solid 0.7 border -1\nset grid ytics\nunset key\n"
                    "set title \"(a) steps to 50% success\"\nset ylabel \"training steps\"\nset yrange [0:*]\n";
    if (n_steps > 0)
      s += "plot \"efficiency_steps.dat\" using 2:3:xtic(1) lc rgb \"#1f77b4\"\n";
    else
      s += "set label 1 \"no run reached 50%\" at graph 0.5, graph 0.5 center\nset xrange [0:1]\nset yrange [0:1]\n"
           "unset xtics\nunset ytics\nplot NaN notitle\nunset label 1\nset autoscale x\nset xtics\nset ytics\n";
    s += "set title \"(b) normalised AUC of success\"\nset ylabel \"AUC\"\nset yrange [0:*]\n"
         "plot \"efficiency_auc.dat\" using 2:3:xtic(1) lc rgb \"#2ca02c\"\nunset multiplot\n";
    f.script = s;
    return f;
  }

  std::optional<Figure> density_figure() const {
    Figure f;
    f.name = "density";
    f.caption = "Obstacle density: success (%) against the number of obstacles, mean ± 1 sd over seeds";
    std::string plots;
    for (const std::string a : {"sac", "dqn", "astar"}) {
      std::string d = "# obstacles mean sd runs\n";
      int rows = 0;
      for (int k : density_levels()) {
        const Stat s = describe(scores(density_runs(a, k), &Score::success));
        if (s.n == 0) continue;
        d += std::to_string(k) + " " + dat(s.mean) + " " + dat(s.n >= 2 ? s.sd : 0.0) + " " + std::to_string(s.n) + "\n";
        ++rows;
      }
      if (rows == 0) continue;
      const std::string file = "density_" + a + ".dat";
      f.data.push_back({file, d});
      plots += (plots.empty() ? "" : ", ") + gp_quote(file) + " using 1:2:3 with yerrorlines lw 2 pt 7 lc rgb " +
               gp_quote(colour(a)) + " title " + gp_quote(display(a));
    }
    if (f.data.empty()) return std::nullopt;
    f.script = "set title \"Obstacle density\"\nset xlabel \"obstacles\"\nset ylabel \"success rate (%)\"\n"
               "set xrange [2:18]\nset xtics (4, 8, 12, 16)\nset yrange [-3:103]\nset grid\nset key outside right top\nplot " +
               plots + "\n";
    return f;
  }

  // The recorded evaluation episodes of a run: layouts from eval.json, paths from trajectories.csv.
  struct Episode {
    const Run* run = nullptr;
    int episode = 0;
    bool success = false;
    json layout;
    std::vector<std::pair<double, double>> xy;
  };

  static std::vector<Episode> recorded_episodes(const Run& run) {
    std::vector<Episode> out;
    const json eval = read_json(run.dir / "eval.json");
    if (!eval.contains("layouts") || !eval.at("layouts").is_array() || eval.at("layouts").empty()) return out;
    const fs::path traj_file = run.dir / "trajectories.csv";
    std::map<int, std::vector<std::pair<double, double>>> paths;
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
      paths[episode].push_back({x, y});
    }
    for (const auto& l : eval.at("layouts")) {
      Episode e;
      e.run = &run;
      e.episode = l.value("episode", -1);
      e.success = l.value("success", false);
      e.layout = l;
      e.xy = paths[e.episode];
      if (!e.xy.empty()) out.push_back(std::move(e));
    }
    return out;
  }

  std::optional<Figure> trajectory_figure() const {
    // SAC's episodes first (the paper shows SAC); other methods only when SAC
    // has no recorded episode of that outcome. The panel title names the run.
    std::optional<Episode> success, failure;
    for (const std::string algo : {"sac", "td3", "ppo", "dqn", "astar", "random"}) {
      for (const Run* r : main_runs(algo))
        for (auto& e : recorded_episodes(*r)) {
          if (e.success && !success) success = e;
          if (!e.success && !failure) failure = e;
        }
      if (success && failure) break;
    }
    if (!success && !failure) return std::nullopt;
    Figure f;
    f.name = "trajectories";
    f.caption = "Sample evaluation trajectories, XY projection: obstacles drawn as circles of their radius, start "
                "(circle) and goal (star)";
    std::string s = "set multiplot layout 1,2\nset size ratio -1\nset xrange [-5:5]\nset yrange [-5:5]\n"
                    "set xlabel \"x (m)\"\nset ylabel \"y (m)\"\nset grid\nset key bottom right\n";
    int panel = 0;
    for (const auto* e : {success ? &*success : nullptr, failure ? &*failure : nullptr}) {
      const std::string tag = panel == 0 ? "success" : "failure";
      ++panel;
      if (!e) {
        s += "set title \"no " + tag + " recorded\"\nplot NaN notitle\n";
        continue;
      }
      std::string obstacles = "# x y radius\n";
      const double radius = e->layout.value("obstacle_radius", 0.6);
      for (const auto& o : e->layout.value("obstacles", json::array()))
        obstacles += fmt(o.at(0).get<double>()) + " " + fmt(o.at(1).get<double>()) + " " + fmt(radius) + "\n";
      std::string path = "# x y\n";
      for (const auto& [x, y] : e->xy) path += fmt(x) + " " + fmt(y) + "\n";
      const auto start = e->layout.at("start"), goal = e->layout.at("goal");
      const std::string ends = "# x y\n" + fmt(start.at(0).get<double>()) + " " + fmt(start.at(1).get<double>()) +
                               "\n" + fmt(goal.at(0).get<double>()) + " " + fmt(goal.at(1).get<double>()) + "\n";
      f.data.push_back({"trajectory_" + tag + "_obstacles.dat", obstacles});
      f.data.push_back({"trajectory_" + tag + "_path.dat", path});
      f.data.push_back({"trajectory_" + tag + "_ends.dat", ends});
      const std::string title = display(e->run->algo) + " " + tag + ": " + e->run->id + ", episode " +
                                std::to_string(e->episode);
      s += "set title " + gp_quote(title) + "\nplot " + gp_quote("trajectory_" + tag + "_obstacles.dat") +
           " using 1:2:3 with circles fill transparent solid 0.35 lc rgb \"#7f7f7f\" title \"obstacle\", " +
           gp_quote("trajectory_" + tag + "_path.dat") + " using 1:2 with lines lw 2 lc rgb " +
           gp_quote(tag == "success" ? "#1f77b4" : "#d62728") + " title \"path\", " +
           gp_quote("trajectory_" + tag + "_ends.dat") +
           " every ::0::0 using 1:2 with points pt 7 ps 2 lc rgb \"#2ca02c\" title \"start\", " +
           gp_quote("trajectory_" + tag + "_ends.dat") +
           " every ::1::1 using 1:2 with points pt 3 ps 2.5 lw 2 lc rgb \"#000000\" title \"goal\"\n";
    }
    s += "unset multiplot\n";
    f.script = s;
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
    std::vector<Figure> figs = learning_figures();
    for (auto maybe : {ablation_figure(), trajectory_figure(), robustness_figure(), efficiency_figure(), density_figure()})
      if (maybe) figs.push_back(*maybe);
    fs::create_directories(figures_dir_);
    fs::remove(figures_dir_ / "gnuplot.log");
    json list = json::array();
    bool gnuplot_missing = false;
    for (const auto& f : figs) {
      for (const auto& [file, text] : f.data) write_file_atomic(figures_dir_ / file, text);
      const int width = f.name == "trajectories" || f.name == "sample_efficiency" ? 1200 : 900;
      const int height = f.name == "trajectories" ? 620 : 560;
      write_file_atomic(figures_dir_ / (f.name + ".gp"), terminal(f.name, width, height) + f.script);
      const fs::path png = figures_dir_ / (f.name + ".png");
      bool drawn = false;
      if (options_.draw_figures && !gnuplot_missing) {
        fs::remove(png);
        const bool ok = run_gnuplot(f.name + ".gp");
        drawn = ok && fs::exists(png) && fs::file_size(png) > 0;
        if (!ok && !fs::exists(png) && !gnuplot_available()) gnuplot_missing = true;
      }
      if (drawn) drawn_.push_back(png);
      md_ += "### " + f.caption + "\n\n";
      md_ += drawn ? "![" + f.name + "](figures/" + f.name + ".png)\n\n"
                   : "Not drawn; redraw with `gnuplot " + f.name + ".gp` in figures/.\n\n";
      list.push_back({{"name", f.name}, {"png", "figures/" + f.name + ".png"}, {"script", "figures/" + f.name + ".gp"}});
    }
    if (figs.empty()) md_ += "No figure: no run has the data any figure needs.\n";
    md_ += "Each figure's gnuplot script (.gp) and data (.dat) are in figures/; `gnuplot NAME.gp` run there redraws it.\n";
    if (gnuplot_missing) md_ += "\ngnuplot was not found, so no PNG was drawn.\n";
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
    MarkdownTable t({"Run", "algo", "seed", "episodes", "SR %", "Battery %", "Return"});
    json runs = json::array();
    for (const auto& r : study_.runs) {
      t.row({r.id, r.algo, std::to_string(r.seed), std::to_string(r.eval.episodes), f1(r.eval.success),
             f1(r.eval.battery), f1(r.eval.ret)});
      json conds = json::object();
      for (const auto& [c, s] : r.conditions)
        conds[c] = {{"success", s.success}, {"battery", s.battery}, {"return", s.ret}, {"episodes", s.episodes}};
      runs.push_back({{"id", r.id},
                      {"group", r.group},
                      {"algo", r.algo},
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
  std::string summary_;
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
  const fs::path out = options.out.empty() ? options.root / "report" : options.out;
  fs::create_directories(out);
  Report report(study, options, out / "figures");
  report.build();
  json data = report.data();
  data["paper"] = paper_json();
  ReportOutput result;
  result.markdown = out / "report.md";
  result.json = out / "report.json";
  write_file_atomic(result.markdown, report.markdown());
  write_json_atomic(result.json, data);
  result.figures = report.figures_drawn();
  result.summary = report.summary();
  return result;
}

}  // namespace ag::apps
