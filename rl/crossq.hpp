#pragma once
// CrossQ (Bhatt et al. 2024, "CrossQ: Batch Normalization in Deep
// Reinforcement Learning for Greater Sample Efficiency and Simplicity"):
// SAC without target networks, with batch-normalised critics. The critics
// see (s, a) and (s', a') in ONE forward pass in training mode, so that the
// batch statistics are those of the mixture of both; the output is split,
// the current half fits the target built from the next half, which is held
// fixed (stop-gradient). docs/algorithms.md gives the pseudo-code that
// crossq.cpp follows line by line.
//
// What is SAC's is SAC's: the squashed Gaussian policy (sac_policy_sample),
// the temperature loss (sac_alpha_loss), the temperature and log-sigma
// fields (CrossQConfig derives from SacConfig) and the environment loop
// (rl/off_policy.hpp).
//
// Batch normalisation here is BatchNorm (nn/layers.hpp, PyTorch's
// BatchNorm1d), the paper's first version; its final version and
// SB3-contrib use Batch Renormalization, which this library does not have.
// The actor is a plain MLP (SB3-contrib normalises the actor too; the paper
// normalises the critics, which is what the joint forward is about).
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/nn/init.hpp>
#include <aerograd/nn/layers.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/box_action.hpp>
#include <aerograd/rl/config_fields.hpp>
#include <aerograd/rl/decision_assembly.hpp>
#include <aerograd/rl/obs_scale.hpp>
#include <aerograd/rl/off_policy.hpp>
#include <aerograd/rl/replay_buffer.hpp>
#include <aerograd/rl/squashed_gaussian.hpp>
#include <aerograd/rl/sac.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ag::rl {

// SAC's fields (the shared off-policy ones, the temperature, log sigma's
// range) and CrossQ's own. `hidden` sizes the actor, `critic_hidden` the
// critics; `tau` is not used (there are no target networks).
struct CrossQConfig : SacConfig {
  std::vector<int> critic_hidden = {2048, 2048};  // the paper's wide critics
  int policy_delay = 3;       // the actor (and temperature) step every this many critic updates
  double adam_beta1 = 0.5;    // Adam's first-moment decay for every network (the paper's 0.5)
  double bn_momentum = 0.01;  // PyTorch's convention; the paper's Flax 0.99 is 1 - 0.01
  double bn_eps = 1e-3;

  // Bhatt et al.'s defaults on the project's paper preset for the task's
  // fields (replay, warm-up, gamma); rl/presets.cpp.
  static CrossQConfig paper();
  // The drone study's tuned preset (docs/tuning.md).
  static CrossQConfig tuned();
  void validate() const { validate_fields(*this, "CrossQConfig"); }

  template <class Config, class V>
  static void fields(Config& c, V& v) {
    SacConfig::fields(c, v);
    // SAC's cost budget (rl/lagrange.hpp) needs its cost critic, which this agent does not train.
    v.check(!c.lagrangian, "lagrangian", c.lagrangian, "is SAC's and PPO's only (crossq has no cost critic)");
    v.field("critic_hidden", c.critic_hidden, hidden_layers());
    v.field("policy_delay", c.policy_delay, at_least(1));
    v.field("adam_beta1", c.adam_beta1, rule([](double b) { return b >= 0 && b < 1; }, "in [0, 1)"));
    v.field("bn_momentum", c.bn_momentum, in_range(0, 1));
    v.field("bn_eps", c.bn_eps, greater_than(0));
  }
};

// ---- the critic

// Batch normalisation before every linear layer, the input's included
// (SB3-contrib's create_mlp with the norm as its pre-linear module, the
// paper's JAX code): BN -> Linear -> ReLU -> ... -> BN -> Linear(1). The
// linear layers are drawn as nn::MLP's; the norms are named
// "<name>.bn<i>", i the linear layer they precede.
template <class T>
class BatchNormCritic {
 public:
  BatchNormCritic(int in, const std::vector<int>& hidden, std::string name, Rng& rng, nn::Init init,
                  nn::BatchNormConfig norm);

  // Parameters as t.param; Mode::train normalises with the batch's statistics
  // and moves the running ones, Mode::eval reads the running ones.
  Var<T> forward(Tape<T>& t, Var<T> x, nn::Mode mode);
  // Parameters as t.frozen (the critic held fixed inside the actor's loss).
  Var<T> forward_frozen(Tape<T>& t, Var<T> x, nn::Mode mode);

  std::vector<Parameter<T>*> parameters();  // the linear layers' and the norms' gains and biases
  std::vector<Parameter<T>*> buffers();     // the norms' running statistics (state, not trained)
  const nn::MLP<T>& linear() const { return linear_; }                     // the linear layers
  const std::vector<nn::BatchNorm<T>>& norms() const { return norms_; }  // norms()[l] precedes linear layer l

