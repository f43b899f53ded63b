#include <aerograd/rl/replay_buffer.hpp>

namespace ag::rl {

ReplayBuffer::ReplayBuffer(Eigen::Index capacity, Eigen::Index obs_dim, Eigen::Index act_dim, bool with_cost) {
  if (capacity <= 0)
    throw std::invalid_argument("ReplayBuffer: capacity = " + std::to_string(capacity) + ": must be > 0");
  if (obs_dim <= 0)
    throw std::invalid_argument("ReplayBuffer: obs_dim = " + std::to_string(obs_dim) + ": must be > 0");
  if (act_dim <= 0)
    throw std::invalid_argument("ReplayBuffer: act_dim = " + std::to_string(act_dim) + ": must be > 0");
  obs_.setZero(capacity, obs_dim);
  action_.setZero(capacity, act_dim);
  next_obs_.setZero(capacity, obs_dim);
  reward_.setZero(capacity);
  terminated_.setZero(capacity);
  truncated_.setZero(capacity);
  if (with_cost) cost_.setZero(capacity);
  action_index_.assign(static_cast<std::size_t>(capacity), -1);
}

void ReplayBuffer::check_vector(const char* what, Eigen::Index rows, Eigen::Index cols, Eigen::Index want) {
  if ((rows != 1 && cols != 1) || rows * cols != want)
    throw std::invalid_argument(std::string("ReplayBuffer::add: ") + what + " is " + std::to_string(rows) + "x" +
                                std::to_string(cols) + ", expected a vector of " + std::to_string(want) +
                                " values");
}

Batch ReplayBuffer::make_batch(Eigen::Index batch) const {
  if (batch <= 0)
    throw std::invalid_argument("ReplayBuffer::make_batch: batch = " + std::to_string(batch) + ": must be > 0");
  Batch b;
  b.obs.setZero(batch, obs_dim());
  b.action.setZero(batch, act_dim());
  b.reward.setZero(batch, 1);
  b.next_obs.setZero(batch, obs_dim());
  b.terminated.setZero(batch, 1);
  b.truncated.setZero(batch, 1);
  if (with_cost()) b.cost.setZero(batch, 1);
  b.action_index.assign(static_cast<std::size_t>(batch), -1);
  b.slot.assign(static_cast<std::size_t>(batch), -1);
  return b;
}

void ReplayBuffer::sample(Eigen::Index batch, Rng& rng, Batch& out) const {
  if (batch <= 0)
    throw std::invalid_argument("ReplayBuffer::sample: batch = " + std::to_string(batch) + ": must be > 0");
  if (size_ == 0) throw std::invalid_argument("ReplayBuffer::sample: the buffer is empty");
  // resize() is a no-op when the shape already matches, so a reused batch never allocates.
  out.obs.resize(batch, obs_dim());
  out.action.resize(batch, act_dim());
  out.reward.resize(batch, 1);
  out.next_obs.resize(batch, obs_dim());
  out.terminated.resize(batch, 1);
  out.truncated.resize(batch, 1);
  if (with_cost()) out.cost.resize(batch, 1);
  out.action_index.resize(static_cast<std::size_t>(batch));
  out.slot.resize(static_cast<std::size_t>(batch));
  // Every slot is drawn first (the same draws in the same order), and its
  // rows requested from memory as it is drawn: a large buffer lives in L3 or
  // DRAM, and copying slot by slot would wait for one set of misses after
  // another.
  for (Eigen::Index r = 0; r < batch; ++r) {
    const auto slot = static_cast<Eigen::Index>(rng.uniform_int(static_cast<std::uint64_t>(size_)));
    out.slot[static_cast<std::size_t>(r)] = static_cast<int>(slot);
#if defined(__GNUC__)
    __builtin_prefetch(obs_.row(slot).data());
    __builtin_prefetch(next_obs_.row(slot).data());
    __builtin_prefetch(action_.row(slot).data());
    __builtin_prefetch(reward_.data() + slot);
    __builtin_prefetch(terminated_.data() + slot);
#endif
  }
  for (Eigen::Index r = 0; r < batch; ++r) {
    const Eigen::Index slot = out.slot[static_cast<std::size_t>(r)];
    out.obs.row(r) = obs_.row(slot);
    out.action.row(r) = action_.row(slot);
    out.next_obs.row(r) = next_obs_.row(slot);
    out.reward(r, 0) = reward_(slot);
    out.terminated(r, 0) = terminated_(slot);
    out.truncated(r, 0) = truncated_(slot);
    if (with_cost()) out.cost(r, 0) = cost_(slot);
    out.action_index[static_cast<std::size_t>(r)] = action_index_[static_cast<std::size_t>(slot)];
  }
}

}  // namespace ag::rl
