// TD3. Reads like the pseudo-code of docs/algorithms.md: config, the TD
// target with target policy smoothing, the two losses, then the agent.
#include <aerograd/rl/td3.hpp>
#include <aerograd/rl/config_check.hpp>
#include <aerograd/rl/network_util.hpp>
#include <aerograd/rl/off_policy.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::rl {

// ------------------------------------------------------------------ config

Td3Config Td3Config::paper() { return Td3Config{}; }

Td3Config Td3Config::tuned() {
  // The open-arena setting of docs/tuning.md: SAC's tuned recipe (5-step
  // decisions, rewards x 0.1, Huber loss and norm clip against the
  // +-100..300 terminals, batch 256, 2 updates per decision, uniform warm-up,
  // small actor head) with 5-decision returns, broader exploration and
  // SAC's goal-vector scale (test_learn_td3: >= 80% success on seeds 1, 2, 3
  // at 15k, 50k, 15k steps; without the scale seed 2 never learns).
  Td3Config c = paper();
  c.random_warmup_actions = true;
  c.warmup = 1'000;
  c.actor_head_scale = 0.01;
  c.reward_scale = 0.1;
  c.action_repeat = 5;
  c.n_step = 5;
  c.updates_per_step = 2;
  c.batch_size = 256;
  c.grad_clip_norm = 1;
  c.critic_huber_delta = 1;
  c.exploration_sigma = 0.3;
  c.obs_scale = ObsScale::goal_scaled(5.0);
  return c;
}

void Td3Config::validate() const {
  const FieldCheck check("Td3Config");
  check.hidden_layers(hidden);
  if (replay_capacity <= 0) check.fail("replay_capacity", std::to_string(replay_capacity), "must be > 0");
  if (batch_size <= 0) check.fail("batch_size", std::to_string(batch_size), "must be > 0");
  if (warmup < 0) check.fail("warmup", std::to_string(warmup), "must be >= 0");
  if (!(gamma >= 0 && gamma <= 1)) check.fail("gamma", std::to_string(gamma), "must lie in [0, 1]");
  if (!(tau >= 0 && tau <= 1)) check.fail("tau", std::to_string(tau), "must lie in [0, 1]");
  if (!(actor_lr > 0)) check.fail("actor_lr", std::to_string(actor_lr), "must be > 0");
  if (!(critic_lr > 0)) check.fail("critic_lr", std::to_string(critic_lr), "must be > 0");
  if (!(exploration_sigma >= 0 && std::isfinite(exploration_sigma)))
    check.fail("exploration_sigma", std::to_string(exploration_sigma), "must be >= 0 and finite");
  if (!(target_noise_sigma >= 0 && std::isfinite(target_noise_sigma)))
    check.fail("target_noise_sigma", std::to_string(target_noise_sigma), "must be >= 0 and finite");
  if (!(target_noise_clip >= 0 && std::isfinite(target_noise_clip)))
    check.fail("target_noise_clip", std::to_string(target_noise_clip), "must be >= 0 and finite");
  if (policy_delay < 1) check.fail("policy_delay", std::to_string(policy_delay), "must be >= 1");
  if (updates_per_step < 0) check.fail("updates_per_step", std::to_string(updates_per_step), "must be >= 0");
  if (!(actor_head_scale > 0 && std::isfinite(actor_head_scale)))
    check.fail("actor_head_scale", std::to_string(actor_head_scale), "must be > 0 and finite");
  if (!(reward_scale > 0 && std::isfinite(reward_scale)))
    check.fail("reward_scale", std::to_string(reward_scale), "must be > 0 and finite");
  if (!(grad_clip_norm >= 0 && std::isfinite(grad_clip_norm)))
    check.fail("grad_clip_norm", std::to_string(grad_clip_norm), "must be >= 0 (0 = off) and finite");
  if (action_repeat < 1)
    check.fail("action_repeat", std::to_string(action_repeat), "must be >= 1 (1 = a decision every step)");
  if (n_step < 1) check.fail("n_step", std::to_string(n_step), "must be >= 1 (1 = one-step targets)");
  if (!(critic_huber_delta >= 0 && std::isfinite(critic_huber_delta)))
    check.fail("critic_huber_delta", std::to_string(critic_huber_delta), "must be >= 0 (0 = squared error) and finite");
  ObsScale::validate(obs_scale, check);
}

