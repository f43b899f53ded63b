#pragma once
// Proximal Policy Optimisation with GAE (paper 2.4.2, Table 4) on the tape.
//
// For a Box action space the policy is a diagonal Gaussian: mean =
// tanh(actor(s)), log sigma fixed at -0.5 (the paper) or a learnable
// state-independent (1, m) parameter. An action is sampled as
// z = mean + sigma eps; the environment receives clip(z, -1, 1), rescaled to
// its box (rl/box_action.hpp), but the stored log-probability is that of the
// unclipped z, so the ratio of the update is the ratio of the densities that
// generated it. For a Discrete action space the policy is categorical:
// actor(s) are the logits of the n actions (CleanRL's ppo.py), the entropy
// that of the softmax, state by state.
//
// GAE bootstraps through a time-limit truncation (V of the final observation,
// kept before the reset) and stops only at a true terminal.
// docs/algorithms_dqn_ppo.md gives the pseudo-code and the provenance of
// every number.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/gym/env.hpp>
#include <aerograd/nn/init.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/box_action.hpp>
#include <aerograd/rl/config_fields.hpp>
#include <aerograd/rl/lagrange.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ag::rl {

// PPO's fields, and the cost budget of PPO-Lag (rl/lagrange.hpp; off by default).
struct PpoConfig : LagrangianConfig {
  std::vector<int> hidden = {128, 128};  // actor obs -> hidden -> actions, critic obs -> hidden -> 1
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
  // Multiplies every reward before GAE. The drone's terminal rewards
  // (+-100..300) make value errors of order 1e4, whose gradient then
  // dominates the shared norm clip; 1 keeps the paper's scale.
  double reward_scale = 1.0;
  double log_std_init = -0.5;            // a Box action space's Gaussian
  bool learn_log_std = false;            // true: the (1, m) log sigma is trained with the rest
  // he: the paper's code; orthogonal: gain sqrt(2) hidden, 0.01 policy head, 1 value head.
  nn::Init init = nn::Init::he;

  // Table 4 where it speaks, SB3/CleanRL where it is silent; rl/presets.cpp,
  // with every other preset.
  static PpoConfig paper();
  // The drone study's frozen tuned preset (rl/presets.cpp says which and why; docs/tuning.md).
  static PpoConfig tuned();
  // tuned() with the Lagrangian cost budget (PPO-Lag; docs/tuning.md).
  static PpoConfig tuned_lag();

  // Throws std::invalid_argument naming the field and the allowed range.
  void validate() const { validate_fields(*this, "PpoConfig"); }

  template <class Config, class V>
  static void fields(Config& c, V& v) {
    v.field("hidden", c.hidden, hidden_layers());
    v.field("n_steps", c.n_steps, greater_than(0));
    v.field("epochs", c.epochs, greater_than(0));
    v.field("minibatch_size", c.minibatch_size);
    v.check(c.minibatch_size >= 2 && c.minibatch_size <= c.n_steps, "minibatch_size", c.minibatch_size,
            "must be in [2, n_steps]");
    v.field("gamma", c.gamma, in_range(0, 1));
    v.field("gae_lambda", c.gae_lambda, in_range(0, 1));
    v.field("clip_range", c.clip_range, rule([](double x) { return x > 0 && x < 1; }, "must be in (0, 1)"));
    v.field("entropy_coef", c.entropy_coef, non_negative_finite());
    v.field("value_coef", c.value_coef, non_negative_finite());
    v.field("grad_clip_norm", c.grad_clip_norm, non_negative_finite("0 = off"));
    v.field("lr", c.lr, positive_finite());
    v.field("normalize_advantages", c.normalize_advantages);
    v.field("reward_scale", c.reward_scale, positive_finite());
    v.field("log_std_init", c.log_std_init, in_range(-20, 2));
    v.field("learn_log_std", c.learn_log_std);
    v.field("init", c.init, init_names());
    LagrangianConfig::fields(c, v);
  }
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
  Var<T> entropy;  // Gaussian: sum_j (log sigma_j + 1/2 log(2 pi e)); categorical: mean_s H(pi(.|s))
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

// The PPO loss of a categorical policy on a minibatch: the actor's outputs
// are the logits of the actions, log pi(a|s) = log_softmax(logits)[a] with a
// = action_index (n), and the entropy is the batch mean of
// -sum_a pi(a|s) log pi(a|s). batch.actions is not read.
template <class T>
PpoLoss<T> ppo_categorical_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& critic, const PpoBatch<T>& batch,
                                std::span<const int> action_index, const PpoLossOptions<T>& options);

// PPO-Lag's advantage, OmniSafe's ppo_lag convention: (A_r - lambda A_c) /
// (1 + lambda), A_c centred (its mean subtracted, not scaled: the cost's size
// is what lambda weighs), A_r as the caller normalised it. (n, 1) each.
template <class T>
Mat<T> lagrangian_advantage(const Mat<T>& reward_advantage, const Mat<T>& cost_advantage, T lambda);

