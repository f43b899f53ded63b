#include <aerograd/rl/lagrange.hpp>

#include <aerograd/rl/agent_state.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::rl {

double pid_lagrange_update(PidLagrangeState& s, const LagrangianConfig& c, double jc) {
  const double e = jc - c.cost_limit;
  s.integral = std::max(0.0, s.integral + c.lagrange_ki * e);
  const double rise = std::isnan(s.previous_cost) ? 0.0 : std::max(0.0, jc - s.previous_cost);
  s.previous_cost = jc;
  s.lambda = std::min(c.lagrange_max, std::max(0.0, c.lagrange_kp * e + s.integral + c.lagrange_kd * rise));
  return s.lambda;
}

LagrangeMultiplier::LagrangeMultiplier(const LagrangianConfig& config) : config_(config) {
  state_.integral = config_.lagrange_init;
  state_.lambda = config_.lagrange_init;
  warmup_left_ = config_.lagrange_warmup;
}

void LagrangeMultiplier::record_step(double cost, bool episode_over) {
  if (warmup_left_ > 0) {
    --warmup_left_;
    return;  // an episode running when the warm-up ends counts only from then on
  }
  episode_cost_ += cost;
  ++period_steps_;
  if (episode_over) {
    period_cost_sum_ += episode_cost_;
    ++period_episodes_;
    episode_cost_ = 0;
  }
  if (period_steps_ < config_.lagrange_period || period_episodes_ == 0) return;
  pid_lagrange_update(state_, config_, period_cost_sum_ / static_cast<double>(period_episodes_));
  ++updates_;
  period_cost_sum_ = 0;
  period_episodes_ = 0;
  period_steps_ = 0;
}

void LagrangeMultiplier::visit_state(StateVisitor& v, const std::string& name) {
  v.value(name + ".integral", state_.integral);
  v.value(name + ".previous_cost", state_.previous_cost);
  v.value(name + ".lambda", state_.lambda);
  v.value(name + ".episode_cost", episode_cost_);
  v.value(name + ".period_cost_sum", period_cost_sum_);
  v.value(name + ".period_episodes", period_episodes_);
  v.value(name + ".period_steps", period_steps_);
  v.value(name + ".updates", updates_);
  v.value(name + ".warmup_left", warmup_left_);
  if (v.restoring() && (!(state_.lambda >= 0) || !(state_.integral >= 0) || period_episodes_ < 0 || period_steps_ < 0 ||
                        warmup_left_ < 0))
    v.dict().fail(name, "a negative multiplier, integral or count");
}

double step_cost(const gym::Env& env, const char* who) {
  for (const gym::InfoItem& item : env.info())
    if (item.name == "cost") return item.value;
  throw std::invalid_argument(std::string(who) +
                              ": lagrangian = true needs an environment that reports a per-step info[\"cost\"]; "
                              "this one does not");
}

}  // namespace ag::rl
