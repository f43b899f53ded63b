// The hyperparameter JSON of apps/algorithms.hpp: presets, overrides, and
// configurations written before an option existed.
#include "algorithms.hpp"

#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/td3.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace {

using ag::apps::make_agent;
using ag::apps::preset_config;

TEST(AlgorithmConfig, AMissingKeyTakesTheDefaultSoOldConfigsReadAsTheyWereMade) {
  // A config.json written before `dueling` and `init` existed lacks them:
  // it must read as a plain He-initialised DQN, the run it was.
  nlohmann::json old = preset_config("dqn", "paper");
  old.erase("dueling");
  old.erase("init");
  old["gamma"] = 0.95;  // the keys present still count
  auto agent = make_agent("dqn", old, 1);
  const auto& c = dynamic_cast<ag::rl::DqnAgent&>(*agent).config();
  EXPECT_FALSE(c.dueling);
  EXPECT_EQ(c.init, ag::nn::Init::he);
  EXPECT_DOUBLE_EQ(c.gamma, 0.95);
  // The default is the paper preset's value, not the preset the rest came from.
  nlohmann::json tuned = preset_config("td3", "tuned");
  ASSERT_EQ(tuned.at("n_step"), 5);
  tuned.erase("n_step");
  auto td3 = make_agent("td3", tuned, 1);
  EXPECT_EQ(dynamic_cast<ag::rl::Td3Agent&>(*td3).config().n_step, ag::rl::Td3Config::paper().n_step);
}

TEST(AlgorithmConfig, RenamedKeysAreRefusedNamingTheNewName) {
  for (const auto& [algo, old_name, new_name] :
       std::vector<std::tuple<std::string, std::string, std::string>>{{"sac", "buffer_capacity", "replay_capacity"},
                                                                      {"dqn", "warmup_steps", "warmup"},
                                                                      {"ppo", "max_grad_norm", "grad_clip_norm"}}) {
    nlohmann::json c = preset_config(algo, "paper");
    c[old_name] = 1;
    try {
      make_agent(algo, c, 1);
      FAIL() << algo << " accepted " << old_name;
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(old_name), std::string::npos) << m;
      EXPECT_NE(m.find("'" + new_name + "'"), std::string::npos) << m;
    }
  }
}

}  // namespace

namespace {

// The presets as they were frozen before the confirmation runs on unseen seeds
// (docs/tuning.md, "Frozen presets"); the paper presets are the paper's Table 4.
// A change to any preset must fail here: after the confirmation, a tuned
// preset that changes needs a new confirmation on new seeds, and the paper
// presets never change.
TEST(AlgorithmConfig, EveryPresetIsTheFrozenOne) {
  const auto path = std::filesystem::path(AEROGRAD_SOURCE_DIR) / "tests" / "apps" / "data" / "frozen_presets.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  const nlohmann::json frozen = nlohmann::json::parse(in);
  for (const auto& algo : ag::apps::algorithm_names()) {
    for (const auto& preset : ag::apps::preset_names()) {
      ASSERT_TRUE(frozen.contains(algo) && frozen.at(algo).contains(preset)) << algo << " " << preset;
      const nlohmann::json now = preset_config(algo, preset);
      const nlohmann::json diff = nlohmann::json::diff(frozen.at(algo).at(preset), now);
      EXPECT_TRUE(diff.empty()) << algo << " " << preset << " differs from the frozen preset: " << diff.dump();
    }
  }
}

}  // namespace