// PPO-Lag's cost value loss, mean (Vc(s) - R_c)^2, R_c the cost's GAE return.
template <class T>
Var<T> ppo_cost_value_loss(Tape<T>& tape, nn::MLP<T>& cost_critic, const Mat<T>& obs, const Mat<T>& cost_returns);

class PpoAgent final : public Agent {
 public:
  // The actor maps an observation of the Box observation space to the mean
  // of each component of a bounded Box action space, or to the logits of a
  // Discrete one; the critic to one value.
  PpoAgent(PpoConfig config, const gym::Box& observation_space, const gym::Space& action_space, std::uint64_t seed);
  PpoAgent(const PpoAgent&) = delete;  // the optimiser points into the networks
  PpoAgent& operator=(const PpoAgent&) = delete;

  std::string name() const override { return "ppo"; }
  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  // clip(mean(obs), -1, 1) rescaled to the box, or the likeliest action; tape-free.
  const gym::Action& act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) override;
  void train(gym::Env& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  // With lagrangian: lagrange_multiplier and cost_estimate (rl/lagrange.hpp);
  // empty otherwise.
  Diagnostics diagnostics(const TaskProbe& task = {}) override;

  // The update on the rollout collected so far (n_steps rows, or fewer):
  // advantages, then `epochs` passes of shuffled minibatches. Empties the rollout.
  void update();
  // One minibatch step on the given rows of the current rollout; returns the total loss.
  float update_minibatch(std::span<const int> rows);

  long updates_done() const { return updates_; }
  int rollout_size() const { return filled_; }
  bool discrete() const { return discrete_; }
  const PpoConfig& config() const { return config_; }
  nn::MLP<float>& actor() { return actor_; }
  nn::MLP<float>& critic() { return critic_; }
  Parameter<float>& log_std() { return log_std_; }
  // PPO-Lag (config().lagrangian): the cost critic Vc(s) and the multiplier; null otherwise.
  nn::MLP<float>* cost_critic() { return cost_critic_ ? &*cost_critic_ : nullptr; }
  const LagrangeMultiplier* lagrange() const { return lagrange_ ? &*lagrange_ : nullptr; }
  // Diagnostics of the last minibatch step.
  struct Stats {
    float policy_loss = 0, value_loss = 0, entropy = 0, clip_fraction = 0;
  };
  const Stats& last_stats() const { return stats_; }

 private:
  void compute_advantages();
  // The sampled action of the current row t (the rollout's action columns
  // and its log-probability), into action_ for the environment.
  float sample_action(int t);

  PpoConfig config_;
  gym::Box observation_space_;
  gym::Space action_space_;
  bool discrete_;
  int obs_dim_, act_dim_;  // act_dim_: the Box's components, or the Discrete's actions
  std::optional<BoxAction> box_action_;  // a Box action space's rescaling
  Rng init_rng_, sample_rng_, shuffle_rng_;
  nn::MLP<float> actor_, critic_;
  Parameter<float> log_std_;  // a Box action space's (1, m) log sigma
  nn::Adam<float> adam_;
  std::vector<Parameter<float>*> trained_;  // what Adam and the clip see
  Tape<float> tape_;
  PpoLossOptions<float> loss_options_;

  // The rollout, one row per environment step (a discrete action is stored
  // as its index, one column).
  Mat<float> obs_, actions_, log_prob_;
  std::vector<float> reward_, value_, next_value_, advantage_, return_;
  std::vector<std::uint8_t> terminated_, done_;
  int filled_ = 0;

  // Minibatch and act-time workspaces.
  std::vector<int> order_, mb_index_;
  Mat<float> mb_obs_, mb_actions_, mb_log_prob_, mb_adv_, mb_ret_;
  Mat<float> obs_row_, mean_row_, value_row_;
  Eigen::VectorXd u_;   // a Box action in [-1, 1]^m before the rescaling
  gym::Action action_;  // act_deterministic()'s result, and the step's action in training
  Stats stats_;

  long steps_ = 0, updates_ = 0;
  // The episode in progress.
  EpisodeProgress episode_;
  bool have_value_ = false;  // current_value_ is V(episode_.obs) under the current critic
  float current_value_ = 0;
  long episodes_ = 0;

  // PPO-Lag only (built last, so that the unconstrained agent is what it was
  // before it existed): the cost critic and its own optimiser (the shared
  // norm clip of the policy and value stays as it was), the multiplier, the
  // rollout's costs and their GAE, Vc of the current observation.
  std::optional<nn::MLP<float>> cost_critic_;
  std::unique_ptr<nn::Adam<float>> cost_adam_;
  std::optional<LagrangeMultiplier> lagrange_;
  std::vector<float> cost_, cost_value_, cost_next_value_, cost_advantage_, cost_return_;
  Mat<float> mb_cost_adv_, mb_cost_ret_;
  Tape<float> cost_tape_;
  float current_cost_value_ = 0;
};

}  // namespace ag::rl
