#include <aerograd/rl/agent_state.hpp>

#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/decision_assembly.hpp>
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/replay_buffer.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include <algorithm>

namespace ag::rl {

using nn::DType;

// ---------------------------------------------------------------- the visitor

void StateVisitor::raw(const std::string& name, DType dtype, void* data, std::int64_t rows, std::int64_t cols) {
  if (restoring_)
    dict_.get(name, dtype, data, rows, cols);
  else
    dict_.put(name, dtype, data, rows, cols);
}

void StateVisitor::value(const std::string& name, float& x) { raw(name, DType::F32, &x, 1, 1); }
void StateVisitor::value(const std::string& name, double& x) { raw(name, DType::F64, &x, 1, 1); }
void StateVisitor::value(const std::string& name, std::uint64_t& x) { raw(name, DType::U64, &x, 1, 1); }

void StateVisitor::value(const std::string& name, long& x) {
  std::int64_t v = x;
  raw(name, DType::I64, &v, 1, 1);
  x = static_cast<long>(v);
}

void StateVisitor::value(const std::string& name, int& x) {
  std::int64_t v = x;
  raw(name, DType::I64, &v, 1, 1);
  if (v < INT32_MIN || v > INT32_MAX) dict_.fail(name, std::to_string(v) + " does not fit an int");
  x = static_cast<int>(v);
}

void StateVisitor::value(const std::string& name, bool& x) {
  std::uint8_t v = x ? 1 : 0;
  raw(name, DType::U8, &v, 1, 1);
  if (v > 1) dict_.fail(name, "a flag must be 0 or 1, the file has " + std::to_string(v));
  x = v == 1;
}

void StateVisitor::vector(const std::string& name, std::vector<float>& v) {
  raw(name, DType::F32, v.data(), static_cast<std::int64_t>(v.size()), 1);
}

void StateVisitor::vector(const std::string& name, std::vector<std::uint8_t>& v) {
  raw(name, DType::U8, v.data(), static_cast<std::int64_t>(v.size()), 1);
}

void StateVisitor::vector(const std::string& name, std::vector<int>& v) {
  std::vector<std::int64_t> wide(v.begin(), v.end());
  raw(name, DType::I64, wide.data(), static_cast<std::int64_t>(wide.size()), 1);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<int>(wide[i]);
}

void StateVisitor::rng(const std::string& name, Rng& r) {
  Rng::State s = r.state();
  raw(name, DType::U64, s.data(), 1, static_cast<std::int64_t>(s.size()));
  if (restoring_) {
    if (s == Rng::State{}) dict_.fail(name, "an all-zero generator state (xoshiro cannot leave it)");
    r.set_state(s);
  }
}

void StateVisitor::parameter(Parameter<float>& p) {
  dense(p.name, p.value);
  // Adam's moments exist once it has stepped; their count is part of the state.
  long moments = static_cast<long>(p.state.size());
  value(p.name + "#moments", moments);
  if (restoring_) {
    if (moments < 0 || moments > 2) dict_.fail(p.name + "#moments", std::to_string(moments) + " (allowed: 0 to 2)");
    p.state.assign(static_cast<std::size_t>(moments), Mat<float>::Zero(p.rows(), p.cols()));
    ++p.version;
  }
  for (std::size_t k = 0; k < p.state.size(); ++k) dense(p.name + "#moment" + std::to_string(k), p.state[k]);
}

void StateVisitor::parameters(const std::vector<Parameter<float>*>& ps) {
  for (Parameter<float>* p : ps) parameter(*p);
}

void StateVisitor::adam(const std::string& name, nn::Adam<float>& opt) {
  long steps = opt.steps();
  value(name + ".steps", steps);
  if (restoring_) {
    if (steps < 0) dict_.fail(name + ".steps", std::to_string(steps) + " (must be >= 0)");
    opt.set_steps(steps);
  }
}

void StateVisitor::episode(const std::string& name, EpisodeProgress& e) {
  value(name + ".over", e.over);
  dense(name + ".obs", e.obs);
  value(name + ".return", e.return_);
  value(name + ".length", e.length);
  if (restoring_ && e.length < 0) dict_.fail(name + ".length", std::to_string(e.length) + " (must be >= 0)");
}

// ---------------------------------------------------------------- the replay buffer

void ReplayBuffer::visit_state(StateVisitor& v, const std::string& name) {
  // Only the filled slots: [0, size) is all of them until the ring wraps.
  long size = static_cast<long>(size_), next = static_cast<long>(next_);
  v.value(name + ".size", size);
  v.value(name + ".next", next);
  if (v.restoring() && (size < 0 || size > capacity() || next < 0 || next >= capacity() ||
                        (size < capacity() && next != size)))
    v.dict().fail(name + ".size", "size " + std::to_string(size) + " / next " + std::to_string(next) +
                                      " impossible for capacity " + std::to_string(capacity()));
  v.raw(name + ".obs", DType::F32, obs_.data(), size, obs_dim());
  v.raw(name + ".action", DType::F32, action_.data(), size, act_dim());
  v.raw(name + ".next_obs", DType::F32, next_obs_.data(), size, obs_dim());
  v.raw(name + ".reward", DType::F32, reward_.data(), size, 1);
  v.raw(name + ".terminated", DType::F32, terminated_.data(), size, 1);
  v.raw(name + ".truncated", DType::F32, truncated_.data(), size, 1);
  if (with_cost()) v.raw(name + ".cost", DType::F32, cost_.data(), size, 1);
  std::vector<std::int64_t> index(action_index_.begin(), action_index_.begin() + size);
  v.raw(name + ".action_index", DType::I64, index.data(), size, 1);
  std::copy(index.begin(), index.end(), action_index_.begin());
  size_ = size;
  next_ = next;
}

// ---------------------------------------------------------------- the decision assembly

void DecisionAssembly::visit_state(StateVisitor& v, const std::string& name, int actions) {
  auto decision = [&v, actions, this](const std::string& prefix, Decision& p) {
    v.dense(prefix + ".obs", p.obs);
    v.dense(prefix + ".action", p.action);
    v.value(prefix + ".reward", p.reward);
    if (with_cost_) v.value(prefix + ".cost", p.cost);
    v.value(prefix + ".discount", p.discount);
    v.value(prefix + ".action_index", p.action_index);
    if (v.restoring() && (p.action_index < -1 || p.action_index >= std::max(actions, 0)))
      v.dict().fail(prefix + ".action_index", std::to_string(p.action_index) + " outside [-1, " +
                                                   std::to_string(actions) + ")");
  };
  v.value(name + ".hold_left", hold_left_);
  decision(name + ".decision", decision_);
  v.value(name + ".pending_start", pending_start_);
  v.value(name + ".pending_count", pending_count_);
  const int ring = static_cast<int>(pending_.size());
  if (v.restoring() && (hold_left_ < 0 || hold_left_ > action_repeat_ || pending_start_ < 0 ||
                        pending_start_ >= std::max(ring, 1) || pending_count_ < 0 || pending_count_ > ring))
    v.dict().fail(name, "hold " + std::to_string(hold_left_) + ", ring start " + std::to_string(pending_start_) +
                            " / count " + std::to_string(pending_count_) + " impossible for action_repeat " +
                            std::to_string(action_repeat_) + ", n_step " + std::to_string(n_step_));
  for (int i = 0; i < ring; ++i) decision(name + ".pending." + std::to_string(i), pending_[static_cast<std::size_t>(i)]);
}

// ---------------------------------------------------------------- the agents

void DqnAgent::visit_state(StateVisitor& v) {
  v.parameters(parameters());
  v.adam("q.adam", adam_);
  v.rng("rng.init", init_rng_);
  v.rng("rng.explore", explore_rng_);
  v.rng("rng.replay", replay_rng_);
  replay_.visit_state(v, "replay");
  v.value("steps", steps_);
  v.value("updates", updates_);
  v.value("epsilon", epsilon_);
  v.episode("episode", episode_);
  v.value("episodes", episodes_);
  assembly_.visit_state(v, "assembly", n_actions_);
  v.vector("assembly.slot_discount", slot_discount_);
}

void PpoAgent::visit_state(StateVisitor& v) {
  v.parameters(parameters());
  v.adam("adam", adam_);
  v.rng("rng.init", init_rng_);
  v.rng("rng.sample", sample_rng_);
  v.rng("rng.shuffle", shuffle_rng_);
  v.dense("rollout.obs", obs_);
  v.dense("rollout.actions", actions_);
  v.dense("rollout.log_prob", log_prob_);
  v.vector("rollout.reward", reward_);
  v.vector("rollout.value", value_);
  v.vector("rollout.next_value", next_value_);
  v.vector("rollout.advantage", advantage_);
  v.vector("rollout.return", return_);
  v.vector("rollout.terminated", terminated_);
  v.vector("rollout.done", done_);
  v.value("rollout.filled", filled_);
  if (v.restoring() && (filled_ < 0 || filled_ > obs_.rows()))
    v.dict().fail("rollout.filled", std::to_string(filled_) + " outside [0, " + std::to_string(obs_.rows()) + "]");
  v.value("steps", steps_);
  v.value("updates", updates_);
  v.episode("episode", episode_);
  v.value("episode.have_value", have_value_);
  v.value("episode.value", current_value_);
  v.value("episodes", episodes_);
  // PPO-Lag: the cost critic's parameters are among parameters(); its
  // optimiser, the rollout's costs and the multiplier here.
  if (cost_adam_) {
    v.adam("cost.adam", *cost_adam_);
    v.vector("rollout.cost", cost_);
    v.vector("rollout.cost_value", cost_value_);
    v.vector("rollout.cost_next_value", cost_next_value_);
    v.vector("rollout.cost_advantage", cost_advantage_);
    v.vector("rollout.cost_return", cost_return_);
    v.value("episode.cost_value", current_cost_value_);
  }
  if (lagrange_) lagrange_->visit_state(v, "lagrange");
}

void SacAgent::visit_state(StateVisitor& v) {
  v.parameters(parameters());
  v.adam("actor.adam", *actor_opt_);
  v.adam("critic.adam", *critic_opt_);
  v.adam("alpha.adam", *alpha_opt_);
  v.value("alpha", alpha_);
  v.rng("rng", rng_);
  buffer_.visit_state(v, "replay");
  v.value("steps", steps_done_);
  v.value("updates", updates_done_);
  v.value("episodes", episodes_done_);
  v.episode("episode", episode_);
  // The transition being assembled (action repeat, n-step returns): the hold
  // in progress, the ring of finished decisions and each slot's discount.
  assembly_.visit_state(v, "assembly", 0);
  v.vector("assembly.slot_discount", slot_discount_);
  // SAC-Lag: the cost critic's parameters are among parameters(); its
  // optimiser's step count and the multiplier here.
  if (qc_opt_) v.adam("qc.adam", *qc_opt_);
  if (lagrange_) lagrange_->visit_state(v, "lagrange");
}

void Td3Agent::visit_state(StateVisitor& v) {
  v.parameters(parameters());
  v.adam("actor.adam", *actor_opt_);
  v.adam("critic.adam", *critic_opt_);
  v.rng("rng", rng_);
  buffer_.visit_state(v, "replay");
  v.value("steps", steps_done_);
  v.value("updates", updates_done_);
  v.value("episodes", episodes_done_);
  v.episode("episode", episode_);
  assembly_.visit_state(v, "assembly", 0);
  v.vector("assembly.slot_discount", slot_discount_);
}

void CrossQAgent::visit_state(StateVisitor& v) {
  // parameters() ends with the batch norms' running statistics: what
  // evaluation mode reads, moved by every update, so a resumed run must
  // continue from them.
  v.parameters(parameters());
  v.adam("actor.adam", *actor_opt_);
  v.adam("critic.adam", *critic_opt_);
  v.adam("alpha.adam", *alpha_opt_);
  v.value("alpha", alpha_);
  v.rng("rng", rng_);
  buffer_.visit_state(v, "replay");
  v.value("steps", steps_done_);
  v.value("updates", updates_done_);
  v.value("episodes", episodes_done_);
  v.episode("episode", episode_);
  assembly_.visit_state(v, "assembly", 0);
  v.vector("assembly.slot_discount", slot_discount_);
}

void RedqAgent::visit_state(StateVisitor& v) {
  v.parameters(parameters());
  v.adam("actor.adam", *actor_opt_);
  v.adam("critic.adam", *critic_opt_);
  v.adam("alpha.adam", *alpha_opt_);
  v.value("alpha", alpha_);
  v.rng("rng", rng_);  // the subsets are drawn from it: no other state
  buffer_.visit_state(v, "replay");
  v.value("steps", steps_done_);
  v.value("updates", updates_done_);
  v.value("episodes", episodes_done_);
  v.episode("episode", episode_);
  assembly_.visit_state(v, "assembly", 0);
  v.vector("assembly.slot_discount", slot_discount_);
}

void DroqAgent::visit_state(StateVisitor& v) {
  v.parameters(parameters());
  v.adam("actor.adam", *actor_opt_);
  v.adam("critic.adam", *critic_opt_);
  v.adam("alpha.adam", *alpha_opt_);
  v.value("alpha", alpha_);
  v.rng("rng", rng_);  // the dropout masks are drawn from it too
  buffer_.visit_state(v, "replay");
  v.value("steps", steps_done_);
  v.value("updates", updates_done_);
  v.value("episodes", episodes_done_);
  v.episode("episode", episode_);
  assembly_.visit_state(v, "assembly", 0);
  v.vector("assembly.slot_discount", slot_discount_);
}

}  // namespace ag::rl
