// Soft Actor-Critic. Reads top to bottom like the pseudo-code of
// docs/algorithms.md: config, the policy sample, the TD target, the three
// losses, then the agent's act / update / train loop.
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/network_util.hpp>
#include <aerograd/rl/off_policy.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ag::rl {

// The presets (paper, tuned) are in rl/presets.cpp, the field table and its
// rules in sac.hpp.

// ------------------------------------------------------------------ losses

// u = mean + sigma * eps; a = tanh(u);
// log pi(a|s) = log N(u; mean, sigma) - sum_j log(1 - tanh(u_j)^2).
template <class T>
PolicySample<T> sac_policy_sample(Tape<T>& tape, nn::MLP<T>& actor, Var<T> obs, const Mat<T>& noise,
                                  T log_std_min, T log_std_max) {
  const Var<T> out = actor.forward(tape, obs);
  const Eigen::Index act_dim = out.cols() / 2;
  if (out.cols() != 2 * act_dim || noise.rows() != out.rows() || noise.cols() != act_dim)
    throw std::invalid_argument("sac_policy_sample: noise is " + std::to_string(noise.rows()) + "x" +
                                std::to_string(noise.cols()) + ", the actor gives " + std::to_string(out.rows()) +
                                " rows of " + std::to_string(out.cols()) + " = (mean, log sigma) columns");
  const Var<T> mean = slice_cols(out, 0, act_dim);
  const Var<T> log_std = clamp(slice_cols(out, act_dim, act_dim), log_std_min, log_std_max);
  const Var<T> u = mean + mul(exp(log_std), tape.constant(noise));
  return {tanh(u), gaussian_log_prob(u, mean, log_std) - tanh_log_det_jacobian(u)};
}

// y = r + gamma (1 - terminated) (min_i Q_i'(s', a') - alpha log pi(a'|s')), a' ~ pi(.|s').
template <class T>
Var<T> sac_td_target(Tape<T>& tape, nn::MLP<T>& actor, const TwinCritics<T>& critics, const TransitionBatch<T>& batch,
                     const Mat<T>& next_noise, const SacLossOptions<T>& o) {
  NoGradGuard<T> no_grad(tape);
  const Var<T> s2 = tape.constant(batch.next_obs);
  const PolicySample<T> next = sac_policy_sample(tape, actor, s2, next_noise, o.log_std_min, o.log_std_max);
  const Var<T> s2a2 = concat_cols(s2, next.action);
  const Var<T> q_next = minimum(critics.q1_target.forward(tape, s2a2), critics.q2_target.forward(tape, s2a2));
  const Var<T> not_terminal = tape.constant((T(1) - batch.terminated.array()).matrix());
  return tape.constant(batch.reward) + o.gamma * mul(not_terminal, q_next - o.alpha * next.log_pi);
}

// L_Q = mse(Q1(s, a), y) + mse(Q2(s, a), y).
template <class T>
Var<T> sac_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const TwinCritics<T>& critics,
                       const TransitionBatch<T>& batch, const Mat<T>& next_noise, const SacLossOptions<T>& o) {
  const Var<T> y = sac_td_target(tape, actor, critics, batch, next_noise, o);
  const Var<T> sa = concat_cols(tape.constant(batch.obs), tape.constant(batch.action));
  if (o.huber_delta > 0)
    return huber_loss(critics.q1.forward(tape, sa), y, o.huber_delta) +
           huber_loss(critics.q2.forward(tape, sa), y, o.huber_delta);
  return mse_loss(critics.q1.forward(tape, sa), y) + mse_loss(critics.q2.forward(tape, sa), y);
}

// L_pi = mean(alpha log pi(a|s) - min_i Q_i(s, a)), a = tanh(mean + sigma eps), critics frozen.
template <class T>
Var<T> sac_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& q1, nn::MLP<T>& q2, const Mat<T>& obs,
                      const Mat<T>& noise, const SacLossOptions<T>& o, Mat<T>* log_pi_out) {
  const Var<T> s = tape.constant(obs);
  const PolicySample<T> pi = sac_policy_sample(tape, actor, s, noise, o.log_std_min, o.log_std_max);
  const Var<T> sa = concat_cols(s, pi.action);
  const Var<T> q = minimum(q1.forward_frozen(tape, sa), q2.forward_frozen(tape, sa));
  if (log_pi_out) *log_pi_out = pi.log_pi.value();
  return mean(o.alpha * pi.log_pi - q);
}

