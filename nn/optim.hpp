#pragma once
// Optimisers, gradient clipping and target-network updates.
//
// Every in-place change of a parameter's value here bumps Parameter::version,
// so a tape that read the old value refuses to run backward through it.
#include <aerograd/autograd/tape.hpp>

#include <vector>

namespace ag::nn {

struct AdamConfig {
  double lr = 3e-4, beta1 = 0.9, beta2 = 0.999, eps = 1e-8, weight_decay = 0;
};

// Adam with PyTorch's formula (torch.optim.Adam, amsgrad off):
//   g <- grad + weight_decay * p            (L2 penalty, not AdamW's decoupled decay)
//   m <- beta1 m + (1 - beta1) g
//   v <- beta2 v + (1 - beta2) g^2
//   p <- p - lr / (1 - beta1^t) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
// i.e. eps is added to sqrt(v_hat), not to sqrt(v). The moments live in each
// Parameter's `state` as {m, v}: a parameter whose state already holds two
// matrices of its shape (e.g. restored from a checkpoint) keeps them,
// otherwise they start at zero. Allocation-free after the first step.
template <class T>
class Adam {
 public:
  // Null parameters, lr <= 0, betas outside [0, 1), eps < 0 or
  // weight_decay < 0 throw std::invalid_argument.
  Adam(std::vector<Parameter<T>*> params, AdamConfig cfg);

  void step();
  void zero_grad();
  // step() then zero_grad() in one pass over memory: for training loops that
  // clear the gradients after every step anyway.
  void step_and_zero_grad();
  long steps() const { return steps_; }
  void set_steps(long steps);  // for checkpoints; steps >= 0
  AdamConfig& config() { return cfg_; }
  const AdamConfig& config() const { return cfg_; }
  const std::vector<Parameter<T>*>& parameters() const { return params_; }

 private:
  void update(bool zero_grad_after);

  std::vector<Parameter<T>*> params_;
  AdamConfig cfg_;
  long steps_ = 0;
};

// SGD with PyTorch's momentum (no dampening, no Nesterov):
//   b <- momentum b + grad ;  p <- p - lr b      (b = grad on the first step)
// The buffer b lives in Parameter::state as {b} when momentum > 0.
template <class T>
class SGD {
 public:
  SGD(std::vector<Parameter<T>*> params, double lr, double momentum = 0);
  void step();
  void zero_grad();

 private:
  std::vector<Parameter<T>*> params_;
  double lr_, momentum_;
};

// Scales all gradients together so that their global L2 norm is at most
// max_norm (scale = max_norm / norm when norm > max_norm). Returns the norm
// before clipping. A non-finite norm is returned and the gradients are left
// as they are, so the caller can detect it. max_norm must be > 0 and finite.
template <class T>
T clip_grad_norm(const std::vector<Parameter<T>*>& params, T max_norm);

// target <- tau * source + (1 - tau) * target, parameter by parameter;
// tau in [0, 1]. Lists must have equal length and shapes.
template <class T>
void polyak_update(const std::vector<Parameter<T>*>& target, const std::vector<Parameter<T>*>& source, T tau);
// target <- source.
template <class T>
void hard_update(const std::vector<Parameter<T>*>& target, const std::vector<Parameter<T>*>& source);

}  // namespace ag::nn
