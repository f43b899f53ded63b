// CrossQ. Reads top to bottom like the pseudo-code of docs/algorithms.md:
// the batch-normalised critic, the joint-forward critic loss, the actor
// loss, then the agent's act / update / train loop. The presets are in
// rl/presets.cpp.
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/network_util.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ag::rl {

// ------------------------------------------------------------------ the critic

template <class T>
BatchNormCritic<T>::BatchNormCritic(int in, const std::vector<int>& hidden, std::string name, Rng& rng,
                                    nn::Init init, nn::BatchNormConfig norm)
    : linear_(layer_sizes(in, hidden, 1), nn::Activation::relu, nn::Activation::none, name, rng, init) {
  norms_.reserve(static_cast<std::size_t>(linear_.num_layers()));
  for (int l = 0; l < linear_.num_layers(); ++l)
    norms_.emplace_back(linear_.layer(l).in(), name + ".bn" + std::to_string(l), norm);
}

// x -> BN_0 -> Linear_0 -> ReLU -> BN_1 -> Linear_1 -> ReLU -> ... -> BN_L -> Linear_L.
template <class T>
template <bool Frozen>
Var<T> BatchNormCritic<T>::record(Tape<T>& t, Var<T> x, nn::Mode mode) {
  Var<T> h = x;
  for (int l = 0; l < linear_.num_layers(); ++l) {
    nn::BatchNorm<T>& norm = norms_[static_cast<std::size_t>(l)];
    const nn::Linear<T>& layer = linear_.layer(l);
    h = Frozen ? norm.forward_frozen(t, h, mode) : norm.forward(t, h, mode);
    h = Frozen ? layer.frozen(t, h) : layer(t, h);
    if (l + 1 < linear_.num_layers()) h = relu(h);
  }
  return h;
}

template <class T>
Var<T> BatchNormCritic<T>::forward(Tape<T>& t, Var<T> x, nn::Mode mode) {
  return record<false>(t, x, mode);
}

template <class T>
Var<T> BatchNormCritic<T>::forward_frozen(Tape<T>& t, Var<T> x, nn::Mode mode) {
  return record<true>(t, x, mode);
}

template <class T>
std::vector<Parameter<T>*> BatchNormCritic<T>::parameters() {
  std::vector<Parameter<T>*> all = linear_.parameters();
  for (nn::BatchNorm<T>& norm : norms_)
    for (Parameter<T>* p : norm.parameters()) all.push_back(p);
  return all;
}

template <class T>
std::vector<Parameter<T>*> BatchNormCritic<T>::buffers() {
  std::vector<Parameter<T>*> all;
  for (nn::BatchNorm<T>& norm : norms_)
    for (Parameter<T>* p : norm.buffers()) all.push_back(p);
  return all;
}

template class BatchNormCritic<float>;
template class BatchNormCritic<double>;

// ------------------------------------------------------------------ losses

// a' ~ pi(.|s'); [q; q'] = Q([(s, a); (s', a')]) in training mode; q' held fixed;
// y = r + gamma (1 - terminated) (min_i q_i' - alpha log pi(a'|s')); L = sum_i mse(q_i, y).
template <class T>
Var<T> crossq_critic_loss(Tape<T>& tape, nn::MLP<T>& actor, const CrossQCritics<T>& critics,
                          const TransitionBatch<T>& batch, const Mat<T>& next_noise, const SacLossOptions<T>& o) {
  const Eigen::Index n = batch.obs.rows();
  const Var<T> s = tape.constant(batch.obs), s2 = tape.constant(batch.next_obs);
  Var<T> a2, next_log_pi;
  {
    NoGradGuard<T> no_grad(tape);
    const PolicySample<T> next = sac_policy_sample(tape, actor, s2, next_noise, o.log_std_min, o.log_std_max);
    a2 = next.action;
    next_log_pi = next.log_pi;
  }
  // The joint batch: 2n rows through each critic, one set of batch statistics.
  const Var<T> joint = concat_rows(concat_cols(s, tape.constant(batch.action)), concat_cols(s2, a2));
  const Var<T> q1_all = critics.q1.forward(tape, joint, nn::Mode::train);
  const Var<T> q2_all = critics.q2.forward(tape, joint, nn::Mode::train);
  const Var<T> q1 = slice_rows(q1_all, 0, n), q2 = slice_rows(q2_all, 0, n);
  const Var<T> q_next = minimum(detach(slice_rows(q1_all, n, n)), detach(slice_rows(q2_all, n, n)));
  const Var<T> not_terminal = tape.constant((T(1) - batch.terminated.array()).matrix());
  const Var<T> y = detach(tape.constant(batch.reward) + o.gamma * mul(not_terminal, q_next - o.alpha * next_log_pi));
  if (o.huber_delta > 0) return huber_loss(q1, y, o.huber_delta) + huber_loss(q2, y, o.huber_delta);
  return mse_loss(q1, y) + mse_loss(q2, y);
}

// L_pi = mean(alpha log pi(a|s) - min_i Q_i(s, a)), critics frozen, running statistics.
template <class T>
Var<T> crossq_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, const CrossQCritics<T>& critics, const Mat<T>& obs,
                         const Mat<T>& noise, const SacLossOptions<T>& o, Mat<T>* log_pi_out) {
  const Var<T> s = tape.constant(obs);
  const PolicySample<T> pi = sac_policy_sample(tape, actor, s, noise, o.log_std_min, o.log_std_max);
  const Var<T> sa = concat_cols(s, pi.action);
  const Var<T> q = minimum(critics.q1.forward_frozen(tape, sa, nn::Mode::eval),
                           critics.q2.forward_frozen(tape, sa, nn::Mode::eval));
  if (log_pi_out) *log_pi_out = pi.log_pi.value();
  return mean(o.alpha * pi.log_pi - q);
}

