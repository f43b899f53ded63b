// DQN, reading top to bottom like its pseudo-code:
//
//   Q, Q_target <- Q; replay D (capacity 40,000); epsilon <- 1
//   for every environment step:
//     a <- uniform over the 27 actions with probability epsilon, else argmax_a Q(s, a)
//     s', r, terminated, truncated <- env.step(discrete_action(a))
//     D.add(s, a, r, s', terminated, truncated)
//     if |D| >= warm-up and step % update_every == 0:
//       sample a minibatch of 64
//       y <- r + gamma (1 - terminated) max_a' Q_target(s', a')      (no gradient)
//       minimise mean (Q(s, a) - y)^2 (or Huber) with Adam
//       epsilon <- max(0.05, 0.9997 epsilon)
//     every 400 steps after warm-up: Q_target <- Q
//     s <- s', or reset when the episode ended
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/config_check.hpp>

#include <aerograd/autograd/op.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::rl {

// ---------------------------------------------------------------- configuration

DqnConfig DqnConfig::paper() { return DqnConfig{}; }

DqnConfig DqnConfig::tuned() {
  // docs/tuning.md, one step at a time on the 8-obstacle arena, seeds 1-3,
  // 200,000 steps: the open-arena setting (Huber loss, norm clip 10, linear
  // epsilon over 30%) flies out of bounds (0%); the goal-vector scale makes
  // it learn (44%: 60, 0, 72.5) but Q then runs away and the policy
  // collapses; a target network copied every 2,000 steps instead of 400
  // keeps it (89%), and 5-step returns on top give 95.8% (97.5, 92.5, 97.5)
  // at 19.4% battery. The action hold and the reward scale that helped SAC
  // made DQN worse here (7%, 0%).
  DqnConfig c = paper();
  c.loss = TdLossKind::huber;
  c.huber_delta = 1;
  c.grad_clip_norm = 10;
  c.epsilon_schedule = EpsilonSchedule::linear;
  c.exploration_fraction = 0.3;
  c.obs_scale = ObsScale::goal_scaled(5.0);
  c.target_update_interval = 2'000;
  c.n_step = 5;
  return c;
}

void DqnConfig::validate() const {
  const FieldCheck check("DqnConfig");
  check.hidden_layers(hidden);
  check.require(replay_capacity > 0, "replay_capacity", replay_capacity, "must be > 0");
  check.require(batch_size > 0, "batch_size", batch_size, "must be > 0");
  check.require(warmup >= 1, "warmup", warmup, "must be >= 1");
  check.require(target_update_interval > 0, "target_update_interval", target_update_interval, "must be > 0");
  check.require(update_every > 0, "update_every", update_every, "must be > 0");
  check.require(gamma >= 0 && gamma <= 1, "gamma", gamma, "must be in [0, 1]");
  check.require(lr > 0 && std::isfinite(lr), "lr", lr, "must be > 0 and finite");
  check.require(huber_delta > 0, "huber_delta", huber_delta, "must be > 0");
  check.require(grad_clip_norm >= 0 && std::isfinite(grad_clip_norm), "grad_clip_norm", grad_clip_norm,
                "must be >= 0 (0 = off) and finite");
  check.require(reward_scale > 0 && std::isfinite(reward_scale), "reward_scale", reward_scale,
                "must be > 0 and finite");
  if (!(epsilon_end >= 0 && epsilon_end <= epsilon_start && epsilon_start <= 1))
    check.fail("epsilon_start/epsilon_end", std::to_string(epsilon_start) + "/" + std::to_string(epsilon_end),
               "need 0 <= epsilon_end <= epsilon_start <= 1");
  check.require(epsilon_decay > 0 && epsilon_decay <= 1, "epsilon_decay", epsilon_decay, "must be in (0, 1]");
  check.require(total_steps > 0, "total_steps", total_steps, "must be > 0");
  check.require(exploration_fraction > 0 && exploration_fraction <= 1, "exploration_fraction", exploration_fraction,
                "must be in (0, 1]");
  check.require(action_repeat >= 1, "action_repeat", action_repeat, "must be >= 1");
  check.require(n_step >= 1, "n_step", n_step, "must be >= 1");
  ObsScale::validate(obs_scale, check);
}

double dqn_epsilon(const DqnConfig& c, long steps, long updates) {
  if (c.epsilon_schedule == EpsilonSchedule::multiplicative) {
    const double e = c.epsilon_start * std::pow(c.epsilon_decay, static_cast<double>(updates));
    return e > c.epsilon_end ? e : c.epsilon_end;
  }
  const double span = c.exploration_fraction * static_cast<double>(c.total_steps);
  const double progress = static_cast<double>(steps) / span;
  if (progress >= 1) return c.epsilon_end;
  return c.epsilon_start + (c.epsilon_end - c.epsilon_start) * progress;
}

// ---------------------------------------------------------------- the TD loss

