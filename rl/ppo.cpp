// PPO with GAE, reading top to bottom like its pseudo-code:
//
//   actor mu(s) = tanh(MLP(s)), critic V(s), log sigma (fixed -0.5 or learned)
//   loop:
//     collect n_steps = 2048 steps:
//       z <- mu(s) + sigma eps, eps ~ N(0, I);  env.step(clip(z, -1, 1))
//       store s, z, log N(z; mu(s), sigma), r, V(s), V(s') (0 at a terminal;
//       at a truncation V of the final observation), terminated, done
//     A <- GAE(gamma 0.99, lambda 0.95);  R <- A + V
//     for 10 epochs, for each shuffled minibatch of 64:
//       A_mb <- (A_mb - mean) / (std + 1e-8)
//       rho <- exp(log pi(z | s) - log pi_old(z | s))
//       L <- -mean min(rho A, clip(rho, 0.8, 1.2) A) + 0.5 mean (V(s) - R)^2 - 0.01 H
//       Adam step on L after clipping the global gradient norm to 0.5
#include <aerograd/rl/ppo.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ag::rl {

// ---------------------------------------------------------------- configuration

// The presets are in rl/presets.cpp, the field table in ppo.hpp.

// ---------------------------------------------------------------- GAE

void compute_gae(const GaeRollout& rollout, const GaeOptions& options, std::span<float> advantage,
                 std::span<float> returns) {
  const auto& [reward, value, next_value, terminated, done] = rollout;
  const double gamma = options.gamma, lambda = options.lambda;
  const std::size_t n = reward.size();
  if (value.size() != n || next_value.size() != n || terminated.size() != n || done.size() != n ||
      advantage.size() != n || returns.size() != n)
    throw std::invalid_argument("compute_gae: " + std::to_string(n) + " rewards but " + std::to_string(value.size()) +
                                " values, " + std::to_string(next_value.size()) + " next values, " +
                                std::to_string(terminated.size()) + " terminated, " + std::to_string(done.size()) +
                                " done, " + std::to_string(advantage.size()) + "/" + std::to_string(returns.size()) +
                                " outputs; all must be equal");
  // Accumulated in double: 2,048 terms with gamma lambda ~ 0.94 lose bits in float.
  double gae = 0;
  for (std::size_t k = n; k-- > 0;) {
    const double bootstrap = terminated[k] ? 0.0 : gamma * next_value[k];
    const double delta = reward[k] + bootstrap - value[k];
    gae = delta + (done[k] ? 0.0 : gamma * lambda * gae);
    advantage[k] = static_cast<float>(gae);
    returns[k] = static_cast<float>(gae + value[k]);
  }
}

// ---------------------------------------------------------------- the loss

namespace {
// -mean min(rho A, clip(rho, 1 - eps, 1 + eps) A).
template <class T>
Var<T> clipped_surrogate(Var<T> ratio, Var<T> adv, T clip_range) {
  const Var<T> unclipped = mul(ratio, adv);
  const Var<T> clipped = mul(clamp(ratio, T(1) - clip_range, T(1) + clip_range), adv);
  return -mean(minimum(unclipped, clipped));
}
}  // namespace

template <class T>
PpoLoss<T> ppo_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& critic, Var<T> log_std, const PpoBatch<T>& batch,
                    const PpoLossOptions<T>& options) {
  const auto& [obs, actions, old_log_prob, advantages, returns] = batch;
  const Eigen::Index n = obs.rows();
  if (actions.rows() != n || old_log_prob.rows() != n || old_log_prob.cols() != 1 || advantages.rows() != n ||
      advantages.cols() != 1 || returns.rows() != n || returns.cols() != 1 || log_std.rows() != 1 ||
      log_std.cols() != actions.cols())
    throw std::invalid_argument("ppo_loss: " + std::to_string(n) + " observations need actions (n, m), " +
                                "old_log_prob, advantages, returns (n, 1) and log_std (1, m); got actions " +
                                std::to_string(actions.rows()) + "x" + std::to_string(actions.cols()) +
                                ", log_std " + std::to_string(log_std.rows()) + "x" +
                                std::to_string(log_std.cols()));
  const Var<T> s = tape.constant(obs);
  const Var<T> adv = tape.constant(advantages);

  const Var<T> log_prob = gaussian_log_prob(tape.constant(actions), actor.forward(tape, s), log_std);
  const Var<T> ratio = exp(log_prob - tape.constant(old_log_prob));
  const Var<T> policy = clipped_surrogate(ratio, adv, options.clip_range);

  const Var<T> value = mse_loss(critic.forward(tape, s), tape.constant(returns));

  // H = sum_j (log sigma_j + 1/2 log(2 pi e)) for a diagonal Gaussian.
  const T half_log_2pi_e = T(0.5) * std::log(T(2) * std::numbers::pi_v<T> * std::numbers::e_v<T>);
  const Var<T> entropy = sum(log_std) + T(log_std.cols()) * half_log_2pi_e;

  const Var<T> total = policy + options.value_coef * value - options.entropy_coef * entropy;
  return {total, policy, value, entropy, ratio};
}

