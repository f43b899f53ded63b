#pragma once
// N independent copies of DroneEnv stepped together, with auto-reset: the
// copy i is seeded with seed + i, and a copy whose episode ends is reset at
// once, its last observation of the ended episode reported separately (like
// Gymnasium's final_observation), so the returned observation is always the
// one the next action acts on.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "env/drone_env.hpp"

namespace ag::env {

// Rows are the copies (row-major so one copy's observation is contiguous).
using ObsBatch = Eigen::Matrix<double, Eigen::Dynamic, kObsDim, Eigen::RowMajor>;

struct VecStepResult {
  ObsBatch obs;                     // N x 16: observation for the next action
  Eigen::VectorXd rewards;          // N
  std::vector<char> terminated;     // N, 0/1
  std::vector<char> truncated;      // N, 0/1
  ObsBatch final_obs;               // N x 16: row i valid where the episode ended
  std::vector<StepInfo> infos;      // N: the info of the step just taken
};

class VecEnv {
 public:
  // Throws std::invalid_argument for n < 1 or an invalid config. Every copy
  // is reset at construction.
  VecEnv(int n, EnvConfig config, std::uint64_t seed);

  // Resets every copy (continuing their streams); returns N x 16.
  ObsBatch reset();

  // actions: N x 3, one action u per copy. Every row is checked before any
  // copy steps, so a bad row leaves all copies untouched.
  VecStepResult step(const Eigen::Ref<const Eigen::MatrixXd>& actions);

  int size() const { return static_cast<int>(envs_.size()); }
  const DroneEnv& env(int i) const { return envs_.at(static_cast<std::size_t>(i)); }
  const ObsBatch& observations() const { return obs_; }

 private:
  std::vector<DroneEnv> envs_;
  ObsBatch obs_;
};

}  // namespace ag::env
