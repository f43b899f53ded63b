#pragma once
// A cost budget per episode and the multiplier that enforces it: what turns
// SAC and PPO into their Lagrangian variants (SAC-Lag, PPO-Lag as OmniSafe
// names them), as an option of each agent, off by default.
//
// The constrained problem is  max_pi J_r(pi)  subject to  J_c(pi) <= d,
// J_c the expected sum of the environment's per-step cost over an episode
// (info["cost"]; the drone: 1 on a crash or out-of-bounds step) and d =
// cost_limit. Its Lagrangian  J_r - lambda (J_c - d)  is maximised by the
// policy at a fixed lambda >= 0 (each agent's loss says how) while lambda
// follows the constraint's violation. The multiplier here is the
// PID-Lagrangian of Stooke, Achiam and Abbeel (2020), with
// e = Jc_estimate - d measured once per period:
//
//   I      <- max(0, I + Ki e)            (starts at lagrange_init)
//   D       = max(0, Jc - Jc_previous)    (only a rising cost pushes)
//   lambda  = min(lagrange_max, max(0, Kp e + I + Kd D))
//
// Kp = Kd = 0 is the plain Lagrangian, gradient ascent on lambda with step
// size Ki: lambda <- max(0, lambda + Ki (Jc - d)). Jc_estimate is the mean
// cost of the episodes that ended in the period (lagrange_period training
// steps; a period in which none ended is extended until one does). I enters
// unscaled, as OmniSafe's pid_lagrange.py keeps it (Ki folded into the sum).
// For the first lagrange_warmup training steps lambda stays at lagrange_init
// and nothing is tallied (OmniSafe's warmup_epochs): a policy that has not
// yet learned to fly crashes in most episodes, and a multiplier integrating
// that would only say so.
#include <aerograd/gym/env.hpp>
#include <aerograd/rl/config_fields.hpp>

#include <limits>
#include <string>

namespace ag::rl {

class StateVisitor;  // rl/agent_state.hpp

struct LagrangianConfig {
  bool lagrangian = false;     // off: the agent is the unconstrained one, bit for bit
  double cost_limit = 0.01;    // d: the budget of expected cost per episode
  double lagrange_init = 0;    // lambda (and I) before the first period
  double lagrange_kp = 0;      // proportional gain
  double lagrange_ki = 1;      // integral gain: the plain Lagrangian's step size
  double lagrange_kd = 0;      // derivative gain
  double lagrange_max = 100;   // lambda's upper bound
  long lagrange_period = 2'000;  // training steps between multiplier updates
  long lagrange_warmup = 0;      // training steps before the first period starts

  // A section of the owning config's table: its keys appear in a config.json
  // only when `lagrangian` is on (rl/config_fields.hpp).
  template <class Config, class V>
  static void fields(Config& c, V& v) {
    v.section("lagrangian", c.lagrangian, [&] {
      v.field("cost_limit", c.cost_limit, non_negative_finite());
      v.field("lagrange_init", c.lagrange_init, non_negative_finite());
      v.field("lagrange_kp", c.lagrange_kp, non_negative_finite());
      v.field("lagrange_ki", c.lagrange_ki, non_negative_finite());
      v.field("lagrange_kd", c.lagrange_kd, non_negative_finite());
      v.field("lagrange_max", c.lagrange_max, positive_finite());
      v.field("lagrange_period", c.lagrange_period, greater_than(0));
      v.field("lagrange_warmup", c.lagrange_warmup, at_least(0));
      v.check(c.lagrange_init <= c.lagrange_max, "lagrange_init", c.lagrange_init, "must be <= lagrange_max");
    });
  }
};

// The controller's state between periods.
struct PidLagrangeState {
  double integral = 0;  // I
  double previous_cost = std::numeric_limits<double>::quiet_NaN();  // Jc of the last period (none yet: NaN)
  double lambda = 0;
};

// One update of the multiplier from a period's cost estimate `jc` (the
// formulas above); returns the new lambda, also stored in `state`.
double pid_lagrange_update(PidLagrangeState& state, const LagrangianConfig& config, double jc);

// The multiplier as an agent runs it: fed every training step's cost, it
// keeps the episode's and the period's tallies and updates lambda at the end
// of each period.
class LagrangeMultiplier {
 public:
  explicit LagrangeMultiplier(const LagrangianConfig& config);

  // After a training step that cost `cost`; `episode_over` when the step
  // ended its episode. At a period's end (and at least one episode in it)
  // the multiplier is updated.
  void record_step(double cost, bool episode_over);

  double lambda() const { return state_.lambda; }
  // The last period's mean episode cost (NaN before the first update).
  double cost_estimate() const { return state_.previous_cost; }
  long updates() const { return updates_; }

  // Saves or restores the controller and the tallies under `name`.
  void visit_state(StateVisitor& v, const std::string& name);

 private:
  LagrangianConfig config_;
  PidLagrangeState state_;
  double episode_cost_ = 0;       // the running episode's cost so far
  double period_cost_sum_ = 0;    // the costs of the episodes ended in this period
  long period_episodes_ = 0;
  long period_steps_ = 0;
  long updates_ = 0;
  long warmup_left_ = 0;          // steps before the first period starts
};

// The step's cost as the environment reports it, info()["cost"];
// std::invalid_argument naming `who` if the environment reports none.
double step_cost(const gym::Env& env, const char* who);

}  // namespace ag::rl
