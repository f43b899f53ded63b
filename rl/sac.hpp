#pragma once
// Soft Actor-Critic (Haarnoja et al. 2018) with twin critics, Polyak-averaged
// target critics, a tanh-squashed Gaussian policy and optional automatic
// temperature, as the paper's section 2.4.3 describes it. docs/algorithms.md
// gives the pseudo-code that sac.cpp follows line by line.
//
// The losses are free templates over the scalar type so that the very code
// the float agent trains with is gradient-checked in double.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/nn/init.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/decision_assembly.hpp>
#include <aerograd/rl/obs_scale.hpp>
#include <aerograd/rl/off_policy.hpp>
#include <aerograd/rl/replay_buffer.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ag::rl {

struct SacConfig {
  std::vector<int> hidden = {128, 128};  // ReLU hidden layers of actor and critics
  long replay_capacity = 40'000;
  int batch_size = 64;
  long warmup = 1'500;          // updates start once the buffer holds this many transitions
  double gamma = 0.99;
  double tau = 0.005;           // Polyak coefficient of the target critics
  double actor_lr = 3e-4, critic_lr = 3e-4, alpha_lr = 3e-4;
  double alpha = 0.2;           // fixed temperature, or the initial one with auto_alpha
  bool auto_alpha = false;      // learn log alpha towards target_entropy
  double target_entropy = -3;   // -|A|
  double log_std_min = -4, log_std_max = 2;  // the paper code's clamp of log sigma
  int updates_per_step = 1;
  bool random_warmup_actions = false;  // uniform actions until the buffer reaches warmup
  // Multiplies the actor's output-layer weights after initialisation; 1 keeps
  // the paper's He init, a small value starts the policy near tanh(0) = 0,
  // away from tanh saturation (DDPG's small final layer, CleanRL's 0.01 gain).
  double actor_head_scale = 1.0;
  // Rewards are multiplied by this before they are stored: the critics'
  // targets then span about +-3 instead of +-300 (1 = the paper).
  double reward_scale = 1.0;
  double grad_clip_norm = 0;    // > 0: clip each network's gradient norm to this
  // > 1: n-step returns. Each stored transition carries the discounted sum of
  // the next n rewards and bootstraps from the state n steps on with gamma^n
  // (fewer at an episode's end). The action changes the state mostly through
  // the velocity, so its one-step effect on the reward is ~0.01 against
  // returns of +-100s; over n steps it enters the target directly.
  int n_step = 1;
  // > 1: each action is held for this many environment steps and stored as
  // one transition (discounted reward sum over the hold, bootstrap with
  // gamma^k); updates_per_step then counts updates per decision. At 20 Hz
  // with drag, one step's action moves the goal distance by ~0.005 m, so the
  // critic's action gradient is buried in the noise of its fit; a longer
  // decision interval makes it k times larger (the continuous-time collapse
  // of Q to V, Tallec et al. 2019). Deterministic actions are still decided
  // at every step.
  int action_repeat = 1;
  // > 0: the critics' loss is the Huber loss with this delta (in scaled reward
  // units) instead of the squared error, so the rare +-100..300 terminal
  // targets do not dominate every critic step (DQN's remedy here too).
  double critic_huber_delta = 0;
  // Empty: the networks see the observation as the environment gives it.
  // Otherwise kObsDim positive factors, one per component, applied to every
  // observation the actor and the critics see (acting and updating; the
  // buffer keeps the raw values).
  std::vector<double> obs_scale = {};
  // The networks' initialisation (he: the paper code's; torch_default:
  // PyTorch's nn.Linear default, uniform +-1/sqrt(fan_in) weights and biases).
  nn::Init init = nn::Init::he;

  // Table 4 of the paper (and its section 2.4.3; log sigma range from its code).
  static SacConfig paper();
  // To be set from the tuning study; until then the paper's values.
  static SacConfig tuned();

  // Throws std::invalid_argument naming the field and the allowed range.
  void validate() const;
};

// ---- the losses, for any scalar type

// A reparameterised sample of the squashed Gaussian policy at `obs`:
// u = mean + exp(clamp(log_sigma)) * noise, action = tanh(u),
// log_pi = log N(u; mean, sigma) - sum log(1 - tanh(u)^2) (stable form).
template <class T>
struct PolicySample {
  Var<T> action;  // (n, act_dim)
  Var<T> log_pi;  // (n, 1)
};
template <class T>
PolicySample<T> sac_policy_sample(Tape<T>& tape, nn::MLP<T>& actor, Var<T> obs, const Mat<T>& noise,
                                  T log_std_min, T log_std_max);

// The scalars of SAC's losses (the agent fills them from SacConfig).
template <class T>
struct SacLossOptions {
  T gamma = T(0.99);
  T alpha = T(0.2);         // the temperature
  T log_std_min = T(-4);    // the actor's log sigma is clamped to [log_std_min, log_std_max]
  T log_std_max = T(2);
  T huber_delta = T(0);     // > 0: the critics' Huber loss with this delta instead of the squared error
};

// The detached TD target, recorded under NoGradGuard:
// y = r + gamma (1 - terminated) (min(Q1', Q2')(s', a') - alpha log pi(a'|s')),
// a' ~ pi(.|s') drawn with next_noise, from the batch's reward, next_obs and
// terminated and the critics' targets. Truncation is not an argument: a
// time-limit end still bootstraps.
template <class T>
Var<T> sac_td_target(Tape<T>& tape, nn::MLP<T>& actor, const TwinCritics<T>& critics, const TransitionBatch<T>& batch,
                     const Mat<T>& next_noise, const SacLossOptions<T>& options);

