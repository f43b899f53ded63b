#pragma once
// Proximal Policy Optimisation with GAE (paper 2.4.2, Table 4) on the tape.
//
// The policy is a diagonal Gaussian: mean = tanh(actor(s)), log sigma fixed
// at -0.5 (the paper) or a learnable state-independent 1x3 parameter. An
// action is sampled as z = mean + sigma eps; the environment receives
// clip(z, -1, 1) but the stored log-probability is that of the unclipped z,
// so the ratio of the update is the ratio of the densities that generated it.
//
// GAE bootstraps through a time-limit truncation (V of the final observation,
// kept before the reset) and stops only at a true terminal.
// docs/algorithms_dqn_ppo.md gives the pseudo-code and the provenance of
// every number.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/nn/init.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ag::rl {

struct PpoConfig {
  std::vector<int> hidden = {128, 128};  // actor 16 -> hidden -> 3 (tanh), critic 16 -> hidden -> 1
  int n_steps = 2048;                    // rollout length (decided)
  int epochs = 10;                       // (decided)
  int minibatch_size = 64;               // (decided)
  double gamma = 0.99;
  double gae_lambda = 0.95;
  double clip_range = 0.2;
  double entropy_coef = 0.01;
  double value_coef = 0.5;               // (decided)
  double grad_clip_norm = 0.5;            // (decided); 0: no clipping
  double lr = 3e-4;
  bool normalize_advantages = true;      // per minibatch (decided)
  // Multiplies every reward before GAE. The terminal rewards (+-100..300)
  // make value errors of order 1e4, whose gradient then dominates the shared
  // norm clip; 1 keeps the paper's scale.
  double reward_scale = 1.0;
  double log_std_init = -0.5;
  bool learn_log_std = false;            // true: a 1x3 Parameter trained with the rest
  // he: the paper's code; orthogonal: gain sqrt(2) hidden, 0.01 policy head, 1 value head.
  nn::Init init = nn::Init::he;

  // Table 4 where it speaks, SB3/CleanRL where it is silent.
  static PpoConfig paper();
  // The best setting found for this task (rl/ppo.cpp says which and why; docs/tuning.md).
  static PpoConfig tuned();

  // Throws std::invalid_argument naming the field and the allowed range.
  void validate() const;
};

// A rollout of n steps as GAE reads it. For step t: reward[t], value[t] =
// V(s_t), next_value[t] = V(s'_t) of the observation the step produced (the
// final observation when it was truncated; ignored when it terminated),
// terminated[t] (true terminal), done[t] (terminated or truncated: the
// episode does not continue into step t+1).
struct GaeRollout {
  std::span<const float> reward;
  std::span<const float> value;
  std::span<const float> next_value;
  std::span<const std::uint8_t> terminated;
  std::span<const std::uint8_t> done;
};

struct GaeOptions {
  double gamma = 0.99;
  double lambda = 0.95;
};

// Generalised advantage estimation over a rollout of n steps:
//   delta_t = r_t + gamma (1 - terminated_t) next_value_t - value_t
//   A_t     = delta_t + gamma lambda (1 - done_t) A_{t+1},  A_n = 0
//   return_t = A_t + value_t
// into advantage and returns (n each). Spans must have equal sizes
// (std::invalid_argument otherwise).
void compute_gae(const GaeRollout& rollout, const GaeOptions& options, std::span<float> advantage,
                 std::span<float> returns);

template <class T>
struct PpoLossOptions {
  T clip_range = T(0.2);
  T value_coef = T(0.5);
  T entropy_coef = T(0.01);
};

template <class T>
struct PpoLoss {
  Var<T> total;    // policy + value_coef * value - entropy_coef * entropy
  Var<T> policy;   // -mean min(rho A, clip(rho, 1 - eps, 1 + eps) A)
  Var<T> value;    // mean (V(s) - R)^2
  Var<T> entropy;  // sum_j (log sigma_j + 1/2 log(2 pi e))
  Var<T> ratio;    // rho, (n, 1)
};

// A minibatch of n rollout rows: obs (n, obs_dim), actions (n, act_dim)
// (the unclipped samples), and old_log_prob, advantages, returns (n, 1).
template <class T>
struct PpoBatch {
  const Mat<T>& obs;
  const Mat<T>& actions;
  const Mat<T>& old_log_prob;
  const Mat<T>& advantages;
  const Mat<T>& returns;
};

// The PPO loss on a minibatch. log_std is a (1, act_dim) node: tape.param of
// a learnable parameter, or a constant. The actor's output (its output
// activation included) is the mean.
template <class T>
PpoLoss<T> ppo_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& critic, Var<T> log_std, const PpoBatch<T>& batch,
                    const PpoLossOptions<T>& options);

class PpoAgent final : public Agent {
 public:
  PpoAgent(PpoConfig config, std::uint64_t seed);
  PpoAgent(const PpoAgent&) = delete;  // the optimiser points into the networks
  PpoAgent& operator=(const PpoAgent&) = delete;

  std::string name() const override { return "ppo"; }
  // clip(mean(obs), -1, 1), tape-free.
  env::Vec3 act_deterministic(const env::Observation& obs) override;
  void train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp

  // The update on the rollout collected so far (n_steps rows, or fewer):
  // advantages, then `epochs` passes of shuffled minibatches. Empties the rollout.
  void update();
  // One minibatch step on the given rows of the current rollout; returns the total loss.
  float update_minibatch(std::span<const int> rows);

  long updates_done() const { return updates_; }
  int rollout_size() const { return filled_; }
  const PpoConfig& config() const { return config_; }
  nn::MLP<float>& actor() { return actor_; }
  nn::MLP<float>& critic() { return critic_; }
  Parameter<float>& log_std() { return log_std_; }
  // Diagnostics of the last minibatch step.
  struct Stats {
    float policy_loss = 0, value_loss = 0, entropy = 0, clip_fraction = 0;
  };
  const Stats& last_stats() const { return stats_; }

 private:
  void compute_advantages();

  PpoConfig config_;
  Rng init_rng_, sample_rng_, shuffle_rng_;
  nn::MLP<float> actor_, critic_;
  Parameter<float> log_std_;
  nn::Adam<float> adam_;
  std::vector<Parameter<float>*> trained_;  // what Adam and the clip see
  Tape<float> tape_;
  PpoLossOptions<float> loss_options_;

  // The rollout, one row per environment step.
  Mat<float> obs_, actions_, log_prob_;
  std::vector<float> reward_, value_, next_value_, advantage_, return_;
  std::vector<std::uint8_t> terminated_, done_;
  int filled_ = 0;

  // Minibatch and act-time workspaces.
  std::vector<int> order_;
  Mat<float> mb_obs_, mb_actions_, mb_log_prob_, mb_adv_, mb_ret_;
  Mat<float> obs_row_, mean_row_, value_row_;
  Stats stats_;

  long steps_ = 0, updates_ = 0;
  // The episode in progress.
  env::Observation current_obs_ = env::Observation::Zero();
  bool have_value_ = false;  // current_value_ is V(current_obs_) under the current critic
  float current_value_ = 0;
  EpisodeRecord episode_;
  long episodes_ = 0;
};

}  // namespace ag::rl
