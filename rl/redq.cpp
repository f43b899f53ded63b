// REDQ. Reads top to bottom like the pseudo-code of docs/algorithms.md
// (Chen et al.'s Algorithm 1): the target over a random subset, the
// ensemble's critic loss, the actor on the ensemble's mean, then the agent's
// act / update / train loop. The presets are in rl/presets.cpp.
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/network_util.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ag::rl {

// ------------------------------------------------------------------ losses

// y = r + gamma (1 - terminated) (min_{i in M} Q_i'(s', a') - alpha log pi(a'|s')), a' ~ pi(.|s').
template <class T>
Var<T> redq_td_target(Tape<T>& tape, nn::MLP<T>& actor, const RedqCritics<T>& critics,
                      const TransitionBatch<T>& batch, const Mat<T>& next_noise, const std::vector<int>& subset,
                      const SacLossOptions<T>& o) {
  const int members = critics.q_target.members();
  if (subset.empty())
    throw std::invalid_argument("redq_td_target: the subset is empty (it needs 1 to " + std::to_string(members) +
                                " member indices)");
  for (const int i : subset)
    if (i < 0 || i >= members)
      throw std::invalid_argument("redq_td_target: member " + std::to_string(i) + " outside [0, " +
                                  std::to_string(members) + ")");
  NoGradGuard<T> no_grad(tape);
  const Var<T> s2 = tape.constant(batch.next_obs);
  const PolicySample<T> next = sac_policy_sample(tape, actor, s2, next_noise, o.log_std_min, o.log_std_max);
  const Var<T> q_all = critics.q_target.forward(tape, concat_cols(s2, next.action));  // (n, N)
  Var<T> q_next = slice_cols(q_all, subset.front(), 1);
  for (std::size_t k = 1; k < subset.size(); ++k) q_next = minimum(q_next, slice_cols(q_all, subset[k], 1));
  const Var<T> not_terminal = tape.constant((T(1) - batch.terminated.array()).matrix());
  return tape.constant(batch.reward) + o.gamma * mul(not_terminal, q_next - o.alpha * next.log_pi);
}

// L_Q = sum_i mse(Q_i(s, a), y): N times the mean over the (n, N) residuals.
template <class T>
Var<T> redq_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const RedqCritics<T>& critics,
                        const TransitionBatch<T>& batch, const Mat<T>& next_noise, const std::vector<int>& subset,
                        const SacLossOptions<T>& o) {
  const Var<T> y = redq_td_target(tape, actor, critics, batch, next_noise, subset, o);
  const int members = critics.q.members();
  const Var<T> y_each = tape.constant(y.value().replicate(1, members));  // the same target for every critic
  const Var<T> q_all = critics.q.forward(tape, concat_cols(tape.constant(batch.obs), tape.constant(batch.action)));
  const T n_critics = static_cast<T>(members);
  if (o.huber_delta > 0) return n_critics * huber_loss(q_all, y_each, o.huber_delta);
  return n_critics * mse_loss(q_all, y_each);
}

// L_pi = mean(alpha log pi(a|s) - mean_i Q_i(s, a)), the ensemble frozen.
template <class T>
Var<T> redq_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLPEnsemble<T>& q, const Mat<T>& obs,
                       const Mat<T>& noise, const SacLossOptions<T>& o, Mat<T>* log_pi_out) {
  const Var<T> s = tape.constant(obs);
  const PolicySample<T> pi = sac_policy_sample(tape, actor, s, noise, o.log_std_min, o.log_std_max);
  const Var<T> q_mean = row_mean(q.forward_frozen(tape, concat_cols(s, pi.action)));
  if (log_pi_out) *log_pi_out = pi.log_pi.value();
  return mean(o.alpha * pi.log_pi - q_mean);
}

#define AG_REDQ_INSTANTIATE(T)                                                                                  \
  template Var<T> redq_td_target(Tape<T>&, nn::MLP<T>&, const RedqCritics<T>&, const TransitionBatch<T>&,        \
                                 const Mat<T>&, const std::vector<int>&, const SacLossOptions<T>&);             \
  template Var<T> redq_critic_loss(Tape<T>&, nn::MLP<T>&, const RedqCritics<T>&, const TransitionBatch<T>&,      \
                                   const Mat<T>&, const std::vector<int>&, const SacLossOptions<T>&);           \
  template Var<T> redq_actor_loss(Tape<T>&, nn::MLP<T>&, nn::MLPEnsemble<T>&, const Mat<T>&, const Mat<T>&,      \
                                  const SacLossOptions<T>&, Mat<T>*);