template <class T>
PpoLoss<T> ppo_categorical_loss(Tape<T>& tape, nn::MLP<T>& actor, nn::MLP<T>& critic, const PpoBatch<T>& batch,
                                std::span<const int> action_index, const PpoLossOptions<T>& options) {
  const Eigen::Index n = batch.obs.rows();
  if (static_cast<Eigen::Index>(action_index.size()) != n || batch.old_log_prob.rows() != n ||
      batch.old_log_prob.cols() != 1 || batch.advantages.rows() != n || batch.advantages.cols() != 1 ||
      batch.returns.rows() != n || batch.returns.cols() != 1)
    throw std::invalid_argument("ppo_categorical_loss: " + std::to_string(n) + " observations need " +
                                std::to_string(n) + " action indices and old_log_prob, advantages, returns (n, 1); got " +
                                std::to_string(action_index.size()) + " indices");
  const Var<T> s = tape.constant(batch.obs);
  const Var<T> adv = tape.constant(batch.advantages);

  const Var<T> log_pi = log_softmax(actor.forward(tape, s));  // (n, actions)
  const Var<T> log_prob = gather_rows(log_pi, action_index);
  const Var<T> ratio = exp(log_prob - tape.constant(batch.old_log_prob));
  const Var<T> policy = clipped_surrogate(ratio, adv, options.clip_range);

  const Var<T> value = mse_loss(critic.forward(tape, s), tape.constant(batch.returns));

  // H(s) = -sum_a pi(a|s) log pi(a|s), averaged over the batch.
  const Var<T> entropy = -mean(row_sum(mul(exp(log_pi), log_pi)));

  const Var<T> total = policy + options.value_coef * value - options.entropy_coef * entropy;
  return {total, policy, value, entropy, ratio};
}

template PpoLoss<float> ppo_loss(Tape<float>&, nn::MLP<float>&, nn::MLP<float>&, Var<float>, const PpoBatch<float>&,
                                 const PpoLossOptions<float>&);
template PpoLoss<double> ppo_loss(Tape<double>&, nn::MLP<double>&, nn::MLP<double>&, Var<double>,
                                  const PpoBatch<double>&, const PpoLossOptions<double>&);
template PpoLoss<float> ppo_categorical_loss(Tape<float>&, nn::MLP<float>&, nn::MLP<float>&, const PpoBatch<float>&,
                                             std::span<const int>, const PpoLossOptions<float>&);
template PpoLoss<double> ppo_categorical_loss(Tape<double>&, nn::MLP<double>&, nn::MLP<double>&,
                                              const PpoBatch<double>&, std::span<const int>,
                                              const PpoLossOptions<double>&);

// ---------------------------------------------------------------- PPO-Lag

// (A_r - lambda (A_c - mean A_c)) / (1 + lambda).
template <class T>
Mat<T> lagrangian_advantage(const Mat<T>& reward_advantage, const Mat<T>& cost_advantage, T lambda) {
  if (reward_advantage.rows() != cost_advantage.rows() || reward_advantage.cols() != 1 || cost_advantage.cols() != 1)
    throw std::invalid_argument("lagrangian_advantage: advantages " + std::to_string(reward_advantage.rows()) + "x" +
                                std::to_string(reward_advantage.cols()) + " and " +
                                std::to_string(cost_advantage.rows()) + "x" + std::to_string(cost_advantage.cols()) +
                                ": both must be (n, 1)");
  if (!(lambda >= T(0)))
    throw std::invalid_argument("lagrangian_advantage: lambda = " + std::to_string(lambda) + ": must be >= 0");
  const T centre = cost_advantage.size() > 0 ? cost_advantage.mean() : T(0);
  return ((reward_advantage.array() - lambda * (cost_advantage.array() - centre)) / (T(1) + lambda)).matrix();
}

