#include "env/vec_env.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::env {

VecEnv::VecEnv(int n, EnvConfig config, std::uint64_t seed) {
  if (n < 1) throw std::invalid_argument("VecEnv: n = " + std::to_string(n) + ": must be >= 1");
  config.validate();
  envs_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) envs_.emplace_back(config, seed + static_cast<std::uint64_t>(i));
  reset();
}

ObsBatch VecEnv::reset() {
  obs_.resize(size(), kObsDim);
  for (int i = 0; i < size(); ++i) obs_.row(i) = envs_[static_cast<std::size_t>(i)].reset().obs.transpose();
  return obs_;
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

}  // namespace ag::env
