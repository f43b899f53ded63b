#pragma once
// The paper's study as lists of runs (section 2.6 and sections 3.1-3.6).
//
// Every run has an id that is its directory under the study's root (RunId,
// run_id.hpp, builds and parses it):
//   main/<algo>_s<seed>            sac, td3, ppo, dqn trained; astar evaluated (Tables 5-7, 10)
//   ablation/sac_<mode>_s<seed>    SAC under each reward mode (Table 8); "full" is main/sac_s<seed>
//   robustness/sac_<cond>_s<seed>  SAC retrained under a condition (Table 9)
//                                  (the clean-trained main runs also evaluate under every
//                                  condition without retraining: eval_<cond>.json)
//   density/<algo>_o<k>_s<seed>    SAC, DQN and A*+P with k obstacles (Figure 5b); k = 8 is main
//   transfer/<algo>_s<seed>        main's policy (weights_run = main/<algo>_s<seed>), and A*+P,
//                                  evaluated on the quadrotor (docs/quadrotor.md), with the point
//                                  mass as eval_point_mass.json beside: the paper's 4.4 and 4.5
//   transfer/sac_dr_s<seed>        SAC trained with domain randomisation on the point mass
//   transfer/sac_quadrotor_s<seed> SAC trained on the quadrotor itself (with train_on_quadrotor;
//                                  both on the retrain seeds)
//   safety/<algo>-<preset>_s<seed> SAC and PPO at tuned and tuned-lag (the Lagrangian cost
//                                  budget), trained; and A*+P (safety/astar_s<seed>)
//   safety/<algo>-<preset>_shield_s<seed>  the same weights evaluated with the shield
//                                  (env/shield.hpp); safety_variants() lists the variants
//   sample_efficiency/<algo>_s<seed> SAC, REDQ and CrossQ on the 8-obstacle task at the study's
//                                  --steps and --eval-every (docs/experiments: 50,000 and 2,500):
//                                  how few steps each needs (the paper's future work, limitations 1).
//                                  Not part of "all", and without main's runs.
// With several presets (StudyOptions::presets = paper, tuned) every learned
// run is planned once per preset and its id carries the preset after the
// algorithm: main/sac-tuned_s42, ablation/sac-paper_no_energy_s42,
// density/dqn-tuned_o4_s42. A*+P has no preset: main/astar_s42 once.
// Runs shared by two experiments (main/sac_s42 is also ablation's "full")
// appear once.
#include "run.hpp"
#include "run_id.hpp"

#include <string>
#include <vector>

namespace ag::apps {

struct StudyOptions {
  std::vector<std::uint64_t> seeds = {42, 123, 456, 789, 1011};
  int ablation_seeds = 0;     // the first this many seeds; 0: every seed (the paper: its 5)
  int robustness_seeds = 3;   // the first this many seeds (paper: 3)
  int density_seeds = 3;      // (paper: 3)
  long steps = 200'000;
  // The learned agents' presets; one: today's ids, several: ids with the preset.
  std::vector<std::string> presets = {"paper"};
  bool preset_in_ids = false;  // ids carry the preset even with one (the report's plan of a partial study)
  long eval_every = 10'000;
  int curve_episodes = 10;
  int eval_episodes = 40;
  std::vector<std::string> algos = {"sac", "td3", "ppo", "dqn"};  // main's learned agents
  // transfer: the seeds SAC is retrained on (with domain randomisation, and
  // on the quadrotor); empty: the first min(5, seeds) seeds.
  std::vector<std::uint64_t> retrain_seeds;
  // transfer: also train SAC on the quadrotor itself on those seeds (what
  // retraining recovers, when the point mass's policies fail on it).
  bool train_on_quadrotor = false;
  // Hyperparameter overrides "algo.key=value" (e.g. "sac.auto_alpha=true"),
  // applied on top of the preset to every run of that algorithm.
  std::vector<std::string> overrides;
  void validate() const;
};

struct PlannedRun {
  RunId run;
  std::string id;  // run.str(): the relative run directory
  RunSpec spec;
};

// main ablation robustness efficiency density transfer safety sample_efficiency all
const std::vector<std::string>& experiment_names();
// The learned agents of the sample_efficiency group: sac, redq, crossq.
const std::vector<std::string>& sample_efficiency_algos();

// The transfer group's variants besides the plain evaluation: dr, quadrotor.
const std::vector<std::string>& transfer_variants();
// What the transfer group's runs are evaluated on, and what is beside it in
// eval_point_mass.json.
// (kTransferPointMassEval, run.hpp, names the latter).
env::EnvConfig transfer_eval_env();

// The safety group's variants of each (algorithm, preset, seed): the trained
// run itself (name ""), and runs that are its weights evaluated otherwise.
// A variant is a name in the run id, whether it trains (else: whose weights
// it evaluates), whether its evaluations (and training) pass the shield,
// and what it changes in the environment; an environment option (another
// sensor) is one more pair of entries here: {"opt", trains, env}, {"opt_shield",
// weights of "opt", shield}.
struct SafetyVariant {
  std::string name;          // "" | "shield" | ...
  std::string weights_of;    // "": trains; else the variant whose weights it evaluates ("" included)
  bool evaluates_weights = false;
  bool shield = false;
  void (*env)(env::EnvConfig&) = nullptr;  // null: the paper's environment
};
const std::vector<SafetyVariant>& safety_variants();
// The safety group's learned agents and presets (it ignores StudyOptions'
// algos and presets): sac, ppo at tuned and tuned-lag.
const std::vector<std::string>& safety_algos();
const std::vector<std::string>& safety_presets();

// The robustness conditions of Table 9: name, sensor-noise sigma, wind sigma.
struct Condition {
  std::string name;
  double noise, wind;
};
const std::vector<Condition>& robustness_conditions();
const std::vector<int>& density_levels();
// The reward modes of the ablation besides "full" (Table 8).
const std::vector<std::string>& ablation_modes();  // no_energy no_bat_scale standard

// Throws std::invalid_argument for an unknown name (naming the allowed ones).
std::vector<PlannedRun> plan_experiment(const std::string& name, const StudyOptions& options);

}  // namespace ag::apps