// ------------------------------------------------------------------ losses

// a' = clip(mu'(s') + eps, -1, 1), eps = clip(N(0, sigma^2), -c, c);
// y = r + gamma (1 - terminated) min_i Q_i'(s', a').
template <class T>
Var<T> td3_td_target(Tape<T>& tape, nn::MLP<T>& actor_target, const TwinCritics<T>& critics,
                     const TransitionBatch<T>& batch, const Mat<T>& smoothing_noise, const Td3LossOptions<T>& o) {
  NoGradGuard<T> no_grad(tape);
  const Var<T> s2 = tape.constant(batch.next_obs);
  const Var<T> a2 = clamp(actor_target.forward(tape, s2) + tape.constant(smoothing_noise), T(-1), T(1));
  const Var<T> s2a2 = concat_cols(s2, a2);
  const Var<T> q_next = minimum(critics.q1_target.forward(tape, s2a2), critics.q2_target.forward(tape, s2a2));
  const Var<T> not_terminal = tape.constant((T(1) - batch.terminated.array()).matrix());
  return tape.constant(batch.reward) + o.gamma * mul(not_terminal, q_next);
}

// L_Q = mse(Q1(s, a), y) + mse(Q2(s, a), y) (or the Huber loss).
template <class T>
Var<T> td3_critic_loss(Tape<T>& tape, nn::MLP<T>& actor_target, const TwinCritics<T>& critics,
                       const TransitionBatch<T>& batch, const Mat<T>& smoothing_noise, const Td3LossOptions<T>& o) {
  const Var<T> y = td3_td_target(tape, actor_target, critics, batch, smoothing_noise, o);
  const Var<T> sa = concat_cols(tape.constant(batch.obs), tape.constant(batch.action));
  if (o.huber_delta > 0)
    return huber_loss(critics.q1.forward(tape, sa), y, o.huber_delta) +
           huber_loss(critics.q2.forward(tape, sa), y, o.huber_delta);
  return mse_loss(critics.q1.forward(tape, sa), y) + mse_loss(critics.q2.forward(tape, sa), y);
}

// L_mu = -mean(Q1(s, mu(s))), Q1 frozen.
template <class T>
Var<T> td3_actor_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& q1, const Mat<T>& obs) {
  const Var<T> s = tape.constant(obs);
  return -mean(q1.forward_frozen(tape, concat_cols(s, actor.forward(tape, s))));
}

#define AG_TD3_INSTANTIATE(T)                                                                              \
  template Var<T> td3_td_target(Tape<T>&, nn::MLP<T>&, const TwinCritics<T>&, const TransitionBatch<T>&,   \
                                const Mat<T>&, const Td3LossOptions<T>&);                                  \
  template Var<T> td3_critic_loss(Tape<T>&, nn::MLP<T>&, const TwinCritics<T>&, const TransitionBatch<T>&, \
                                  const Mat<T>&, const Td3LossOptions<T>&);                                \
  template Var<T> td3_actor_loss(Tape<T>&, nn::MLP<T>&, nn::MLP<T>&, const Mat<T>&);
AG_TD3_INSTANTIATE(float)
AG_TD3_INSTANTIATE(double)
#undef AG_TD3_INSTANTIATE

// ------------------------------------------------------------------ agent

