#pragma once
// Randomized Ensembled Double Q-learning (Chen et al. 2021, "Randomized
// Ensembled Double Q-Learning: Learning Fast Without a Model"): SAC with an
// ensemble of N critics and their Polyak-averaged targets, a high
// update-to-data ratio G, and an in-target minimisation over a random
// subset of M of the N target critics, drawn anew for every update; the
// actor ascends the mean of all N critics. docs/algorithms.md gives the
// pseudo-code that redq.cpp follows line by line.
//
// The N critics are one nn::MLPEnsemble (one wide product for the first
// layer, grouped products after it), their targets another. What is SAC's
// is SAC's: the policy sample, the temperature loss, SacConfig's fields
// and the environment loop.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/nn/ensemble.hpp>
#include <aerograd/nn/init.hpp>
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

// SAC's fields and REDQ's own. updates_per_step is the update-to-data
// ratio G.
struct RedqConfig : SacConfig {
  int ensemble_size = 10;  // N critics
  int target_subset = 2;   // M of them in the target's minimum, drawn per update
  int policy_delay = 20;   // the actor (and temperature) step every this many critic updates (the authors' code: G)

  // Chen et al.'s defaults on the project's paper preset for the task's
  // fields; rl/presets.cpp.
  static RedqConfig paper();
  // The drone study's tuned preset (docs/tuning.md).
  static RedqConfig tuned();
  void validate() const {
    validate_fields(*this, "RedqConfig");
    if (target_subset > ensemble_size)
      throw std::invalid_argument("RedqConfig: target_subset = " + std::to_string(target_subset) +
                                  ": must be at most ensemble_size = " + std::to_string(ensemble_size));
  }

  template <class Config, class V>
  static void fields(Config& c, V& v) {
    SacConfig::fields(c, v);
    // SAC's cost budget (rl/lagrange.hpp) needs its cost critic, which this agent does not train.
    v.check(!c.lagrangian, "lagrangian", c.lagrangian, "is SAC's and PPO's only (redq has no cost critic)");
    v.field("ensemble_size", c.ensemble_size, at_least(1));
    v.field("target_subset", c.target_subset, at_least(1, "at most ensemble_size"));
    v.field("policy_delay", c.policy_delay, at_least(1));
  }
};

// ---- the losses, for any scalar type

template <class T>
struct RedqCritics {
  nn::MLPEnsemble<T>& q;         // (s, a) -> N columns
  nn::MLPEnsemble<T>& q_target;  // their Polyak averages
};

// y = r + gamma (1 - terminated) (min_{i in subset} Q_i'(s', a') - alpha log pi(a'|s')),
// a' ~ pi(.|s') drawn with next_noise; subset: M distinct member indices.
// Recorded under NoGradGuard.
template <class T>
Var<T> redq_td_target(Tape<T>& tape, nn::MLP<T>& actor, const RedqCritics<T>& critics,
                      const TransitionBatch<T>& batch, const Mat<T>& next_noise, const std::vector<int>& subset,
                      const SacLossOptions<T>& options);

// sum_{i=1..N} mse(Q_i(s, a), y) (Huber with options.huber_delta > 0), y
// from redq_td_target: every critic fits the same target. Gradients reach
// the online ensemble only.
template <class T>
Var<T> redq_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const RedqCritics<T>& critics,
                        const TransitionBatch<T>& batch, const Mat<T>& next_noise, const std::vector<int>& subset,
                        const SacLossOptions<T>& options);

// mean(alpha log pi(a|s) - (1/N) sum_i Q_i(s, a)), the ensemble frozen.
template <class T>
Var<T> redq_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLPEnsemble<T>& q, const Mat<T>& obs,
                       const Mat<T>& noise, const SacLossOptions<T>& options, Mat<T>* log_pi_out = nullptr);

// ---- the agent (float)

class RedqAgent : public Agent {
 public:
  static constexpr std::uint64_t kRngStream = 0x4ED9;

  RedqAgent(const RedqConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
            std::uint64_t seed);

  std::string name() const override { return "redq"; }
  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  const gym::Action& act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) override;  // tanh(mean)
  const Eigen::VectorXd& act(const Eigen::Ref<const Eigen::VectorXd>& obs);  // tanh(mean + sigma eps)
  void train(gym::Env& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_done_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  Diagnostics diagnostics(const TaskProbe& task = {}) override;

  // One critic update with a fresh subset, the targets' Polyak step, and
  // every policy_delay-th update the actor and the temperature.
  void update();

  const RedqConfig& config() const { return config_; }
  float alpha() const { return alpha_; }
  long updates_done() const { return updates_done_; }
  const std::vector<int>& last_subset() const { return subset_; }
  ReplayBuffer& buffer() { return buffer_; }
  nn::MLP<float>& actor() { return actor_; }
  nn::MLPEnsemble<float>& q() { return q_; }
  nn::MLPEnsemble<float>& q_target() { return q_target_; }

 private:
  void draw_subset();  // M distinct indices of N into subset_ (a partial Fisher-Yates shuffle)

  RedqConfig config_;
  gym::Box observation_space_;
  gym::Space action_space_;
  BoxAction box_action_;
  int obs_dim_, act_dim_;
  Rng rng_;
  nn::MLP<float> actor_;
  nn::MLPEnsemble<float> q_, q_target_;
  Parameter<float> log_alpha_;
  float alpha_;
  std::unique_ptr<nn::Adam<float>> actor_opt_, critic_opt_, alpha_opt_;
  ReplayBuffer buffer_;
  Batch batch_;
  Mat<float> noise_, next_noise_, log_pi_;
  std::vector<int> subset_, members_;
  Tape<float> critic_tape_, actor_tape_, alpha_tape_, probe_tape_;
  SquashedGaussianActing acting_;  // act / act_deterministic's workspaces (rl/squashed_gaussian.hpp)
  ObsScale obs_scale_;
  Mat<float> unit_seed_;
  DecisionAssembly assembly_;
  std::vector<float> slot_discount_;
  Mat<float> bootstrap_terminated_;
  long steps_done_ = 0, updates_done_ = 0, episodes_done_ = 0;
  EpisodeProgress episode_;
};

}  // namespace ag::rl
