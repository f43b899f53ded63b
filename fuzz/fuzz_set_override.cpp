// libFuzzer target: the command line's --set parser, as `train` and
// `experiment` use it (apps/algorithms.hpp apply_overrides and
// split_study_override; apps/experiments.hpp plan_experiment).
//
// The first byte chooses:
//   bit 0: train (each line one `--set key=value` of one algorithm) or
//          experiment (each line one `--set algo.key=value` of a study);
//   then the algorithm (train: sac, td3, ppo, dqn, astar, random; experiment:
//   which of the four the study's --algos lists, as a bit mask) and the preset.
// The rest: one --set argument a line.
//
// What an accepted --set list promises:
//   - it gave each key once, and only keys the algorithm has: the
//     configuration has exactly the preset's keys, and astar and random took none;
//   - what it produced validates or is refused, and serialises;
//   - in a study, every override reached a run of its algorithm.
#include "fuzz_support.hpp"

#include <aerograd/apps/algorithms.hpp>
#include <aerograd/apps/experiments.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace {

using nlohmann::json;

std::set<std::string> keys_of(const json& j) {
  std::set<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.insert(key);
  return keys;
}

// One --set argument a line; a last newline ends the last line (an empty
// line in between is an empty argument, as `--set ''` would be).
std::vector<std::string> lines_of(std::string_view text) {
  std::vector<std::string> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    lines.emplace_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return lines;
}

std::string key_of(const std::string& item) { return item.substr(0, item.find('=')); }

void train_overrides(const std::string& algo, const std::string& preset, const std::vector<std::string>& sets) {
  const bool learned = algo != "astar" && algo != "random";
  const json preset_json = learned ? ag::apps::preset_config(algo, preset) : json::object();
  json config = preset_json;
  if (!ag::fuzz::accepted([&] { ag::apps::apply_overrides(algo, config, sets); })) return;
  ag::fuzz::require(learned || sets.empty(), "astar and random take no --set");
  ag::fuzz::require(keys_of(config) == keys_of(preset_json), "--set adds no key and removes none");
  std::set<std::string> given;
  for (const auto& s : sets) ag::fuzz::require(given.insert(key_of(s)).second, "an accepted --set list gives each key once");
  ag::fuzz::require(ag::fuzz::accepted([&] { (void)config.dump(); }), "an accepted configuration serialises");
  if (learned) ag::fuzz::accepted([&] { ag::apps::validate_algo_config(algo, config); });
}

void study_overrides(unsigned algo_mask, const std::string& preset, const std::vector<std::string>& sets) {
  ag::apps::StudyOptions o;
  o.seeds = {1};
  o.presets = {preset};
  o.overrides = sets;
  o.algos.clear();
  const auto& names = ag::apps::algorithm_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (algo_mask & (1u << i)) o.algos.push_back(names[i]);
  std::vector<ag::apps::PlannedRun> runs;
  if (!ag::fuzz::accepted([&] { runs = ag::apps::plan_experiment("main", o); })) return;
  std::set<std::string> given;
  for (const auto& s : sets) {
    ag::fuzz::require(given.insert(key_of(s)).second, "an accepted study --set list gives each algo.key once");
    const std::string algo = ag::apps::split_study_override(s).first;
    bool reached = false;
    for (const auto& r : runs) reached = reached || r.run.algo == algo;
    ag::fuzz::require(reached, "every accepted study override reaches a run");
  }
  for (const auto& r : runs) {
    if (!r.spec.trains()) continue;
    ag::fuzz::require(keys_of(r.spec.algo_config) == keys_of(ag::apps::preset_config(r.spec.algo, preset)),
                      "a study's --set adds no key to a run's configuration");
    ag::fuzz::require(ag::fuzz::accepted([&] { (void)r.spec.algo_config.dump(); }), "a planned configuration serialises");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned selector = data[0];
  const std::vector<std::string> sets = lines_of(std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  if (sets.size() > 64) return 0;  // a command line of more than 64 --set is not what this explores
  const std::string& preset = ag::apps::preset_names()[(selector >> 7) & 1u];
  if ((selector & 1u) == 0) {
    static const std::vector<std::string> algos = {"sac", "td3", "ppo", "dqn", "astar", "random"};
    train_overrides(algos[((selector >> 1) & 63u) % algos.size()], preset, sets);
  } else {
    study_overrides((selector >> 1) & 15u, preset, sets);
  }
  return 0;
}