// y_c = c + gamma (1 - terminated) Qc'(s', a'), a' ~ pi(.|s'); L_Qc = mse(Qc(s, a), y_c).
template <class T>
Var<T> sac_cost_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& qc, nn::MLP<T>& qc_target,
                            const TransitionBatch<T>& batch, const Mat<T>& next_noise, const SacLossOptions<T>& o) {
  Var<T> y;
  {
    NoGradGuard<T> no_grad(tape);
    const Var<T> s2 = tape.constant(batch.next_obs);
    const PolicySample<T> next = sac_policy_sample(tape, actor, s2, next_noise, o.log_std_min, o.log_std_max);
    const Var<T> qc_next = qc_target.forward(tape, concat_cols(s2, next.action));
    const Var<T> not_terminal = tape.constant((T(1) - batch.terminated.array()).matrix());
    y = tape.constant(batch.reward) + o.gamma * mul(not_terminal, qc_next);
  }
  const Var<T> sa = concat_cols(tape.constant(batch.obs), tape.constant(batch.action));
  return mse_loss(qc.forward(tape, sa), y);
}

// L_pi = mean(alpha log pi(a|s) - min_i Q_i(s, a) + lambda Qc(s, a)) / (1 + lambda), critics frozen.
template <class T>
Var<T> sac_lagrangian_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& q1, nn::MLP<T>& q2, nn::MLP<T>& qc,
                                 const Mat<T>& obs, const Mat<T>& noise, const SacLossOptions<T>& o, T lambda,
                                 Mat<T>* log_pi_out) {
  if (!(lambda >= T(0)))
    throw std::invalid_argument("sac_lagrangian_actor_loss: lambda = " + std::to_string(lambda) + ": must be >= 0");
  const Var<T> s = tape.constant(obs);
  const PolicySample<T> pi = sac_policy_sample(tape, actor, s, noise, o.log_std_min, o.log_std_max);
  const Var<T> sa = concat_cols(s, pi.action);
  const Var<T> q = minimum(q1.forward_frozen(tape, sa), q2.forward_frozen(tape, sa));
  const Var<T> q_cost = qc.forward_frozen(tape, sa);
  if (log_pi_out) *log_pi_out = pi.log_pi.value();
  return (T(1) / (T(1) + lambda)) * mean(o.alpha * pi.log_pi - q + lambda * q_cost);
}

// L_alpha = -mean(log alpha * (log pi + target entropy)).
template <class T>
Var<T> sac_alpha_loss(Tape<T>& tape, Parameter<T>& log_alpha, const Mat<T>& log_pi, T target_entropy) {
  if (log_alpha.rows() != 1 || log_alpha.cols() != 1)
    throw std::invalid_argument("sac_alpha_loss: log_alpha is " + std::to_string(log_alpha.rows()) + "x" +
                                std::to_string(log_alpha.cols()) + ", expected 1x1");
  const Var<T> entropy_gap = tape.constant((log_pi.array() + target_entropy).matrix());
  return -mean(mul(tape.param(log_alpha), entropy_gap));
}

float sac_temperature_step(Tape<float>& tape, Parameter<float>& log_alpha, nn::Adam<float>& opt,
                           const Mat<float>& log_pi, float target_entropy, const char* what, long step) {
  tape.clear();
  const Var<float> loss = sac_alpha_loss(tape, log_alpha, log_pi, target_entropy);
  require_finite_loss(loss.item(), what, step);
  tape.backward(loss);
  opt.step_and_zero_grad();
  return std::exp(log_alpha.value(0, 0));
}

