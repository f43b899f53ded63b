#include <aerograd/autograd/gradcheck.hpp>

#include <aerograd/random/rng.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ag {
namespace {

struct Weighted {
  double sum;      // L = sum(R * f)
  double abs_sum;  // sum |R * f|: the scale of L's rounding error
};

// L at the current parameter values, without recording gradients.
Weighted weighted_output(const GradcheckFn& f, const Mat<double>& upstream) {
  Tape<double> tape;
  NoGradGuard<double> no_grad(tape);
  const Var<double> out = f(tape);
  return {upstream.cwiseProduct(out.value()).sum(), upstream.cwiseProduct(out.value()).cwiseAbs().sum()};
}

}  // namespace

GradcheckResult gradcheck(const GradcheckFn& f, const std::vector<Parameter<double>*>& params,
                          const GradcheckOptions& options) {
  if (!(options.eps > 0) || !(options.atol >= 0) || !(options.rtol >= 0) || !(options.noise_multiple >= 0))
    throw std::invalid_argument("gradcheck: need eps > 0, atol >= 0, rtol >= 0 and noise_multiple >= 0; got eps = " +
                                std::to_string(options.eps) + ", atol = " + std::to_string(options.atol) +
                                ", rtol = " + std::to_string(options.rtol) +
                                ", noise_multiple = " + std::to_string(options.noise_multiple));
  if (params.empty()) throw std::invalid_argument("gradcheck: the parameter list is empty; nothing to check");
  long elements = 0;
  for (std::size_t k = 0; k < params.size(); ++k) {
    if (!params[k]) throw std::invalid_argument("gradcheck: parameter #" + std::to_string(k) + " is null");
    elements += static_cast<long>(params[k]->size());
  }
  if (elements == 0) throw std::invalid_argument("gradcheck: the parameters have no elements; nothing to check");
  Rng rng(options.seed);

  // Analytic: one backward pass with a random upstream gradient, under two
  // traps for ops that break the accumulation contract:
  // - each parameter's gradient starts at a random offset that is subtracted
  //   afterwards, so a closure that assigns into a parameter's gradient instead
  //   of adding to it loses the offset and fails;
  // - every intermediate gradient buffer starts as NaN, so a closure that adds
  //   into a buffer it never initialised (bypassing OpBackward's add/buffer)
  //   turns the result into NaN and fails.
  Tape<double> tape;
  const Var<double> out = f(tape);
  Mat<double> upstream(out.rows(), out.cols());
  for (Eigen::Index i = 0; i < upstream.size(); ++i) upstream(i) = rng.normal();
  std::vector<Mat<double>> offset;
  for (Parameter<double>* p : params) {
    offset.emplace_back(p->value.rows(), p->value.cols());
    for (Eigen::Index i = 0; i < offset.back().size(); ++i) offset.back()(i) = rng.normal();
    p->grad = offset.back();
  }
  for (int i = 0; i < tape.size(); ++i) {
    detail::Node<double>& n = detail::TapeAccess<double>::node(tape, i);
    if (!n.param) n.grad.setConstant(n.value.rows(), n.value.cols(), std::nan(""));
  }
  tape.backward(out, upstream);
  std::vector<Mat<double>> analytic;
  for (std::size_t k = 0; k < params.size(); ++k) {
    analytic.push_back(params[k]->grad - offset[k]);
    params[k]->grad = analytic.back();
  }

  GradcheckResult result;
  for (std::size_t k = 0; k < params.size(); ++k) {
    Parameter<double>& p = *params[k];
    std::vector<Eigen::Index> elements(static_cast<std::size_t>(p.value.size()));
    std::iota(elements.begin(), elements.end(), Eigen::Index{0});
    if (options.max_elements_per_param > 0 &&
        static_cast<long>(elements.size()) > options.max_elements_per_param) {
      for (std::size_t i = 0; i < static_cast<std::size_t>(options.max_elements_per_param); ++i)
        std::swap(elements[i], elements[i + rng.uniform_int(elements.size() - i)]);
      elements.resize(static_cast<std::size_t>(options.max_elements_per_param));
    }
    for (const Eigen::Index e : elements) {
      const double saved = p.value(e);
      p.value(e) = saved + options.eps;
      const Weighted plus = weighted_output(f, upstream);
      p.value(e) = saved - options.eps;
      const Weighted minus = weighted_output(f, upstream);
      p.value(e) = saved;
      const double numeric = (plus.sum - minus.sum) / (2 * options.eps);
      const double noise = options.noise_multiple * std::numeric_limits<double>::epsilon() *
                           (plus.abs_sum + minus.abs_sum) / (2 * options.eps);
      const double a = analytic[k](e);
      const double err = std::abs(a - numeric);
      // Both criteria at once: the smaller floor binds.
      const double floor = options.relative ? std::min(options.atol, noise) : options.atol;
      const double bound = floor + options.rtol * std::abs(numeric);
      const double ratio = std::isfinite(a) ? err / bound : INFINITY;
      ++result.checked;
      if (!(ratio <= 1.0)) result.ok = false;
      if (!(ratio <= result.worst_ratio) || result.worst_param.empty()) {
        result.worst_ratio = ratio;
        result.worst_param = p.name.empty() ? "param#" + std::to_string(k) : p.name;
        result.worst_row = static_cast<long>(e % p.value.rows());
        result.worst_col = static_cast<long>(e / p.value.rows());
        result.worst_analytic = a;
        result.worst_numeric = numeric;
        result.worst_abs_error = err;
        result.worst_allowed = bound;
        result.worst_floor = floor;
      }
    }
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "gradcheck %s: %ld elements checked; worst: %s(%ld,%ld) analytic %.10g numeric %.10g "
                "|diff| %.3g (allowed %s %.3g + rtol %.1g * |numeric| = %.3g)",
                result.ok ? "passed" : "FAILED", result.checked, result.worst_param.c_str(), result.worst_row,
                result.worst_col, result.worst_analytic, result.worst_numeric, result.worst_abs_error,
                result.worst_floor < options.atol ? "noise" : "atol", result.worst_floor, options.rtol,
                result.worst_allowed);
  result.report = buf;
  return result;
}

GradcheckResult gradcheck(const GradcheckInputsFn& f, const std::vector<Mat<double>>& inputs,
                          const GradcheckOptions& options) {
  if (inputs.empty()) throw std::invalid_argument("gradcheck: the input list is empty; nothing to check");
  std::vector<Parameter<double>> leaves;
  leaves.reserve(inputs.size());
  for (std::size_t k = 0; k < inputs.size(); ++k) leaves.emplace_back("input#" + std::to_string(k), inputs[k]);
  std::vector<Parameter<double>*> params;
  for (Parameter<double>& p : leaves) params.push_back(&p);
  std::vector<Var<double>> vars;
  return gradcheck(
      [&](Tape<double>& t) {
        vars.clear();
        for (Parameter<double>* p : params) vars.push_back(t.param(*p));
        return f(t, vars);
      },
      params, options);
}

}  // namespace ag
