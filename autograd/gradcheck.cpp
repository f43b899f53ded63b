#include <autograd/gradcheck.hpp>

#include <random/rng.hpp>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ag {
namespace {

// L = sum(R * f(params)) without recording gradients.
double weighted_output(const GradcheckFn& f, const Mat<double>& upstream) {
  Tape<double> tape;
  NoGradGuard<double> no_grad(tape);
  const Var<double> out = f(tape);
  return upstream.cwiseProduct(out.value()).sum();
}

}  // namespace

GradcheckResult gradcheck(const GradcheckFn& f, const std::vector<Parameter<double>*>& params,
                          const GradcheckOptions& options) {
  if (!(options.eps > 0) || !(options.atol >= 0) || !(options.rtol >= 0))
    throw std::invalid_argument("gradcheck: need eps > 0, atol >= 0 and rtol >= 0; got eps = " +
                                std::to_string(options.eps) + ", atol = " + std::to_string(options.atol) +
                                ", rtol = " + std::to_string(options.rtol));
  Rng rng(options.seed);

  // Analytic: one backward pass with a random upstream gradient, under two
  // traps for ops that break the accumulation contract:
  // - each parameter's gradient starts at a random offset that is subtracted
  //   afterwards, so a closure that assigns into a parameter's gradient instead
  //   of adding to it loses the offset and fails;
  // - every intermediate gradient buffer starts as NaN, so a closure that adds
  //   into a buffer it never initialised (bypassing accumulate/grad_buffer)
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
    Node<double>& n = tape.node(i);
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
      const double plus = weighted_output(f, upstream);
      p.value(e) = saved - options.eps;
      const double minus = weighted_output(f, upstream);
      p.value(e) = saved;
      const double numeric = (plus - minus) / (2 * options.eps);
      const double a = analytic[k](e);
      const double err = std::abs(a - numeric);
      const double bound = options.atol + options.rtol * std::abs(numeric);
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
      }
    }
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "gradcheck %s: %ld elements checked; worst: %s(%ld,%ld) analytic %.10g numeric %.10g "
                "|diff| %.3g (allowed atol %.1g + rtol %.1g * |numeric| = %.3g)",
                result.ok ? "passed" : "FAILED", result.checked, result.worst_param.c_str(), result.worst_row,
                result.worst_col, result.worst_analytic, result.worst_numeric, result.worst_abs_error,
                options.atol, options.rtol, options.atol + options.rtol * std::abs(result.worst_numeric));
  result.report = buf;
  return result;
}

}  // namespace ag
