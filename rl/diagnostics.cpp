#include <aerograd/rl/diagnostics.hpp>

#include <aerograd/env/drone_env.hpp>

#include <cmath>
#include <limits>

namespace ag::rl {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kGoalScale = 5.0 * std::sqrt(3.0);  // the observation's goal-vector divisor (docs/env-contract.md)
constexpr double kNear = 2.0;                    // m

// The unit goal direction of each raw observation row (zero where at the goal).
Mat<float> goal_directions(const Mat<float>& obs) {
  Mat<float> g = obs.leftCols(3);
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    const float n = g.row(i).norm();
    if (n > 0) g.row(i) /= n;
  }
  return g;
}

bool near_goal(const Mat<float>& obs, Eigen::Index i) { return obs(i, 7) * kGoalScale < kNear; }

double cosine(const Eigen::Ref<const Eigen::RowVectorXf>& a, const Eigen::Ref<const Eigen::RowVectorXf>& b) {
  const double na = a.norm(), nb = b.norm();
  return na > 0 && nb > 0 ? a.dot(b) / (na * nb) : 0.0;
}

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

}  // namespace

Mat<float> newest_observations(const ReplayBuffer& buffer, Eigen::Index count) {
  const Eigen::Index n = std::min(count, buffer.size());
  Mat<float> obs(n, buffer.obs_dim());
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index slot = (buffer.next_slot() - 1 - k + buffer.capacity()) % buffer.capacity();
    obs.row(k) = buffer.obs().row(slot);
  }
  return obs;
}

Diagnostics probe_continuous(const ReplayBuffer& buffer, const ObsScale& scale, const ContinuousProbe& probe,
                             double exploration_sigma, Eigen::Index count) {
  const Mat<float> raw = newest_observations(buffer, count);
  const Eigen::Index n = raw.rows();
  if (n == 0) {
    Diagnostics d;
    for (const char* name : {"probe_states", "q_policy", "action_abs", "saturated", "goal_cos", "goal_cos_near",
                             "q_prefers_goal", "q_goal_margin"})
      d.push_back({name, name == std::string("probe_states") ? 0.0 : kNaN});
    if (exploration_sigma > 0) d.push_back({"explore_clipped", kNaN});
    return d;
  }
  Mat<float> obs = raw;
  scale.apply(obs);
  const Mat<float> g = goal_directions(raw);

  Mat<float> mu, q_policy, q_toward, q_away;
  probe.actor(obs, mu);
  probe.critic(obs, mu, q_policy);
  probe.critic(obs, (0.8f * g).eval(), q_toward);
  probe.critic(obs, (-0.8f * g).eval(), q_away);

  double action_abs = 0, saturated = 0, cos_all = 0, cos_near = 0, prefers = 0, margin = 0, clipped = 0;
  long n_near = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double c = cosine(mu.row(i), g.row(i));
    cos_all += c;
    if (near_goal(raw, i)) {
      cos_near += c;
      ++n_near;
    }
    prefers += q_toward(i, 0) > q_away(i, 0) ? 1 : 0;
    margin += q_toward(i, 0) - q_away(i, 0);
    for (Eigen::Index j = 0; j < mu.cols(); ++j) {
      const double m = mu(i, j);
      action_abs += std::abs(m);
      saturated += std::abs(m) > 0.99 ? 1 : 0;
      if (exploration_sigma > 0)
        clipped += normal_cdf((-1 - m) / exploration_sigma) + 1 - normal_cdf((1 - m) / exploration_sigma);
    }
  }
  const double nd = static_cast<double>(n), components = nd * static_cast<double>(mu.cols());
  Diagnostics d = {{"probe_states", nd},
                   {"q_policy", q_policy.cast<double>().mean()},
                   {"action_abs", action_abs / components},
                   {"saturated", saturated / components},
                   {"goal_cos", cos_all / nd},
                   {"goal_cos_near", n_near > 0 ? cos_near / static_cast<double>(n_near) : kNaN},
                   {"q_prefers_goal", prefers / nd},
                   {"q_goal_margin", margin / nd}};
  if (exploration_sigma > 0) d.push_back({"explore_clipped", clipped / components});
  return d;
}

Diagnostics probe_discrete(const ReplayBuffer& buffer, const ObsScale& scale,
                           const std::function<void(const Mat<float>&, Mat<float>&)>& q, Eigen::Index count) {
  const Mat<float> raw = newest_observations(buffer, count);
  const Eigen::Index n = raw.rows();
  if (n == 0)
    return {{"probe_states", 0.0}, {"q_max", kNaN}, {"q_gap", kNaN}, {"goal_cos", kNaN}, {"goal_cos_near", kNaN},
            {"hover", kNaN}};
  Mat<float> obs = raw;
  scale.apply(obs);
  const Mat<float> g = goal_directions(raw);
  Mat<float> values;
  q(obs, values);

  double q_max = 0, q_gap = 0, cos_all = 0, cos_near = 0, hover = 0;
  long n_near = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best = 0;
    const double m = values.row(i).maxCoeff(&best);
    q_max += m;
    q_gap += m - values.row(i).mean();
    const env::Vec3 u = env::discrete_action(static_cast<int>(best));
    hover += u.isZero() ? 1 : 0;
    const double c = cosine(u.cast<float>().transpose(), g.row(i));
    cos_all += c;
    if (near_goal(raw, i)) {
      cos_near += c;
      ++n_near;
    }
  }
  const double nd = static_cast<double>(n);
  return {{"probe_states", nd},
          {"q_max", q_max / nd},
          {"q_gap", q_gap / nd},
          {"goal_cos", cos_all / nd},
          {"goal_cos_near", n_near > 0 ? cos_near / static_cast<double>(n_near) : kNaN},
          {"hover", hover / nd}};
}

}  // namespace ag::rl