// mse(Q1(s, a), y) + mse(Q2(s, a), y) with y from sac_td_target (the Huber
// loss with options.huber_delta instead when it is > 0): gradients reach the
// two critics only.
template <class T>
Var<T> sac_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const TwinCritics<T>& critics,
                       const TransitionBatch<T>& batch, const Mat<T>& next_noise, const SacLossOptions<T>& options);

// mean(alpha log pi(a|s) - min(Q1, Q2)(s, a)), a = tanh(mean + sigma noise),
// the critics recorded frozen (gradient to the action, none to their
// parameters). If log_pi_out is given it receives the (n, 1) log pi values,
// for the temperature loss. options.gamma and huber_delta are not used.
template <class T>
Var<T> sac_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& q1, nn::MLP<T>& q2, const Mat<T>& obs,
                      const Mat<T>& noise, const SacLossOptions<T>& options, Mat<T>* log_pi_out = nullptr);

// -mean(log_alpha (log_pi + target_entropy)), log_pi treated as data: the
// log-alpha form of SB3 (its gradient, -mean(log pi + target), is the same
// sign as the alpha form's, with a step size independent of alpha).
template <class T>
Var<T> sac_alpha_loss(Tape<T>& tape, Parameter<T>& log_alpha, const Mat<T>& log_pi, T target_entropy);

// ---- the agent (float)

class SacAgent : public Agent {
 public:
  // Network initialisation, action noise and minibatch sampling all draw from
  // one stream derived from `seed` (label kRngStream), separate from the
  // environment's streams.
  static constexpr std::uint64_t kRngStream = 0x5AC;

  SacAgent(const SacConfig& config, std::uint64_t seed);

  std::string name() const override { return "sac"; }
  env::Vec3 act_deterministic(const env::Observation& obs) override;  // tanh(mean), tape-free
  // A stochastic action tanh(mean + sigma eps), as training explores.
  env::Vec3 act(const env::Observation& obs);
  void train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_done_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  // probe_continuous at tanh(mean), plus policy_sigma (the mean sigma of the
  // pre-tanh Gaussian over the probed states) and alpha.
  Diagnostics diagnostics() override;

  // One gradient update from a minibatch of the buffer (critics, actor,
  // temperature, targets); train() calls it once warm. Throws
  // std::logic_error if the buffer is empty.
  void update();

  const SacConfig& config() const { return config_; }
  float alpha() const { return alpha_; }
  long updates_done() const { return updates_done_; }
  float last_critic_loss() const { return last_critic_loss_; }
  float last_actor_loss() const { return last_actor_loss_; }
  ReplayBuffer& buffer() { return buffer_; }
  // The bootstrap discount of a buffer slot's transition: gamma^k, k the
  // environment steps its reward sum covers (gamma with n_step = action_repeat = 1).
  float slot_discount(Eigen::Index slot) const {
    return slot_discount_.empty() ? static_cast<float>(config_.gamma)
                                  : slot_discount_[static_cast<std::size_t>(slot)];
  }
  nn::MLP<float>& actor() { return actor_; }
  nn::MLP<float>& q1() { return q1_; }
  nn::MLP<float>& q2() { return q2_; }
  nn::MLP<float>& q1_target() { return q1_target_; }
  nn::MLP<float>& q2_target() { return q2_target_; }
  Rng& rng() { return rng_; }

 private:
  void fill_normal(Mat<float>& m);

  SacConfig config_;
  Rng rng_;
  nn::MLP<float> actor_, q1_, q2_, q1_target_, q2_target_;
  Parameter<float> log_alpha_;
  float alpha_;
  std::vector<Parameter<float>*> critic_params_, critic_target_params_;
  std::unique_ptr<nn::Adam<float>> actor_opt_, critic_opt_, alpha_opt_;
  ReplayBuffer buffer_;
  Batch batch_;
  Mat<float> noise_, next_noise_, log_pi_;
  // A tape per step: each records the same graph every update, so its node
  // buffers keep their shapes and nothing is allocated after the first one.
  Tape<float> critic_tape_, actor_tape_, alpha_tape_;
  Mat<float> obs_row_, actor_out_;  // one-row workspaces for act / act_deterministic
  ObsScale obs_scale_;              // config_.obs_scale (rl/obs_scale.hpp)
  Mat<float> unit_seed_;            // the 1x1 backward seed, kept so backward allocates nothing
  // Transition assembly (rl/decision_assembly.hpp, shared with TD3): the
  // hold, the ring of the last n_step decisions and, beside the buffer, the
  // bootstrap discount gamma^k of each slot (k = the environment steps the
  // slot's reward sum covers; empty for one-step transitions).
  bool variable_discount() const { return assembly_.variable_discount(); }
  DecisionAssembly assembly_;
  std::vector<float> slot_discount_;
  Mat<float> bootstrap_terminated_;  // 1 - gamma^k (1 - terminated), with gamma passed as 1
  long steps_done_ = 0;
  long updates_done_ = 0;
  long episodes_done_ = 0;
  double episode_return_ = 0;
  float last_critic_loss_ = 0, last_actor_loss_ = 0;
};

}  // namespace ag::rl