template <class T>
Var<T> ppo_cost_value_loss(Tape<T>& tape, nn::MLP<T>& cost_critic, const Mat<T>& obs, const Mat<T>& cost_returns) {
  if (cost_returns.rows() != obs.rows() || cost_returns.cols() != 1)
    throw std::invalid_argument("ppo_cost_value_loss: " + std::to_string(obs.rows()) +
                                " observations need cost returns (n, 1), got " +
                                std::to_string(cost_returns.rows()) + "x" + std::to_string(cost_returns.cols()));
  return mse_loss(cost_critic.forward(tape, tape.constant(obs)), tape.constant(cost_returns));
}

template Mat<float> lagrangian_advantage(const Mat<float>&, const Mat<float>&, float);
template Mat<double> lagrangian_advantage(const Mat<double>&, const Mat<double>&, double);
template Var<float> ppo_cost_value_loss(Tape<float>&, nn::MLP<float>&, const Mat<float>&, const Mat<float>&);
template Var<double> ppo_cost_value_loss(Tape<double>&, nn::MLP<double>&, const Mat<double>&, const Mat<double>&);

// ---------------------------------------------------------------- the agent

namespace {
int action_count(const gym::Space& space) {
  return space.is_discrete() ? space.discrete().n() : space.box().size();
}

std::vector<int> net_sizes(const PpoConfig& c, int in, int out) {
  c.validate();
  std::vector<int> sizes{in};
  sizes.insert(sizes.end(), c.hidden.begin(), c.hidden.end());
  sizes.push_back(out);
  return sizes;
}

std::vector<Parameter<float>*> trainable(nn::MLP<float>& actor, nn::MLP<float>& critic, Parameter<float>& log_std,
                                         bool with_log_std) {
  std::vector<Parameter<float>*> all = actor.parameters();
  for (Parameter<float>* p : critic.parameters()) all.push_back(p);
  if (with_log_std) all.push_back(&log_std);
  return all;
}
}  // namespace

PpoAgent::PpoAgent(PpoConfig config, const gym::Box& observation_space, const gym::Space& action_space,
                   std::uint64_t seed)
    : config_(std::move(config)),
      observation_space_(observation_space),
      action_space_(action_space),
      discrete_(action_space_.is_discrete()),
      obs_dim_(observation_space_.size()),
      act_dim_(action_count(action_space_)),
      init_rng_(Rng::derive(seed, 0)),
      sample_rng_(Rng::derive(seed, 1)),
      shuffle_rng_(Rng::derive(seed, 2)),
      actor_(net_sizes(config_, obs_dim_, act_dim_), nn::Activation::relu,
             discrete_ ? nn::Activation::none : nn::Activation::tanh, "actor", init_rng_, config_.init),
      critic_(net_sizes(config_, obs_dim_, 1), nn::Activation::relu, nn::Activation::none, "critic", init_rng_,
              config_.init),
      log_std_("actor.log_std",
               Mat<float>::Constant(1, discrete_ ? 1 : act_dim_, static_cast<float>(config_.log_std_init))),
      adam_(trainable(actor_, critic_, log_std_, config_.learn_log_std && !discrete_),
            nn::AdamConfig{config_.lr, 0.9, 0.999, 1e-8, 0}),
      obs_(config_.n_steps, obs_dim_),
      actions_(config_.n_steps, discrete_ ? 1 : act_dim_),
      log_prob_(config_.n_steps, 1),
      reward_(static_cast<std::size_t>(config_.n_steps)),
      value_(reward_.size()),
      next_value_(reward_.size()),
      advantage_(reward_.size()),
      return_(reward_.size()),
      terminated_(reward_.size()),
      done_(reward_.size()),
      order_(reward_.size()),
      mb_obs_(config_.minibatch_size, obs_dim_),
      mb_actions_(config_.minibatch_size, discrete_ ? 1 : act_dim_),
      mb_log_prob_(config_.minibatch_size, 1),
      mb_adv_(config_.minibatch_size, 1),
      mb_ret_(config_.minibatch_size, 1),
      obs_row_(1, obs_dim_),
      mean_row_(1, act_dim_),
      value_row_(1, 1),
      u_(Eigen::VectorXd::Zero(discrete_ ? 0 : act_dim_)) {
  if (!discrete_) box_action_.emplace(action_space_, "PpoAgent");
  episode_.obs = Eigen::VectorXd::Zero(obs_dim_);
  if (config_.init == nn::Init::orthogonal) {
    // A near-zero policy head starts every action near the mean 0 (or every
    // logit near 0: a uniform policy) with the same spread (SB3/CleanRL);
    // the MLP already gave the value head gain 1.
    nn::init_orthogonal(actor_.layer(actor_.num_layers() - 1).weight, init_rng_, 0.01f);
  }
  trained_ = adam_.parameters();
  loss_options_.clip_range = static_cast<float>(config_.clip_range);
  loss_options_.value_coef = static_cast<float>(config_.value_coef);
  loss_options_.entropy_coef = static_cast<float>(config_.entropy_coef);
  if (config_.lagrangian) {
    cost_critic_.emplace(net_sizes(config_, obs_dim_, 1), nn::Activation::relu, nn::Activation::none, "cost_critic",
                         init_rng_, config_.init);
    cost_adam_ = std::make_unique<nn::Adam<float>>(cost_critic_->parameters(),
                                                   nn::AdamConfig{config_.lr, 0.9, 0.999, 1e-8, 0});
    lagrange_.emplace(config_);
    for (auto* v : {&cost_, &cost_value_, &cost_next_value_, &cost_advantage_, &cost_return_})
      v->assign(reward_.size(), 0.0f);
    mb_cost_adv_.resize(config_.minibatch_size, 1);
    mb_cost_ret_.resize(config_.minibatch_size, 1);
  }
}

