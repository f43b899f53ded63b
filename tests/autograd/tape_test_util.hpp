#pragma once
// Random inputs for the tape tests, drawn through ag::Rng so every run sees
// the same points.
#include <aerograd/autograd/tape.hpp>
#include <cmath>
#include <aerograd/random/rng.hpp>

namespace ag::test {

inline Mat<double> normal_matrix(Rng& rng, Eigen::Index rows, Eigen::Index cols) {
  Mat<double> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng.normal();
  return m;
}

inline Mat<double> uniform_matrix(Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo, double hi) {
  Mat<double> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng.uniform(lo, hi);
  return m;
}

// Magnitudes in [lo, hi] with random signs: points at least `lo` away from 0.
inline Mat<double> signed_magnitude_matrix(Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo, double hi) {
  Mat<double> m = uniform_matrix(rng, rows, cols, lo, hi);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (rng.uniform() < 0.5) m(i) = -m(i);
  return m;
}

// The largest |a - b| over all elements, for comparisons against a tolerance.
template <class A, class B>
double max_abs_diff(const A& a, const B& b) {
  return (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff();
}

}  // namespace ag::test