template <class T>
Var<T> q_values(Var<T> output, bool dueling) {
  if (!dueling) return output;
  const Eigen::Index k = output.cols() - 1;
  if (k < 1)
    throw std::invalid_argument("q_values: a dueling output needs 1 + k columns (V, then k advantages), got " +
                                std::to_string(output.cols()));
  const Var<T> v = slice_cols(output, 0, 1);
  const Var<T> a = slice_cols(output, 1, k);
  // (V - mean A) broadcast over the k columns as a product with a row of ones.
  const Var<T> ones = output.tape->constant(Mat<T>::Ones(1, k));
  return add(a, matmul(sub(v, row_mean(a)), ones));
}
template Var<float> q_values(Var<float>, bool);
template Var<double> q_values(Var<double>, bool);

template <class T>
Var<T> dqn_td_loss(Tape<T>& tape, nn::MLP<T>& online, nn::MLP<T>& target, const DiscreteTransitionBatch<T>& batch,
                   const TdLossOptions<T>& options) {
  const Mat<T>& obs = batch.obs;
  const std::span<const int> actions = batch.action;
  const Mat<T>& reward = batch.reward;
  const Mat<T>& next_obs = batch.next_obs;
  const Mat<T>& terminated = batch.terminated;
  const Eigen::Index n = obs.rows();
  if (next_obs.rows() != n || reward.rows() != n || reward.cols() != 1 || terminated.rows() != n ||
      terminated.cols() != 1 || static_cast<Eigen::Index>(actions.size()) != n)
    throw std::invalid_argument("dqn_td_loss: batch of " + std::to_string(n) + " observations but next_obs has " +
                                std::to_string(next_obs.rows()) + " rows, reward is " +
                                std::to_string(reward.rows()) + "x" + std::to_string(reward.cols()) +
                                ", terminated is " + std::to_string(terminated.rows()) + "x" +
                                std::to_string(terminated.cols()) + ", actions has " +
                                std::to_string(actions.size()) + "; need n, (n,1), (n,1), n");

  // The target y is a constant of this loss: one node without a gradient,
  // written into its reused buffer, so a reused tape allocates nothing for it
  // after the first update. The action is chosen by q_select (the online
  // network under double DQN) and valued by the target network.
  Var<T> y{};
  {
    NoGradGuard<T> no_grad(tape);
    const Var<T> s2 = tape.constant(next_obs);
    const Var<T> q_next = q_values(target.forward(tape, s2), options.dueling);
    const Var<T> q_select = options.double_dqn ? q_values(online.forward(tape, s2), options.dueling) : q_next;
    y = record_constant("dqn_td_target", {q_next, q_select}, [&](auto& fw) {
      const Mat<T>& qn = fw.in(0);
      const Mat<T>& qs = fw.in(1);
      Mat<T>& yv = fw.value();
      yv.resize(n, 1);
      for (Eigen::Index i = 0; i < n; ++i) {
        Eigen::Index best = 0;
        qs.row(i).maxCoeff(&best);
        yv(i, 0) = reward(i, 0) + options.gamma * (T(1) - terminated(i, 0)) * qn(i, best);
      }
    });
  }

  const Var<T> q_sa = gather_rows(q_values(online.forward(tape, tape.constant(obs)), options.dueling), actions);
  return options.loss == TdLossKind::huber ? huber_loss(q_sa, y, options.huber_delta) : mse_loss(q_sa, y);
}

template Var<float> dqn_td_loss(Tape<float>&, nn::MLP<float>&, nn::MLP<float>&, const DiscreteTransitionBatch<float>&,
                                const TdLossOptions<float>&);
template Var<double> dqn_td_loss(Tape<double>&, nn::MLP<double>&, nn::MLP<double>&,
                                 const DiscreteTransitionBatch<double>&, const TdLossOptions<double>&);

// ---------------------------------------------------------------- the agent

namespace {
std::vector<int> q_sizes(const DqnConfig& c) {
  c.validate();
  std::vector<int> sizes{env::kObsDim};
  sizes.insert(sizes.end(), c.hidden.begin(), c.hidden.end());
  sizes.push_back(env::kNumDiscreteActions + (c.dueling ? 1 : 0));
  return sizes;
}
}  // namespace

DqnAgent::DqnAgent(DqnConfig config, std::uint64_t seed)
    : config_(std::move(config)),
      init_rng_(Rng::derive(seed, 0)),
      explore_rng_(Rng::derive(seed, 1)),
      replay_rng_(Rng::derive(seed, 2)),
      q_(q_sizes(config_), nn::Activation::relu, nn::Activation::none, "q", init_rng_, config_.init),
      q_target_(q_sizes(config_), nn::Activation::relu, nn::Activation::none, "q_target", init_rng_, config_.init),
      adam_(q_.parameters(), nn::AdamConfig{config_.lr, 0.9, 0.999, 1e-8, 0}),
      replay_(config_.replay_capacity, env::kObsDim, 1),
      batch_(replay_.make_batch(config_.batch_size)),
      obs_row_(1, env::kObsDim),
      q_row_(1, env::kNumDiscreteActions + (config_.dueling ? 1 : 0)),
      obs_scale_(config_.obs_scale),
      assembly_(config_.action_repeat, config_.n_step, config_.gamma, config_.reward_scale),
      slot_discount_(assembly_.make_slot_discounts(config_.replay_capacity)),
      epsilon_(config_.epsilon_start) {
  if (assembly_.variable_discount()) bootstrap_terminated_.setZero(config_.batch_size, 1);
  nn::hard_update(q_target_.parameters(), q_.parameters());
  loss_options_.gamma = static_cast<float>(config_.gamma);
  loss_options_.loss = config_.loss;
  loss_options_.huber_delta = static_cast<float>(config_.huber_delta);
  loss_options_.double_dqn = config_.double_dqn;
  loss_options_.dueling = config_.dueling;
}

