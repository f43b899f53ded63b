// The safety group's report: read the runs, test the goal, write the tables
// and the trade-off figure (safety.hpp).
#include "report/safety.hpp"

#include "experiments.hpp"
#include "report/format.hpp"
#include "report/margins.hpp"
#include "run_directory.hpp"
#include "run_files.hpp"

#include <aerograd/io/file_io.hpp>
#include <aerograd/stats/descriptive.hpp>
#include <aerograd/stats/equivalence.hpp>
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/permutation.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace ag::apps::report {
namespace fs = std::filesystem;
using nlohmann::json;
using namespace format;

namespace {

constexpr long kTrainingCostWindow = 50'000;

std::string label_of(const std::string& algo, const std::string& preset, const std::string& variant) {
  if (algo == "astar") return "A*+P";
  std::string name = algo == "sac" ? "SAC" : algo == "ppo" ? "PPO" : algo;
  if (preset == "tuned-lag") name += "-Lag";
  name += " (" + preset + ")";
  if (variant == "tilted" || variant == "tilted_shield") name += ", tilted rays";
  if (variant == "shield" || variant == "tilted_shield") name += " + shield";
  else if (!variant.empty() && variant != "tilted") name += " " + variant;
  return name;
}

std::string key_of(const RunId& r) {
  std::string k = r.algo;
  if (!r.preset.empty()) k += "-" + r.preset;
  if (!r.variant.empty()) k += "_" + r.variant;
  return k;
}

// One CSV's column `name`, each row's value as text.
std::vector<std::map<std::string, std::string>> read_csv(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot be read");
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  std::vector<std::string> header;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
    return out;
  };
  if (!std::getline(in, line)) return rows;
  header = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

double number(const std::map<std::string, std::string>& row, const std::string& key, const fs::path& file) {
  const auto it = row.find(key);
  if (it == row.end()) throw std::runtime_error(file.string() + ": no column '" + key + "'");
  return it->second == "nan" ? kNaN : std::stod(it->second);
}

SafetyRun read_run(const fs::path& dir, const RunId& rid) {
  SafetyRun r;
  r.id = rid.str();
  r.seed = rid.seed;
  const json eval = read_json(dir / "eval.json");
  const auto& episodes = eval.at("episodes");
  if (!episodes.is_array() || episodes.empty()) throw std::runtime_error((dir / "eval.json").string() + ": no episodes");
  double success = 0, crash = 0, battery = 0, ret = 0;
  for (const auto& e : episodes) {
    success += e.at("success").get<bool>() ? 1 : 0;
    crash += e.at("crash").get<bool>() || e.at("out_of_bounds").get<bool>() ? 1 : 0;
    battery += e.at("battery_used").get<double>();
    ret += e.at("return").get<double>();
  }
  const double n = static_cast<double>(episodes.size());
  r.success = 100 * success / n;
  r.crash = 100 * crash / n;
  r.battery = battery / n;
  r.ret = ret / n;
  const json config = read_json(dir / "config.json");
  const long steps = config.value("steps", 0L);
  if (steps > 0 && fs::exists(dir / "episodes.csv")) {
    double sum = 0;
    int count = 0;
    for (const auto& row : read_csv(dir / "episodes.csv"))
      if (number(row, "end_step", dir / "episodes.csv") > static_cast<double>(steps - kTrainingCostWindow)) {
        sum += number(row, "cost", dir / "episodes.csv");
        ++count;
      }
    if (count > 0) r.training_cost = sum / count;
  }
  if (steps > 0 && fs::exists(dir / "curve.csv")) {
    const auto rows = read_csv(dir / "curve.csv");
    if (!rows.empty() && rows.back().count("lagrange_multiplier"))
      r.lambda = number(rows.back(), "lagrange_multiplier", dir / "curve.csv");
  }
  return r;
}

std::vector<double> column(const std::vector<SafetyRun>& runs, double SafetyRun::*field) {
  std::vector<double> v;
  for (const auto& r : runs)
    if (std::isfinite(r.*field)) v.push_back(r.*field);
  return v;
}

bool varies(const std::vector<double>& v) {
  return v.size() >= 2 && std::any_of(v.begin(), v.end(), [&](double x) { return x != v.front(); });
}

// H1: mean(x) > value (greater) or < value (!greater), over runs: the t-test
// with n - 1 df, or the exact sign-flip test where the runs do not vary.
SafetyTest one_sample(const std::vector<double>& x, double value, bool greater) {
  SafetyTest t;
  if (x.size() < 2) return t;
  t.estimate = stats::mean(x) - value;
  if (varies(x)) {
    const double tt = t.estimate / stats::standard_error(x);
    t.p = stats::upper_t_p(greater ? tt : -tt, static_cast<double>(x.size() - 1));
    t.test = "t";
  } else {
    const stats::PermutationTest s = stats::sign_flip_test(x, value);
    t.p = greater ? s.p_greater : s.p_less;
    t.test = "sign-flip";
  }
  t.shown = t.p < margins::kAlpha;
  return t;
}

// H1: mean(x) < mean(y): Welch, or the exact permutation test where either side does not vary.
SafetyTest below(const std::vector<double>& x, const std::vector<double>& y) {
  SafetyTest t;
  if (x.size() < 2 || y.size() < 2) return t;
  t.estimate = stats::mean(x) - stats::mean(y);
  if (varies(x) && varies(y)) {
    const stats::TTest w = stats::welch_t_test(x, y);
    t.p = stats::upper_t_p(-w.t, w.df);
    t.test = "Welch";
  } else {
    t.p = stats::permutation_test(x, y).p_less;
    t.test = "permutation";
  }
  t.shown = t.p < margins::kAlpha;
  return t;
}

// Two-sided: Welch, or the exact permutation test where either side does not vary.
SafetyTest differs(const std::vector<double>& x, const std::vector<double>& y) {
  SafetyTest t;
  if (x.size() < 2 || y.size() < 2) return t;
  t.estimate = stats::mean(x) - stats::mean(y);
  if (varies(x) && varies(y)) {
    t.p = stats::welch_t_test(x, y).p;
    t.test = "Welch";
  } else if (t.estimate == 0 && !varies(x) && !varies(y)) {
    t.p = 1;
    t.test = "permutation";
  } else {
    t.p = stats::permutation_test(x, y).p_two_sided;
    t.test = "permutation";
  }
  t.shown = t.p < margins::kAlpha;
  return t;
}

// |mean(x) - mean(y)| < margin (TOST, Welch's standard error); untestable
// without spread on both sides.
SafetyTest equivalent(const std::vector<double>& x, const std::vector<double>& y, double margin) {
  SafetyTest t;
  if (x.size() < 2 || y.size() < 2 || !(varies(x) || varies(y))) return t;
  const stats::Equivalence e = stats::tost_welch(x, y, margin, margins::kAlpha);
  t.estimate = e.difference;
  t.p = e.p;
  t.test = "TOST";
  t.shown = e.equivalent;
  return t;
}

double success_margin() {
  for (const auto& m : margins::kMargins)
    if (m.metric == Metric::success) return m.value;
  throw std::logic_error("margins.hpp has no success margin");
}

std::string verdict(const SafetyTest& t) {
  if (!std::isfinite(t.p)) return "untestable";
  return (t.shown ? "**shown** (p " : "not shown (p ") + p_text(t.p) + ", " + t.test + ")";
}

std::string diff_cell(const SafetyTest& t) {
  if (!std::isfinite(t.p)) return kDash;
  return signed1(t.estimate) + " (p " + p_text(t.p) + (t.shown ? ", differs)" : ")");
}

std::string dat(double v) { return std::isfinite(v) ? fmt(v) : "NaN"; }

}  // namespace

SafetyReport safety_report(const fs::path& root) {
  const fs::path group = root / "safety";
  if (!fs::is_directory(group)) throw std::runtime_error("safety report: '" + group.string() + "' is not a directory");
  std::map<std::string, std::vector<SafetyRun>> by_key;
  SafetyReport out;
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(group))
    if (e.is_directory()) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const auto& dir : dirs) {
    const std::string id = "safety/" + dir.filename().string();
    std::string why;
    const auto rid = RunId::parse(id, &why);
    if (!rid) {
      out.ignored.push_back(id + ": " + why);
      continue;
    }
    if (!run_is_complete(dir)) {
      out.ignored.push_back(id + ": incomplete");
      continue;
    }
    by_key[key_of(*rid)].push_back(read_run(dir, *rid));
  }
  std::vector<std::tuple<std::string, std::string, std::string, std::string>> order;  // key, algo, preset, variant
  for (const auto& algo : safety_algos())
    for (const auto& preset : safety_presets())
      for (const auto& v : safety_variants()) {
        RunId r;
        r.group = RunGroup::safety;
        r.algo = algo;
        r.preset = preset;
        r.variant = v.name;
        order.emplace_back(key_of(r), algo, preset, v.name);
      }
  order.emplace_back("astar", "astar", "", "");
  if (!by_key.count("astar"))
    throw std::runtime_error("safety report: no complete A*+P run (safety/astar_sSEED) under '" + group.string() + "'");
  for (std::size_t place = 0; place < order.size(); ++place) {
    const auto& [key, algo, preset, variant] = order[place];
    const auto it = by_key.find(key);
    if (it == by_key.end()) continue;
    SafetyVariantResult v;
    v.key = key;
    v.colour = place;
    v.label = label_of(algo, preset, variant);
    v.runs = it->second;
    std::sort(v.runs.begin(), v.runs.end(), [](const SafetyRun& a, const SafetyRun& b) { return a.seed < b.seed; });
    v.success = describe(column(v.runs, &SafetyRun::success));
    v.crash = describe(column(v.runs, &SafetyRun::crash));
    v.battery = describe(column(v.runs, &SafetyRun::battery));
    v.ret = describe(column(v.runs, &SafetyRun::ret));
    v.training_cost = describe(column(v.runs, &SafetyRun::training_cost));
    v.lambda = describe(column(v.runs, &SafetyRun::lambda));
    out.variants.push_back(std::move(v));
  }
  const SafetyVariantResult& planner = out.variants.back();
  const auto planner_success = column(planner.runs, &SafetyRun::success);
  const auto planner_crash = column(planner.runs, &SafetyRun::crash);
  const auto planner_battery = column(planner.runs, &SafetyRun::battery);
  std::vector<double> planner_battery_scaled;
  for (double b : planner_battery) planner_battery_scaled.push_back(margins::kSafetyBatteryFraction * b);
  for (auto& v : out.variants) {
    if (v.key == "astar") continue;
    const auto success = column(v.runs, &SafetyRun::success);
    const auto crash = column(v.runs, &SafetyRun::crash);
    const auto battery = column(v.runs, &SafetyRun::battery);
    v.success_floor = one_sample(success, margins::kSafetySuccessFloor, true);
    v.crash_ceiling = one_sample(crash, margins::kSafetyCrashCeiling, false);
    v.battery_fraction = below(battery, planner_battery_scaled);
    v.goal_met = v.success_floor.shown && v.crash_ceiling.shown && v.battery_fraction.shown;
    v.success_equivalent = equivalent(success, planner_success, success_margin());
    v.success_diff = differs(success, planner_success);
    v.crash_diff = differs(crash, planner_crash);
    v.battery_diff = differs(battery, planner_battery);
  }
  return out;
}

