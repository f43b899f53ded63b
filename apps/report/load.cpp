#include "report/load.hpp"

#include "algorithms.hpp"
#include "experiments.hpp"
#include "run_files.hpp"

#include <aerograd/stats/descriptive.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <set>
#include <stdexcept>

namespace ag::apps::report {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Score read_score(const fs::path& file) {
  const json j = read_json(file);
  if (!j.contains("episodes") || !j.at("episodes").is_array() || j.at("episodes").empty())
    throw std::runtime_error(file.string() + ": needs a non-empty 'episodes' array");
  std::vector<double> success, battery, ret, crash, out_of_bounds;
  std::size_t i = 0;
  for (const auto& e : j.at("episodes")) {
    auto bad = [&](const char* key, const char* want) {
      return std::runtime_error(file.string() + ": episodes[" + std::to_string(i) + "]." + key + " must be " + want);
    };
    if (!e.is_object() || !e.contains("success") || !e.at("success").is_boolean()) throw bad("success", "a boolean");
    if (!e.contains("battery_used") || !e.at("battery_used").is_number()) throw bad("battery_used", "a number");
    if (!e.contains("return") || !e.at("return").is_number()) throw bad("return", "a number");
    for (const char* key : {"crash", "out_of_bounds"})
      if (!e.contains(key) || !e.at(key).is_boolean()) throw bad(key, "a boolean");
    success.push_back(e.at("success").get<bool>() ? 100.0 : 0.0);
    battery.push_back(e.at("battery_used").get<double>());
    ret.push_back(e.at("return").get<double>());
    crash.push_back(e.at("crash").get<bool>() ? 100.0 : 0.0);
    out_of_bounds.push_back(e.at("out_of_bounds").get<bool>() ? 100.0 : 0.0);
    ++i;
  }
  Score s;
  s.episodes = static_cast<int>(success.size());
  try {
    s.success = stats::mean(success);
    s.battery = stats::mean(battery);
    s.ret = stats::mean(ret);
    s.crash = stats::mean(crash);
    s.out_of_bounds = stats::mean(out_of_bounds);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  return s;
}

}  // namespace

bool is_learned(const std::string& algo) { return algo != "astar" && algo != "random"; }

namespace {

// Parses the run's id (RunId) and checks it against config.json. Returns
// false (with a reason) for a directory that is not one of the study's runs.
bool classify(Run& run, const std::string& id, std::string& reason) {
  const auto rid = RunId::parse(id, &reason);
  if (!rid) return false;
  run.rid = *rid;
  run.id = rid->str();
  const json config = read_json(run.dir / "config.json");
  const std::string algo = config.value("algo", std::string());
  if (algo != run.rid.algo) {
    reason = "config.json says algo '" + algo + "', the id says '" + run.rid.algo + "'";
    return false;
  }
  if (!config.contains("seed") || !config.at("seed").is_number_unsigned() ||
      config.at("seed").get<std::uint64_t>() != run.rid.seed) {
    reason = "config.json's seed " + (config.contains("seed") ? config.at("seed").dump() : std::string("(none)")) +
             " differs from the id's " + std::to_string(run.rid.seed);
    return false;
  }
  const std::string preset = config.contains("preset") && config.at("preset").is_string()
                                 ? config.at("preset").get<std::string>()
                                 : std::string();
  run.preset = is_learned(run.rid.algo) && preset != "none" ? preset : "";
  if (!rid->preset.empty()) {
    if (run.preset.empty()) run.preset = rid->preset;
    if (run.preset != rid->preset) {
      reason = "config.json says preset '" + run.preset + "', the id says '" + rid->preset + "'";
      return false;
    }
  }
  return true;
}

}  // namespace

const std::vector<std::string> kMethods = {"sac", "td3", "redq", "crossq", "droq", "ppo", "dqn", "astar", "random"};

std::string display(const std::string& algo) {
  static const std::map<std::string, std::string> names = {{"sac", "SAC"},     {"td3", "TD3"},     {"ppo", "PPO"},
                                                           {"dqn", "DQN"},     {"astar", "A*+P"}, {"random", "Random"},
                                                           {"redq", "REDQ"},   {"crossq", "CrossQ"}, {"droq", "DroQ"}};
  const auto it = names.find(algo);
  return it == names.end() ? algo : it->second;
}

namespace {

// The study's methods: each algorithm once per preset it was run at.
void find_methods(Study& study) {
  std::map<std::string, std::set<std::string>> presets_of;
  std::set<std::string> presets;
  for (const auto& r : study.runs) {
    presets_of[r.rid.algo].insert(r.preset);
    if (!r.preset.empty()) presets.insert(r.preset);
    if (!r.rid.preset.empty()) study.preset_in_ids = true;
  }
  std::vector<std::string> order = preset_names();
  for (const auto& p : presets)
    if (std::find(order.begin(), order.end(), p) == order.end()) order.push_back(p);
  order.insert(order.begin(), "");
  for (const auto& p : order)
    if (presets.count(p)) study.presets.push_back(p);
  for (const auto& algo : kMethods) {
    const auto it = presets_of.find(algo);
    if (it == presets_of.end()) continue;
    const bool several = it->second.size() > 1;
    int rank = 0;
    for (const auto& p : order)
      if (it->second.count(p)) {
        Method m;
        m.algo = algo;
        m.preset = p;
        m.rank = rank++;
        m.key = several ? algo + "-" + (p.empty() ? std::string("none") : p) : algo;
        m.label = display(algo) + (several ? " (" + (p.empty() ? std::string("no preset") : p) + ")" : "");
        study.methods.push_back(m);
      }
  }
  for (auto& r : study.runs)
    for (const auto& m : study.methods)
      if (m.algo == r.rid.algo && m.preset == r.preset) r.method = m.key;
}

// A run is complete only for the configuration it was made with: a COMPLETE
// marker with a hash must vouch for the config.json beside it (a marker
// without one predates the hash: accepted, unchecked), and the study's plan
// file of the run (ROOT/plan/<id, '/' as '.'>.json), if there is one, must ask
// for that configuration. Returns why not, or "".
std::string stale_reason(const fs::path& root, const Run& run) {
  const json config = read_json(run.dir / "config.json");
  std::optional<json> here;
  try {
    here = normalised_config(config);
  } catch (const std::exception&) {
  }
  std::optional<std::string> hash;
  try {
    hash = completion_hash(run.dir);
  } catch (const std::exception& e) {
    return std::string("its COMPLETE marker cannot be read: ") + e.what();
  }
  if (hash) {
    if (!here) return "config.json is not a valid run configuration, so its COMPLETE marker cannot vouch for it";
    if (*hash != config_hash(config))
      return "config.json is not the configuration its COMPLETE marker was written for (edited after the run?)";
  }
  const std::string plan_file = run.rid.plan_file();
  const fs::path plan = root / plan_file;
  if (here && fs::is_regular_file(plan)) {
    try {
      const json asked = normalised_config(read_json(plan));
      if (asked != *here)
        return "the study's plan (" + plan_file + ") asks for another configuration: " +
               describe_difference(*here, asked);
    } catch (const std::exception& e) {
      return "the study's plan (" + plan_file + ") is not a valid run spec: " + e.what();
    }
  }
  return "";
}

}  // namespace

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
    const std::string id = dir.lexically_relative(root).generic_string();
    std::string reason;
    if (!classify(run, id, reason)) {
      study.ignored.push_back({id, reason});
      continue;
    }
    if (const std::string stale = stale_reason(root, run); !stale.empty()) {
      study.ignored.push_back({run.id, stale});
      continue;
    }
    run.eval = read_score(dir / "eval.json");
    for (const auto& c : robustness_conditions()) {
      const fs::path f = dir / ("eval_" + c.name + ".json");
      if (fs::exists(f)) run.conditions[c.name] = read_score(f);
    }
    // A transfer run's evaluations beside the quadrotor's eval.json.
    if (run.rid.group == RunGroup::transfer)
      for (const char* c : {kTransferPointMassEval, kTransferVelocityOnlyEval}) {
        const fs::path f = dir / ("eval_" + std::string(c) + ".json");
        if (fs::exists(f)) run.conditions[c] = read_score(f);
      }
    if (fs::exists(dir / "curve.csv")) run.curve = read_curve_csv(dir / "curve.csv");
    study.runs.push_back(std::move(run));
  }
  std::sort(study.runs.begin(), study.runs.end(), [](const Run& a, const Run& b) { return a.id < b.id; });
  std::sort(study.ignored.begin(), study.ignored.end(), [](const Ignored& a, const Ignored& b) { return a.id < b.id; });
  find_methods(study);
  return study;
}