std::vector<Parameter<float>*> PpoAgent::parameters() {
  std::vector<Parameter<float>*> all = actor_.parameters();
  if (!discrete_) all.push_back(&log_std_);
  for (Parameter<float>* p : critic_.parameters()) all.push_back(p);
  if (cost_critic_)
    for (Parameter<float>* p : cost_critic_->parameters()) all.push_back(p);
  return all;
}

Diagnostics PpoAgent::diagnostics(const TaskProbe&) {
  if (!lagrange_) return {};
  return {{"lagrange_multiplier", lagrange_->lambda()}, {"cost_estimate", lagrange_->cost_estimate()}};
}

const gym::Action& PpoAgent::act_deterministic(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  to_row(obs, obs_row_);
  actor_.infer(obs_row_, mean_row_);
  if (discrete_) {
    Eigen::Index best = 0;
    mean_row_.row(0).maxCoeff(&best);
    action_.discrete = static_cast<int>(best);
    return action_;
  }
  for (int j = 0; j < act_dim_; ++j) u_(j) = std::clamp(static_cast<double>(mean_row_(0, j)), -1.0, 1.0);
  action_ = box_action_->to_env(u_);
  return action_;
}

float PpoAgent::sample_action(int t) {
  if (discrete_) {
    // a ~ softmax(logits), by inversion of one uniform draw; log pi(a|s) in
    // the form log_softmax uses, so the first epoch's ratio is 1 up to rounding.
    const float m = mean_row_.maxCoeff();
    const float lse = m + std::log((mean_row_.array() - m).exp().sum());
    const double draw = sample_rng_.uniform();
    double cumulative = 0;
    int a = act_dim_ - 1;
    for (int j = 0; j < act_dim_; ++j) {
      cumulative += std::exp(static_cast<double>(mean_row_(0, j) - lse));
      if (draw < cumulative) {
        a = j;
        break;
      }
    }
    actions_(t, 0) = static_cast<float>(a);
    action_.discrete = a;
    return mean_row_(0, a) - lse;
  }
  // z = mean + sigma eps; log N(z; mean, sigma) in the form gaussian_log_prob
  // uses, so the first epoch's ratio is 1 up to rounding.
  const float half_log_2pi = 0.5f * std::log(2.0f * std::numbers::pi_v<float>);
  float log_prob = 0;
  for (int j = 0; j < act_dim_; ++j) {
    const float log_sigma = log_std_.value(0, j);
    const float z = mean_row_(0, j) + std::exp(log_sigma) * static_cast<float>(sample_rng_.normal());
    actions_(t, j) = z;
    const float standardised = (z - mean_row_(0, j)) * std::exp(-log_sigma);
    log_prob += -0.5f * standardised * standardised - log_sigma - half_log_2pi;
    u_(j) = std::clamp(static_cast<double>(z), -1.0, 1.0);
  }
  action_ = box_action_->to_env(u_);
  return log_prob;
}

