#pragma once
// gradcheck: compares the tape's gradients with central finite differences,
// in double precision, in the spirit of PyTorch's torch.autograd.gradcheck.
//
// The function under test records a graph on the given tape, reading the
// parameters through tape.param(...), and returns its output (any shape).
// gradcheck draws a random upstream gradient R of the output's shape and
// checks, for every element p of every parameter,
//     |analytic - numeric| <= atol + rtol * |numeric|
// where analytic = d sum(R * f) / dp from one backward pass and numeric =
// (L(p + eps) - L(p - eps)) / (2 eps). The function must be deterministic
// (draw any noise outside it) and be checked away from kinks (ReLU at 0,
// clamp edges, min/max ties). Each parameter's previous grad is overwritten:
// on return it holds the analytic gradient.
#include <autograd/tape.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ag {

struct GradcheckOptions {
  double eps = 1e-6;
  double atol = 1e-5;
  double rtol = 1e-3;
  std::uint64_t seed = 0;            // for the random upstream gradient
  long max_elements_per_param = -1;  // > 0: check a seeded random sample of this many per parameter
};

struct GradcheckResult {
  bool ok = true;
  long checked = 0;  // elements compared
  // The worst element: the one with the largest |analytic - numeric| / (atol + rtol |numeric|).
  std::string worst_param;
  long worst_row = -1, worst_col = -1;
  double worst_analytic = 0, worst_numeric = 0, worst_abs_error = 0, worst_ratio = 0;
  std::string report;  // one readable paragraph naming the worst element
};

using GradcheckFn = std::function<Var<double>(Tape<double>&)>;

GradcheckResult gradcheck(const GradcheckFn& f, const std::vector<Parameter<double>*>& params,
                          const GradcheckOptions& options = {});

}  // namespace ag
