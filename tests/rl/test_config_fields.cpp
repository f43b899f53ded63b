// The configurations' one field table (rl/config_fields.hpp): SAC and TD3
// share the off-policy fields of one struct and one table, each refused by
// the one validate() with the same words; every config's key list is its
// table's; and the table's rules say what they check.
#include <aerograd/rl/config_fields.hpp>
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/off_policy_config.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace ag::rl;

template <class Config>
std::string message(const Config& c) {
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigFields, SacAndTd3ListTheSharedOffPolicyFieldsOnceAndFirst) {
  const std::vector<std::string> shared = field_names<OffPolicyConfig>();
  ASSERT_EQ(shared.size(), 18u);
  for (const auto& names : {field_names<SacConfig>(), field_names<Td3Config>()}) {
    ASSERT_GE(names.size(), shared.size());
    EXPECT_TRUE(std::equal(shared.begin(), shared.end(), names.begin()));
    EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size()) << "a key listed twice";
  }
  // SAC and PPO: their own, then the 9 of the Lagrangian section (rl/lagrange.hpp).
  EXPECT_EQ(field_names<SacConfig>().size(), 33u);
  EXPECT_EQ(field_names<Td3Config>().size(), 22u);
  EXPECT_EQ(field_names<DqnConfig>().size(), 24u);
  EXPECT_EQ(field_names<PpoConfig>().size(), 25u);
}

// Each shared field broken the same way in a SAC and a TD3 config: refused
// with the same message, the config's name apart.
TEST(ConfigFields, OneValidateForTheSharedFields) {
  const std::vector<std::function<void(OffPolicyConfig&)>> breaks = {
      [](OffPolicyConfig& c) { c.hidden = {}; },
      [](OffPolicyConfig& c) { c.hidden = {64, 0}; },
      [](OffPolicyConfig& c) { c.replay_capacity = 0; },
      [](OffPolicyConfig& c) { c.batch_size = -3; },
      [](OffPolicyConfig& c) { c.warmup = -1; },
      [](OffPolicyConfig& c) { c.gamma = 1.5; },
      [](OffPolicyConfig& c) { c.tau = std::nan(""); },
      [](OffPolicyConfig& c) { c.actor_lr = 0; },
      [](OffPolicyConfig& c) { c.critic_lr = -1e-3; },
      [](OffPolicyConfig& c) { c.updates_per_step = -1; },
      [](OffPolicyConfig& c) { c.actor_head_scale = 0; },
      [](OffPolicyConfig& c) { c.reward_scale = INFINITY; },
      [](OffPolicyConfig& c) { c.grad_clip_norm = -1; },
      [](OffPolicyConfig& c) { c.n_step = 0; },
      [](OffPolicyConfig& c) { c.action_repeat = 0; },
      [](OffPolicyConfig& c) { c.critic_huber_delta = -0.5; },
      [](OffPolicyConfig& c) { c.obs_scale = {1.0, -2.0}; },
  };
  for (std::size_t k = 0; k < breaks.size(); ++k) {
    SacConfig sac;
    Td3Config td3;
    breaks[k](sac);
    breaks[k](td3);
    const std::string s = message(sac), t = message(td3);
    ASSERT_EQ(s.rfind("SacConfig.", 0), 0u) << k << ": " << s;
    EXPECT_EQ("Td3Config." + s.substr(10), t) << k;
  }
  SacConfig sac;
  sac.gamma = 1.5;
  EXPECT_EQ(message(sac), "SacConfig.gamma = 1.500000: must be in [0, 1]");
  sac = SacConfig{};
  sac.hidden = {};
  EXPECT_EQ(message(sac), "SacConfig.hidden = {}: needs at least one hidden layer");
  sac = SacConfig{};
  sac.obs_scale = {1.0, -2.0};
  EXPECT_EQ(message(sac), "SacConfig.obs_scale[1] = -2.000000: must be > 0 and finite");
}

// The rules between fields are the table's too.
TEST(ConfigFields, CrossFieldRulesAreChecked) {
  SacConfig sac;
  sac.log_std_min = 3;
  EXPECT_EQ(message(sac), "SacConfig.log_std_min = 3.000000: must be finite and below log_std_max");
  sac = SacConfig{};
  sac.auto_alpha = true;
  sac.alpha = 0;
  EXPECT_EQ(message(sac), "SacConfig.alpha = 0.000000: must be > 0 (its log is learned)");
  DqnConfig dqn;
  dqn.epsilon_end = 2;
  EXPECT_EQ(message(dqn), "DqnConfig.epsilon_start/epsilon_end = 1.000000/2.000000: need 0 <= epsilon_end <= "
                          "epsilon_start <= 1");
  PpoConfig ppo;
  ppo.minibatch_size = 4096;
  EXPECT_EQ(message(ppo), "PpoConfig.minibatch_size = 4096: must be in [2, n_steps]");
  EXPECT_EQ(message(SacConfig::paper()), "no error");
  EXPECT_EQ(message(SacConfig::tuned()), "no error");
}

TEST(ConfigFields, RulesSayWhatTheyCheck) {
  EXPECT_EQ(greater_than(0).allowed, "must be > 0");
  EXPECT_TRUE(greater_than(0).ok(1e-300));
  EXPECT_FALSE(greater_than(0).ok(0));
  EXPECT_FALSE(greater_than(0).ok(std::nan("")));
  EXPECT_EQ(at_least(1, "1 = off").allowed, "must be >= 1 (1 = off)");
  EXPECT_TRUE(at_least(1).ok(1));
  EXPECT_EQ(in_range(0, 1).allowed, "must be in [0, 1]");
  EXPECT_FALSE(in_range(0, 1).ok(1.0000001));
  EXPECT_EQ(non_negative_finite("0 = off").allowed, "must be >= 0 (0 = off) and finite");
  EXPECT_FALSE(non_negative_finite().ok(INFINITY));
  EXPECT_FALSE(positive_finite().ok(0));
  EXPECT_FALSE(finite().ok(-INFINITY));
  EXPECT_TRUE(hidden_layers().nonempty);
  EXPECT_FALSE(positive_factors().nonempty);
}

}  // namespace
