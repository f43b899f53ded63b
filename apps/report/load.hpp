#pragma once
// The study as the report reads it: every complete run directory under a
// study's root, recognised by its id (RunId, run_id.hpp, the one parser of
// run directory names), each run's evaluation averaged into one score (the
// unit of replication), and the study's methods: each algorithm once per
// preset it was run at. Also the recorded evaluation episodes of a run, read
// only for the runs whose trajectories the figures draw.
#include "report/curves.hpp"
#include "run_id.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace ag::apps::report {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One run's evaluation averaged over its episodes: the unit of replication.
struct Score {
  int episodes = 0;
  double success = kNaN;  // % of episodes
  double battery = kNaN;  // % of the battery used, mean over all episodes
  double ret = kNaN;      // mean episode return
  double crash = kNaN;          // % of episodes ended by a collision
  double out_of_bounds = kNaN;  // % of episodes ended by leaving the arena
};

struct Run {
  RunId rid;           // group, algorithm, variant, obstacles and seed: the id, parsed
  std::string id;      // rid.str(), the directory relative to the root
  std::string preset;  // config.json's preset of a learned run ("" if it has none; A*+P: "")
  std::string method;  // the method's key (Method::key)
  std::filesystem::path dir;
  Score eval;
  std::map<std::string, Score> conditions;  // eval_<cond>.json
  std::vector<CurvePoint> curve;

  std::string group() const { return std::string(to_string(rid.group)); }
};

// A method of the study: an algorithm at a preset. Its key is the algorithm
// alone unless the study holds that algorithm at several presets
// ("sac-tuned"); its label then names the preset: "SAC (tuned)".
struct Method {
  std::string key, algo, preset, label;
  int rank = 0;  // its place among the study's methods of the same algorithm (0: the first); the figures' colours
};

struct Ignored {
  std::string id, reason;
};

struct Study {
  std::vector<Run> runs;  // sorted by id
  std::vector<Ignored> ignored;
  std::vector<std::string> incomplete;  // a config.json but no COMPLETE
  std::vector<Method> methods;          // every (algo, preset) with a run, in kMethods then preset order
  std::vector<std::string> presets;     // the learned runs' presets, in preset_names() order
  bool preset_in_ids = false;           // some run id names its preset
};

// The algorithms in the report's order.
extern const std::vector<std::string> kMethods;  // sac td3 redq crossq droq ppo dqn astar random
std::string display(const std::string& algo);    // "SAC", "A*+P", ...
bool is_learned(const std::string& algo);

// Throws std::runtime_error when root does not exist, holds no complete run,
// or a complete run's files are malformed (naming the file).
Study load_study(const std::filesystem::path& root);

// A recorded evaluation episode of a run: its arena from eval.json's
// "layouts", how it ended, and its path from trajectories.csv.
struct RecordedEpisode {
  int episode = 0;
  bool success = false;
  std::string ending;                              // success | crash | out of bounds | battery depleted | truncated
  std::vector<std::array<double, 3>> obstacles;    // centres (z 0 when the layout gives none)
  double obstacle_radius = 0.6;
  std::vector<double> start, goal;                 // as the layout gives them
  std::vector<std::array<double, 3>> path;         // x, y, z
};

// The run's recorded episodes that have a path, in eval.json's order; none
// when eval.json lists no layout. Throws std::runtime_error when
// trajectories.csv is missing or malformed (naming it).
// `evaluation` names another evaluation of the run: eval_NAME.json and
// trajectories_NAME.csv (a transfer run's "point_mass").
std::vector<RecordedEpisode> recorded_episodes(const Run& run, const std::string& evaluation = "");

}  // namespace ag::apps::report
