#pragma once
// The observation scale of SAC and TD3 (their Config::obs_scale): one positive
// factor per observation component, applied to every observation row the
// actor and the critics see (acting and updating; the replay buffer keeps
// the raw values). Empty: the observation as the environment gives it.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/rl/config_check.hpp>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace ag::rl {

class ObsScale {
 public:
  // Throws std::invalid_argument ("<Config>.obs_scale..." via `check`) unless
  // `factors` is empty or holds kObsDim values, each > 0 and finite.
  static void validate(const std::vector<double>& factors, const FieldCheck& check) {
    if (!factors.empty() && factors.size() != static_cast<std::size_t>(env::kObsDim))
      check.fail("obs_scale", std::to_string(factors.size()) + " values",
                 "must be empty or hold one factor per observation component (" + std::to_string(env::kObsDim) + ")");
    for (std::size_t i = 0; i < factors.size(); ++i)
      if (!(factors[i] > 0 && std::isfinite(factors[i])))
        check.fail("obs_scale[" + std::to_string(i) + "]", std::to_string(factors[i]), "must be > 0 and finite");
  }

  // `factors` as validate() accepts them.
  explicit ObsScale(const std::vector<double>& factors) {
    if (factors.empty()) return;
    row_.resize(1, env::kObsDim);
    for (int j = 0; j < env::kObsDim; ++j) row_(0, j) = static_cast<float>(factors[static_cast<std::size_t>(j)]);
  }

  // The tuned presets' factors: the goal vector and the goal distance
  // (components 0-2 and 7) times `factor`, everything else as it is. Near the
  // goal the raw goal vector reads ~0.1, too small for the networks to tell
  // its direction (docs/tuning.md).
  static std::vector<double> goal_scaled(double factor) {
    std::vector<double> f(static_cast<std::size_t>(env::kObsDim), 1.0);
    for (const int j : {0, 1, 2, 7}) f[static_cast<std::size_t>(j)] = factor;
    return f;
  }

  bool empty() const { return row_.size() == 0; }

  // rows * diag(factors), each row one observation; a no-op when empty.
  void apply(Mat<float>& rows) const {
    if (empty()) return;
    rows.array().rowwise() *= row_.row(0).array();
  }

 private:
  Mat<float> row_;  // (1, kObsDim), empty when off
};

}  // namespace ag::rl
