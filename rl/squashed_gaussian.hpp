#pragma once
// Acting with a squashed-Gaussian actor, as SAC and the agents built like it
// (REDQ, DroQ, CrossQ) do. The actor maps one observation to (mean, log sigma)
// per action dimension; the deterministic action is tanh(mean), the exploring
// one tanh(mean + sigma eps) with log sigma clamped to [lo, hi] and eps a
// standard normal from the agent's own stream, one draw per dimension in
// order. The losses' batched version of the same sample is
// sac_policy_sample (rl/sac.hpp).
#include <aerograd/autograd/tape.hpp>
#include <aerograd/gym/env.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/box_action.hpp>
#include <aerograd/rl/obs_scale.hpp>

#include <algorithm>
#include <cmath>

namespace ag::rl {

// m's entries as standard normals from rng, in storage order: a batch's
// reparameterisation noise.
inline void fill_normal(Mat<float>& m, Rng& rng) {
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = static_cast<float>(rng.normal());
}

// The one-row workspaces of acting and the last actions, so that an agent's
// act() and act_deterministic() allocate nothing.
class SquashedGaussianActing {
 public:
  SquashedGaussianActing(int obs_dim, int act_dim)
      : act_dim_(act_dim),
        obs_row_(Mat<float>::Zero(1, obs_dim)),
        actor_out_(Mat<float>::Zero(1, 2 * act_dim)),
        u_(Eigen::VectorXd::Zero(act_dim)),
        action_{Eigen::VectorXd::Zero(act_dim), -1} {}

  // tanh(mean) at obs (scaled as the actor was trained), as the environment's action.
  const gym::Action& deterministic(const nn::MLP<float>& actor, const ObsScale& scale, BoxAction& box,
                                   const Eigen::Ref<const Eigen::VectorXd>& obs) {
    actor_row(actor, scale, obs);
    for (int j = 0; j < act_dim_; ++j) u_(j) = std::tanh(static_cast<double>(actor_out_(0, j)));
    action_ = box.to_env(u_);
    return action_;
  }

  // tanh(mean + sigma eps) at obs, in [-1, 1]^m (what the replay buffer stores).
  const Eigen::VectorXd& sample(const nn::MLP<float>& actor, const ObsScale& scale,
                                const Eigen::Ref<const Eigen::VectorXd>& obs, float log_std_min, float log_std_max,
                                Rng& rng) {
    actor_row(actor, scale, obs);
    for (int j = 0; j < act_dim_; ++j) {
      const float sigma = std::exp(std::clamp(actor_out_(0, act_dim_ + j), log_std_min, log_std_max));
      u_(j) = std::tanh(static_cast<double>(actor_out_(0, j) + sigma * static_cast<float>(rng.normal())));
    }
    return u_;
  }

 private:
  void actor_row(const nn::MLP<float>& actor, const ObsScale& scale, const Eigen::Ref<const Eigen::VectorXd>& obs) {
    to_row(obs, obs_row_);
    scale.apply(obs_row_);
    actor.infer(obs_row_, actor_out_);
  }

  int act_dim_;
  Mat<float> obs_row_, actor_out_;
  Eigen::VectorXd u_;   // the last action in [-1, 1]^m: sample()'s result
  gym::Action action_;  // deterministic()'s result
};

}  // namespace ag::rl
