#pragma once
// What a learning curve cannot show: how an agent's networks see the states
// it visits now. Computed at every learning-curve point (diagnostics.csv of a
// run) on the newest transitions of the replay buffer, tape-free and without
// drawing a random number, so training is exactly the same with or without.
//
// Every probe returns the same columns whatever the buffer holds (NaN values
// while it is empty), so they can head a CSV file from the first row.
//
// The goal direction g^ of a state is its raw observation's goal vector
// (components 0-2) normalised; "near" states are within 2 m of the goal.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/rl/obs_scale.hpp>
#include <aerograd/rl/replay_buffer.hpp>

#include <functional>
#include <string>
#include <vector>

namespace ag::rl {

struct Diagnostic {
  std::string name;
  double value;
};
using Diagnostics = std::vector<Diagnostic>;

// The states probed: the newest `count` observations of the buffer (fewer
// while it holds fewer), raw, one per row.
Mat<float> newest_observations(const ReplayBuffer& buffer, Eigen::Index count);

// A continuous actor-critic agent seen through two tape-free functions of
// observation rows as the networks read them (obs_scale applied):
//   actor(obs, actions): the deterministic actions in [-1, 1]^3, (n, 3);
//   critic(obs, actions, q): min(Q1, Q2) of those actions, (n, 1).
struct ContinuousProbe {
  std::function<void(const Mat<float>&, Mat<float>&)> actor;
  std::function<void(const Mat<float>&, const Mat<float>&, Mat<float>&)> critic;
};

// Columns (each a mean over the probed states unless it says otherwise):
//   q_policy        min Q(s, mu(s)), in the critic's (scaled) reward units
//   action_abs      |mu_j(s)| over the 3 components
//   saturated       the fraction of components with |mu_j(s)| > 0.99
//   goal_cos        cos(mu(s), g^)
//   goal_cos_near   the same over the states within 2 m of the goal (NaN if none)
//   q_prefers_goal  the fraction of states with Q(s, 0.8 g^) > Q(s, -0.8 g^)
//   q_goal_margin   Q(s, 0.8 g^) - Q(s, -0.8 g^)
// and, when exploration_sigma > 0 (TD3's Gaussian noise), explore_clipped:
// the probability that a component of mu(s) + N(0, sigma^2) lies outside
// [-1, 1] and is clipped.
Diagnostics probe_continuous(const ReplayBuffer& buffer, const ObsScale& scale, const ContinuousProbe& probe,
                             double exploration_sigma, Eigen::Index count = 512);

// A discrete agent (DQN) seen through q(obs, values): its Q values (n, 27).
// Columns: q_max (max_a Q), q_gap (max_a Q - mean_a Q), goal_cos (cos of the
// greedy action's u with g^), goal_cos_near, hover (the fraction of states
// whose greedy action is u = 0).
Diagnostics probe_discrete(const ReplayBuffer& buffer, const ObsScale& scale,
                           const std::function<void(const Mat<float>&, Mat<float>&)>& q, Eigen::Index count = 512);

}  // namespace ag::rl
