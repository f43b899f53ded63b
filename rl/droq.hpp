#pragma once
// DroQ (Hiraoka et al. 2022, "Dropout Q-Functions for Doubly Efficient
// Reinforcement Learning"): REDQ's high update-to-data ratio with two
// critics instead of ten, each regularised by dropout and layer
// normalisation, and their Polyak-averaged targets. docs/algorithms.md
// gives the pseudo-code that droq.cpp follows line by line.
//
// Following the authors' code (built on REDQ's), every critic pass runs
// with dropout on: the targets' in the TD target and the critics' in the
// actor's loss too; the masks are drawn from the agent's one stream. What
// is SAC's is SAC's (policy sample, temperature loss, fields, loop).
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

// SAC's fields and DroQ's own; updates_per_step is the update-to-data ratio.
struct DroqConfig : SacConfig {
  double dropout = 0.01;  // each critic hidden layer's dropout probability
  int policy_delay = 20;  // the actor (and temperature) step every this many critic updates

  // Hiraoka et al.'s defaults on the project's paper preset for the task's
  // fields; rl/presets.cpp.
  static DroqConfig paper();
  // The paper preset with the drone recipe; not chosen on any seed (docs/tuning.md).
  static DroqConfig tuned();
  void validate() const { validate_fields(*this, "DroqConfig"); }

  template <class Config, class V>
  static void fields(Config& c, V& v) {
    SacConfig::fields(c, v);
    // SAC's cost budget (rl/lagrange.hpp) needs its cost critic, which this agent does not train.
    v.check(!c.lagrangian, "lagrangian", c.lagrangian, "is SAC's and PPO's only (droq has no cost critic)");
    v.field("dropout", c.dropout, rule([](double p) { return p >= 0 && p < 1; }, "in [0, 1)"));
    v.field("policy_delay", c.policy_delay, at_least(1));
  }
};

// ---- the critic

// Linear -> Dropout -> LayerNorm -> ReLU for every hidden layer, then a
// linear output (the DroQ paper's Q-function). The linear layers are drawn
// as nn::MLP's; the norms are "<name>.ln<i>", i the hidden layer.
template <class T>
class DropoutCritic {
 public:
  DropoutCritic(int in, const std::vector<int>& hidden, std::string name, Rng& rng, nn::Init init, T dropout);

  // Mode::train draws the dropout masks from `rng`; Mode::eval draws nothing.
  Var<T> forward(Tape<T>& t, Var<T> x, nn::Mode mode, Rng& rng);
  Var<T> forward_frozen(Tape<T>& t, Var<T> x, nn::Mode mode, Rng& rng);  // parameters as t.frozen

  std::vector<Parameter<T>*> parameters();  // the linear layers', then the norms' gains and biases

 private:
  template <bool Frozen>
  Var<T> record(Tape<T>& t, Var<T> x, nn::Mode mode, Rng& rng);

  nn::MLP<T> linear_;
  std::vector<nn::LayerNorm<T>> norms_;
  nn::Dropout<T> dropout_;
};

// ---- the losses, for any scalar type

template <class T>
struct DroqCritics {
  DropoutCritic<T>& q1;
  DropoutCritic<T>& q2;
  DropoutCritic<T>& q1_target;
  DropoutCritic<T>& q2_target;
};

// y = r + gamma (1 - terminated) (min(Q1', Q2')(s', a') - alpha log pi(a'|s')),
// a' ~ pi(.|s') drawn with next_noise, the targets with dropout on (masks from
// `rng`); recorded under NoGradGuard.
template <class T>
Var<T> droq_td_target(Tape<T>& tape, nn::MLP<T>& actor, const DroqCritics<T>& critics, const TransitionBatch<T>& batch,
                      const Mat<T>& next_noise, Rng& rng, const SacLossOptions<T>& options);

// mse(Q1(s, a), y) + mse(Q2(s, a), y) with dropout on (Huber with huber_delta > 0).
template <class T>
Var<T> droq_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const DroqCritics<T>& critics,
                        const TransitionBatch<T>& batch, const Mat<T>& next_noise, Rng& rng,
                        const SacLossOptions<T>& options);

// mean(alpha log pi(a|s) - (Q1 + Q2)(s, a) / 2), the critics frozen, dropout on
// (the authors' code: REDQ's actor on the ensemble's mean, with N = 2).
template <class T>
Var<T> droq_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, DropoutCritic<T>& q1, DropoutCritic<T>& q2, const Mat<T>& obs,
                       const Mat<T>& noise, Rng& rng, const SacLossOptions<T>& options, Mat<T>* log_pi_out = nullptr);

// ---- the agent (float)

class DroqAgent : public Agent {
 public:
  static constexpr std::uint64_t kRngStream = 0xD20;

  DroqAgent(const DroqConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
            std::uint64_t seed);

  std::string name() const override { return "droq"; }
  const gym::Box& observation_space() const override { return observation_space_; }
  const gym::Space& action_space() const override { return action_space_; }
  const gym::Action& act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) override;  // tanh(mean)
  const Eigen::VectorXd& act(const Eigen::Ref<const Eigen::VectorXd>& obs);  // tanh(mean + sigma eps)
  void train(gym::Env& env, long steps, const TrainCallbacks& callbacks) override;
  long steps_done() const override { return steps_done_; }
  std::vector<Parameter<float>*> parameters() override;
  void visit_state(StateVisitor& v) override;  // rl/agent_state.cpp
  Diagnostics diagnostics(const TaskProbe& task = {}) override;

  // One critic update and the targets' Polyak step; every policy_delay-th
  // also the actor and the temperature.
  void update();

  const DroqConfig& config() const { return config_; }
  long updates_done() const { return updates_done_; }
  ReplayBuffer& buffer() { return buffer_; }
  nn::MLP<float>& actor() { return actor_; }
  DropoutCritic<float>& q1() { return q1_; }
  DropoutCritic<float>& q1_target() { return q1_target_; }

 private:

  DroqConfig config_;
  gym::Box observation_space_;
  gym::Space action_space_;
  BoxAction box_action_;
  int obs_dim_, act_dim_;
  Rng rng_;
  nn::MLP<float> actor_;
  DropoutCritic<float> q1_, q2_, q1_target_, q2_target_;
  Parameter<float> log_alpha_;
  float alpha_;
  std::vector<Parameter<float>*> critic_params_, critic_target_params_;
  std::unique_ptr<nn::Adam<float>> actor_opt_, critic_opt_, alpha_opt_;
  ReplayBuffer buffer_;
  Batch batch_;
  Mat<float> noise_, next_noise_, log_pi_;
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