#define AG_SAC_INSTANTIATE(T)                                                                              \
  template PolicySample<T> sac_policy_sample(Tape<T>&, nn::MLP<T>&, Var<T>, const Mat<T>&, T, T);          \
  template Var<T> sac_td_target(Tape<T>&, nn::MLP<T>&, const TwinCritics<T>&, const TransitionBatch<T>&,   \
                                const Mat<T>&, const SacLossOptions<T>&);                                  \
  template Var<T> sac_critic_loss(Tape<T>&, nn::MLP<T>&, const TwinCritics<T>&, const TransitionBatch<T>&, \
                                  const Mat<T>&, const SacLossOptions<T>&);                                \
  template Var<T> sac_actor_loss(Tape<T>&, nn::MLP<T>&, nn::MLP<T>&, nn::MLP<T>&, const Mat<T>&,           \
                                 const Mat<T>&, const SacLossOptions<T>&, Mat<T>*);                        \
  template Var<T> sac_cost_critic_loss(Tape<T>&, nn::MLP<T>&, nn::MLP<T>&, nn::MLP<T>&,                       \
                                       const TransitionBatch<T>&, const Mat<T>&, const SacLossOptions<T>&);    \
  template Var<T> sac_lagrangian_actor_loss(Tape<T>&, nn::MLP<T>&, nn::MLP<T>&, nn::MLP<T>&, nn::MLP<T>&,       \
                                            const Mat<T>&, const Mat<T>&, const SacLossOptions<T>&, T, Mat<T>*); \
  template Var<T> sac_alpha_loss(Tape<T>&, Parameter<T>&, const Mat<T>&, T);
AG_SAC_INSTANTIATE(float)
AG_SAC_INSTANTIATE(double)
#undef AG_SAC_INSTANTIATE

// ------------------------------------------------------------------ agent

namespace {
const SacConfig& validated(const SacConfig& c) {
  c.validate();
  return c;
}
}  // namespace

SacAgent::SacAgent(const SacConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
                   std::uint64_t seed)
    : config_(validated(config)),
      observation_space_(observation_space),
      action_space_(action_space),
      box_action_(action_space_, "SacAgent"),
      obs_dim_(observation_space_.size()),
      act_dim_(box_action_.size()),
      rng_(Rng::derive(seed, kRngStream)),
      actor_(layer_sizes(obs_dim_, config_.hidden, 2 * act_dim_), nn::Activation::relu, nn::Activation::none,
             "actor", rng_, config_.init),
      q1_(layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1), nn::Activation::relu, nn::Activation::none, "q1", rng_,
          config_.init),
      q2_(layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1), nn::Activation::relu, nn::Activation::none, "q2", rng_,
          config_.init),
      q1_target_(layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1), nn::Activation::relu, nn::Activation::none,
                 "q1_target", rng_, config_.init),
      q2_target_(layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1), nn::Activation::relu, nn::Activation::none,
                 "q2_target", rng_, config_.init),
      log_alpha_("log_alpha", Mat<float>::Constant(1, 1, static_cast<float>(std::log(config_.alpha)))),
      alpha_(static_cast<float>(config_.alpha)),
      buffer_(config_.replay_capacity, obs_dim_, act_dim_, config_.lagrangian),
      batch_(buffer_.make_batch(config_.batch_size)),
      noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      next_noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      log_pi_(Mat<float>::Zero(config_.batch_size, 1)),
      acting_(obs_dim_, act_dim_),
      obs_scale_(config_.obs_scale, obs_dim_, "SacConfig"),
      unit_seed_(Mat<float>::Ones(1, 1)),
      assembly_(config_.action_repeat, config_.n_step, config_.gamma, config_.reward_scale, obs_dim_, act_dim_,
                config_.lagrangian),
      slot_discount_(assembly_.make_slot_discounts(config_.replay_capacity)) {
  episode_.obs = Eigen::VectorXd::Zero(obs_dim_);
  if (variable_discount()) bootstrap_terminated_.setZero(config_.batch_size, 1);
  if (config_.actor_head_scale != 1.0) {
    Parameter<float>& head = actor_.layer(actor_.num_layers() - 1).weight;
    head.value *= static_cast<float>(config_.actor_head_scale);
    ++head.version;
  }
  nn::hard_update(q1_target_.parameters(), q1_.parameters());
  nn::hard_update(q2_target_.parameters(), q2_.parameters());
  critic_params_ = concat_params(q1_.parameters(), q2_.parameters());
  critic_target_params_ = concat_params(q1_target_.parameters(), q2_target_.parameters());
  const auto adam = [](double lr) { return nn::AdamConfig{lr, 0.9, 0.999, 1e-8, 0}; };
  actor_opt_ = std::make_unique<nn::Adam<float>>(actor_.parameters(), adam(config_.actor_lr));
  critic_opt_ = std::make_unique<nn::Adam<float>>(critic_params_, adam(config_.critic_lr));
  alpha_opt_ = std::make_unique<nn::Adam<float>>(std::vector<Parameter<float>*>{&log_alpha_}, adam(config_.alpha_lr));
  if (config_.lagrangian) {
    // One cost critic (OmniSafe's SAC-Lag), of the reward critics' shape, learning at their rate.
    const auto sizes = layer_sizes(obs_dim_ + act_dim_, config_.hidden, 1);
    qc_.emplace(sizes, nn::Activation::relu, nn::Activation::none, "qc", rng_, config_.init);
    qc_target_.emplace(sizes, nn::Activation::relu, nn::Activation::none, "qc_target", rng_, config_.init);
    nn::hard_update(qc_target_->parameters(), qc_->parameters());
    qc_opt_ = std::make_unique<nn::Adam<float>>(qc_->parameters(), adam(config_.critic_lr));
    lagrange_.emplace(config_);
  }
}

