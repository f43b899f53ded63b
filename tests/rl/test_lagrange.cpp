// The cost budget's multiplier (rl/lagrange.hpp): the PID-Lagrangian update
// worked by hand, the plain Lagrangian as its Kp = Kd = 0 case, the period
// accounting, and the section of the configs' field table that keeps every
// config without the option as it was.
#include <aerograd/rl/config_fields.hpp>
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/lagrange.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/sac.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace {
using namespace ag::rl;

TEST(PidLagrange, HandWorkedUpdates) {
  LagrangianConfig c;
  c.cost_limit = 0.1;
  c.lagrange_kp = 2;
  c.lagrange_ki = 0.5;
  c.lagrange_kd = 4;
  c.lagrange_max = 10;
  PidLagrangeState s;
  // Jc = 0.3: e = 0.2, I = 0 + 0.5 * 0.2 = 0.1, no previous cost: D = 0; lambda = 2 * 0.2 + 0.1 = 0.5.
  EXPECT_NEAR(pid_lagrange_update(s, c, 0.3), 0.5, 1e-15);
  EXPECT_NEAR(s.integral, 0.1, 1e-15);
  // Jc = 0.5: e = 0.4, I = 0.1 + 0.2 = 0.3, D = 0.2; lambda = 0.8 + 0.3 + 0.8 = 1.9.
  EXPECT_NEAR(pid_lagrange_update(s, c, 0.5), 1.9, 1e-15);
  // Jc = 0: e = -0.1, I = 0.3 - 0.05 = 0.25, D = max(0, -0.5) = 0; lambda = -0.2 + 0.25 = 0.05.
  EXPECT_NEAR(pid_lagrange_update(s, c, 0.0), 0.05, 1e-15);
  // Jc = 0 again: I = 0.2; lambda = max(0, -0.2 + 0.2) = 0 (up to rounding).
  EXPECT_NEAR(pid_lagrange_update(s, c, 0.0), 0.0, 1e-15);
  EXPECT_GE(s.lambda, 0.0);
  // A cost far above the budget: lambda stops at lagrange_max.
  EXPECT_EQ(pid_lagrange_update(s, c, 100.0), 10.0);
}

// Kp = Kd = 0: lambda <- max(0, lambda + Ki (Jc - d)), gradient ascent.
TEST(PidLagrange, PlainLagrangianIsProjectedGradientAscent) {
  LagrangianConfig c;
  c.cost_limit = 1;
  c.lagrange_ki = 0.25;
  PidLagrangeState s;
  double lambda = 0;
  for (const double jc : {3.0, 2.0, 0.0, 0.0, 0.0, 5.0}) {
    lambda = std::max(0.0, lambda + 0.25 * (jc - 1));
    EXPECT_DOUBLE_EQ(pid_lagrange_update(s, c, jc), lambda) << jc;
  }
  EXPECT_DOUBLE_EQ(lambda, 1.0);  // 0.5, 0.75, 0.5, 0.25, 0, 1
}

// The estimate is the mean cost of the episodes that ended in the period; a
// period without an ended episode waits for one.
TEST(LagrangeMultiplier, UpdatesOncePerPeriodFromTheEpisodesThatEnded) {
  LagrangianConfig c;
  c.cost_limit = 0.5;
  c.lagrange_ki = 1;
  c.lagrange_period = 4;
  c.lagrange_init = 0.25;
  LagrangeMultiplier m(c);
  EXPECT_EQ(m.lambda(), 0.25);
  EXPECT_TRUE(std::isnan(m.cost_estimate()));
  // Steps 1-4: an episode of 2 steps costing 1, then an episode of 3 steps
  // costing 2 whose third step falls into the next period.
  m.record_step(0, false);
  m.record_step(1, true);   // episode cost 1
  m.record_step(1, false);
  m.record_step(0, false);  // period end: Jc = 1, e = 0.5, lambda = 0.25 + 0.5
  EXPECT_EQ(m.updates(), 1);
  EXPECT_DOUBLE_EQ(m.cost_estimate(), 1.0);
  EXPECT_DOUBLE_EQ(m.lambda(), 0.75);
  m.record_step(1, true);  // that episode's cost: 2
  for (int k = 0; k < 3; ++k) m.record_step(0, false);  // period end: Jc = 2, lambda = 0.75 + 1.5
  EXPECT_EQ(m.updates(), 2);
  EXPECT_DOUBLE_EQ(m.lambda(), 2.25);
  // Four steps with no episode ending: no update until one ends.
  for (int k = 0; k < 6; ++k) m.record_step(0, false);
  EXPECT_EQ(m.updates(), 2);
  m.record_step(0, true);  // an episode of 10 steps costing 0: Jc = 0, lambda = 2.25 - 0.5
  EXPECT_EQ(m.updates(), 3);
  EXPECT_DOUBLE_EQ(m.lambda(), 1.75);
}

// For lagrange_warmup steps nothing is tallied; the episode in progress
// counts from the warm-up's end.
TEST(LagrangeMultiplier, WarmUpStepsAreNotTallied) {
  LagrangianConfig c;
  c.cost_limit = 0;
  c.lagrange_ki = 1;
  c.lagrange_period = 2;
  c.lagrange_warmup = 3;
  LagrangeMultiplier m(c);
  m.record_step(1, true);
  m.record_step(1, false);
  m.record_step(1, false);  // the warm-up's last step
  EXPECT_EQ(m.updates(), 0);
  m.record_step(0.5, false);
  m.record_step(0.25, true);  // period end: Jc = 0.75
  EXPECT_EQ(m.updates(), 1);
  EXPECT_DOUBLE_EQ(m.lambda(), 0.75);
}

TEST(LagrangianConfig, FieldsAreValidatedByTheOwningConfig) {
  SacConfig s = SacConfig::tuned_lag();
  s.cost_limit = -1;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  PpoConfig p = PpoConfig::tuned_lag();
  p.lagrange_period = 0;
  try {
    p.validate();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("PpoConfig.lagrange_period = 0"), std::string::npos) << e.what();
  }
  p = PpoConfig::tuned_lag();
  p.lagrange_init = 200;  // above lagrange_max = 100
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

// The agents built on SAC's config without its cost critic refuse the cost
// budget rather than train without it.
TEST(LagrangianConfig, AgentsWithoutACostCriticRefuseIt) {
  auto expect_refused = [](auto config, const std::string& name) {
    config.validate();  // off: fine
    config.lagrangian = true;
    try {
      config.validate();
      FAIL() << name << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name + ".lagrangian"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("no cost critic"), std::string::npos) << e.what();
    }
  };
  expect_refused(CrossQConfig::tuned(), "CrossQConfig");
  expect_refused(RedqConfig::tuned(), "RedqConfig");
  expect_refused(DroqConfig::tuned(), "DroqConfig");
}

// Every key of the section is listed (for --set and the unknown-key check)
// whatever the flag, after the agent's own.
TEST(LagrangianConfig, TheSectionsKeysAreListedLast) {
  const std::vector<std::string> section = {"lagrangian",    "cost_limit",  "lagrange_init",  "lagrange_kp",
                                            "lagrange_ki",   "lagrange_kd", "lagrange_max",   "lagrange_period", "lagrange_warmup"};
  for (const auto& names : {field_names<SacConfig>(), field_names<PpoConfig>()}) {
    ASSERT_GT(names.size(), section.size());
    EXPECT_TRUE(std::equal(section.begin(), section.end(), names.end() - static_cast<long>(section.size())));
  }
}

}  // namespace
