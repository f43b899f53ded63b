#pragma once
// How an off-policy agent (SAC, TD3, DQN) turns environment steps into replay
// transitions: each decision's action is held for action_repeat steps (or
// until the episode ends) and becomes one transition with the discounted
// reward sum over the hold; with n_step > 1, consecutive decisions of one
// episode are joined n at a time. Each buffer slot's bootstrap discount is
// then gamma^k, k the environment steps its reward sum covers, kept in a
// per-slot list beside the buffer (empty when every transition is one step,
// whose discount is gamma).
//
// The agent chooses the actions (it owns the random stream); the assembly
// keeps the hold, the ring of finished decisions and writes the buffer.
// With action_repeat = n_step = 1 it stores each step's transition as it comes.
#include <aerograd/gym/env.hpp>
#include <aerograd/rl/replay_buffer.hpp>

#include <string>
#include <vector>

namespace ag::rl {

class StateVisitor;  // rl/agent_state.hpp

class DecisionAssembly {
 public:
  // One decision: the state it was taken in, its action as the buffer stores
  // it (a continuous agent's vector, or a discrete agent's index as one
  // value), the index (-1 for a continuous agent), the discounted sum of its
  // scaled rewards and gamma^(steps held).
  struct Decision {
    Eigen::VectorXd obs;
    Eigen::VectorXd action;
    double reward = 0;
    double discount = 1;
    int action_index = -1;
    double cost = 0;  // the discounted sum of its costs (with_cost)
  };

  // The arguments are the agent's validated config fields (action_repeat >= 1,
  // n_step >= 1); reward_scale multiplies each reward before it is summed.
  // obs_dim and act_dim are the buffer's (act_dim 1 for a discrete agent).
  // with_cost: each step's cost is summed like its reward (discounted, never
  // scaled) and stored in the buffer's cost column.
  DecisionAssembly(int action_repeat, int n_step, double gamma, double reward_scale, int obs_dim, int act_dim,
                   bool with_cost = false);

  // Whether transitions need their own bootstrap discount (n_step > 1 or
  // action_repeat > 1); otherwise each one bootstraps with gamma.
  bool variable_discount() const { return n_step_ > 1 || action_repeat_ > 1; }
  // The per-slot discount list for a buffer of `capacity` slots: `capacity`
  // zeros if variable_discount(), empty otherwise.
  std::vector<float> make_slot_discounts(long capacity) const;

  // True when the next step needs a new action (no hold in progress).
  bool deciding() const { return hold_left_ == 0; }
  // Starts a decision in state `obs` with a continuous action, held for
  // action_repeat steps.
  void begin(const Eigen::Ref<const Eigen::VectorXd>& obs, const Eigen::Ref<const Eigen::VectorXd>& action);
  // The same for a discrete agent's action index; the buffer (act_dim 1)
  // stores the index.
  void begin(const Eigen::Ref<const Eigen::VectorXd>& obs, int action_index);
  // The decision in progress: its continuous action, or its index.
  const Eigen::VectorXd& action() const { return decision_.action; }
  int action_index() const { return decision_.action_index; }
  // Adds one environment step's result to the decision in progress. When the
  // decision ends (its hold is over, or the episode ended) it is stored: at
  // once with n_step = 1, else into the ring, from which the buffer receives
  // the oldest decision's n-step transition once n are pending, and every
  // pending one at an episode's end. Returns whether the decision ended.
  // `cost` is the step's cost, summed only with_cost.
  bool record(const gym::Step& step, ReplayBuffer& buffer, std::vector<float>& slot_discount, double cost = 0);

  // Saves or restores the hold in progress and the ring under `name`
  // ("name.hold_left", "name.decision.*", "name.pending_start", ...),
  // refusing an impossible hold or ring position; `actions` is the number of
  // discrete actions (an index must lie in [-1, actions)), 0 for a
  // continuous agent.
  void visit_state(StateVisitor& v, const std::string& name, int actions);

 private:
  void store(const Decision& decision, const gym::Step& last, ReplayBuffer& buffer, std::vector<float>& slot_discount);

  int action_repeat_, n_step_;
  double gamma_, reward_scale_;
  bool with_cost_;
  std::vector<Decision> pending_;  // the ring of the last n_step finished decisions, allocated once
  int pending_start_ = 0, pending_count_ = 0;
  Decision decision_{};
  int hold_left_ = 0;
};

// The TD target's terminal mask with each slot's discount folded in:
// out(r) = 1 - slot_discount[slot r] (1 - terminated(r)), so that
// y = r + 1 * (1 - out) (...) bootstraps with gamma^k. `out` has the batch's rows.
void fold_slot_discounts(const Batch& batch, const std::vector<float>& slot_discount, Mat<float>& out);

}  // namespace ag::rl
