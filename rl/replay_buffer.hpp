#pragma once
// The experience replay buffer shared by the off-policy agents (DQN, SAC, TD3).
//
// Storage is contiguous and sized once at construction: one row per
// transition in row-major float matrices, so add() and the gather in sample()
// copy whole rows and nothing is allocated after construction.
//
// Terminated and truncated are stored apart. A TD target bootstraps through a
// time-limit truncation and stops only at a true terminal, so targets use
// (1 - terminated) and never read truncated for that purpose; truncated is
// kept for diagnostics and for algorithms that need episode boundaries.
//
// A cost column (with_cost: the Lagrangian agents, rl/lagrange.hpp) stores
// each transition's cost beside its reward, sampled with it into Batch::cost;
// without it nothing about the buffer changes, its checkpoint included.
//
// Discrete actions (DQN): construct with act_dim = 1 and use the add()
// overload taking an int; the index is stored both as a float in the action
// column and as an int in `action_index`, which sample() copies into
// Batch::action_index (ready for gather_rows). Continuous adds store -1 there.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/random/rng.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ag::rl {

class StateVisitor;  // rl/agent_state.hpp

// One sampled minibatch, rows = transitions. Allocate it once with
// ReplayBuffer::make_batch (or size it yourself) and reuse it: sample() writes
// into it in place.
struct Batch {
  Mat<float> obs;          // (n, obs_dim)
  Mat<float> action;       // (n, act_dim)
  Mat<float> reward;       // (n, 1)
  Mat<float> next_obs;     // (n, obs_dim)
  Mat<float> terminated;   // (n, 1), 1 = true terminal: no bootstrap
  Mat<float> truncated;    // (n, 1), 1 = time limit: bootstrap anyway
  Mat<float> cost;         // (n, 1) with a cost column (ReplayBuffer's with_cost), else empty
  std::vector<int> action_index;  // (n): discrete action, -1 for continuous transitions
  std::vector<int> slot;          // (n): the buffer slots sampled

  Eigen::Index size() const { return obs.rows(); }
};

class ReplayBuffer {
 public:
  using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  // Throws std::invalid_argument unless capacity, obs_dim and act_dim are all > 0.
  ReplayBuffer(Eigen::Index capacity, Eigen::Index obs_dim, Eigen::Index act_dim, bool with_cost = false);

  // Stores one transition, overwriting the oldest once full. obs, next_obs and
  // action are vectors (row or column, any scalar type) of the buffer's sizes;
  // a size mismatch throws std::invalid_argument. `cost` is stored only with
  // a cost column.
  template <class O, class A, class O2>
  void add(const Eigen::MatrixBase<O>& obs, const Eigen::MatrixBase<A>& action, double reward,
           const Eigen::MatrixBase<O2>& next_obs, bool terminated, bool truncated, double cost = 0) {
    check_vector("obs", obs.rows(), obs.cols(), obs_dim());
    check_vector("action", action.rows(), action.cols(), act_dim());
    check_vector("next_obs", next_obs.rows(), next_obs.cols(), obs_dim());
    const Eigen::Index i = next_;
    for (Eigen::Index k = 0; k < obs_dim(); ++k) obs_(i, k) = static_cast<float>(obs.derived().coeff(k));
    for (Eigen::Index k = 0; k < act_dim(); ++k) action_(i, k) = static_cast<float>(action.derived().coeff(k));
    for (Eigen::Index k = 0; k < obs_dim(); ++k)
      next_obs_(i, k) = static_cast<float>(next_obs.derived().coeff(k));
    finish_add(i, reward, terminated, truncated, -1, cost);
  }

  // Discrete action: requires act_dim == 1 and index >= 0.
  template <class O, class O2>
  void add(const Eigen::MatrixBase<O>& obs, int action_index, double reward, const Eigen::MatrixBase<O2>& next_obs,
           bool terminated, bool truncated, double cost = 0) {
    if (act_dim() != 1)
      throw std::invalid_argument("ReplayBuffer::add: a discrete action index needs act_dim = 1, the buffer has " +
                                  std::to_string(act_dim()));
    if (action_index < 0)
      throw std::invalid_argument("ReplayBuffer::add: action index " + std::to_string(action_index) +
                                  " must be >= 0");
    check_vector("obs", obs.rows(), obs.cols(), obs_dim());
    check_vector("next_obs", next_obs.rows(), next_obs.cols(), obs_dim());
    const Eigen::Index i = next_;
    for (Eigen::Index k = 0; k < obs_dim(); ++k) obs_(i, k) = static_cast<float>(obs.derived().coeff(k));
    action_(i, 0) = static_cast<float>(action_index);
    for (Eigen::Index k = 0; k < obs_dim(); ++k)
      next_obs_(i, k) = static_cast<float>(next_obs.derived().coeff(k));
    finish_add(i, reward, terminated, truncated, action_index, cost);
  }

  // Draws `batch` slots uniformly with replacement among the filled ones and
  // copies them into `out`. `out` is resized only if its shape differs (so a
  // batch from make_batch(batch) is never reallocated). Throws
  // std::invalid_argument if the buffer is empty or batch <= 0.
  void sample(Eigen::Index batch, Rng& rng, Batch& out) const;

  // A Batch shaped for `batch` rows of this buffer.
  Batch make_batch(Eigen::Index batch) const;

  Eigen::Index size() const { return size_; }
  Eigen::Index capacity() const { return obs_.rows(); }
  Eigen::Index obs_dim() const { return obs_.cols(); }
  Eigen::Index act_dim() const { return action_.cols(); }
  bool empty() const { return size_ == 0; }
  bool with_cost() const { return cost_.size() > 0; }
  // Forgets every transition (keeps the memory).
  void clear() {
    size_ = 0;
    next_ = 0;
  }

  // Read-only views of the storage, slot-indexed (slot order is not age
  // order once the ring has wrapped; the next write goes to next_slot()).
  const RowMat& obs() const { return obs_; }
  const RowMat& action() const { return action_; }
  const RowMat& next_obs() const { return next_obs_; }
  const Eigen::VectorXf& reward() const { return reward_; }
  const Eigen::VectorXf& terminated() const { return terminated_; }
  const Eigen::VectorXf& truncated() const { return truncated_; }
  const Eigen::VectorXf& cost() const { return cost_; }  // empty without a cost column
  const std::vector<int>& action_index() const { return action_index_; }
  Eigen::Index next_slot() const { return next_; }

  // Saves or restores the filled slots and the ring position under `name`.
  void visit_state(StateVisitor& v, const std::string& name);

 private:
  static void check_vector(const char* what, Eigen::Index rows, Eigen::Index cols, Eigen::Index want);
  void finish_add(Eigen::Index slot, double reward, bool terminated, bool truncated, int action_index, double cost) {
    reward_(slot) = static_cast<float>(reward);
    if (with_cost()) cost_(slot) = static_cast<float>(cost);
    terminated_(slot) = terminated ? 1.0f : 0.0f;
    truncated_(slot) = truncated ? 1.0f : 0.0f;
    action_index_[static_cast<std::size_t>(slot)] = action_index;
    next_ = (next_ + 1) % capacity();
    if (size_ < capacity()) ++size_;
  }

  RowMat obs_, action_, next_obs_;
  Eigen::VectorXf reward_, terminated_, truncated_;
  Eigen::VectorXf cost_;  // empty without a cost column
  std::vector<int> action_index_;
  Eigen::Index size_ = 0;
  Eigen::Index next_ = 0;
};

}  // namespace ag::rl
