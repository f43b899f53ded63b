#pragma once
// N independent copies of DroneEnv stepped together, with auto-reset: the
// copy i is seeded with seed + i, and a copy whose episode ends is reset at
// once, its last observation of the ended episode reported separately (like
// Gymnasium's final_observation), so the returned observation is always the
// one the next action acts on.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include <aerograd/env/drone_env.hpp>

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

// Where VecEnv::step_into writes, for callers that keep their own arrays
// (the Python module's preallocated numpy arrays). Each pointer holds N
// values (obs and final_obs: N x 16, row-major) or is null when not wanted.
struct VecStepBuffers {
  double* obs = nullptr;             // observation for the next action
  double* rewards = nullptr;
  std::uint8_t* terminated = nullptr;  // 0/1
  std::uint8_t* truncated = nullptr;   // 0/1
  double* final_obs = nullptr;       // the ended episode's last observation; zero rows elsewhere
  // The info of the step just taken (StepInfo's fields).
  std::uint8_t* success = nullptr;
  std::uint8_t* crash = nullptr;
  std::uint8_t* out_of_bounds = nullptr;
  std::uint8_t* depleted = nullptr;
  double* battery_used = nullptr;
  double* goal_distance = nullptr;
  double* battery_drain = nullptr;
  std::int32_t* steps = nullptr;     // t' (for an ended episode: its length)
  double* r_step = nullptr;
  double* r_progress = nullptr;
  double* r_energy = nullptr;
  double* r_terminal = nullptr;
};

class VecEnv {
 public:
  // Throws std::invalid_argument for n < 1 or an invalid config. Every copy
  // is reset at construction.
  VecEnv(int n, EnvConfig config, std::uint64_t seed);

  // Resets every copy (continuing their streams; with a seed, copy i
  // restarts both streams from seed + i); returns N x 16.
  ObsBatch reset(std::optional<std::uint64_t> seed = std::nullopt);
  // The same into `obs` (N x 16 row-major, N * 16 values); allocates nothing.
  void reset_into(std::span<double> obs, std::optional<std::uint64_t> seed = std::nullopt);

  // actions: N x 3, one action u per copy. Every row is checked before any
  // copy steps, so a bad row leaves all copies untouched.
  VecStepResult step(const Eigen::Ref<const Eigen::MatrixXd>& actions);

  // step() without allocating: actions are N x 3 row-major (N * 3 values),
  // checked like step()'s before any copy steps; results go to `out`.
  void step_into(std::span<const double> actions, const VecStepBuffers& out);

  int size() const { return static_cast<int>(envs_.size()); }
  const DroneEnv& env(int i) const { return envs_.at(static_cast<std::size_t>(i)); }
  const ObsBatch& observations() const { return obs_; }

 private:
  std::vector<DroneEnv> envs_;
  ObsBatch obs_;
};

}  // namespace ag::env
