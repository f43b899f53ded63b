// Run ids: built and parsed in one place (RunId), the study plan's ids with
// one preset (today's) and with several (the preset in the id).
#include "algorithms.hpp"
#include "experiments.hpp"
#include "run_id.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

namespace {
using ag::apps::RunGroup;
using ag::apps::RunId;

TEST(RunId, ParsesEveryFormAndWritesItBack) {
  struct Case {
    std::string id;
    RunGroup group;
    std::string algo, preset, variant;
    int obstacles;
    std::uint64_t seed;
  };
  const std::vector<Case> cases = {
      {"main/sac_s42", RunGroup::main, "sac", "", "", 8, 42},
      {"main/astar_s1011", RunGroup::main, "astar", "", "", 8, 1011},
      {"main/sac-tuned_s2001", RunGroup::main, "sac", "tuned", "", 8, 2001},
      {"ablation/sac_no_bat_scale_s123", RunGroup::ablation, "sac", "", "no_bat_scale", 8, 123},
      {"ablation/sac-paper_no_energy_s7", RunGroup::ablation, "sac", "paper", "no_energy", 8, 7},
      {"robustness/sac_noise5_wind03_s456", RunGroup::robustness, "sac", "", "noise5_wind03", 8, 456},
      {"robustness/sac-tuned_wind05_s1", RunGroup::robustness, "sac", "tuned", "wind05", 8, 1},
      {"density/dqn_o16_s42", RunGroup::density, "dqn", "", "", 16, 42},
      {"density/dqn-tuned_o4_s42", RunGroup::density, "dqn", "tuned", "", 4, 42},
      {"density/astar_o12_s0", RunGroup::density, "astar", "", "", 12, 0},
      {"sample_efficiency/redq_s6001", RunGroup::sample_efficiency, "redq", "", "", 8, 6001},
      {"sample_efficiency/crossq-tuned_s6005", RunGroup::sample_efficiency, "crossq", "tuned", "", 8, 6005},
  };
  for (const auto& c : cases) {
    std::string reason;
    const auto r = RunId::parse(c.id, &reason);
    ASSERT_TRUE(r.has_value()) << c.id << ": " << reason;
    EXPECT_EQ(r->group, c.group) << c.id;
    EXPECT_EQ(r->algo, c.algo) << c.id;
    EXPECT_EQ(r->preset, c.preset) << c.id;
    EXPECT_EQ(r->variant, c.variant) << c.id;
    EXPECT_EQ(r->obstacles, c.obstacles) << c.id;
    EXPECT_EQ(r->seed, c.seed) << c.id;
    EXPECT_EQ(r->str(), c.id);
  }
}

TEST(RunId, RefusesWhatIsNotARunOfTheStudyAndSaysWhy) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"scratch/try1", "unknown group 'scratch'"},
      {"main/sac", "no _sSEED"},
      {"main/sac_s", "no _sSEED"},
      {"main/sac_s042", "not written as main/sac_s42"},
      {"main/sax_s42", "algorithm 'sax'"},
      {"main/astar-tuned_s42", "astar has no preset"},
      {"main/sac-fancy_s42", "unknown preset 'fancy'"},
      {"sample_efficiency/td3_s42", "algorithm 'td3' has no runs in sample_efficiency"},
      {"sample_efficiency/astar_s42", "algorithm 'astar' has no runs in sample_efficiency"},
      {"sample_efficiency/sac_o4_s42", "has no runs in sample_efficiency"},
      {"main/sac-_s42", "empty preset"},
      {"ablation/ppo_no_energy_s42", "algorithm 'ppo' has no runs in ablation"},
      {"ablation/sac_nothing_s42", "unknown reward mode 'nothing'"},
      {"robustness/sac_noise7_s42", "unknown condition 'noise7'"},
      {"density/sac_o8_s42", "not a density level of its own"},
      {"density/sac_o5_s42", "not a density level"},
      {"density/td3_o4_s42", "algorithm 'td3' has no runs in density"},
      {"density/sac_s42", "no _oK"},
  };
  for (const auto& [id, fragment] : bad) {
    std::string reason;
    EXPECT_FALSE(RunId::parse(id, &reason).has_value()) << id;
    EXPECT_NE(reason.find(fragment), std::string::npos) << id << ": " << reason;
    EXPECT_NE(reason.find("expected main/ALGO[-PRESET]_sSEED"), std::string::npos) << reason;
  }
  RunId r;
  r.algo = "astar";
  r.preset = "paper";
  EXPECT_THROW(r.str(), std::invalid_argument);
}

