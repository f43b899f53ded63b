// DroQ. Reads top to bottom like the pseudo-code of docs/algorithms.md: the
// dropout critic, the TD target, the critic and actor losses, then the
// agent's act / update / train loop. The presets are in rl/presets.cpp.
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/network_util.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::rl {

// ------------------------------------------------------------------ the critic

template <class T>
DropoutCritic<T>::DropoutCritic(int in, const std::vector<int>& hidden, std::string name, Rng& rng, nn::Init init,
                                T dropout)
    : linear_(layer_sizes(in, hidden, 1), nn::Activation::relu, nn::Activation::none, name, rng, init),
      dropout_(dropout) {
  norms_.reserve(hidden.size());
  for (std::size_t l = 0; l < hidden.size(); ++l) norms_.emplace_back(hidden[l], name + ".ln" + std::to_string(l));
}

// x -> (Linear_l -> Dropout -> LayerNorm_l -> ReLU) for each hidden layer -> Linear_L.
template <class T>
template <bool Frozen>
Var<T> DropoutCritic<T>::record(Tape<T>& t, Var<T> x, nn::Mode mode, Rng& rng) {
  Var<T> h = x;
  const int last = linear_.num_layers() - 1;
  for (int l = 0; l < last; ++l) {
    const nn::Linear<T>& layer = linear_.layer(l);
    const nn::LayerNorm<T>& norm = norms_[static_cast<std::size_t>(l)];
    h = Frozen ? layer.frozen(t, h) : layer(t, h);
    h = dropout_(h, mode, rng);
    h = relu(Frozen ? norm.frozen(t, h) : norm(t, h));
  }
  return Frozen ? linear_.layer(last).frozen(t, h) : linear_.layer(last)(t, h);
}

template <class T>
Var<T> DropoutCritic<T>::forward(Tape<T>& t, Var<T> x, nn::Mode mode, Rng& rng) {
  return record<false>(t, x, mode, rng);
}

template <class T>
Var<T> DropoutCritic<T>::forward_frozen(Tape<T>& t, Var<T> x, nn::Mode mode, Rng& rng) {
  return record<true>(t, x, mode, rng);
}

template <class T>
std::vector<Parameter<T>*> DropoutCritic<T>::parameters() {
  std::vector<Parameter<T>*> all = linear_.parameters();
  for (nn::LayerNorm<T>& norm : norms_)
    for (Parameter<T>* p : norm.parameters()) all.push_back(p);
  return all;
}

template class DropoutCritic<float>;
template class DropoutCritic<double>;

// ------------------------------------------------------------------ losses

// y = r + gamma (1 - terminated) (min_i Q_i'(s', a') - alpha log pi(a'|s')), a' ~ pi(.|s'), dropout on.
template <class T>
Var<T> droq_td_target(Tape<T>& tape, nn::MLP<T>& actor, const DroqCritics<T>& critics, const TransitionBatch<T>& batch,
                      const Mat<T>& next_noise, Rng& rng, const SacLossOptions<T>& o) {
  NoGradGuard<T> no_grad(tape);
  const Var<T> s2 = tape.constant(batch.next_obs);
  const PolicySample<T> next = sac_policy_sample(tape, actor, s2, next_noise, o.log_std_min, o.log_std_max);
  const Var<T> s2a2 = concat_cols(s2, next.action);
  const Var<T> q1 = critics.q1_target.forward(tape, s2a2, nn::Mode::train, rng);
  const Var<T> q2 = critics.q2_target.forward(tape, s2a2, nn::Mode::train, rng);
  const Var<T> not_terminal = tape.constant((T(1) - batch.terminated.array()).matrix());
  return tape.constant(batch.reward) + o.gamma * mul(not_terminal, minimum(q1, q2) - o.alpha * next.log_pi);
}

// L_Q = mse(Q1(s, a), y) + mse(Q2(s, a), y), dropout on.
template <class T>
Var<T> droq_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const DroqCritics<T>& critics,
                        const TransitionBatch<T>& batch, const Mat<T>& next_noise, Rng& rng,
                        const SacLossOptions<T>& o) {
  const Var<T> y = droq_td_target(tape, actor, critics, batch, next_noise, rng, o);
  const Var<T> sa = concat_cols(tape.constant(batch.obs), tape.constant(batch.action));
  const Var<T> q1 = critics.q1.forward(tape, sa, nn::Mode::train, rng);
  const Var<T> q2 = critics.q2.forward(tape, sa, nn::Mode::train, rng);
  if (o.huber_delta > 0) return huber_loss(q1, y, o.huber_delta) + huber_loss(q2, y, o.huber_delta);
  return mse_loss(q1, y) + mse_loss(q2, y);
}

