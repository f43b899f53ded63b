#pragma once
// Deep Q-Network (paper 2.4.1, Table 4) on the tape.
//
// The TD loss is a free template over the scalar type so that it can be
// gradient-checked in double; the agent trains in float. Targets bootstrap
// through a time-limit truncation and stop only at a true terminal:
//     y = r + gamma (1 - terminated) max_a' Q_target(s', a')
// (the paper's code uses done = terminated or truncated; this does not).
// docs/algorithms_dqn_ppo.md gives the pseudo-code and where each number
// comes from.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/nn/mlp.hpp>
#include <aerograd/nn/optim.hpp>
#include <aerograd/random/rng.hpp>
#include <aerograd/nn/init.hpp>
#include <aerograd/rl/agent.hpp>
#include <aerograd/rl/decision_assembly.hpp>
#include <aerograd/rl/obs_scale.hpp>
#include <aerograd/rl/replay_buffer.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ag::rl {

enum class TdLossKind { mse, huber };
enum class EpsilonSchedule {
  multiplicative,  // epsilon <- max(end, epsilon * decay) after every update (the paper's code)
  linear,          // start -> end linearly over exploration_fraction * total_steps environment steps
};

struct DqnConfig {
  std::vector<int> hidden = {128, 128};  // Q network 16 -> hidden... -> 27, ReLU
  long replay_capacity = 40'000;
  int batch_size = 64;
  long warmup = 1'000;             // updates start once the replay holds this many transitions
  long target_update_interval = 400;    // environment steps between hard target updates
  int update_every = 1;                 // environment steps per gradient update
  double gamma = 0.99;
  double lr = 3e-4;
  TdLossKind loss = TdLossKind::mse;
  double huber_delta = 1.0;
  bool double_dqn = false;
  double grad_clip_norm = 0;  // 0: no clipping
  // Multiplies every reward as it enters the replay (1: the paper's scale).
  double reward_scale = 1.0;

  EpsilonSchedule epsilon_schedule = EpsilonSchedule::multiplicative;
  double epsilon_start = 1.0, epsilon_end = 0.05;
  double epsilon_decay = 0.9997;     // multiplicative: per update
  long total_steps = 200'000;        // linear: the training length the schedule spans
  double exploration_fraction = 0.1; // linear: fraction of total_steps spent decaying

  // The options below are off in paper(); docs/tuning.md has what each did.
  // > 1: each chosen action is held for this many environment steps and
  // stored as one transition (discounted reward sum over the hold, bootstrap
  // with gamma^k): SAC's and TD3's decision assembly (rl/decision_assembly.hpp).
  // Epsilon-greedy chooses once per decision; update_every and
  // target_update_interval still count environment steps.
  int action_repeat = 1;
  // > 1: n-step returns over consecutive decisions (Mnih et al. 2016's and
  // Rainbow's multi-step targets, Hessel et al. 2018).
  int n_step = 1;
  // SacConfig's obs_scale (rl/obs_scale.hpp): empty, or kObsDim positive
  // factors applied to every observation the Q networks see.
  std::vector<double> obs_scale = {};
  // The dueling head (Wang et al. 2016): the network outputs V and 27
  // advantages, Q = V + A - mean(A).
  bool dueling = false;
  // The Q network's initialisation (he: the paper code's; torch_default:
  // PyTorch's nn.Linear default, uniform +-1/sqrt(fan_in) weights and biases).
  nn::Init init = nn::Init::he;

  // Table 4 and the paper's code (multiplicative epsilon decay, MSE, no clip).
  static DqnConfig paper();
  // The best setting found for this task (rl/dqn.cpp says which and why; docs/tuning.md).
  static DqnConfig tuned();

  // Throws std::invalid_argument naming the field and the allowed range.
  void validate() const;
};

// Epsilon after `updates` gradient updates and `steps` environment steps.
double dqn_epsilon(const DqnConfig& config, long steps, long updates);

template <class T>
struct TdLossOptions {
  T gamma = T(0.99);
  TdLossKind loss = TdLossKind::mse;
  T huber_delta = T(1);
  bool double_dqn = false;
  bool dueling = false;  // the networks' outputs are [V, A...]: Q = V + A - mean(A)
};

// The Q values a network's output stands for: the output itself, or with the
// dueling head ((n, 1 + k): V then k advantages) V + A - mean_row(A), (n, k).
template <class T>
Var<T> q_values(Var<T> output, bool dueling);

// A minibatch of n transitions with discrete actions: obs, next_obs
// (n, obs_dim), the action indices (n), reward and terminated (n, 1),
// terminated 1 for a true terminal (a time-limit end still bootstraps).
template <class T>
struct DiscreteTransitionBatch {
  const Mat<T>& obs;
  std::span<const int> action;
  const Mat<T>& reward;
  const Mat<T>& next_obs;
  const Mat<T>& terminated;
};

// Mean TD loss over a batch: Q_online(obs) gathered at the actions against
// the target y computed without gradient from `target` (Double DQN: argmax
// from `online`, value from `target`). Only `online` receives gradients.
template <class T>
Var<T> dqn_td_loss(Tape<T>& tape, nn::MLP<T>& online, nn::MLP<T>& target, const DiscreteTransitionBatch<T>& batch,
                   const TdLossOptions<T>& options);

class DqnAgent final : public Agent {
 public:
  DqnAgent(DqnConfig config, std::uint64_t seed);
  DqnAgent(const DqnAgent&) = delete;  // the optimiser points into the networks
  DqnAgent& operator=(const DqnAgent&) = delete;

  std::string name() const override { return "dqn"; }
  env::Vec3 act_deterministic(const env::Observation& obs) override;
  void train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  Diagnostics diagnostics() override;           // probe_discrete on the online network

  // The index of the greedy action (argmax_a Q(obs, a)), tape-free.
  int greedy_action(const env::Observation& obs);
  // One gradient update on a sampled minibatch; returns the TD loss.
  float update();

  double epsilon() const { return epsilon_; }
  long updates_done() const { return updates_; }
  const DqnConfig& config() const { return config_; }
  nn::MLP<float>& q_network() { return q_; }
  nn::MLP<float>& target_network() { return q_target_; }
  const ReplayBuffer& replay() const { return replay_; }
  // The bootstrap discount of a buffer slot's transition: gamma^k, k the
  // environment steps its reward sum covers (gamma for one-step transitions).
  float slot_discount(Eigen::Index slot) const {
    return slot_discount_.empty() ? static_cast<float>(config_.gamma)
                                  : slot_discount_[static_cast<std::size_t>(slot)];
  }

 private:
  DqnConfig config_;
  Rng init_rng_, explore_rng_, replay_rng_;
  nn::MLP<float> q_, q_target_;
  nn::Adam<float> adam_;
  ReplayBuffer replay_;
  Batch batch_;
  Tape<float> tape_;
  TdLossOptions<float> loss_options_;
  Mat<float> obs_row_, q_row_;  // act-time workspaces
  ObsScale obs_scale_;          // config_.obs_scale
  // The hold and n-step ring (rl/decision_assembly.hpp) and each slot's
  // bootstrap discount (empty for one-step transitions).
  DecisionAssembly assembly_;
  std::vector<float> slot_discount_;
  Mat<float> bootstrap_terminated_;  // 1 - gamma^k (1 - terminated), with gamma passed as 1

  long steps_ = 0, updates_ = 0;
  double epsilon_;
  // The episode in progress.
  env::Observation obs_ = env::Observation::Zero();
  EpisodeRecord episode_;
  long episodes_ = 0;
};

}  // namespace ag::rl