// A seed is any 64-bit value, as --seed takes it; one more does not wrap.
// The name inside the group and the plan's file are built from the same
// parts as the id, so `experiment` and the report cannot spell them apart.
TEST(RunId, NameAndPlanFileAreTheIdsParts) {
  const auto r = RunId::parse("ablation/sac-tuned_no_energy_s42");
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->name(), "sac-tuned_no_energy_s42");
  EXPECT_EQ(r->plan_file(), "plan/ablation.sac-tuned_no_energy_s42.json");
  const auto d = RunId::parse("density/astar_o12_s0");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->name(), "astar_o12_s0");
  EXPECT_EQ(d->plan_file(), "plan/density.astar_o12_s0.json");
  RunId bad;
  bad.algo = "sax";
  EXPECT_THROW(bad.name(), std::invalid_argument);
}

TEST(RunId, SeedsUseAll64BitsAndNoMore) {
  const auto largest = RunId::parse("main/sac_s18446744073709551615");
  ASSERT_TRUE(largest.has_value());
  EXPECT_EQ(largest->seed, 18446744073709551615ull);
  EXPECT_EQ(largest->str(), "main/sac_s18446744073709551615");
  std::string reason;
  EXPECT_FALSE(RunId::parse("main/sac_s18446744073709551616", &reason).has_value());
  EXPECT_NE(reason.find("beyond 18446744073709551615"), std::string::npos) << reason;
  EXPECT_FALSE(RunId::parse("main/sac_s99999999999999999999999", &reason).has_value());
}

std::vector<std::string> ids(const std::vector<ag::apps::PlannedRun>& runs) {
  std::vector<std::string> out;
  for (const auto& r : runs) {
    EXPECT_EQ(r.id, r.run.str());
    out.push_back(r.id);
  }
  return out;
}

TEST(StudyPlan, OnePresetKeepsTodaysIds) {
  ag::apps::StudyOptions o;
  o.seeds = {42, 123};
  o.presets = {"tuned"};
  const auto main = ids(ag::apps::plan_experiment("main", o));
  const std::vector<std::string> expected = {"main/sac_s42", "main/sac_s123", "main/td3_s42", "main/td3_s123",
                                             "main/ppo_s42", "main/ppo_s123", "main/dqn_s42", "main/dqn_s123",
                                             "main/astar_s42", "main/astar_s123"};
  EXPECT_EQ(main, expected);
  for (const auto& r : ag::apps::plan_experiment("main", o))
    EXPECT_EQ(r.spec.preset, r.run.algo == "astar" ? "none" : "tuned") << r.id;
  const auto all = ids(ag::apps::plan_experiment("all", o));
  EXPECT_NE(std::find(all.begin(), all.end(), "ablation/sac_standard_s123"), all.end());
  EXPECT_NE(std::find(all.begin(), all.end(), "density/dqn_o16_s42"), all.end());
}