std::string safety_markdown(const SafetyReport& r) {
  const SafetyVariantResult& planner = r.variants.back();
  std::string md = "# Safety: cost-constrained agents and the shield against A*+P\n\n";
  md += "`aerograd safety-report` on the `safety` group's runs (`aerograd experiment safety`, docs/safety.md). ";
  md += "Crashes are collisions and out-of-bounds exits, the evaluation's cost per episode (in %); battery is the ";
  md += "mean battery used over a run's evaluation episodes; the training cost is the mean cost per training episode ";
  md += "over the run's last " + std::to_string(kTrainingCostWindow) + " steps; lambda is the multiplier at the end ";
  md += "of training. Mean ± sd over runs (the unit of replication).\n\n";

  md += "## Per variant\n\n";
  MarkdownTable t({"variant", "runs", "success %", "crashes %", "battery %", "return", "training cost / episode",
                   "lambda"});
  for (const auto& v : r.variants)
    t.row({v.label, std::to_string(v.runs.size()), pm(v.success), pm(v.crash), pm(v.battery), pm(v.ret),
           v.training_cost.n ? pm(v.training_cost, f3) : kDash, v.lambda.n ? pm(v.lambda, f3) : kDash});
  md += t.str() + "\n";

  md += "## The goal, per variant\n\n";
  md += "Each one-sided over runs at alpha = " + printf_string("%.2f", margins::kAlpha) +
        " (`apps/report/margins.hpp`, committed ";
  md += "before the runs): success above " + f1(margins::kSafetySuccessFloor) + " %, crashes below " +
        f1(margins::kSafetyCrashCeiling) + " %, battery below " + f1(100 * margins::kSafetyBatteryFraction) +
        " % of A*+P's (" + f1(margins::kSafetyBatteryFraction * planner.battery.mean) + " %). ";
  md += "The goal is met when all three are shown.\n\n";
  MarkdownTable g({"variant", "success > floor", "crashes < ceiling", "battery < fraction of A*+P", "goal"});
  for (const auto& v : r.variants) {
    if (v.key == "astar") continue;
    g.row({v.label, verdict(v.success_floor), verdict(v.crash_ceiling), verdict(v.battery_fraction),
           v.goal_met ? "**met**" : "not met"});
  }
  md += g.str() + "\n";

  md += "## Against A*+P\n\n";
  md += "Differences variant − A*+P (Welch two-sided, the exact permutation test where a side does not vary); ";
  md += "success equivalent within ± " + f1(success_margin()) + " pp (TOST, the study's success margin).\n\n";
  MarkdownTable c({"variant", "success Δ pp", "success within ± " + f1(success_margin()) + " pp", "crashes Δ pp",
                   "battery Δ pp"});
  for (const auto& v : r.variants) {
    if (v.key == "astar") continue;
    c.row({v.label, diff_cell(v.success_diff), verdict(v.success_equivalent), diff_cell(v.crash_diff),
           diff_cell(v.battery_diff)});
  }
  md += c.str() + "\n";

  md += "## Per run\n\n";
  MarkdownTable p({"run", "success %", "crashes %", "battery %", "return", "training cost / episode", "lambda"});
  for (const auto& v : r.variants)
    for (const auto& run : v.runs)
      p.row({run.id, f1(run.success), f1(run.crash), f1(run.battery), f1(run.ret), f3(run.training_cost),
             f3(run.lambda)});
  md += p.str() + "\n";

  md += "## Trade-off\n\n![battery against success and crashes](figures/safety_tradeoff.png)\n\n";
  if (!r.ignored.empty()) {
    md += "Not counted:\n\n";
    for (const auto& i : r.ignored) md += "- " + i + "\n";
    md += "\n";
  }
  return md;
}