#define AG_CROSSQ_INSTANTIATE(T)                                                                               \
  template Var<T> crossq_critic_loss(Tape<T>&, nn::MLP<T>&, const CrossQCritics<T>&, const TransitionBatch<T>&, \
                                     const Mat<T>&, const SacLossOptions<T>&);                                 \
  template Var<T> crossq_actor_loss(Tape<T>&, nn::MLP<T>&, const CrossQCritics<T>&, const Mat<T>&,              \
                                    const Mat<T>&, const SacLossOptions<T>&, Mat<T>*);
AG_CROSSQ_INSTANTIATE(float)
AG_CROSSQ_INSTANTIATE(double)
#undef AG_CROSSQ_INSTANTIATE

// ------------------------------------------------------------------ agent

namespace {
const CrossQConfig& validated(const CrossQConfig& c) {
  c.validate();
  return c;
}

nn::BatchNormConfig norm_config(const CrossQConfig& c) { return {c.bn_momentum, c.bn_eps}; }
}  // namespace

CrossQAgent::CrossQAgent(const CrossQConfig& config, const gym::Box& observation_space,
                         const gym::Space& action_space, std::uint64_t seed)
    : config_(validated(config)),
      observation_space_(observation_space),
      action_space_(action_space),
      box_action_(action_space_, "CrossQAgent"),
      obs_dim_(observation_space_.size()),
      act_dim_(box_action_.size()),
      rng_(Rng::derive(seed, kRngStream)),
      actor_(layer_sizes(obs_dim_, config_.hidden, 2 * act_dim_), nn::Activation::relu, nn::Activation::none,
             "actor", rng_, config_.init),
      q1_(obs_dim_ + act_dim_, config_.critic_hidden, "q1", rng_, config_.init, norm_config(config_)),
      q2_(obs_dim_ + act_dim_, config_.critic_hidden, "q2", rng_, config_.init, norm_config(config_)),
      log_alpha_("log_alpha", Mat<float>::Constant(1, 1, static_cast<float>(std::log(config_.alpha)))),
      alpha_(static_cast<float>(config_.alpha)),
      buffer_(config_.replay_capacity, obs_dim_, act_dim_),
      batch_(buffer_.make_batch(config_.batch_size)),
      noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      next_noise_(Mat<float>::Zero(config_.batch_size, act_dim_)),
      log_pi_(Mat<float>::Zero(config_.batch_size, 1)),
      acting_(obs_dim_, act_dim_),
      obs_scale_(config_.obs_scale, obs_dim_, "CrossQConfig"),
      unit_seed_(Mat<float>::Ones(1, 1)),
      assembly_(config_.action_repeat, config_.n_step, config_.gamma, config_.reward_scale, obs_dim_, act_dim_),
      slot_discount_(assembly_.make_slot_discounts(config_.replay_capacity)) {
  if (config_.batch_size < 2)
    throw std::invalid_argument("CrossQConfig: batch_size = " + std::to_string(config_.batch_size) +
                                ": must be >= 2 (batch normalisation needs two rows)");
  episode_.obs = Eigen::VectorXd::Zero(obs_dim_);
  if (assembly_.variable_discount()) bootstrap_terminated_.setZero(config_.batch_size, 1);
  if (config_.actor_head_scale != 1.0) {
    Parameter<float>& head = actor_.layer(actor_.num_layers() - 1).weight;
    head.value *= static_cast<float>(config_.actor_head_scale);
    ++head.version;
  }
  critic_params_ = concat_params(q1_.parameters(), q2_.parameters());
  critic_buffers_ = concat_params(q1_.buffers(), q2_.buffers());
  const double beta1 = config_.adam_beta1;
  const auto adam = [beta1](double lr) { return nn::AdamConfig{lr, beta1, 0.999, 1e-8, 0}; };
  actor_opt_ = std::make_unique<nn::Adam<float>>(actor_.parameters(), adam(config_.actor_lr));
  critic_opt_ = std::make_unique<nn::Adam<float>>(critic_params_, adam(config_.critic_lr));
  alpha_opt_ = std::make_unique<nn::Adam<float>>(std::vector<Parameter<float>*>{&log_alpha_}, adam(config_.alpha_lr));
}