// The safety group: SAC and PPO at tuned and tuned-lag trained first, with
// the paper's sensors and with the tilted rays, then A*+P, then each trained
// run's weights evaluated with the shield; no main runs; the ids round-trip,
// the evaluations name their weights and the tilted runs carry the option.
TEST(StudyPlan, SafetyTrainsFourAgentsAndEvaluatesEachWithTheShield) {
  ag::apps::StudyOptions o;
  o.seeds = {5001, 5002};
  const auto runs = ag::apps::plan_experiment("safety", o);
  std::vector<std::string> expected;
  const std::vector<std::pair<std::string, std::string>> agents = {
      {"sac", "tuned"}, {"sac", "tuned-lag"}, {"ppo", "tuned"}, {"ppo", "tuned-lag"}};
  for (const std::string variant : {"", "_tilted"})
    for (const auto& [algo, preset] : agents)
      for (int seed : {5001, 5002}) expected.push_back("safety/" + algo + "-" + preset + variant + "_s" + std::to_string(seed));
  for (int seed : {5001, 5002}) expected.push_back("safety/astar_s" + std::to_string(seed));
  for (const std::string variant : {"_shield", "_tilted_shield"})
    for (const auto& [algo, preset] : agents)
      for (int seed : {5001, 5002}) expected.push_back("safety/" + algo + "-" + preset + variant + "_s" + std::to_string(seed));
  EXPECT_EQ(ids(runs), expected);
  int tilted = 0;
  for (const auto& r : runs) {
    const auto parsed = RunId::parse(r.id);
    ASSERT_TRUE(parsed.has_value()) << r.id;
    EXPECT_EQ(parsed->str(), r.id);
    const bool is_tilted = r.run.variant == "tilted" || r.run.variant == "tilted_shield";
    EXPECT_EQ(r.spec.train_env.tilted_rays, is_tilted) << r.id;
    EXPECT_EQ(r.spec.eval_env.tilted_rays, is_tilted) << r.id;
    tilted += is_tilted;
    if (r.run.variant == "shield" || r.run.variant == "tilted_shield") {
      EXPECT_TRUE(r.spec.shield) << r.id;
      EXPECT_EQ(r.spec.steps, 0) << r.id;
      EXPECT_EQ(r.spec.weights_run, "safety/" + r.run.algo + "-" + r.run.preset + (is_tilted ? "_tilted" : "") +
                                        "_s" + std::to_string(r.run.seed));
    } else {
      EXPECT_FALSE(r.spec.shield) << r.id;
      EXPECT_TRUE(r.spec.weights_run.empty()) << r.id;
    }
    if (r.run.preset == "tuned-lag" && (r.run.variant.empty() || r.run.variant == "tilted"))
      EXPECT_EQ(r.spec.algo_config.at("lagrangian"), true) << r.id;
    if (r.run.preset == "tuned") EXPECT_FALSE(r.spec.algo_config.contains("lagrangian")) << r.id;
  }
  EXPECT_EQ(tilted, 16);
  std::string why;
  EXPECT_FALSE(RunId::parse("safety/sac-tuned_wind_s5001", &why).has_value());
  EXPECT_NE(why.find("unknown safety variant 'wind'"), std::string::npos) << why;
  EXPECT_FALSE(RunId::parse("safety/sac_s5001", &why).has_value());
  EXPECT_FALSE(RunId::parse("safety/td3-tuned_s5001", &why).has_value());
  EXPECT_FALSE(RunId::parse("main/td3-tuned-lag_s1", &why).has_value());
  EXPECT_NE(why.find("td3 has no preset 'tuned-lag'"), std::string::npos) << why;
}

// tuned-lag exists for SAC and PPO only: a study at it plans those two and
// A*+P, and a report's plan of the expected runs does not ask for the others.
TEST(StudyPlan, AnAlgorithmIsPlannedOnlyAtThePresetsItHas) {
  ag::apps::StudyOptions o;
  o.seeds = {7};
  o.presets = {"tuned", "tuned-lag"};
  const auto main = ids(ag::apps::plan_experiment("main", o));
  const std::vector<std::string> expected = {
      "main/sac-tuned_s7",     "main/td3-tuned_s7", "main/ppo-tuned_s7", "main/dqn-tuned_s7",
      "main/sac-tuned-lag_s7", "main/ppo-tuned-lag_s7", "main/astar_s7"};
  EXPECT_EQ(main, expected);
  for (const auto& r : ag::apps::plan_experiment("all", o)) EXPECT_NE(r.run.algo + r.run.preset, "dqntuned-lag") << r.id;
}

