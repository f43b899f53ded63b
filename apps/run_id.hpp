#pragma once
// A run's id: its directory under a study's root. Built (str) and parsed
// (parse) here and nowhere else; the study plan (experiments.hpp), the report
// and the archive all go through it.
//
//   main/<algo>[-<preset>]_s<seed>              sac, td3, ppo, dqn; astar (never a preset)
//   ablation/sac[-<preset>]_<mode>_s<seed>      mode: no_energy | no_bat_scale | standard
//   robustness/sac[-<preset>]_<cond>_s<seed>    cond: a robustness condition (experiments.hpp)
//   density/<algo>[-<preset>]_o<k>_s<seed>      sac, dqn, astar; k: a density level other than 8
//   transfer/<algo>[-<preset>][_<variant>]_s<seed>  evaluated on the quadrotor (experiments.hpp):
//                                               sac, td3, ppo, dqn (main's weights), astar; variant
//                                               dr or quadrotor: SAC retrained (sac only)
//   sample_efficiency/<algo>[-<preset>]_s<seed> sac, redq, crossq at the group's budget
//                                               (experiments.hpp)
//
// The preset is part of the id only in a study of several presets
// (`experiment --preset paper,tuned`): main/sac-tuned_s42. A study of one
// preset has today's ids (main/sac_s42) and its preset is in config.json.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ag::apps {

enum class RunGroup { main, ablation, robustness, density, transfer, safety, sample_efficiency };
std::string_view to_string(RunGroup group);

struct RunId {
  RunGroup group = RunGroup::main;
  std::string algo;     // sac | td3 | ppo | dqn | astar | random
  std::string preset;   // empty: the id names none
  std::string variant;  // ablation: the reward mode; robustness: the condition; transfer: empty, dr or quadrotor
  int obstacles = 8;    // density: k; 8 for the other groups
  std::uint64_t seed = 0;

  // The directory name, e.g. "ablation/sac-tuned_no_energy_s42". Throws
  // std::invalid_argument for a combination parse() would refuse.
  std::string str() const;
  // The directory name inside its group, e.g. "sac-tuned_no_energy_s42":
  // str() is the group, a '/', and this. Throws like str().
  std::string name() const;
  // The file of the study's plan that asks for this run, relative to the
  // study root: plan/<group>.<name>.json (e.g. plan/main.sac_s42.json).
  // `experiment` writes it and the report checks a run against it.
  std::string plan_file() const;
  // nullopt for a path that is not a run id; *reason (when given) then says
  // what is expected.
  static std::optional<RunId> parse(const std::string& id, std::string* reason = nullptr);

  bool operator==(const RunId&) const = default;
};

// What parse() accepts, for messages.
const char* run_id_forms();

}  // namespace ag::apps
