#include <aerograd/rl/decision_assembly.hpp>

#include <string>

// Its checkpoint list, visit_state, is in rl/agent_state.cpp with the others.

namespace ag::rl {

DecisionAssembly::DecisionAssembly(int action_repeat, int n_step, double gamma, double reward_scale, int obs_dim,
                                   int act_dim, bool with_cost)
    : action_repeat_(action_repeat), n_step_(n_step), gamma_(gamma), reward_scale_(reward_scale),
      with_cost_(with_cost) {
  decision_.obs = Eigen::VectorXd::Zero(obs_dim);
  decision_.action = Eigen::VectorXd::Zero(act_dim);
  pending_.assign(static_cast<std::size_t>(n_step_), decision_);
}

std::vector<float> DecisionAssembly::make_slot_discounts(long capacity) const {
  return variable_discount() ? std::vector<float>(static_cast<std::size_t>(capacity), 0.0f) : std::vector<float>{};
}

void DecisionAssembly::begin(const Eigen::Ref<const Eigen::VectorXd>& obs,
                             const Eigen::Ref<const Eigen::VectorXd>& action) {
  decision_.obs = obs;
  decision_.action = action;
  decision_.action_index = -1;
  decision_.reward = 0;
  decision_.discount = 1;
  decision_.cost = 0;
  hold_left_ = action_repeat_;
}

void DecisionAssembly::begin(const Eigen::Ref<const Eigen::VectorXd>& obs, int action_index) {
  decision_.obs = obs;
  decision_.action.setConstant(static_cast<double>(action_index));
  decision_.action_index = action_index;
  decision_.reward = 0;
  decision_.discount = 1;
  decision_.cost = 0;
  hold_left_ = action_repeat_;
}

bool DecisionAssembly::record(const gym::Step& r, ReplayBuffer& buffer, std::vector<float>& slot_discount,
                              double cost) {
  decision_.reward += decision_.discount * (reward_scale_ * r.reward);
  if (with_cost_) decision_.cost += decision_.discount * cost;
  decision_.discount *= gamma_;
  --hold_left_;
  if (r.terminated || r.truncated) hold_left_ = 0;
  if (hold_left_ != 0) return false;
  store(decision_, r, buffer, slot_discount);
  return true;
}

// One-step: the decision as it is. n-step: the oldest pending decision once
// n are pending, and every pending one at an episode's end (their sums are
// shorter, their bootstrap discount smaller; a terminal end stops
// bootstrapping for all of them, a truncation does not).
namespace {
void add_decision(const DecisionAssembly::Decision& d, double reward, double cost, const gym::Step& r,
                  ReplayBuffer& buffer) {
  if (d.action_index >= 0)
    buffer.add(d.obs, d.action_index, reward, r.obs, r.terminated, r.truncated, cost);
  else
    buffer.add(d.obs, d.action, reward, r.obs, r.terminated, r.truncated, cost);
}
}  // namespace

void DecisionAssembly::store(const Decision& decision, const gym::Step& r, ReplayBuffer& buffer,
                             std::vector<float>& slot_discount) {
  if (!variable_discount()) {
    add_decision(decision, decision.reward, decision.cost, r, buffer);
    return;
  }
  const int n = n_step_;
  pending_[static_cast<std::size_t>((pending_start_ + pending_count_) % n)] = decision;
  ++pending_count_;
  const bool episode_end = r.terminated || r.truncated;
  if (pending_count_ < n && !episode_end) return;
  const int emit = episode_end ? pending_count_ : 1;
  for (int e = 0; e < emit; ++e) {
    double sum = 0, cost = 0, discount = 1;
    for (int j = 0; j < pending_count_; ++j) {
      const Decision& p = pending_[static_cast<std::size_t>((pending_start_ + j) % n)];
      sum += discount * p.reward;
      if (with_cost_) cost += discount * p.cost;
      discount *= p.discount;
    }
    const Decision& first = pending_[static_cast<std::size_t>(pending_start_)];
    slot_discount[static_cast<std::size_t>(buffer.next_slot())] = static_cast<float>(discount);
    add_decision(first, sum, cost, r, buffer);
    pending_start_ = (pending_start_ + 1) % n;
    --pending_count_;
  }
}

void fold_slot_discounts(const Batch& batch, const std::vector<float>& slot_discount, Mat<float>& out) {
  for (Eigen::Index r = 0; r < batch.size(); ++r)
    out(r, 0) = 1.0f - slot_discount[static_cast<std::size_t>(batch.slot[static_cast<std::size_t>(r)])] *
                           (1.0f - batch.terminated(r, 0));
}

}  // namespace ag::rl