void PpoAgent::train(gym::Env& env, long steps, const TrainCallbacks& callbacks) {
  if (steps < 0) throw std::invalid_argument("PpoAgent::train: steps = " + std::to_string(steps) + " must be >= 0");
  require_spaces("PpoAgent", env, observation_space_, action_space_);
  for (long k = 0; k < steps; ++k) {
    if (episode_.over) {
      episode_.obs = env.reset();
      episode_.over = false;
      episode_.return_ = 0;
      episode_.length = 0;
      have_value_ = false;
    }
    to_row(episode_.obs, obs_row_);
    if (!have_value_) {
      critic_.infer(obs_row_, value_row_);
      current_value_ = value_row_(0, 0);
      if (cost_critic_) {
        cost_critic_->infer(obs_row_, value_row_);
        current_cost_value_ = value_row_(0, 0);
      }
    }

    actor_.infer(obs_row_, mean_row_);
    const int t = filled_;
    const float log_prob = sample_action(t);
    const gym::Step r = env.step(action_);
    ++steps_;

    obs_.row(t) = obs_row_;
    log_prob_(t, 0) = log_prob;
    reward_[static_cast<std::size_t>(t)] = static_cast<float>(config_.reward_scale * r.reward);
    value_[static_cast<std::size_t>(t)] = current_value_;
    terminated_[static_cast<std::size_t>(t)] = r.terminated ? 1 : 0;
    done_[static_cast<std::size_t>(t)] = (r.terminated || r.truncated) ? 1 : 0;
    // V(s') of the observation this step produced; at a truncation it is the
    // final observation, read here before the next reset replaces it.
    float next_value = 0, next_cost_value = 0;
    if (!r.terminated) {
      to_row(r.obs, obs_row_);
      critic_.infer(obs_row_, value_row_);
      next_value = value_row_(0, 0);
      if (cost_critic_) {
        cost_critic_->infer(obs_row_, value_row_);
        next_cost_value = value_row_(0, 0);
      }
    }
    next_value_[static_cast<std::size_t>(t)] = next_value;
    double cost = 0;
    if (lagrange_) {
      // PPO-Lag: the step's cost (unscaled) and Vc beside the reward's.
      cost = step_cost(env, "PpoAgent");
      const auto i = static_cast<std::size_t>(t);
      cost_[i] = static_cast<float>(cost);
      cost_value_[i] = current_cost_value_;
      cost_next_value_[i] = next_cost_value;
      current_cost_value_ = next_cost_value;
    }
    ++filled_;

    episode_.return_ += r.reward;
    ++episode_.length;
    episode_.obs = r.obs;
    current_value_ = next_value;
    have_value_ = !(r.terminated || r.truncated);
    end_episode_if_over(episode_, r, episodes_, steps_, env, callbacks);
    // The multiplier first: a rollout that ends a period is updated with the lambda it measured.
    if (lagrange_) lagrange_->record_step(cost, r.terminated || r.truncated);

    if (filled_ == config_.n_steps) {
      update();
      have_value_ = false;  // the critic changed
    }
  }
}

void PpoAgent::compute_advantages() {
  const auto n = static_cast<std::size_t>(filled_);
  const GaeRollout rollout{std::span<const float>(reward_.data(), n), std::span<const float>(value_.data(), n),
                           std::span<const float>(next_value_.data(), n),
                           std::span<const std::uint8_t>(terminated_.data(), n),
                           std::span<const std::uint8_t>(done_.data(), n)};
  compute_gae(rollout, GaeOptions{config_.gamma, config_.gae_lambda}, std::span<float>(advantage_.data(), n),
              std::span<float>(return_.data(), n));
  if (!lagrange_) return;
  const GaeRollout costs{std::span<const float>(cost_.data(), n), std::span<const float>(cost_value_.data(), n),
                         std::span<const float>(cost_next_value_.data(), n),
                         std::span<const std::uint8_t>(terminated_.data(), n),
                         std::span<const std::uint8_t>(done_.data(), n)};
  compute_gae(costs, GaeOptions{config_.gamma, config_.gae_lambda}, std::span<float>(cost_advantage_.data(), n),
              std::span<float>(cost_return_.data(), n));
}

void PpoAgent::update() {
  if (filled_ < 2) {
    filled_ = 0;
    return;
  }
  compute_advantages();
  const int n = filled_;
  for (int i = 0; i < n; ++i) order_[static_cast<std::size_t>(i)] = i;
  for (int epoch = 0; epoch < config_.epochs; ++epoch) {
    // Fisher-Yates with the project's generator.
    for (int i = n - 1; i > 0; --i) {
      const auto j = static_cast<int>(shuffle_rng_.uniform_int(static_cast<std::uint64_t>(i) + 1));
      std::swap(order_[static_cast<std::size_t>(i)], order_[static_cast<std::size_t>(j)]);
    }
    for (int start = 0; start < n; start += config_.minibatch_size) {
      const int count = std::min(config_.minibatch_size, n - start);
      if (count < 2) continue;  // a lone row has no advantage spread to normalise by
      update_minibatch(std::span<const int>(order_.data() + start, static_cast<std::size_t>(count)));
    }
  }
  ++updates_;
  filled_ = 0;
}

