#include <aerograd/stats/pairwise.hpp>

#include <aerograd/stats/checks.hpp>
#include <aerograd/stats/corrections.hpp>
#include <aerograd/stats/descriptive.hpp>

#include <sstream>
#include <stdexcept>

namespace ag::stats {

PairwiseTable pairwise_comparisons(const std::vector<NamedGroup>& groups, double alpha,
                                   CorrectedTest corrected_test) {
  constexpr const char* where = "ag::stats::pairwise_comparisons";
  detail::require_open_unit(alpha, "alpha", where);
  if (groups.size() < 2) {
    std::ostringstream msg;
    msg << where << ": " << groups.size() << " group(s) given; at least 2 are needed";
    throw std::invalid_argument(msg.str());
  }
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].name.empty()) {
      throw std::invalid_argument(std::string(where) + ": group " + std::to_string(g) +
                                  " has an empty name; every group needs a distinct name");
    }
    for (std::size_t h = 0; h < g; ++h) {
      if (groups[h].name == groups[g].name) {
        throw std::invalid_argument(std::string(where) + ": group name '" + groups[g].name +
                                    "' appears twice; names must be distinct");
      }
    }
    // Checked here, by name, so the message says which agent is at fault.
    detail::require_sample(groups[g].values, 2, "group '" + groups[g].name + "'", where, "a sample variance");
  }

  PairwiseTable table;
  table.alpha = alpha;
  table.corrected_test = corrected_test;
  std::vector<double> p_values;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    for (std::size_t j = i + 1; j < groups.size(); ++j) {
      const auto& a = groups[i];
      const auto& b = groups[j];
      if (!(pooled_sd(a.values, b.values) > 0.0)) {
        throw std::invalid_argument(std::string(where) + ": groups '" + a.name + "' and '" + b.name +
                                    "' both have zero variance; the t statistic is undefined");
      }
      PairwiseRow row;
      row.first = a.name;
      row.second = b.name;
      row.mean_difference = mean(a.values) - mean(b.values);
      row.student = student_t_test(a.values, b.values);
      row.welch = welch_t_test(a.values, b.values);
      row.cohens_d = cohens_d(a.values, b.values);
      row.effect = effect_size_category(row.cohens_d);
      p_values.push_back(corrected_test == CorrectedTest::student ? row.student.p : row.welch.p);
      table.rows.push_back(std::move(row));
    }
  }
  table.comparisons = table.rows.size();
  const CorrectedPValues by_bonferroni = bonferroni(p_values, alpha);
  const CorrectedPValues by_holm = holm(p_values, alpha);
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    table.rows[r].p_bonferroni = by_bonferroni.adjusted_p[r];
    table.rows[r].p_holm = by_holm.adjusted_p[r];
    table.rows[r].significant_bonferroni = by_bonferroni.reject[r];
    table.rows[r].significant_holm = by_holm.reject[r];
  }
  return table;
}

}  // namespace ag::stats