AG_REDQ_INSTANTIATE(float)
AG_REDQ_INSTANTIATE(double)
#undef AG_REDQ_INSTANTIATE

// ------------------------------------------------------------------ agent

namespace {
const RedqConfig& validated(const RedqConfig& c) {
  c.validate();
  return c;
}
}  // namespace

RedqAgent::RedqAgent(const RedqConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
                     std::uint64_t seed)
    : config_(validated(config)),
      observation_space_(observation_space),
      action_space_(action_space),
      box_action_(action_space_, "RedqAgent"),
      obs_dim_(observation_space_.size()),
      act_dim_(box_action_.size()),
      rng_(Rng::derive(seed, kRngStream)),
      actor_(layer_sizes(obs_dim_, config_.hidden, 2 * act_dim_), nn::Activation::relu, nn::Activation::none,
             "actor", rng_, config_.init),
      q_(config_.ensemble_size, layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1), "q", rng_, config_.init),
      q_target_(config_.ensemble_size, layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1), "q_target", rng_,
                config_.init),
      log_alpha_("log_alpha", Mat<float>::Constant(1, 1, static_cast<float>(std::log(config_.alpha)))),
      alpha_(static_cast<float>(config_.alpha)),
      buffer_(config_.replay_capacity, obs_dim_, act_dim_),
      batch_(buffer_.make_batch(config_.batch_size)),
      noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      next_noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      log_pi_(Mat<float>::Zero(config_.batch_size, 1)),
      subset_(static_cast<std::size_t>(config_.target_subset)),
      members_(static_cast<std::size_t>(config_.ensemble_size)),
      acting_(obs_dim_, act_dim_),
      obs_scale_(config_.obs_scale, obs_dim_, "RedqConfig"),
      unit_seed_(Mat<float>::Ones(1, 1)),
      assembly_(config_.action_repeat, config_.n_step, config_.gamma, config_.reward_scale, obs_dim_, act_dim_),
      slot_discount_(assembly_.make_slot_discounts(config_.replay_capacity)) {
  episode_.obs = Eigen::VectorXd::Zero(obs_dim_);
  if (assembly_.variable_discount()) bootstrap_terminated_.setZero(config_.batch_size, 1);
  if (config_.actor_head_scale != 1.0) {
    Parameter<float>& head = actor_.layer(actor_.num_layers() - 1).weight;
    head.value *= static_cast<float>(config_.actor_head_scale);
    ++head.version;
  }
  nn::hard_update(q_target_.parameters(), q_.parameters());
  const auto adam = [](double lr) { return nn::AdamConfig{lr, 0.9, 0.999, 1e-8, 0}; };
  actor_opt_ = std::make_unique<nn::Adam<float>>(actor_.parameters(), adam(config_.actor_lr));
  critic_opt_ = std::make_unique<nn::Adam<float>>(q_.parameters(), adam(config_.critic_lr));
  alpha_opt_ = std::make_unique<nn::Adam<float>>(std::vector<Parameter<float>*>{&log_alpha_}, adam(config_.alpha_lr));
}

std::vector<Parameter<float>*> RedqAgent::parameters() {
  auto all = concat_params(actor_.parameters(), q_.parameters());
  all = concat_params(std::move(all), q_target_.parameters());
  all.push_back(&log_alpha_);
  return all;
}

// The first M of a partial Fisher-Yates shuffle of 0..N-1: M distinct members, uniformly.
void RedqAgent::draw_subset() {
  std::iota(members_.begin(), members_.end(), 0);
  const std::size_t n = members_.size();
  for (std::size_t k = 0; k < subset_.size(); ++k) {
    const std::size_t j = k + static_cast<std::size_t>(rng_.uniform_int(n - k));
    std::swap(members_[k], members_[j]);
    subset_[k] = members_[k];
  }
}

const gym::Action& RedqAgent::act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.deterministic(actor_, obs_scale_, box_action_, obs);
}

const Eigen::VectorXd& RedqAgent::act(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.sample(actor_, obs_scale_, obs, static_cast<float>(config_.log_std_min),
                        static_cast<float>(config_.log_std_max), rng_);
}