float PpoAgent::update_minibatch(std::span<const int> rows) {
  const auto m = static_cast<Eigen::Index>(rows.size());
  mb_obs_.resize(m, obs_dim_);
  mb_actions_.resize(m, actions_.cols());
  mb_log_prob_.resize(m, 1);
  mb_adv_.resize(m, 1);
  mb_ret_.resize(m, 1);
  mb_index_.resize(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < m; ++i) {
    const int r = rows[static_cast<std::size_t>(i)];
    if (r < 0 || r >= filled_)
      throw std::invalid_argument("PpoAgent::update_minibatch: row " + std::to_string(r) + " outside [0, " +
                                  std::to_string(filled_) + ")");
    mb_obs_.row(i) = obs_.row(r);
    mb_actions_.row(i) = actions_.row(r);
    mb_log_prob_(i, 0) = log_prob_(r, 0);
    mb_adv_(i, 0) = advantage_[static_cast<std::size_t>(r)];
    mb_ret_(i, 0) = return_[static_cast<std::size_t>(r)];
    if (discrete_) mb_index_[static_cast<std::size_t>(i)] = static_cast<int>(actions_(r, 0));
  }
  if (lagrange_) {
    mb_cost_adv_.resize(m, 1);
    mb_cost_ret_.resize(m, 1);
    for (Eigen::Index i = 0; i < m; ++i) {
      const auto r = static_cast<std::size_t>(rows[static_cast<std::size_t>(i)]);
      mb_cost_adv_(i, 0) = cost_advantage_[r];
      mb_cost_ret_(i, 0) = cost_return_[r];
    }
  }
  if (config_.normalize_advantages && m > 1) {
    const float mu = mb_adv_.mean();
    // Sample standard deviation (n - 1), as torch.std in SB3.
    const float sd = std::sqrt((mb_adv_.array() - mu).square().sum() / static_cast<float>(m - 1));
    mb_adv_ = ((mb_adv_.array() - mu) / (sd + 1e-8f)).matrix();
  }
  if (lagrange_) mb_adv_ = lagrangian_advantage(mb_adv_, mb_cost_adv_, static_cast<float>(lagrange_->lambda()));

  tape_.clear();
  const PpoBatch<float> batch{mb_obs_, mb_actions_, mb_log_prob_, mb_adv_, mb_ret_};
  PpoLoss<float> loss;
  if (discrete_) {
    loss = ppo_categorical_loss(tape_, actor_, critic_, batch, mb_index_, loss_options_);
  } else {
    const Var<float> log_std = config_.learn_log_std ? tape_.param(log_std_) : tape_.frozen(log_std_);
    loss = ppo_loss(tape_, actor_, critic_, log_std, batch, loss_options_);
  }
  require_finite_loss(loss.total.item(), "PPO loss", steps_);
  tape_.backward(loss.total);  // the gradients are zero: every update leaves them so
  if (config_.grad_clip_norm > 0) nn::clip_grad_norm(trained_, static_cast<float>(config_.grad_clip_norm));
  adam_.step_and_zero_grad();

  if (cost_critic_) {
    cost_tape_.clear();
    const Var<float> cost_loss = ppo_cost_value_loss(cost_tape_, *cost_critic_, mb_obs_, mb_cost_ret_);
    require_finite_loss(cost_loss.item(), "PPO cost value loss", steps_);
    cost_tape_.backward(cost_loss);
    if (config_.grad_clip_norm > 0)
      nn::clip_grad_norm(cost_adam_->parameters(), static_cast<float>(config_.grad_clip_norm));
    cost_adam_->step_and_zero_grad();
  }

  const Mat<float>& rho = loss.ratio.value();
  const float lo = 1.0f - loss_options_.clip_range, hi = 1.0f + loss_options_.clip_range;
  stats_.policy_loss = loss.policy.item();
  stats_.value_loss = loss.value.item();
  stats_.entropy = loss.entropy.item();
  stats_.clip_fraction =
      static_cast<float>(((rho.array() < lo) || (rho.array() > hi)).count()) / static_cast<float>(m);
  return loss.total.item();
}

}  // namespace ag::rl
