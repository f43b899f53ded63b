#include <aerograd/nn/optim.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::nn {
namespace {

template <class T>
void require_non_null(const char* who, const std::vector<Parameter<T>*>& params) {
  for (std::size_t i = 0; i < params.size(); ++i)
    if (!params[i])
      throw std::invalid_argument(std::string(who) + ": parameter " + std::to_string(i) + " is null");
}

// Makes p.state hold `count` matrices of p's shape, keeping any that already do.
// A parameter built without the (name, value) constructor may have no
// gradient buffer yet; give it a zero one, as Tape::param does.
template <class T>
void ensure_state(Parameter<T>& p, std::size_t count) {
  if (p.grad.rows() != p.rows() || p.grad.cols() != p.cols()) p.grad.setZero(p.rows(), p.cols());
  bool fits = p.state.size() == count;
  for (std::size_t i = 0; fits && i < count; ++i)
    fits = p.state[i].rows() == p.rows() && p.state[i].cols() == p.cols();
  if (fits) return;
  p.state.assign(count, Mat<T>::Zero(p.rows(), p.cols()));
}

template <class T>
void require_same_shapes(const char* who, const std::vector<Parameter<T>*>& target,
                         const std::vector<Parameter<T>*>& source) {
  require_non_null(who, target);
  require_non_null(who, source);
  if (target.size() != source.size())
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(target.size()) + " target vs " +
                                std::to_string(source.size()) + " source parameters; need equal counts");
  for (std::size_t i = 0; i < target.size(); ++i)
    if (target[i]->rows() != source[i]->rows() || target[i]->cols() != source[i]->cols())
      throw std::invalid_argument(std::string(who) + ": target '" + target[i]->name + "' is " +
                                  std::to_string(target[i]->rows()) + "x" + std::to_string(target[i]->cols()) +
                                  " but source '" + source[i]->name + "' is " +
                                  std::to_string(source[i]->rows()) + "x" + std::to_string(source[i]->cols()));
}

// The sum of a gradient's squares, in double: a float sum over ~10^5
// elements drifts. Eight interleaved partial sums, added in a fixed order at
// the end: one running sum is a chain of dependent adds (3-4 cycles an
// element), eight let the adds overlap and vectorise, and the order is still
// the same on every call.
template <class T>
double sum_of_squares(const Mat<T>& m) {
  const T* x = m.data();
  const Eigen::Index n = m.size();
  double part[8] = {};
  Eigen::Index i = 0;
  for (; i + 8 <= n; i += 8)
    for (int k = 0; k < 8; ++k) part[k] += static_cast<double>(x[i + k]) * static_cast<double>(x[i + k]);
  double sum = ((part[0] + part[1]) + (part[2] + part[3])) + ((part[4] + part[5]) + (part[6] + part[7]));
  for (; i < n; ++i) sum += static_cast<double>(x[i]) * static_cast<double>(x[i]);
  return sum;
}

}  // namespace

// ---------------------------------------------------------------- Adam

template <class T>
Adam<T>::Adam(std::vector<Parameter<T>*> params, AdamConfig cfg) : params_(std::move(params)), cfg_(cfg) {
  require_non_null("Adam", params_);
  if (!(cfg_.lr > 0) || !std::isfinite(cfg_.lr))
    throw std::invalid_argument("Adam: lr = " + std::to_string(cfg_.lr) + "; must be > 0 and finite");
  if (!(cfg_.beta1 >= 0 && cfg_.beta1 < 1))
    throw std::invalid_argument("Adam: beta1 = " + std::to_string(cfg_.beta1) + "; must be in [0, 1)");
  if (!(cfg_.beta2 >= 0 && cfg_.beta2 < 1))
    throw std::invalid_argument("Adam: beta2 = " + std::to_string(cfg_.beta2) + "; must be in [0, 1)");
  if (!(cfg_.eps >= 0))
    throw std::invalid_argument("Adam: eps = " + std::to_string(cfg_.eps) + "; must be >= 0");
  if (!(cfg_.weight_decay >= 0))
    throw std::invalid_argument("Adam: weight_decay = " + std::to_string(cfg_.weight_decay) + "; must be >= 0");
  for (Parameter<T>* p : params_) ensure_state(*p, 2);
}

template <class T>
void Adam<T>::step() {
  update(false);
}

template <class T>
void Adam<T>::step_and_zero_grad() {
  update(true);
}

