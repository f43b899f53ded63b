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
#include <aerograd/rl/box_action.hpp>
#include <aerograd/rl/config_fields.hpp>
#include <aerograd/rl/decision_assembly.hpp>
#include <aerograd/rl/lagrange.hpp>
#include <aerograd/rl/obs_scale.hpp>
#include <aerograd/rl/off_policy.hpp>
#include <aerograd/rl/off_policy_config.hpp>
#include <aerograd/rl/replay_buffer.hpp>
#include <aerograd/rl/squashed_gaussian.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ag::rl {

// The shared off-policy fields (rl/off_policy_config.hpp), SAC's own, and
// the cost budget of SAC-Lag (rl/lagrange.hpp; off by default).
struct SacConfig : OffPolicyConfig, LagrangianConfig {
  double alpha_lr = 3e-4;
  double alpha = 0.2;           // fixed temperature, or the initial one with auto_alpha
  bool auto_alpha = false;      // learn log alpha towards target_entropy
  double target_entropy = -3;   // -|A|: -3 for the drone's 3 action components; -m for m of them
  double log_std_min = -4, log_std_max = 2;  // the paper code's clamp of log sigma

  // Table 4 of the paper (and its section 2.4.3; log sigma range from its
  // code); rl/presets.cpp, with every other preset.
  static SacConfig paper();
  // The drone study's frozen tuned preset (docs/tuning.md).
  static SacConfig tuned();
  // tuned() with the Lagrangian cost budget (SAC-Lag; docs/tuning.md).
  static SacConfig tuned_lag();

  // Throws std::invalid_argument naming the field and the allowed range.
  void validate() const { validate_fields(*this, "SacConfig"); }

  template <class Config, class V>
  static void fields(Config& c, V& v) {
    OffPolicyConfig::fields(c, v);
    v.field("alpha_lr", c.alpha_lr, greater_than(0));
    v.field("alpha", c.alpha);
    v.field("auto_alpha", c.auto_alpha);
    v.check(c.auto_alpha ? c.alpha > 0 && std::isfinite(c.alpha) : c.alpha >= 0 && std::isfinite(c.alpha), "alpha",
            c.alpha, c.auto_alpha ? "must be > 0 (its log is learned)" : "must be >= 0 and finite");
    v.field("target_entropy", c.target_entropy, finite());
    v.field("log_std_min", c.log_std_min);
    v.field("log_std_max", c.log_std_max);
    v.check(c.log_std_min < c.log_std_max && std::isfinite(c.log_std_min) && std::isfinite(c.log_std_max),
            "log_std_min", c.log_std_min, "must be finite and below log_std_max");
    LagrangianConfig::fields(c, v);
  }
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

// SAC-Lag's cost critic: mse(Qc(s, a), y_c) with the detached target
// y_c = c + gamma (1 - terminated) Qc'(s', a'), a' ~ pi(.|s') drawn with
// next_noise (no entropy term: the cost is not soft), batch.reward holding
// the transitions' costs. Gradients reach Qc only. options.alpha and
// huber_delta are not used.
template <class T>
Var<T> sac_cost_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& qc, nn::MLP<T>& qc_target,
                            const TransitionBatch<T>& batch, const Mat<T>& next_noise, const SacLossOptions<T>& options);

// SAC-Lag's actor loss, OmniSafe's sac_lag convention:
// mean(alpha log pi(a|s) - min(Q1, Q2)(s, a) + lambda Qc(s, a)) / (1 + lambda),
// the three critics frozen; lambda = 0 is sac_actor_loss's value. Dividing
// by 1 + lambda keeps the actor's step size from growing with lambda.
template <class T>
Var<T> sac_lagrangian_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& q1, nn::MLP<T>& q2, nn::MLP<T>& qc,
                                 const Mat<T>& obs, const Mat<T>& noise, const SacLossOptions<T>& options, T lambda,
                                 Mat<T>* log_pi_out = nullptr);

// -mean(log_alpha (log_pi + target_entropy)), log_pi treated as data: the
// log-alpha form of SB3 (its gradient, -mean(log pi + target), is the same
// sign as the alpha form's, with a step size independent of alpha).
template <class T>
Var<T> sac_alpha_loss(Tape<T>& tape, Parameter<T>& log_alpha, const Mat<T>& log_pi, T target_entropy);

// The temperature's step after an actor step, as SAC and the agents built like
// it (REDQ, DroQ, CrossQ) take it: sac_alpha_loss on `tape` (cleared first)
// with that step's log pi, backward, one step of `opt`; returns the new
// alpha = exp(log_alpha). A non-finite loss throws, naming `what` and `step`.
float sac_temperature_step(Tape<float>& tape, Parameter<float>& log_alpha, nn::Adam<float>& opt,
                           const Mat<float>& log_pi, float target_entropy, const char* what, long step);

// ---- the agent (float)

class SacAgent : public Agent {
 public:
  // Network initialisation, action noise and minibatch sampling all draw from
  // one stream derived from `seed` (label kRngStream), separate from the
  // environment's streams.
  static constexpr std::uint64_t kRngStream = 0x5AC;

  // The networks are sized from the spaces: the actor maps an observation of
  // the Box observation space to the mean and log sigma of each action
  // component, the critics an observation and an action to one value. The
  // action space must be a bounded Box (rl/box_action.hpp).
  SacAgent(const SacConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
           std::uint64_t seed);

  std::string name() const override { return "sac"; }
  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  // tanh(mean), rescaled to the action box; tape-free.
  const gym::Action& act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) override;
  // A stochastic u = tanh(mean + sigma eps) in [-1, 1]^m, as training explores
  // (before the rescaling to the box); the agent's storage, valid until the next call.
  const Eigen::VectorXd& act(const Eigen::Ref<const Eigen::VectorXd>& obs);
  void train(gym::Env& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_done_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  // probe_continuous at tanh(mean), plus policy_sigma (the mean sigma of the
  // pre-tanh Gaussian over the probed states) and alpha; with lagrangian,
  // also lagrange_multiplier and cost_estimate (the last period's mean
  // episode cost, rl/lagrange.hpp).
  Diagnostics diagnostics(const TaskProbe& task = {}) override;

  // One gradient update from a minibatch of the buffer (critics, actor,
  // temperature, targets); train() calls it once warm. Throws
  // std::logic_error if the buffer is empty.
  void update();

  const SacConfig& config() const { return config_; }
  float alpha() const { return alpha_; }
  // SAC-Lag (config().lagrangian): the multiplier and the cost critic; null otherwise.
  const LagrangeMultiplier* lagrange() const { return lagrange_ ? &*lagrange_ : nullptr; }
  nn::MLP<float>* qc() { return qc_ ? &*qc_ : nullptr; }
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

  SacConfig config_;
  gym::Box observation_space_;
  gym::Space action_space_;
  BoxAction box_action_;  // u in [-1, 1]^m -> the action box
  int obs_dim_, act_dim_;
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
  SquashedGaussianActing acting_;  // act / act_deterministic's workspaces (rl/squashed_gaussian.hpp)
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
  EpisodeProgress episode_;
  float last_critic_loss_ = 0, last_actor_loss_ = 0;
  // SAC-Lag only (built last, so that the unconstrained agent's draws and
  // state are what they were before it existed): the cost critic Qc(s, a),
  // its Polyak target and optimiser, and the multiplier.
  std::optional<nn::MLP<float>> qc_, qc_target_;
  std::unique_ptr<nn::Adam<float>> qc_opt_;
  std::optional<LagrangeMultiplier> lagrange_;
  Tape<float> qc_tape_;
};

}  // namespace ag::rl