TEST(StudyPlan, SampleEfficiencyIsAGroupOfItsOwnAtTheStudysBudget) {
  ag::apps::StudyOptions o;
  o.seeds = {6001, 6002};
  o.presets = {"tuned"};
  o.steps = 50'000;
  o.eval_every = 2'500;
  const auto runs = ag::apps::plan_experiment("sample_efficiency", o);
  const std::vector<std::string> expected = {"sample_efficiency/sac_s6001",    "sample_efficiency/sac_s6002",
                                             "sample_efficiency/redq_s6001",   "sample_efficiency/redq_s6002",
                                             "sample_efficiency/crossq_s6001", "sample_efficiency/crossq_s6002"};
  EXPECT_EQ(ids(runs), expected);  // no main runs, no A*+P
  for (const auto& r : runs) {
    EXPECT_EQ(r.spec.steps, 50'000) << r.id;
    EXPECT_EQ(r.spec.eval_every, 2'500) << r.id;
    EXPECT_EQ(r.spec.preset, "tuned") << r.id;
    EXPECT_EQ(r.spec.algo_config, ag::apps::preset_config(r.run.algo, "tuned")) << r.id;
    EXPECT_TRUE(r.spec.extra_evals.empty()) << r.id;
  }
  const auto all = ids(ag::apps::plan_experiment("all", o));
  EXPECT_EQ(std::find_if(all.begin(), all.end(), [](const std::string& id) { return id.rfind("sample_efficiency/", 0) == 0; }),
            all.end());
}

TEST(StudyPlan, SeveralPresetsPutThePresetInTheLearnedRunsIdsAndPlanAStarOnce) {
  ag::apps::StudyOptions o;
  o.seeds = {42, 123};
  o.presets = {"paper", "tuned"};
  o.algos = {"sac"};
  const auto runs = ag::apps::plan_experiment("main", o);
  const std::vector<std::string> expected = {"main/sac-paper_s42", "main/sac-paper_s123", "main/sac-tuned_s42",
                                             "main/sac-tuned_s123", "main/astar_s42",      "main/astar_s123"};
  EXPECT_EQ(ids(runs), expected);
  for (const auto& r : runs)
    if (r.run.algo == "sac") {
      EXPECT_EQ(r.spec.preset, r.run.preset) << r.id;
      EXPECT_EQ(r.spec.algo_config, ag::apps::preset_config("sac", r.run.preset)) << r.id;
    }
  o.algos = {"sac", "dqn"};
  const auto all = ids(ag::apps::plan_experiment("all", o));
  const std::set<std::string> unique(all.begin(), all.end());
  EXPECT_EQ(unique.size(), all.size());
  for (const char* id : {"ablation/sac-tuned_no_energy_s42", "robustness/sac-paper_wind05_s123",
                         "density/dqn-tuned_o4_s42", "density/astar_o16_s123"})
    EXPECT_NE(std::find(all.begin(), all.end(), id), all.end()) << id;
  // A*+P once per seed and density, not once per preset.
  EXPECT_EQ(std::count_if(all.begin(), all.end(), [](const std::string& id) { return id.rfind("density/astar_o4", 0) == 0; }), 2);
  // The ablation plan keeps only SAC's main runs.
  for (const auto& id : ids(ag::apps::plan_experiment("ablation", o)))
    EXPECT_TRUE(id.rfind("main/sac-", 0) == 0 || id.rfind("ablation/", 0) == 0) << id;
}

TEST(StudyPlan, PresetListIsChecked) {
  ag::apps::StudyOptions o;
  o.presets = {"paper", "fancy"};
  EXPECT_THROW(ag::apps::plan_experiment("main", o), std::invalid_argument);
  o.presets = {"tuned", "tuned"};
  try {
    ag::apps::plan_experiment("main", o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'tuned' is listed twice"), std::string::npos) << e.what();
  }
  o.presets = {};
  EXPECT_THROW(ag::apps::plan_experiment("main", o), std::invalid_argument);
}

}  // namespace

namespace {

// A run's identity reads back as itself: normalise_numbers writes the seed
// as a signed integer, which the unsigned seed field must take (a negative
// one it refuses); before, normalised_config of a normalised configuration threw.
TEST(StudyPlan, ANormalisedConfigurationReadsBackAsItself) {
  ag::apps::StudyOptions o;
  o.seeds = {42, 18446744073709551615ull};
  for (const auto& r : ag::apps::plan_experiment("all", o)) {
    const nlohmann::json identity = ag::apps::normalised_config(ag::apps::to_json(r.spec));
    EXPECT_EQ(ag::apps::normalised_config(identity), identity) << r.id;
  }
  nlohmann::json negative = ag::apps::to_json(ag::apps::plan_experiment("main", o).front().spec);
  negative["seed"] = std::int64_t{-1};
  EXPECT_THROW(ag::apps::normalised_config(negative), std::invalid_argument);
}

}  // namespace