std::vector<Parameter<float>*> SacAgent::parameters() {
  auto all = concat_params(actor_.parameters(), critic_params_);
  all = concat_params(std::move(all), critic_target_params_);
  all.push_back(&log_alpha_);
  if (qc_) {
    all = concat_params(std::move(all), qc_->parameters());
    all = concat_params(std::move(all), qc_target_->parameters());
  }
  return all;
}

const gym::Action& SacAgent::act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.deterministic(actor_, obs_scale_, box_action_, obs);
}

const Eigen::VectorXd& SacAgent::act(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.sample(actor_, obs_scale_, obs, static_cast<float>(config_.log_std_min),
                        static_cast<float>(config_.log_std_max), rng_);
}

Diagnostics SacAgent::diagnostics(const TaskProbe& task) {
  const float lo = static_cast<float>(config_.log_std_min), hi = static_cast<float>(config_.log_std_max);
  double sigma_sum = 0;
  Eigen::Index sigma_count = 0;
  ContinuousProbe probe;
  probe.actor = [&](const Mat<float>& obs, Mat<float>& actions) {
    Mat<float> out;
    actor_.infer(obs, out);
    actions = out.leftCols(act_dim_).array().tanh();
    sigma_sum = out.rightCols(act_dim_).array().max(lo).min(hi).exp().cast<double>().sum();
    sigma_count = out.rows() * act_dim_;
  };
  probe.critic = [this](const Mat<float>& obs, const Mat<float>& actions, Mat<float>& q) {
    Mat<float> sa(obs.rows(), obs.cols() + actions.cols()), q2;
    sa << obs, actions;
    q1_.infer(sa, q);
    q2_.infer(sa, q2);
    q = q.cwiseMin(q2);
  };
  Diagnostics d = probe_continuous(buffer_, obs_scale_, probe, 0, task);
  d.push_back({"policy_sigma", sigma_count > 0 ? sigma_sum / static_cast<double>(sigma_count)
                                               : std::numeric_limits<double>::quiet_NaN()});
  d.push_back({"alpha", alpha_});
  if (lagrange_) {
    d.push_back({"lagrange_multiplier", lagrange_->lambda()});
    d.push_back({"cost_estimate", lagrange_->cost_estimate()});
  }
  return d;
}