 private:
  template <bool Frozen>
  Var<T> record(Tape<T>& t, Var<T> x, nn::Mode mode);

  nn::MLP<T> linear_;
  std::vector<nn::BatchNorm<T>> norms_;
};

// ---- the losses, for any scalar type

template <class T>
struct CrossQCritics {
  BatchNormCritic<T>& q1;
  BatchNormCritic<T>& q2;
};

// The joint forward and the critic loss:
//   a' ~ pi(.|s') (recorded under NoGradGuard, drawn with next_noise);
//   [Q_i(s, a); Q_i(s', a')] = Q_i([(s, a); (s', a')]) in Mode::train, one
//     batch of 2n rows: the batch statistics (and the running ones) are the
//     mixture's;
//   q_i = rows [0, n), q_i' = detach(rows [n, 2n));
//   y = r + gamma (1 - terminated) (min(q_1', q_2') - alpha log pi(a'|s'));
//   L = mse(q_1, y) + mse(q_2, y) (Huber with options.huber_delta > 0).
// Gradients reach the critics through the current half only (and through
// the batch statistics that half shares with the next one).
template <class T>
Var<T> crossq_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const CrossQCritics<T>& critics,
                          const TransitionBatch<T>& batch, const Mat<T>& next_noise, const SacLossOptions<T>& options);

// mean(alpha log pi(a|s) - min(Q1, Q2)(s, a)), a = tanh(mean + sigma noise),
// the critics recorded frozen in Mode::eval (running statistics). If
// log_pi_out is given it receives the (n, 1) log pi values.
template <class T>
Var<T> crossq_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, const CrossQCritics<T>& critics, const Mat<T>& obs,
                         const Mat<T>& noise, const SacLossOptions<T>& options, Mat<T>* log_pi_out = nullptr);

// ---- the agent (float)

class CrossQAgent : public Agent {
 public:
  static constexpr std::uint64_t kRngStream = 0xC055;

  // Sized from the spaces as SacAgent is.
  CrossQAgent(const CrossQConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
              std::uint64_t seed);

  std::string name() const override { return "crossq"; }
  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  const gym::Action& act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) override;  // tanh(mean)
  const Eigen::VectorXd& act(const Eigen::Ref<const Eigen::VectorXd>& obs);  // tanh(mean + sigma eps)
  void train(gym::Env& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_done_; }
  // actor, critics, log alpha, then the norms' running statistics (a checkpoint
  // and the weights file keep them; Adam never sees them)
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  Diagnostics diagnostics(const TaskProbe& task = {}) override;

  // One critic update (the joint forward); every policy_delay-th also steps
  // the actor and the temperature. std::logic_error if the buffer is empty.
  void update();

  const CrossQConfig& config() const { return config_; }
  float alpha() const { return alpha_; }
  long updates_done() const { return updates_done_; }
  float last_critic_loss() const { return last_critic_loss_; }
  ReplayBuffer& buffer() { return buffer_; }
  nn::MLP<float>& actor() { return actor_; }
  BatchNormCritic<float>& q1() { return q1_; }
  BatchNormCritic<float>& q2() { return q2_; }

 private:

  CrossQConfig config_;
  gym::Box observation_space_;
  gym::Space action_space_;
  BoxAction box_action_;
  int obs_dim_, act_dim_;
  Rng rng_;
  nn::MLP<float> actor_;
  BatchNormCritic<float> q1_, q2_;
  Parameter<float> log_alpha_;
  float alpha_;
  std::vector<Parameter<float>*> critic_params_, critic_buffers_;
  std::unique_ptr<nn::Adam<float>> actor_opt_, critic_opt_, alpha_opt_;
  ReplayBuffer buffer_;
  Batch batch_;
  Mat<float> noise_, next_noise_, log_pi_;
  // One tape per mode: the critic's (Mode::train, the joint forward), the
  // actor's (critics in Mode::eval), the temperature's, and one for the
  // diagnostics' probes (Mode::eval).
  Tape<float> critic_tape_, actor_tape_, alpha_tape_, probe_tape_;
  SquashedGaussianActing acting_;  // act / act_deterministic's workspaces (rl/squashed_gaussian.hpp)
  ObsScale obs_scale_;
  Mat<float> unit_seed_;
  DecisionAssembly assembly_;
  std::vector<float> slot_discount_;
  Mat<float> bootstrap_terminated_;
  long steps_done_ = 0, updates_done_ = 0, episodes_done_ = 0;
  EpisodeProgress episode_;
  float last_critic_loss_ = 0;
};

}  // namespace ag::rl
