#pragma once
// Twin Delayed DDPG (Fujimoto et al. 2018): a deterministic tanh actor, twin
// critics, target actor and critics, target policy smoothing and delayed
// actor/target updates. Buffer, batch, gamma, tau, learning rate and warm-up
// are those of SAC's paper preset. docs/algorithms.md gives the pseudo-code.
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

struct Td3Config {
  std::vector<int> hidden = {128, 128};
  long replay_capacity = 40'000;
  int batch_size = 64;
  long warmup = 1'500;             // updates start once the buffer holds this many transitions
  double gamma = 0.99;
  double tau = 0.005;
  double actor_lr = 3e-4, critic_lr = 3e-4;
  double exploration_sigma = 0.1;  // Gaussian noise on the action while training
  double target_noise_sigma = 0.2; // target policy smoothing ...
  double target_noise_clip = 0.5;  // ... clipped to +-this
  int policy_delay = 2;            // actor and targets step every this many critic updates
  int updates_per_step = 1;
  bool random_warmup_actions = false;
  // Multiplies the actor's output-layer weights after initialisation; 1 keeps
  // the paper's He init, a small value starts the policy near tanh(0) = 0,
  // away from tanh saturation (DDPG's small final layer, CleanRL's 0.01 gain).
  double actor_head_scale = 1.0;
  // Rewards are multiplied by this before they are stored: the critics'
  // targets then span about +-3 instead of +-300 (1 = the paper).
  double reward_scale = 1.0;
  double grad_clip_norm = 0;       // > 0: clip each network's gradient norm
  // The transition assembly of SacConfig, with the same meaning
  // (rl/decision_assembly.hpp): > 1 holds each action for this many
  // environment steps and stores one transition (discounted reward sum,
  // bootstrap with gamma^k), updates_per_step then counting updates per
  // decision; deterministic actions are still decided at every step.
  int action_repeat = 1;
  // > 1: n-step returns over consecutive decisions of an episode.
  int n_step = 1;
  // > 0: the critics' loss is the Huber loss with this delta (in scaled
  // reward units) instead of the squared error.
  double critic_huber_delta = 0;
  // SacConfig's obs_scale (rl/obs_scale.hpp): empty, or kObsDim positive
  // factors applied to every observation the actor and the critics see
  // (acting and updating; the buffer keeps the raw values).
  std::vector<double> obs_scale = {};
  // The networks' initialisation (he: the paper code's; torch_default:
  // PyTorch's nn.Linear default, uniform +-1/sqrt(fan_in) weights and biases).
  nn::Init init = nn::Init::he;

  // Fujimoto et al.'s TD3 constants with SAC's paper preset for the rest.
  static Td3Config paper();
  // The best open-arena setting of docs/tuning.md (multi-step transitions, scaled rewards).
  static Td3Config tuned();
  void validate() const;
};

// ---- the losses, for any scalar type

// The scalars of TD3's critic loss.
template <class T>
struct Td3LossOptions {
  T gamma = T(0.99);
  T huber_delta = T(0);  // > 0: the critics' Huber loss with this delta instead of the squared error
};

// y = r + gamma (1 - terminated) min(Q1', Q2')(s', clip(mu'(s') + smoothing_noise, -1, 1)),
// from the batch's reward, next_obs and terminated and the critics' targets,
// recorded under NoGradGuard; smoothing_noise is already clipped by the caller.
template <class T>
Var<T> td3_td_target(Tape<T>& tape, nn::MLP<T>& actor_target, const TwinCritics<T>& critics,
                     const TransitionBatch<T>& batch, const Mat<T>& smoothing_noise, const Td3LossOptions<T>& options);

// mse(Q1(s, a), y) + mse(Q2(s, a), y) (the Huber loss with
// options.huber_delta instead when it is > 0).
template <class T>
Var<T> td3_critic_loss(Tape<T>& tape, nn::MLP<T>& actor_target, const TwinCritics<T>& critics,
                       const TransitionBatch<T>& batch, const Mat<T>& smoothing_noise, const Td3LossOptions<T>& options);

// -mean(Q1(s, mu(s))), mu = the actor (tanh output), Q1 frozen.
template <class T>
Var<T> td3_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& q1, const Mat<T>& obs);

class Td3Agent : public Agent {
 public:
  static constexpr std::uint64_t kRngStream = 0x7D3;

  Td3Agent(const Td3Config& config, std::uint64_t seed);

  std::string name() const override { return "td3"; }
  env::Vec3 act_deterministic(const env::Observation& obs) override;  // mu(s), tape-free
  // mu(s) + N(0, exploration_sigma^2), clipped to [-1, 1].
  env::Vec3 act(const env::Observation& obs);
  void train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_done_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  Diagnostics diagnostics() override;           // probe_continuous, with the exploration sigma

  // One critic update; every policy_delay-th also steps the actor and the
  // three targets. Throws std::logic_error if the buffer is empty.
  void update();

  const Td3Config& config() const { return config_; }
  long updates_done() const { return updates_done_; }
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

 private:
  Td3Config config_;
  Rng rng_;
  nn::MLP<float> actor_, actor_target_, q1_, q2_, q1_target_, q2_target_;
  std::vector<Parameter<float>*> actor_params_, actor_target_params_, critic_params_, critic_target_params_;
  std::unique_ptr<nn::Adam<float>> actor_opt_, critic_opt_;
  ReplayBuffer buffer_;
  Batch batch_;
  Mat<float> smoothing_noise_;
  Tape<float> critic_tape_, actor_tape_;
  Mat<float> obs_row_, actor_out_;
  ObsScale obs_scale_;    // config_.obs_scale
  Mat<float> unit_seed_;  // the 1x1 backward seed, kept so backward allocates nothing
  // Transition assembly (rl/decision_assembly.hpp), as in SacAgent.
  DecisionAssembly assembly_;
  std::vector<float> slot_discount_;  // gamma^k per buffer slot; empty for one-step transitions
  Mat<float> bootstrap_terminated_;   // 1 - gamma^k (1 - terminated), with gamma passed as 1
  long steps_done_ = 0, updates_done_ = 0, episodes_done_ = 0;
  double episode_return_ = 0;
};

}  // namespace ag::rl
