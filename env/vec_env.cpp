#include <aerograd/env/vec_env.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace ag::env {

VecEnv::VecEnv(int n, EnvConfig config, std::uint64_t seed) {
  if (n < 1) throw std::invalid_argument("VecEnv: n = " + std::to_string(n) + ": must be >= 1");
  config.validate();
  // Its batches have the contract's 16 columns; the tilted rays' wider
  // observation is DroneEnv's and DroneGymEnv's alone.
  if (config.tilted_rays)
    throw std::invalid_argument("VecEnv: EnvConfig.tilted_rays = true: not supported (batches hold the 16 contract "
                                "values); use DroneEnv or DroneGymEnv");
  envs_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) envs_.emplace_back(config, seed + static_cast<std::uint64_t>(i));
  reset();
}

ObsBatch VecEnv::reset(std::optional<std::uint64_t> seed) {
  obs_.resize(size(), kObsDim);
  for (int i = 0; i < size(); ++i) {
    const auto copy_seed = seed ? std::optional<std::uint64_t>(*seed + static_cast<std::uint64_t>(i)) : std::nullopt;
    obs_.row(i) = envs_[static_cast<std::size_t>(i)].reset(copy_seed).obs.transpose();
  }
  return obs_;
}

void VecEnv::reset_into(std::span<double> obs, std::optional<std::uint64_t> seed) {
  const auto n = static_cast<std::size_t>(size());
  if (obs.size() != n * kObsDim)
    throw std::invalid_argument("VecEnv::reset_into: obs holds " + std::to_string(obs.size()) + " values: must be " +
                                std::to_string(n * kObsDim));
  for (std::size_t i = 0; i < n; ++i) {
    const auto copy_seed = seed ? std::optional<std::uint64_t>(*seed + i) : std::nullopt;
    obs_.row(static_cast<Eigen::Index>(i)) = envs_[i].reset(copy_seed).obs.transpose();
    for (int j = 0; j < kObsDim; ++j) obs[i * kObsDim + j] = obs_(static_cast<Eigen::Index>(i), j);
  }
}

VecStepResult VecEnv::step(const Eigen::Ref<const Eigen::MatrixXd>& actions) {
  const int n = size();
  if (actions.rows() != n || actions.cols() != kActDim)
    throw std::invalid_argument("VecEnv::step: actions are " + std::to_string(actions.rows()) + " x " +
                                std::to_string(actions.cols()) + ": must be " + std::to_string(n) + " x 3");
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < kActDim; ++j) {
      if (!std::isfinite(actions(i, j)))
        throw std::invalid_argument("VecEnv::step: actions(" + std::to_string(i) + ", " + std::to_string(j) +
                                    ") = " + std::to_string(actions(i, j)) + ": must be finite");
    }
  }
  VecStepResult out;
  out.obs.resize(n, kObsDim);
  out.final_obs = ObsBatch::Zero(n, kObsDim);
  out.rewards.resize(n);
  out.terminated.assign(static_cast<std::size_t>(n), 0);
  out.truncated.assign(static_cast<std::size_t>(n), 0);
  out.infos.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    DroneEnv& env = envs_[static_cast<std::size_t>(i)];
    const StepResult r = env.step(Vec3(actions(i, 0), actions(i, 1), actions(i, 2)));
    out.rewards(i) = r.reward;
    out.terminated[static_cast<std::size_t>(i)] = r.terminated;
    out.truncated[static_cast<std::size_t>(i)] = r.truncated;
    out.infos[static_cast<std::size_t>(i)] = r.info;
    if (r.terminated || r.truncated) {
      out.final_obs.row(i) = r.obs.transpose();
      out.obs.row(i) = env.reset().obs.transpose();
    } else {
      out.obs.row(i) = r.obs.transpose();
    }
  }
  obs_ = out.obs;
  return out;
}

void VecEnv::step_into(std::span<const double> actions, const VecStepBuffers& out) {
  const auto n = static_cast<std::size_t>(size());
  if (actions.size() != n * kActDim)
    throw std::invalid_argument("VecEnv::step_into: actions hold " + std::to_string(actions.size()) +
                                " values: must be " + std::to_string(n) + " x 3");
  for (std::size_t k = 0; k < actions.size(); ++k) {
    if (!std::isfinite(actions[k]))
      throw std::invalid_argument("VecEnv::step: actions(" + std::to_string(k / kActDim) + ", " +
                                  std::to_string(k % kActDim) + ") = " + std::to_string(actions[k]) +
                                  ": must be finite");
  }
  auto put = [](auto* array, std::size_t i, auto value) {
    if (array) array[i] = static_cast<std::remove_pointer_t<decltype(array)>>(value);
  };
  for (std::size_t i = 0; i < n; ++i) {
    DroneEnv& env = envs_[i];
    const StepResult r = env.step(Vec3(actions[i * kActDim], actions[i * kActDim + 1], actions[i * kActDim + 2]));
    const bool ended = r.terminated || r.truncated;
    put(out.rewards, i, r.reward);
    put(out.terminated, i, r.terminated);
    put(out.truncated, i, r.truncated);
    put(out.success, i, r.info.success);
    put(out.crash, i, r.info.crash);
    put(out.out_of_bounds, i, r.info.out_of_bounds);
    put(out.depleted, i, r.info.depleted);
    put(out.battery_used, i, r.info.battery_used);
    put(out.goal_distance, i, r.info.goal_distance);
    put(out.battery_drain, i, r.info.battery_drain);
    put(out.steps, i, r.info.step);
    put(out.r_step, i, r.info.terms.step);
    put(out.r_progress, i, r.info.terms.progress);
    put(out.r_energy, i, r.info.terms.energy);
    put(out.r_terminal, i, r.info.terms.terminal);
    if (out.final_obs) {
      for (int j = 0; j < kObsDim; ++j) out.final_obs[i * kObsDim + j] = ended ? r.obs(j) : 0.0;
    }
    const Observation& next = ended ? env.reset().obs : r.obs;
    obs_.row(static_cast<Eigen::Index>(i)) = next.transpose();
    if (out.obs) {
      for (int j = 0; j < kObsDim; ++j) out.obs[i * kObsDim + j] = next(j);
    }
  }
}

}  // namespace ag::env