namespace {

std::string ending_of(const json& outcome) {
  auto flag = [&](const char* k) { return outcome.is_object() && outcome.value(k, false); };
  if (flag("success")) return "success";
  if (flag("crash")) return "crash";
  if (flag("out_of_bounds")) return "out of bounds";
  if (flag("depleted")) return "battery depleted";
  if (flag("truncated")) return "truncated (step limit)";
  return "failure";
}

std::vector<double> numbers(const json& v) {
  std::vector<double> out;
  for (const auto& x : v) out.push_back(x.get<double>());
  return out;
}

}  // namespace

std::vector<RecordedEpisode> recorded_episodes(const Run& run, const std::string& evaluation) {
  std::vector<RecordedEpisode> out;
  const std::string suffix = evaluation.empty() ? "" : "_" + evaluation;
  const fs::path eval_file = run.dir / ("eval" + suffix + ".json");
  const json eval = read_json(eval_file);
  if (!eval.contains("layouts") || !eval.at("layouts").is_array() || eval.at("layouts").empty()) return out;
  const fs::path traj_file = run.dir / ("trajectories" + suffix + ".csv");
  std::map<int, std::vector<std::array<double, 3>>> paths;
  if (!fs::exists(traj_file))
    throw std::runtime_error(traj_file.string() + ": cannot open (eval.json lists recorded layouts)");
  io::LineReader in(traj_file, kMaxCsvLineBytes, kMaxCsvFileBytes);
  std::string line;
  in.next(line);  // header episode,step,x,y,z
  long line_no = 1;
  while (in.next(line)) {
    line_no = in.line_number();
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
    RecordedEpisode e;
    e.episode = l.value("episode", -1);
    e.success = l.value("success", false);
    const bool has_outcome = e.episode >= 0 && static_cast<std::size_t>(e.episode) < episodes.size();
    e.ending = has_outcome ? ending_of(episodes.at(static_cast<std::size_t>(e.episode)))
                           : (e.success ? "success" : "failure");
    e.path = paths[e.episode];
    if (e.path.empty()) continue;
    try {
      e.obstacle_radius = l.value("obstacle_radius", 0.6);
      for (const auto& o : l.value("obstacles", json::array()))
        e.obstacles.push_back({o.at(0).get<double>(), o.at(1).get<double>(), o.size() > 2 ? o.at(2).get<double>() : 0.0});
      e.start = numbers(l.at("start"));
      e.goal = numbers(l.at("goal"));
    } catch (const json::exception& x) {
      throw std::runtime_error(eval_file.string() + ": layout of episode " + std::to_string(e.episode) + ": " +
                               x.what());
    }
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace ag::apps::report