// One update: critics on the TD target, then the actor against the freshly
// stepped critics (recorded anew, so no graph reads a stale parameter), then
// the temperature, then the targets.
void SacAgent::update() {
  if (buffer_.empty()) throw std::logic_error("SacAgent::update: the replay buffer is empty");
  const auto gamma = static_cast<float>(config_.gamma);
  const auto lo = static_cast<float>(config_.log_std_min), hi = static_cast<float>(config_.log_std_max);
  const auto clip = static_cast<float>(config_.grad_clip_norm);
  buffer_.sample(config_.batch_size, rng_, batch_);
  obs_scale_.apply(batch_.obs);
  obs_scale_.apply(batch_.next_obs);

  // n-step transitions bootstrap with gamma^k, k per slot: folded into the
  // terminal mask, y = r + 1 * (1 - m) (...) with 1 - m = gamma^k (1 - terminated).
  const bool n_step = variable_discount();
  if (n_step) fold_slot_discounts(batch_, slot_discount_, bootstrap_terminated_);
  fill_normal(next_noise_, rng_);
  critic_tape_.clear();
  const SacLossOptions<float> critic_options{n_step ? 1.0f : gamma, alpha_, lo, hi,
                                              static_cast<float>(config_.critic_huber_delta)};
  const Var<float> critic_loss = sac_critic_loss(
      critic_tape_, actor_, TwinCritics<float>{q1_, q2_, q1_target_, q2_target_},
      TransitionBatch<float>{batch_.obs, batch_.action, batch_.reward, batch_.next_obs,
                             n_step ? bootstrap_terminated_ : batch_.terminated},
      next_noise_, critic_options);
  require_finite_loss(critic_loss.item(), "SAC critic loss", steps_done_);
  critic_tape_.backward(critic_loss, unit_seed_);  // the gradients are zero: every step leaves them so
  if (clip > 0) nn::clip_grad_norm(critic_params_, clip);
  critic_opt_->step_and_zero_grad();
  last_critic_loss_ = critic_loss.item();

  if (qc_) {
    // SAC-Lag: the cost critic on the same transitions and next actions, with
    // the costs in the reward's place and the same bootstrap mask.
    qc_tape_.clear();
    const Var<float> cost_loss =
        sac_cost_critic_loss(qc_tape_, actor_, *qc_, *qc_target_,
                             TransitionBatch<float>{batch_.obs, batch_.action, batch_.cost, batch_.next_obs,
                                                    n_step ? bootstrap_terminated_ : batch_.terminated},
                             next_noise_, critic_options);
    require_finite_loss(cost_loss.item(), "SAC cost critic loss", steps_done_);
    qc_tape_.backward(cost_loss, unit_seed_);
    if (clip > 0) nn::clip_grad_norm(qc_opt_->parameters(), clip);
    qc_opt_->step_and_zero_grad();
  }

  fill_normal(noise_, rng_);
  actor_tape_.clear();
  const Var<float> actor_loss =
      qc_ ? sac_lagrangian_actor_loss(actor_tape_, actor_, q1_, q2_, *qc_, batch_.obs, noise_, critic_options,
                                      static_cast<float>(lagrange_->lambda()), &log_pi_)
          : sac_actor_loss(actor_tape_, actor_, q1_, q2_, batch_.obs, noise_, critic_options, &log_pi_);
  require_finite_loss(actor_loss.item(), "SAC actor loss", steps_done_);
  actor_tape_.backward(actor_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(actor_opt_->parameters(), clip);
  actor_opt_->step_and_zero_grad();
  last_actor_loss_ = actor_loss.item();

  if (config_.auto_alpha)
    alpha_ = sac_temperature_step(alpha_tape_, log_alpha_, *alpha_opt_, log_pi_,
                                  static_cast<float>(config_.target_entropy), "SAC temperature loss", steps_done_);

  nn::polyak_update(critic_target_params_, critic_params_, static_cast<float>(config_.tau));
  if (qc_) nn::polyak_update(qc_target_->parameters(), qc_->parameters(), static_cast<float>(config_.tau));
  ++updates_done_;
}

// The environment loop is the one TD3 shares (rl/off_policy.hpp).
void SacAgent::train(gym::Env& env, long steps, const TrainCallbacks& callbacks) {
  require_spaces("SacAgent", env, observation_space_, action_space_);
  const OffPolicySchedule schedule{config_.random_warmup_actions, config_.warmup, config_.updates_per_step};
  train_off_policy(
      "SacAgent",
      {assembly_, buffer_, slot_discount_, rng_, box_action_, steps_done_, episodes_done_, episode_,
       lagrange_ ? &*lagrange_ : nullptr},
      schedule, env, steps, callbacks, [this](const Eigen::VectorXd& obs) -> const Eigen::VectorXd& { return act(obs); },
      [this] { update(); });
}

}  // namespace ag::rl
