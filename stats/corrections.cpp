#include <aerograd/stats/corrections.hpp>

#include <aerograd/stats/checks.hpp>

#include <algorithm>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace ag::stats {

namespace {

void check_p_values(std::span<const double> p_values, double alpha, std::string_view where) {
  detail::require_open_unit(alpha, "alpha", where);
  for (std::size_t i = 0; i < p_values.size(); ++i) {
    if (!(p_values[i] >= 0.0 && p_values[i] <= 1.0)) {  // also catches NaN
      std::ostringstream msg;
      msg << where << ": p-value " << p_values[i] << " at index " << i << " is outside [0, 1]";
      throw std::invalid_argument(msg.str());
    }
  }
}

CorrectedPValues with_decisions(std::vector<double> adjusted, double alpha) {
  std::vector<bool> reject(adjusted.size());
  for (std::size_t i = 0; i < adjusted.size(); ++i) reject[i] = adjusted[i] <= alpha;
  return {std::move(adjusted), std::move(reject), alpha};
}

}  // namespace

CorrectedPValues bonferroni(std::span<const double> p_values, double alpha) {
  check_p_values(p_values, alpha, "ag::stats::bonferroni");
  const double m = static_cast<double>(p_values.size());
  std::vector<double> adjusted(p_values.size());
  for (std::size_t i = 0; i < p_values.size(); ++i) adjusted[i] = std::min(1.0, m * p_values[i]);
  return with_decisions(std::move(adjusted), alpha);
}

CorrectedPValues holm(std::span<const double> p_values, double alpha) {
  check_p_values(p_values, alpha, "ag::stats::holm");
  const std::size_t m = p_values.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Stable, so tied p-values keep input order and the result is reproducible.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p_values[a] < p_values[b]; });
  std::vector<double> adjusted(m);
  double running_max = 0.0;
  for (std::size_t rank = 0; rank < m; ++rank) {
    const double scaled = static_cast<double>(m - rank) * p_values[order[rank]];
    running_max = std::max(running_max, std::min(1.0, scaled));
    adjusted[order[rank]] = running_max;
  }
  return with_decisions(std::move(adjusted), alpha);
}

}  // namespace ag::stats
