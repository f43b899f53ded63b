#pragma once
// All pairwise comparisons between named groups (one score per run), with the
// multiple-comparison corrections applied over every pair actually compared:
// four agents give six pairs, and the family size is six, not three.
#include <aerograd/stats/hypothesis.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace ag::stats {

struct NamedGroup {
  std::string name;
  std::vector<double> values;
};

// Which t-test's p-values the corrections are applied to.
enum class CorrectedTest { student, welch };

struct PairwiseRow {
  std::string first;
  std::string second;
  double mean_difference = 0.0;  // mean(first) - mean(second)
  TTest student{};
  TTest welch{};
  double cohens_d = 0.0;  // (mean(first) - mean(second)) / pooled sd
  EffectSize effect = EffectSize::negligible;
  double p_bonferroni = 1.0;  // adjusted over all rows
  double p_holm = 1.0;        // adjusted over all rows
  bool significant_bonferroni = false;
  bool significant_holm = false;
};

struct PairwiseTable {
  std::vector<PairwiseRow> rows;  // (i, j) for i < j in the order the groups were given
  std::size_t comparisons = 0;    // the family size m used by the corrections
  double alpha = 0.05;
  CorrectedTest corrected_test = CorrectedTest::student;
};

// Needs >= 2 groups with distinct, non-empty names, each with >= 2 finite
// values, and a non-zero pooled variance for every pair; alpha in (0, 1).
PairwiseTable pairwise_comparisons(const std::vector<NamedGroup>& groups, double alpha = 0.05,
                                   CorrectedTest corrected_test = CorrectedTest::student);

}  // namespace ag::stats