std::vector<Parameter<float>*> CrossQAgent::parameters() {
  auto all = concat_params(actor_.parameters(), critic_params_);
  all.push_back(&log_alpha_);
  return concat_params(std::move(all), critic_buffers_);
}

const gym::Action& CrossQAgent::act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.deterministic(actor_, obs_scale_, box_action_, obs);
}

const Eigen::VectorXd& CrossQAgent::act(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  return acting_.sample(actor_, obs_scale_, obs, static_cast<float>(config_.log_std_min),
                        static_cast<float>(config_.log_std_max), rng_);
}

Diagnostics CrossQAgent::diagnostics(const TaskProbe& task) {
  ContinuousProbe probe;
  probe.actor = [this](const Mat<float>& obs, Mat<float>& actions) {
    Mat<float> out;
    actor_.infer(obs, out);
    actions = out.leftCols(act_dim_).array().tanh();
  };
  // The critics as the actor sees them: evaluation mode, on a tape of its own
  // (recording changes no running statistic).
  probe.critic = [this](const Mat<float>& obs, const Mat<float>& actions, Mat<float>& q) {
    Mat<float> sa(obs.rows(), obs.cols() + actions.cols());
    sa << obs, actions;
    probe_tape_.clear();
    NoGradGuard<float> no_grad(probe_tape_);
    const Var<float> x = probe_tape_.constant(sa);
    q = minimum(q1_.forward_frozen(probe_tape_, x, nn::Mode::eval), q2_.forward_frozen(probe_tape_, x, nn::Mode::eval))
            .value();
  };
  Diagnostics d = probe_continuous(buffer_, obs_scale_, probe, 0, task);
  d.push_back({"alpha", alpha_});
  return d;
}

// One update: the critics on the joint forward; every policy_delay-th update
// also the actor against the freshly stepped critics (evaluation mode), then
// the temperature. No target network to move.
void CrossQAgent::update() {
  if (buffer_.empty()) throw std::logic_error("CrossQAgent::update: the replay buffer is empty");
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
  const Var<float> critic_loss = crossq_critic_loss(
      critic_tape_, actor_, CrossQCritics<float>{q1_, q2_},
      TransitionBatch<float>{batch_.obs, batch_.action, batch_.reward, batch_.next_obs,
                             n_step ? bootstrap_terminated_ : batch_.terminated},
      next_noise_, options);
  require_finite_loss(critic_loss.item(), "CrossQ critic loss", steps_done_);
  critic_tape_.backward(critic_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(critic_params_, clip);
  critic_opt_->step_and_zero_grad();
  last_critic_loss_ = critic_loss.item();
  ++updates_done_;
  if (updates_done_ % config_.policy_delay != 0) return;

  fill_normal(noise_, rng_);
  actor_tape_.clear();
  const Var<float> actor_loss =
      crossq_actor_loss(actor_tape_, actor_, CrossQCritics<float>{q1_, q2_}, batch_.obs, noise_, options, &log_pi_);
  require_finite_loss(actor_loss.item(), "CrossQ actor loss", steps_done_);
  actor_tape_.backward(actor_loss, unit_seed_);
  if (clip > 0) nn::clip_grad_norm(actor_opt_->parameters(), clip);
  actor_opt_->step_and_zero_grad();

  if (config_.auto_alpha)
    alpha_ = sac_temperature_step(alpha_tape_, log_alpha_, *alpha_opt_, log_pi_,
                                  static_cast<float>(config_.target_entropy), "CrossQ temperature loss", steps_done_);
}

void CrossQAgent::train(gym::Env& env, long steps, const TrainCallbacks& callbacks) {
  require_spaces("CrossQAgent", env, observation_space_, action_space_);
  const OffPolicySchedule schedule{config_.random_warmup_actions, config_.warmup, config_.updates_per_step};
  train_off_policy(
      "CrossQAgent", {assembly_, buffer_, slot_discount_, rng_, box_action_, steps_done_, episodes_done_, episode_},
      schedule, env, steps, callbacks,
      [this](const Eigen::VectorXd& obs) -> const Eigen::VectorXd& { return act(obs); }, [this] { update(); });
}

}  // namespace ag::rl