namespace {
const Td3Config& validated(const Td3Config& c) {
  c.validate();
  return c;
}


nn::MLP<float> make_critic(const Td3Config& c, const char* name, Rng& rng) {
  return nn::MLP<float>(layer_sizes(env::kObsDim + env::kActDim, c.hidden, 1), nn::Activation::relu,
                        nn::Activation::none, name, rng, c.init);
}

nn::MLP<float> make_actor(const Td3Config& c, const char* name, Rng& rng) {
  return nn::MLP<float>(layer_sizes(env::kObsDim, c.hidden, env::kActDim), nn::Activation::relu,
                        nn::Activation::tanh, name, rng, c.init);
}
}  // namespace

Td3Agent::Td3Agent(const Td3Config& config, std::uint64_t seed)
    : config_(validated(config)),
      rng_(Rng::derive(seed, kRngStream)),
      actor_(make_actor(config_, "actor", rng_)),
      actor_target_(make_actor(config_, "actor_target", rng_)),
      q1_(make_critic(config_, "q1", rng_)),
      q2_(make_critic(config_, "q2", rng_)),
      q1_target_(make_critic(config_, "q1_target", rng_)),
      q2_target_(make_critic(config_, "q2_target", rng_)),
      buffer_(config_.replay_capacity, env::kObsDim, env::kActDim),
      batch_(buffer_.make_batch(config_.batch_size)),
      smoothing_noise_(Mat<float>::Zero(config_.batch_size, env::kActDim)),
      obs_row_(Mat<float>::Zero(1, env::kObsDim)),
      actor_out_(Mat<float>::Zero(1, env::kActDim)),
      obs_scale_(config_.obs_scale),
      unit_seed_(Mat<float>::Ones(1, 1)),
      assembly_(config_.action_repeat, config_.n_step, config_.gamma, config_.reward_scale),
      slot_discount_(assembly_.make_slot_discounts(config_.replay_capacity)) {
  if (assembly_.variable_discount()) bootstrap_terminated_.setZero(config_.batch_size, 1);
  if (config_.actor_head_scale != 1.0) {
    Parameter<float>& head = actor_.layer(actor_.num_layers() - 1).weight;
    head.value *= static_cast<float>(config_.actor_head_scale);
    ++head.version;
  }
  actor_params_ = actor_.parameters();
  actor_target_params_ = actor_target_.parameters();
  nn::hard_update(actor_target_params_, actor_params_);
  nn::hard_update(q1_target_.parameters(), q1_.parameters());
  nn::hard_update(q2_target_.parameters(), q2_.parameters());
  critic_params_ = concat_params(q1_.parameters(), q2_.parameters());
  critic_target_params_ = concat_params(q1_target_.parameters(), q2_target_.parameters());
  actor_opt_ = std::make_unique<nn::Adam<float>>(actor_params_, nn::AdamConfig{config_.actor_lr, 0.9, 0.999, 1e-8, 0});
  critic_opt_ = std::make_unique<nn::Adam<float>>(critic_params_, nn::AdamConfig{config_.critic_lr, 0.9, 0.999, 1e-8, 0});
}

std::vector<Parameter<float>*> Td3Agent::parameters() {
  auto all = concat_params(actor_params_, actor_target_params_);
  all = concat_params(std::move(all), critic_params_);
  return concat_params(std::move(all), critic_target_params_);
}

env::Vec3 Td3Agent::act_deterministic(const env::Observation& obs) {
  obs_row_ = obs.cast<float>().transpose();
  obs_scale_.apply(obs_row_);
  actor_.infer(obs_row_, actor_out_);
  return {static_cast<double>(actor_out_(0, 0)), static_cast<double>(actor_out_(0, 1)),
          static_cast<double>(actor_out_(0, 2))};
}

env::Vec3 Td3Agent::act(const env::Observation& obs) {
  env::Vec3 a = act_deterministic(obs);
  for (int j = 0; j < env::kActDim; ++j) a(j) = std::clamp(a(j) + config_.exploration_sigma * rng_.normal(), -1.0, 1.0);
  return a;
}