std::vector<Parameter<float>*> DqnAgent::parameters() {
  std::vector<Parameter<float>*> all = q_.parameters();
  for (Parameter<float>* p : q_target_.parameters()) all.push_back(p);
  return all;
}

int DqnAgent::greedy_action(const env::Observation& obs) {
  obs_row_ = to_row(obs);
  obs_scale_.apply(obs_row_);
  q_.infer(obs_row_, q_row_);
  // With the dueling head Q = V + A - mean(A) differs from A by one number
  // per row, so the argmax of A is the argmax of Q.
  const Eigen::Index first = config_.dueling ? 1 : 0;
  Eigen::Index best = 0;
  q_row_.row(0).segment(first, env::kNumDiscreteActions).maxCoeff(&best);
  return static_cast<int>(best);
}

env::Vec3 DqnAgent::act_deterministic(const env::Observation& obs) {
  return env::discrete_action(greedy_action(obs));
}

Diagnostics DqnAgent::diagnostics() {
  return probe_discrete(replay_, obs_scale_, [this](const Mat<float>& obs, Mat<float>& q) {
    q_.infer(obs, q);
    if (!config_.dueling) return;
    const Mat<float> a = q.rightCols(env::kNumDiscreteActions);
    const Eigen::VectorXf v = q.col(0) - a.rowwise().mean();
    q = a.colwise() + v;
  });
}

float DqnAgent::update() {
  replay_.sample(config_.batch_size, replay_rng_, batch_);
  obs_scale_.apply(batch_.obs);
  obs_scale_.apply(batch_.next_obs);
  tape_.clear();
  // Multi-step transitions bootstrap with gamma^k, k per slot: folded into
  // the terminal mask, with gamma passed as 1 (as SAC and TD3 do).
  const bool multi_step = assembly_.variable_discount();
  if (multi_step) fold_slot_discounts(batch_, slot_discount_, bootstrap_terminated_);
  TdLossOptions<float> options = loss_options_;
  if (multi_step) options.gamma = 1.0f;
  const DiscreteTransitionBatch<float> batch{batch_.obs, batch_.action_index, batch_.reward, batch_.next_obs,
                                             multi_step ? bootstrap_terminated_ : batch_.terminated};
  const Var<float> loss = dqn_td_loss(tape_, q_, q_target_, batch, options);
  require_finite_loss(loss.item(), "DQN TD loss", steps_);
  tape_.backward(loss);  // the gradients are zero: every update leaves them so
  if (config_.grad_clip_norm > 0) nn::clip_grad_norm(adam_.parameters(), static_cast<float>(config_.grad_clip_norm));
  adam_.step_and_zero_grad();
  ++updates_;
  return loss.item();
}

void DqnAgent::train(env::DroneEnv& env, long steps, const TrainCallbacks& callbacks) {
  if (steps < 0) throw std::invalid_argument("DqnAgent::train: steps = " + std::to_string(steps) + " must be >= 0");
  for (long k = 0; k < steps; ++k) {
    if (env.episode_over()) {
      obs_ = env.reset().obs;
      episode_ = EpisodeRecord{};
    }

    epsilon_ = dqn_epsilon(config_, steps_, updates_);
    if (assembly_.deciding()) {
      const int action = explore_rng_.uniform() < epsilon_
                             ? static_cast<int>(explore_rng_.uniform_int(env::kNumDiscreteActions))
                             : greedy_action(obs_);
      assembly_.begin(obs_, env::discrete_action(action), action);
    }
    const env::StepResult r = env.step(assembly_.action());
    assembly_.record(r, replay_, slot_discount_);
    ++steps_;

    if (replay_.size() >= config_.warmup) {
      if (steps_ % config_.update_every == 0) update();
      if (steps_ % config_.target_update_interval == 0) nn::hard_update(q_target_.parameters(), q_.parameters());
    }

    episode_.return_ += r.reward;
    ++episode_.length;
    obs_ = r.obs;
    if (r.terminated || r.truncated) {
      episode_.episode = ++episodes_;
      episode_.end_step = steps_;
      episode_.success = r.info.success;
      episode_.crash = r.info.crash;
      episode_.out_of_bounds = r.info.out_of_bounds;
      episode_.depleted = r.info.depleted;
      episode_.truncated = r.truncated;
      episode_.battery_used = r.info.battery_used;
      if (callbacks.on_episode) callbacks.on_episode(episode_);
    }
  }
  epsilon_ = dqn_epsilon(config_, steps_, updates_);
}

}  // namespace ag::rl
