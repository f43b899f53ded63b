#pragma once
// gradcheck: compares the tape's gradients with central finite differences,
// in double precision, in the spirit of PyTorch's torch.autograd.gradcheck.
//
// The function under test records a graph on the given tape, reading the
// parameters through tape.param(...), and returns its output (any shape).
// gradcheck draws a random upstream gradient R of the output's shape and
// compares, for every element p of every parameter, analytic = d sum(R * f) / dp
// from one backward pass with numeric = (L(p + eps) - L(p - eps)) / (2 eps),
// L = sum(R * f). An element passes when both hold:
//     |analytic - numeric| <= atol  + rtol * |numeric|     (absolute, PyTorch's)
//     |analytic - numeric| <= noise + rtol * |numeric|     (relative)
// where noise = noise_multiple * DBL_EPSILON * (S(p + eps) + S(p - eps)) / (2 eps),
// S = sum |R * f|, bounds the rounding error of the difference quotient. The
// absolute floor atol hides a wrong derivative wherever gradients are small
// (a mean over many elements divides each by their count); the relative test
// sees it down to what a finite difference can resolve.
//
// The function must be deterministic (draw any noise outside it) and be
// checked away from kinks (ReLU at 0, clamp edges) unless the op's convention
// there is the midpoint of its one-sided derivatives, which is what a central
// difference measures. Each parameter's previous grad is overwritten: on
// return it holds the analytic gradient.
#include <aerograd/autograd/tape.hpp>

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace ag {

struct GradcheckOptions {
  double eps = 1e-6;
  double atol = 1e-5;
  double rtol = 1e-3;
  bool relative = true;          // false: the absolute criterion alone
  double noise_multiple = 1e3;   // the relative criterion's floor, in rounding errors of L
  std::uint64_t seed = 0;            // for the random upstream gradient
  long max_elements_per_param = -1;  // > 0: check a seeded random sample of this many per parameter
};

struct GradcheckResult {
  bool ok = true;
  long checked = 0;  // elements compared
  // The worst element: the one with the largest |analytic - numeric| / allowed.
  std::string worst_param;
  long worst_row = -1, worst_col = -1;
  double worst_analytic = 0, worst_numeric = 0, worst_abs_error = 0, worst_ratio = 0;
  double worst_allowed = 0;  // the bound the worst element was held to
  double worst_floor = 0;    // its absolute part: atol, or the smaller noise floor
  std::string report;  // one readable paragraph naming the worst element
};

using GradcheckFn = std::function<Var<double>(Tape<double>&)>;

// Throws std::invalid_argument for bad options and for an empty parameter
// list (or parameters with no elements): a check of nothing is not a pass.
GradcheckResult gradcheck(const GradcheckFn& f, const std::vector<Parameter<double>*>& params,
                          const GradcheckOptions& options = {});

// The same with respect to plain matrices: each input is bound as a leaf that
// receives a gradient and handed to f as inputs[k]; the report names it input#k.
using GradcheckInputsFn = std::function<Var<double>(Tape<double>&, std::span<const Var<double>> inputs)>;
GradcheckResult gradcheck(const GradcheckInputsFn& f, const std::vector<Mat<double>>& inputs,
                          const GradcheckOptions& options = {});

}  // namespace ag