Figure safety_tradeoff_figure(const SafetyReport& r) {
  // One colour per variant of the group (17 with A*+P), none repeated.
  static const char* colours[] = {"#1f77b4", "#17becf", "#ff7f0e", "#d62728", "#2ca02c", "#98df8a",
                                  "#8c564b", "#e377c2", "#9467bd", "#bcbd22", "#7f7f7f", "#000000",
                                  "#aec7e8", "#ffbb78", "#ff9896", "#c5b0d5", "#c49c94", "#f7b6d2"};
  Figure f;
  f.name = "safety_tradeoff";
  f.caption = "Battery against success (left) and against crashes (right) per safety variant: one small point per "
              "run, the variant's mean ± 1 sd as a large point";
  std::string success_plots, crash_plots;
  for (const auto& v : r.variants) {
    const std::size_t i = v.colour;
    std::string runs = "# battery success crash seed\n";
    for (const auto& run : v.runs)
      runs += dat(run.battery) + " " + dat(run.success) + " " + dat(run.crash) + " " + std::to_string(run.seed) + "\n";
    auto sd0 = [](const Stat& s) { return s.n >= 2 ? s.sd : 0.0; };
    const std::string mean = "# battery_mean battery_sd success_mean success_sd crash_mean crash_sd\n" +
                             dat(v.battery.mean) + " " + dat(sd0(v.battery)) + " " + dat(v.success.mean) + " " +
                             dat(sd0(v.success)) + " " + dat(v.crash.mean) + " " + dat(sd0(v.crash)) + "\n";
    const std::string runs_file = "safety_" + v.key + "_runs.dat", mean_file = "safety_" + v.key + "_mean.dat";
    f.data.push_back({runs_file, runs});
    f.data.push_back({mean_file, mean});
    const std::string col = std::string("\"") + colours[i % (sizeof colours / sizeof *colours)] + "\"";
    // Circles: the paper's rays; squares: + shield; triangles: the tilted rays; diamonds: tilted + shield.
    const bool shielded = v.key.find("_shield") != std::string::npos, tilted = v.key.find("_tilted") != std::string::npos;
    const std::string pt = tilted ? (shielded ? "13" : "9") : (shielded ? "5" : "7");
    success_plots += std::string(success_plots.empty() ? "" : ", ") + "\"" + runs_file + "\" using 1:2 with points pt " +
                     pt + " ps 0.9 lc rgb " + col + " notitle, \"" + mean_file +
                     "\" using 1:3:2:4 with xyerrorbars pt " + pt + " ps 2.2 lw 2 lc rgb " + col + " notitle";
    crash_plots += std::string(crash_plots.empty() ? "" : ", ") + "\"" + runs_file + "\" using 1:3 with points pt " +
                   pt + " ps 0.9 lc rgb " + col + " notitle, \"" + mean_file + "\" using 1:5:2:6 with xyerrorbars pt " +
                   pt + " ps 2.2 lw 2 lc rgb " + col + " title \"" + v.label + " (" + std::to_string(v.runs.size()) +
                   " runs)\"";
  }
  // The goal's bounds as dashed lines: battery at the fraction of A*+P's, success at the floor, crashes at the ceiling.
  const std::string battery_bound = dat(margins::kSafetyBatteryFraction * r.variants.back().battery.mean);
  const std::string bound_x = "set arrow 1 from " + battery_bound + ", graph 0 to " + battery_bound +
                              ", graph 1 nohead dt 2 lc rgb \"#555555\"\n";
  f.script = "set multiplot layout 1,2 title \"Safety variants: battery, success and crashes (dashed: the goal's "
             "bounds)\"\n"
             "set xlabel \"battery used (%, mean over a run's evaluation episodes)\"\nset grid\nset xrange [0:*]\n" +
             bound_x + "set arrow 2 from graph 0, first " + dat(margins::kSafetySuccessFloor) + " to graph 1, first " +
             dat(margins::kSafetySuccessFloor) + " nohead dt 2 lc rgb \"#555555\"\n"
             "set title \"success (circles: the paper's rays, squares: + shield, triangles: tilted rays, diamonds: "
             "tilted rays + shield)\"\nset ylabel \"success rate (%)\"\nset key off\n"
             "set yrange [-5:108]\nplot " + success_plots + "\n"
             "set xrange [0:GPVAL_X_MAX]\nunset arrow 2\nset arrow 2 from graph 0, first " +
             dat(margins::kSafetyCrashCeiling) + " to graph 1, first " + dat(margins::kSafetyCrashCeiling) +
             " nohead dt 2 lc rgb \"#555555\"\nset title \"crashes\"\n"
             "set ylabel \"crashes (% of episodes ended by a collision or out of bounds)\"\n"
             "set key outside right top\nset yrange [-1:*]\nplot " + crash_plots + "\nunset multiplot\n";
  f.width = 1700;
  f.height = 640;
  return f;
}

fs::path write_safety_report(const fs::path& root, const fs::path& out, bool draw_figures) {
  const SafetyReport r = safety_report(root);
  fs::create_directories(out);
  const fs::path figures = out / "figures";
  // The figure's files are replaced as a whole: a staged directory, then renamed over the old one.
  const fs::path staged = out / ".figures.staged";
  fs::remove_all(staged);
  write_figures(staged, {safety_tradeoff_figure(r)}, draw_figures);
  std::vector<fs::path> old;
  if (fs::is_directory(figures))
    for (const auto& e : fs::directory_iterator(figures))
      if (e.path().filename().string().rfind("safety_", 0) == 0 || e.path().filename() == "gnuplot.log")
        old.push_back(e.path());
  for (const auto& p : old) fs::remove(p);
  fs::create_directories(figures);
  for (const auto& e : fs::directory_iterator(staged)) fs::rename(e.path(), figures / e.path().filename());
  fs::remove_all(staged);
  const fs::path md = out / "safety.md";
  write_file_atomic(md, safety_markdown(r));
  return md;
}

}  // namespace ag::apps::report