Diagnostics Td3Agent::diagnostics() {
  ContinuousProbe probe;
  probe.actor = [this](const Mat<float>& obs, Mat<float>& actions) { actor_.infer(obs, actions); };
  probe.critic = [this](const Mat<float>& obs, const Mat<float>& actions, Mat<float>& q) {
    Mat<float> sa(obs.rows(), obs.cols() + actions.cols()), q2;
    sa << obs, actions;
    q1_.infer(sa, q);
    q2_.infer(sa, q2);
    q = q.cwiseMin(q2);
  };
  return probe_continuous(buffer_, obs_scale_, probe, config_.exploration_sigma);
}

// Critics every update; actor and all three targets every policy_delay-th,
// the actor recorded after the critic step so it reads the new critic.
void Td3Agent::update() {
  if (buffer_.empty()) throw std::logic_error("Td3Agent::update: the replay buffer is empty");
  const auto clip = static_cast<float>(config_.grad_clip_norm);
  buffer_.sample(config_.batch_size, rng_, batch_);
  obs_scale_.apply(batch_.obs);
  obs_scale_.apply(batch_.next_obs);

  const double c = config_.target_noise_clip;
  for (Eigen::Index i = 0; i < smoothing_noise_.size(); ++i)
    smoothing_noise_(i) = static_cast<float>(std::clamp(config_.target_noise_sigma * rng_.normal(), -c, c));
  // Multi-step transitions bootstrap with gamma^k, k per slot: folded into
  // the terminal mask, y = r + 1 * (1 - m) (...) with 1 - m = gamma^k (1 - terminated).
  const bool multi_step = assembly_.variable_discount();
  if (multi_step) fold_slot_discounts(batch_, slot_discount_, bootstrap_terminated_);
  critic_tape_.clear();
  const Var<float> critic_loss = td3_critic_loss(
      critic_tape_, actor_target_, TwinCritics<float>{q1_, q2_, q1_target_, q2_target_},
      TransitionBatch<float>{batch_.obs, batch_.action, batch_.reward, batch_.next_obs,
                             multi_step ? bootstrap_terminated_ : batch_.terminated},
      smoothing_noise_,
      Td3LossOptions<float>{multi_step ? 1.0f : static_cast<float>(config_.gamma),
                            static_cast<float>(config_.critic_huber_delta)});
  require_finite_loss(critic_loss.item(), "TD3 critic loss", steps_done_);
  critic_tape_.backward(critic_loss, unit_seed_);  // the gradients are zero: every step leaves them so
  if (clip > 0) nn::clip_grad_norm(critic_params_, clip);
  critic_opt_->step_and_zero_grad();
  ++updates_done_;

  if (updates_done_ % config_.policy_delay == 0) {
    actor_tape_.clear();
    const Var<float> actor_loss = td3_actor_loss(actor_tape_, actor_, q1_, batch_.obs);
    require_finite_loss(actor_loss.item(), "TD3 actor loss", steps_done_);
    actor_tape_.backward(actor_loss, unit_seed_);
    if (clip > 0) nn::clip_grad_norm(actor_params_, clip);
    actor_opt_->step_and_zero_grad();
    const auto tau = static_cast<float>(config_.tau);
    nn::polyak_update(actor_target_params_, actor_params_, tau);
    nn::polyak_update(critic_target_params_, critic_params_, tau);
  }
}

// The environment loop is the one SAC shares (rl/off_policy.hpp).
void Td3Agent::train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) {
  const OffPolicySchedule schedule{config_.random_warmup_actions, config_.warmup, config_.updates_per_step};
  train_off_policy(
      "Td3Agent", {assembly_, buffer_, slot_discount_, rng_, steps_done_, episodes_done_, episode_return_}, schedule, env,
      steps, callbacks, [this](const env::Observation& obs) { return act(obs); }, [this] { update(); });
}

}  // namespace ag::rl