// The moments, the value and (optionally) the gradient are updated in chunks
// that stay in L1: each Eigen statement below is its own pass, and over a
// whole parameter those passes would stream m, v, w and the gradient through
// memory three times (the optimiser's cost is memory traffic, not arithmetic).
// Chunks start at multiples of 16 elements, so every element is computed by
// the same vector or scalar path as one whole-array expression would use.
template <class T>
void Adam<T>::update(bool zero_grad_after) {
  ++steps_;
  const double t = static_cast<double>(steps_);
  const T b1 = static_cast<T>(cfg_.beta1), b2 = static_cast<T>(cfg_.beta2);
  const T wd = static_cast<T>(cfg_.weight_decay), eps = static_cast<T>(cfg_.eps);
  // Bias corrections in double: beta2^t for large t loses digits in float.
  const T step_size = static_cast<T>(cfg_.lr / (1.0 - std::pow(cfg_.beta1, t)));
  const T inv_sqrt_bc2 = static_cast<T>(1.0 / std::sqrt(1.0 - std::pow(cfg_.beta2, t)));
  constexpr Eigen::Index kChunk = 1024;
  using Array = Eigen::Array<T, Eigen::Dynamic, 1>;
  for (Parameter<T>* p : params_) {
    ensure_state(*p, 2);  // no-op unless someone replaced the state
    const Eigen::Index size = p->size();
    for (Eigen::Index start = 0; start < size; start += kChunk) {
      const Eigen::Index n = std::min(kChunk, size - start);
      Eigen::Map<Array> m(p->state[0].data() + start, n);
      Eigen::Map<Array> v(p->state[1].data() + start, n);
      Eigen::Map<Array> w(p->value.data() + start, n);
      Eigen::Map<Array> grad(p->grad.data() + start, n);
      const auto g = grad + wd * w;
      m = b1 * m + (1 - b1) * g;
      v = b2 * v + (1 - b2) * g.square();
      w -= step_size * m / (v.sqrt() * inv_sqrt_bc2 + eps);
      if (zero_grad_after) grad.setZero();
    }
    ++p->version;
  }
}

template <class T>
void Adam<T>::zero_grad() {
  for (Parameter<T>* p : params_) p->zero_grad();
}

template <class T>
void Adam<T>::set_steps(long steps) {
  if (steps < 0) throw std::invalid_argument("Adam::set_steps: steps = " + std::to_string(steps) + "; must be >= 0");
  steps_ = steps;
}

// ---------------------------------------------------------------- SGD

template <class T>
SGD<T>::SGD(std::vector<Parameter<T>*> params, double lr, double momentum)
    : params_(std::move(params)), lr_(lr), momentum_(momentum) {
  require_non_null("SGD", params_);
  if (!(lr_ > 0) || !std::isfinite(lr_))
    throw std::invalid_argument("SGD: lr = " + std::to_string(lr_) + "; must be > 0 and finite");
  if (!(momentum_ >= 0 && momentum_ < 1))
    throw std::invalid_argument("SGD: momentum = " + std::to_string(momentum_) + "; must be in [0, 1)");
  if (momentum_ > 0)
    for (Parameter<T>* p : params_) ensure_state(*p, 1);
}

template <class T>
void SGD<T>::step() {
  const T lr = static_cast<T>(lr_), mu = static_cast<T>(momentum_);
  for (Parameter<T>* p : params_) {
    if (momentum_ > 0) {
      ensure_state(*p, 1);
      // The buffer starts at zero, so the first step gives b = grad as PyTorch does.
      p->state[0] = mu * p->state[0] + p->grad;
      p->value -= lr * p->state[0];
    } else {
      p->value -= lr * p->grad;
    }
    ++p->version;
  }
}

template <class T>
void SGD<T>::zero_grad() {
  for (Parameter<T>* p : params_) p->zero_grad();
}

// ---------------------------------------------------------------- clipping and target updates

template <class T>
T clip_grad_norm(const std::vector<Parameter<T>*>& params, T max_norm) {
  require_non_null("clip_grad_norm", params);
  if (!(max_norm > 0) || !std::isfinite(max_norm))
    throw std::invalid_argument("clip_grad_norm: max_norm = " + std::to_string(max_norm) +
                                "; must be > 0 and finite");
  double sq = 0;
  for (const Parameter<T>* p : params) sq += sum_of_squares(p->grad);
  const double norm = std::sqrt(sq);
  if (std::isfinite(norm) && norm > static_cast<double>(max_norm)) {
    const T scale = static_cast<T>(static_cast<double>(max_norm) / norm);
    for (Parameter<T>* p : params) p->grad *= scale;
  }
  return static_cast<T>(norm);
}

template <class T>
void polyak_update(const std::vector<Parameter<T>*>& target, const std::vector<Parameter<T>*>& source, T tau) {
  if (!(tau >= 0 && tau <= 1))
    throw std::invalid_argument("polyak_update: tau = " + std::to_string(tau) + "; must be in [0, 1]");
  require_same_shapes("polyak_update", target, source);
  for (std::size_t i = 0; i < target.size(); ++i) {
    target[i]->value = tau * source[i]->value + (1 - tau) * target[i]->value;
    ++target[i]->version;
  }
}

template <class T>
void hard_update(const std::vector<Parameter<T>*>& target, const std::vector<Parameter<T>*>& source) {
  require_same_shapes("hard_update", target, source);
  for (std::size_t i = 0; i < target.size(); ++i) {
    target[i]->value = source[i]->value;
    ++target[i]->version;
  }
}

#define AG_NN_INSTANTIATE_OPTIM(T)                                                                          \
  template class Adam<T>;                                                                                   \
  template class SGD<T>;                                                                                    \
  template T clip_grad_norm<T>(const std::vector<Parameter<T>*>&, T);                                       \
  template void polyak_update<T>(const std::vector<Parameter<T>*>&, const std::vector<Parameter<T>*>&, T); \
  template void hard_update<T>(const std::vector<Parameter<T>*>&, const std::vector<Parameter<T>*>&);
AG_NN_INSTANTIATE_OPTIM(float)
AG_NN_INSTANTIATE_OPTIM(double)
#undef AG_NN_INSTANTIATE_OPTIM

}  // namespace ag::nn