Diagnostics RedqAgent::diagnostics(const TaskProbe& task) {
  ContinuousProbe probe;
  probe.actor = [this](const Mat<float>& obs, Mat<float>& actions) {
    Mat<float> out;
    actor_.infer(obs, out);
    actions = out.leftCols(act_dim_).array().tanh();
  };
  // The value the actor ascends: the ensemble's mean.
  probe.critic = [this](const Mat<float>& obs, const Mat<float>& actions, Mat<float>& q) {
    Mat<float> sa(obs.rows(), obs.cols() + actions.cols());
    sa << obs, actions;
    probe_tape_.clear();
    NoGradGuard<float> no_grad(probe_tape_);
    q = row_mean(q_.forward_frozen(probe_tape_, probe_tape_.constant(sa))).value();
  };
  Diagnostics d = probe_continuous(buffer_, obs_scale_, probe, 0, task);
  d.push_back({"alpha", alpha_});
  return d;
}

// One update (Chen et al.'s Algorithm 1, one of its G iterations): a
// minibatch, a fresh subset of M targets, all N critics on the same target,
// the targets' Polyak step; every policy_delay-th the actor on the
// ensemble's mean and the temperature.
void RedqAgent::update() {
  if (buffer_.empty()) throw std::logic_error("RedqAgent::update: the replay buffer is empty");
  const auto gamma = static_cast<float>(config_.gamma);
  const auto lo = static_cast<float>(config_.log_std_min), hi = static_cast<float>(config_.log_std_max);
  const auto clip = static_cast<float>(config_.grad_clip_norm);
  buffer_.sample(config_.batch_size, rng_, batch_);
  obs_scale_.apply(batch_.obs);
  obs_scale_.apply(batch_.next_obs);
  const bool n_step = assembly_.variable_discount();
  if (n_step) fold_slot_discounts(batch_, slot_discount_, bootstrap_terminated_);
  const SacLossOptions<float> options{n_step ? 1.0f : gamma, alpha_, lo, hi,
                                      static_cast<float>(config_.critic_huber_delta)};

  draw_subset();
  fill_normal(next_noise_, rng_);
  critic_tape_.clear();
  const Var<float> critic_loss = redq_critic_loss(
      critic_tape_, actor_, RedqCritics<float>{q_, q_target_},
      TransitionBatch<float>{batch_.obs, batch_.action, batch_.reward, batch_.next_obs,
                             n_step ? bootstrap_terminated_ : batch_.terminated},
      next_noise_, subset_, options);
  require_finite_loss(critic_loss.item(), "REDQ critic loss", steps_done_);
  critic_tape_.backward(critic_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(critic_opt_->parameters(), clip);
  critic_opt_->step_and_zero_grad();
  nn::polyak_update(q_target_.parameters(), q_.parameters(), static_cast<float>(config_.tau));
  ++updates_done_;
  if (updates_done_ % config_.policy_delay != 0) return;

  fill_normal(noise_, rng_);
  actor_tape_.clear();
  const Var<float> actor_loss = redq_actor_loss(actor_tape_, actor_, q_, batch_.obs, noise_, options, &log_pi_);
  require_finite_loss(actor_loss.item(), "REDQ actor loss", steps_done_);
  actor_tape_.backward(actor_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(actor_opt_->parameters(), clip);
  actor_opt_->step_and_zero_grad();

  if (config_.auto_alpha)
    alpha_ = sac_temperature_step(alpha_tape_, log_alpha_, *alpha_opt_, log_pi_,
                                  static_cast<float>(config_.target_entropy), "REDQ temperature loss", steps_done_);
}

void RedqAgent::train(gym::Env& env, long steps, const TrainCallbacks& callbacks) {
  require_spaces("RedqAgent", env, observation_space_, action_space_);
  const OffPolicySchedule schedule{config_.random_warmup_actions, config_.warmup, config_.updates_per_step};
  train_off_policy(
      "RedqAgent", {assembly_, buffer_, slot_discount_, rng_, box_action_, steps_done_, episodes_done_, episode_},
      schedule, env, steps, callbacks,
      [this](const Eigen::VectorXd& obs) -> const Eigen::VectorXd& { return act(obs); }, [this] { update(); });
}

}  // namespace ag::rl
