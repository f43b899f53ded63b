#pragma once
// Family-wise error corrections over a list of p-values. Adjusted p-values are
// capped at 1 and a hypothesis is rejected when its adjusted p <= alpha, which
// is the same decision as comparing the raw p with the corrected threshold.
#include <span>
#include <vector>

namespace ag::stats {

struct CorrectedPValues {
  std::vector<double> adjusted_p;  // same order as the input
  std::vector<bool> reject;        // adjusted_p[i] <= alpha
  double alpha;
};

// Bonferroni: adjusted p_i = min(1, m p_i).
CorrectedPValues bonferroni(std::span<const double> p_values, double alpha = 0.05);

// Holm's step-down: with p_(1) <= ... <= p_(m) sorted ascending,
//   adjusted p_(i) = min(1, max_{j <= i} (m - j + 1) p_(j)),
// the running maximum keeping the adjusted values monotone. Uniformly more
// powerful than Bonferroni with the same family-wise guarantee.
CorrectedPValues holm(std::span<const double> p_values, double alpha = 0.05);

}  // namespace ag::stats