// L_pi = mean(alpha log pi(a|s) - (Q1 + Q2)(s, a) / 2), critics frozen, dropout on.
template <class T>
Var<T> droq_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, DropoutCritic<T>& q1, DropoutCritic<T>& q2, const Mat<T>& obs,
                       const Mat<T>& noise, Rng& rng, const SacLossOptions<T>& o, Mat<T>* log_pi_out) {
  const Var<T> s = tape.constant(obs);
  const PolicySample<T> pi = sac_policy_sample(tape, actor, s, noise, o.log_std_min, o.log_std_max);
  const Var<T> sa = concat_cols(s, pi.action);
  const Var<T> q_mean =
      T(0.5) * (q1.forward_frozen(tape, sa, nn::Mode::train, rng) + q2.forward_frozen(tape, sa, nn::Mode::train, rng));
  if (log_pi_out) *log_pi_out = pi.log_pi.value();
  return mean(o.alpha * pi.log_pi - q_mean);
}

#define AG_DROQ_INSTANTIATE(T)                                                                              \
  template Var<T> droq_td_target(Tape<T>&, nn::MLP<T>&, const DroqCritics<T>&, const TransitionBatch<T>&,    \
                                 const Mat<T>&, Rng&, const SacLossOptions<T>&);                            \
  template Var<T> droq_critic_loss(Tape<T>&, nn::MLP<T>&, const DroqCritics<T>&, const TransitionBatch<T>&,  \
                                   const Mat<T>&, Rng&, const SacLossOptions<T>&);                          \
  template Var<T> droq_actor_loss(Tape<T>&, nn::MLP<T>&, DropoutCritic<T>&, DropoutCritic<T>&, const Mat<T>&, \
                                  const Mat<T>&, Rng&, const SacLossOptions<T>&, Mat<T>*);
AG_DROQ_INSTANTIATE(float)
AG_DROQ_INSTANTIATE(double)
#undef AG_DROQ_INSTANTIATE

// ------------------------------------------------------------------ agent

namespace {
const DroqConfig& validated(const DroqConfig& c) {
  c.validate();
  return c;
}
}  // namespace

DroqAgent::DroqAgent(const DroqConfig& config, const gym::Box& observation_space, const gym::Space& action_space,
                     std::uint64_t seed)
    : config_(validated(config)),
      observation_space_(observation_space),
      action_space_(action_space),
      box_action_(action_space_, "DroqAgent"),
      obs_dim_(observation_space_.size()),
      act_dim_(box_action_.size()),
      rng_(Rng::derive(seed, kRngStream)),
      actor_(layer_sizes(obs_dim_, config_.hidden, 2 * act_dim_), nn::Activation::relu, nn::Activation::none,
             "actor", rng_, config_.init),
      q1_(obs_dim_ + act_dim_, config_.hidden, "q1", rng_, config_.init, static_cast<float>(config_.dropout)),
      q2_(obs_dim_ + act_dim_, config_.hidden, "q2", rng_, config_.init, static_cast<float>(config_.dropout)),
      q1_target_(obs_dim_ + act_dim_, config_.hidden, "q1_target", rng_, config_.init,
                 static_cast<float>(config_.dropout)),
      q2_target_(obs_dim_ + act_dim_, config_.hidden, "q2_target", rng_, config_.init,
                 static_cast<float>(config_.dropout)),
      log_alpha_("log_alpha", Mat<float>::Constant(1, 1, static_cast<float>(std::log(config_.alpha)))),
      alpha_(static_cast<float>(config_.alpha)),
      buffer_(config_.replay_capacity, obs_dim_, act_dim_),
      batch_(buffer_.make_batch(config_.batch_size)),
      noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      next_noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      log_pi_(Mat<float>::Zero(config_.batch_size, 1)),
      acting_(obs_dim_, act_dim_),
      obs_scale_(config_.obs_scale, obs_dim_, "DroqConfig"),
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
  critic_params_ = concat_params(q1_.parameters(), q2_.parameters());
  critic_target_params_ = concat_params(q1_target_.parameters(), q2_target_.parameters());
  nn::hard_update(critic_target_params_, critic_params_);
  const auto adam = [](double lr) { return nn::AdamConfig{lr, 0.9, 0.999, 1e-8, 0}; };
  actor_opt_ = std::make_unique<nn::Adam<float>>(actor_.parameters(), adam(config_.actor_lr));
  critic_opt_ = std::make_unique<nn::Adam<float>>(critic_params_, adam(config_.critic_lr));
  alpha_opt_ = std::make_unique<nn::Adam<float>>(std::vector<Parameter<float>*>{&log_alpha_}, adam(config_.alpha_lr));
}

