// The hyperparameter JSON of apps/algorithms.hpp: presets, overrides, and
// configurations written before an option existed.
#include "algorithms.hpp"

#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <tuple>
#include <vector>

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

// The memory check: every preset fits (a refusal there would stop the
// study), each memory-sized field far beyond the limit is refused naming
// it, and the estimate grows with the field, so that it is the field's doing.
TEST(AlgorithmConfig, MemorySizedFieldsAreCheckedAgainstTheLimit) {
  for (const auto& algo : ag::apps::algorithm_names())
    for (const auto& preset : ag::apps::algorithm_presets(algo))
      EXPECT_NO_THROW(ag::apps::check_agent_memory(algo, preset_config(algo, preset))) << algo << " " << preset;
  EXPECT_LE(ag::apps::agent_memory_limit(), ag::apps::kMaxAgentBytes);
  EXPECT_GT(ag::apps::agent_memory_limit(), 0.0);
  const std::vector<std::tuple<std::string, std::string, nlohmann::json, std::string>> too_big = {
      {"sac", "replay_capacity", 2'000'000'000, "replay_capacity = 2000000000"},
      {"td3", "replay_capacity", 2'000'000'000, "replay_capacity = 2000000000"},
      {"dqn", "replay_capacity", 2'000'000'000, "replay_capacity = 2000000000"},
      {"sac", "hidden", {2'000'000'000, 2'000'000'000}, "hidden = [2000000000,2000000000]"},
      {"td3", "hidden", {2'000'000'000, 2'000'000'000}, "hidden = [2000000000,2000000000]"},
      {"ppo", "hidden", {2'000'000'000, 2'000'000'000}, "hidden = [2000000000,2000000000]"},
      {"dqn", "hidden", {2'000'000'000, 2'000'000'000}, "hidden = [2000000000,2000000000]"},
      {"ppo", "n_steps", 2'000'000'000, "n_steps = 2000000000"},
      {"dqn", "batch_size", 2'000'000'000, "batch_size = 2000000000"},
  };
  for (const auto& [algo, key, value, named] : too_big) {
    nlohmann::json c = preset_config(algo, "paper");
    c[key] = value;
    try {
      ag::apps::check_agent_memory(algo, c);
      FAIL() << algo << " accepted " << key << " = " << value.dump();
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(named), std::string::npos) << m;
      EXPECT_NE(m.find("GiB"), std::string::npos) << m;
    }
    // make_agent checks before it allocates: the same refusal, not std::bad_alloc.
    EXPECT_THROW(make_agent(algo, c, 1), std::invalid_argument) << algo << " " << key;
  }
  // Just below the limit's order of magnitude is accepted: a 10-million-slot
  // replay buffer (about 1.5 GiB) is a real configuration.
  nlohmann::json big = preset_config("dqn", "paper");
  big["replay_capacity"] = 10'000'000;
  if (ag::apps::agent_memory_limit() > 4.0 * (1ull << 30)) {
    EXPECT_NO_THROW(ag::apps::check_agent_memory("dqn", big));
  }
}

// cgroup limit files: v2 writes "max" for no limit, v1 a number (a huge one
// for none); the limit is the smallest of 64 GiB, the machine and the group.
TEST(AlgorithmConfig, ControlGroupLimitsAreReadAsBytes) {
  EXPECT_EQ(ag::apps::memory_limit_from_cgroup_text("1073741824\n"), 1073741824.0);
  EXPECT_EQ(ag::apps::memory_limit_from_cgroup_text("9223372036854771712"), 9223372036854771712.0);
  EXPECT_TRUE(std::isinf(ag::apps::memory_limit_from_cgroup_text("max\n")));
  EXPECT_TRUE(std::isinf(ag::apps::memory_limit_from_cgroup_text("")));
  EXPECT_TRUE(std::isinf(ag::apps::memory_limit_from_cgroup_text("-1")));
  EXPECT_TRUE(std::isinf(ag::apps::memory_limit_from_cgroup_text("123456789012345678901234")));
}

// The estimate behind the check, as a number: it grows with the replay
// buffer by its transition size; a planner has no agent to estimate.
TEST(AlgorithmConfig, AgentMemoryEstimateGrowsWithTheReplayBufferByItsTransitionSize) {
  nlohmann::json c = preset_config("sac", "paper");
  const double base = ag::apps::agent_memory_bytes("sac", c);
  c["replay_capacity"] = c["replay_capacity"].get<long long>() + 1000;
  const double more = ag::apps::agent_memory_bytes("sac", c);
  EXPECT_GT(base, 0.0);
  EXPECT_EQ(more - base, 1000.0 * (2 * 16 + 3 + 5) * 4);
  EXPECT_THROW(ag::apps::agent_memory_bytes("astar", nlohmann::json::object()), std::invalid_argument);
  // SAC-Lag's transitions carry their cost too: one float more a slot.
  nlohmann::json lag = preset_config("sac", "tuned-lag");
  const double lag_base = ag::apps::agent_memory_bytes("sac", lag);
  lag["replay_capacity"] = lag["replay_capacity"].get<long long>() + 1000;
  EXPECT_EQ(ag::apps::agent_memory_bytes("sac", lag) - lag_base, 1000.0 * (2 * 16 + 3 + 5 + 1) * 4);
  EXPECT_GT(lag_base, ag::apps::agent_memory_bytes("sac", preset_config("sac", "tuned")));
  EXPECT_GT(ag::apps::agent_memory_bytes("ppo", preset_config("ppo", "tuned-lag")),
            ag::apps::agent_memory_bytes("ppo", preset_config("ppo", "tuned")));
}

}  // namespace

namespace {

// A configuration's JSON is its field table's (rl/config_fields.hpp): the
// keys of every preset are the table's names (those of the Lagrangian
// section only in a preset that turns it on), a choice is written and read
// by its names and any other value refused naming them, and a key read back
// keeps its value.
template <class Config>
void expect_keys_are_the_table(const std::string& algo) {
  std::vector<std::string> table = ag::rl::field_names<Config>();
  std::sort(table.begin(), table.end());
  const std::vector<std::string> section = ag::rl::field_names<ag::rl::LagrangianConfig>();
  std::vector<std::string> without_section;
  for (const auto& k : table)
    if (std::find(section.begin(), section.end(), k) == section.end()) without_section.push_back(k);
  for (const auto& preset : ag::apps::algorithm_presets(algo)) {
    const nlohmann::json config = preset_config(algo, preset);
    std::vector<std::string> keys;
    for (const auto& [key, value] : config.items()) keys.push_back(key);
    EXPECT_EQ(keys, config.value("lagrangian", false) ? table : without_section) << algo << " " << preset;
  }
}

// tuned-lag exists for SAC and PPO only, differs from tuned by the section
// alone, and reads back as itself; --set cannot turn the section on in a
// preset that lacks it (its keys are not in that preset's JSON).
TEST(AlgorithmConfig, TunedLagIsTunedWithTheCostBudget) {
  for (const std::string algo : {"sac", "ppo"}) {
    nlohmann::json lag = preset_config(algo, "tuned-lag");
    EXPECT_EQ(lag.at("lagrangian"), true) << algo;
    EXPECT_EQ(ag::apps::resolved_algo_config(algo, lag), lag) << algo;
    for (const auto& k : ag::rl::field_names<ag::rl::LagrangianConfig>()) lag.erase(k);
    EXPECT_EQ(lag, preset_config(algo, "tuned")) << algo;
    nlohmann::json tuned = preset_config(algo, "tuned");
    EXPECT_THROW(ag::apps::apply_override(tuned, "cost_limit=0.1"), std::invalid_argument) << algo;
  }
  for (const std::string algo : {"td3", "dqn"}) {
    try {
      preset_config(algo, "tuned-lag");
      FAIL() << algo << " has tuned-lag";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("preset 'tuned-lag' does not exist for " + algo), std::string::npos);
    }
  }
}

TEST(AlgorithmConfig, TheJsonKeysAreTheFieldTable) {
  expect_keys_are_the_table<ag::rl::SacConfig>("sac");
  expect_keys_are_the_table<ag::rl::Td3Config>("td3");
  expect_keys_are_the_table<ag::rl::PpoConfig>("ppo");
  expect_keys_are_the_table<ag::rl::DqnConfig>("dqn");
  EXPECT_EQ(preset_config("dqn", "tuned").at("loss"), "huber");
  EXPECT_EQ(preset_config("ppo", "tuned").at("init"), "orthogonal");
  for (const nlohmann::json bad : {nlohmann::json("quadratic"), nlohmann::json(1)}) {
    nlohmann::json c = preset_config("dqn", "paper");
    c["loss"] = bad;
    try {
      ag::apps::validate_algo_config("dqn", c);
      FAIL() << "loss = " << bad.dump() << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()),
                "dqn configuration: loss = " + bad.dump() + ": not a known name (allowed: mse, huber)");
    }
  }
  nlohmann::json c = preset_config("sac", "paper");
  c["tau"] = 0.25;
  c["hidden"] = {32};
  const nlohmann::json resolved = ag::apps::resolved_algo_config("sac", c);
  EXPECT_EQ(resolved.at("tau"), 0.25);
  EXPECT_EQ(resolved.at("hidden"), nlohmann::json({32}));
  c["tau"] = "fast";
  EXPECT_THROW(ag::apps::validate_algo_config("sac", c), std::invalid_argument);
}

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
    for (const auto& preset : ag::apps::algorithm_presets(algo)) {
      ASSERT_TRUE(frozen.contains(algo) && frozen.at(algo).contains(preset)) << algo << " " << preset;
      const nlohmann::json now = preset_config(algo, preset);
      const nlohmann::json diff = nlohmann::json::diff(frozen.at(algo).at(preset), now);
      EXPECT_TRUE(diff.empty()) << algo << " " << preset << " differs from the frozen preset: " << diff.dump();
    }
  }
}

}  // namespace