std::vector<Parameter<float>*> DroqAgent::parameters() {
  auto all = concat_params(actor_.parameters(), critic_params_);
  all = concat_params(std::move(all), critic_target_params_);
  all.push_back(&log_alpha_);
  return all;
}

const gym::Action& DroqAgent::act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.deterministic(actor_, obs_scale_, box_action_, obs);
}

const Eigen::VectorXd& DroqAgent::act(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.sample(actor_, obs_scale_, obs, static_cast<float>(config_.log_std_min),
                        static_cast<float>(config_.log_std_max), rng_);
}

Diagnostics DroqAgent::diagnostics(const TaskProbe& task) {
  ContinuousProbe probe;
  probe.actor = [this](const Mat<float>& obs, Mat<float>& actions) {
    Mat<float> out;
    actor_.infer(obs, out);
    actions = out.leftCols(act_dim_).array().tanh();
  };
  // The critics without dropout (evaluation mode draws nothing from the stream).
  probe.critic = [this](const Mat<float>& obs, const Mat<float>& actions, Mat<float>& q) {
    Mat<float> sa(obs.rows(), obs.cols() + actions.cols());
    sa << obs, actions;
    probe_tape_.clear();
    NoGradGuard<float> no_grad(probe_tape_);
    const Var<float> x = probe_tape_.constant(sa);
    q = minimum(q1_.forward_frozen(probe_tape_, x, nn::Mode::eval, rng_),
                q2_.forward_frozen(probe_tape_, x, nn::Mode::eval, rng_))
            .value();
  };
  Diagnostics d = probe_continuous(buffer_, obs_scale_, probe, 0, task);
  d.push_back({"alpha", alpha_});
  return d;
}

// One update: the critics on the TD target, the targets' Polyak step; every
// policy_delay-th update the actor on the critics' mean and the temperature.
void DroqAgent::update() {
  if (buffer_.empty()) throw std::logic_error("DroqAgent::update: the replay buffer is empty");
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

  fill_normal(next_noise_, rng_);
  critic_tape_.clear();
  const Var<float> critic_loss = droq_critic_loss(
      critic_tape_, actor_, DroqCritics<float>{q1_, q2_, q1_target_, q2_target_},
      TransitionBatch<float>{batch_.obs, batch_.action, batch_.reward, batch_.next_obs,
                             n_step ? bootstrap_terminated_ : batch_.terminated},
      next_noise_, rng_, options);
  require_finite_loss(critic_loss.item(), "DroQ critic loss", steps_done_);
  critic_tape_.backward(critic_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(critic_params_, clip);
  critic_opt_->step_and_zero_grad();
  nn::polyak_update(critic_target_params_, critic_params_, static_cast<float>(config_.tau));
  ++updates_done_;
  if (updates_done_ % config_.policy_delay != 0) return;

  fill_normal(noise_, rng_);
  actor_tape_.clear();
  const Var<float> actor_loss =
      droq_actor_loss(actor_tape_, actor_, q1_, q2_, batch_.obs, noise_, rng_, options, &log_pi_);
  require_finite_loss(actor_loss.item(), "DroQ actor loss", steps_done_);
  actor_tape_.backward(actor_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(actor_opt_->parameters(), clip);
  actor_opt_->step_and_zero_grad();

  if (config_.auto_alpha)
    alpha_ = sac_temperature_step(alpha_tape_, log_alpha_, *alpha_opt_, log_pi_,
                                  static_cast<float>(config_.target_entropy), "DroQ temperature loss", steps_done_);
}

void DroqAgent::train(gym::Env& env, long steps, const TrainCallbacks& callbacks) {
  require_spaces("DroqAgent", env, observation_space_, action_space_);
  const OffPolicySchedule schedule{config_.random_warmup_actions, config_.warmup, config_.updates_per_step};
  train_off_policy(
      "DroqAgent", {assembly_, buffer_, slot_discount_, rng_, box_action_, steps_done_, episodes_done_, episode_},
      schedule, env, steps, callbacks,
      [this](const Eigen::VectorXd& obs) -> const Eigen::VectorXd& { return act(obs); }, [this] { update(); });
}

}  // namespace ag::rl
