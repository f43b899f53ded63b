#pragma once
// The ops of the tape. Each is a forward value plus a short backward closure,
// written next to each other in ops.cpp. All are instantiated for float
// (training) and double (gradient checks).
//
// Shape errors throw std::invalid_argument naming the op and both shapes.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/random/rng.hpp>

#include <span>

namespace ag {

// Every op of the library is one line of AG_OPS below: its name and its
// parameters (T the scalar type), with what it computes. That line is the
// op's only registration: the declarations that follow are generated from
// the list, and so are the float and double instantiations at the end of
// ops.cpp, where the op is defined (docs/tape.md section 5).
#define AG_OPS(OP, T)                                                                                  \
  /* ---- linear algebra */                                                                           \
  OP(T, matmul, (Var<T> a, Var<T> b))                /* (n,k)(k,m) -> (n,m) */                         \
  OP(T, linear, (Var<T> x, Var<T> w, Var<T> b))      /* x w + b, b is (1,m): one fused node */         \
  OP(T, linear_relu, (Var<T> x, Var<T> w, Var<T> b)) /* relu(x w + b): one node, in place */           \
  OP(T, add_rowwise, (Var<T> x, Var<T> row))         /* x + row broadcast over rows (bias) */          \
  /* Layers side by side (an ensemble): x (n, G k), w (k, G m), b (1, G m); column block i                  \
     (m wide) of the result is x_i w_i + b_i, the i-th blocks of each: G products of one                     \
     shape in one node, each on the GEMM backend's kernel (gemm::product_into). */                           \
  OP(T, grouped_linear, (Var<T> x, Var<T> w, Var<T> b, Eigen::Index groups))                                \
  OP(T, grouped_linear_relu, (Var<T> x, Var<T> w, Var<T> b, Eigen::Index groups)) /* relu of it, one node */ \
  /* ---- elementwise binaries. Operands of equal shape, or one of them 1x1, or                       \
     (add/sub/mul/div) an (n,1) column against an (n,m) matrix; the smaller one                       \
     is broadcast and its gradient is the sum of its elementwise share. */                            \
  OP(T, add, (Var<T> a, Var<T> b))                                                                     \
  OP(T, sub, (Var<T> a, Var<T> b))                                                                     \
  OP(T, mul, (Var<T> a, Var<T> b))                                                                     \
  OP(T, div, (Var<T> a, Var<T> b))                                                                     \
  OP(T, minimum, (Var<T> a, Var<T> b)) /* ties give each side half (PyTorch) */                        \
  OP(T, maximum, (Var<T> a, Var<T> b))                                                                 \
  /* ---- scalar and unary */                                                                         \
  OP(T, scale, (Var<T> x, T s)) /* s * x */                                                            \
  OP(T, shift, (Var<T> x, T s)) /* x + s */                                                            \
  OP(T, neg, (Var<T> x))                                                                               \
  OP(T, relu, (Var<T> x))                                                                              \
  OP(T, tanh, (Var<T> x))                                                                              \
  OP(T, sigmoid, (Var<T> x))                                                                           \
  OP(T, exp, (Var<T> x))                                                                               \
  OP(T, log, (Var<T> x))                                                                               \
  OP(T, softplus, (Var<T> x)) /* log(1 + e^x), stable form */                                          \
  OP(T, square, (Var<T> x))                                                                            \
  OP(T, sqrt, (Var<T> x))                                                                              \
  OP(T, clamp, (Var<T> x, T lo, T hi)) /* gradient passes for lo <= x <= hi */                         \
  OP(T, abs, (Var<T> x))               /* gradient sign(x), 0 at x = 0 */                              \
  /* x^p, elementwise; NaN where x < 0 and p is not an integer (as std::pow).                         \
     Gradient p x^(p-1), and 0 everywhere when p = 0. */                                              \
  OP(T, pow, (Var<T> x, T p))                                                                          \
  /* ---- reductions */                                                                               \
  OP(T, sum, (Var<T> x))      /* all -> (1,1) */                                                       \
  OP(T, mean, (Var<T> x))     /* all -> (1,1) */                                                       \
  OP(T, row_sum, (Var<T> x))  /* per row -> (n,1) */                                                   \
  OP(T, row_mean, (Var<T> x)) /* per row -> (n,1) */                                                   \
  OP(T, col_sum, (Var<T> x))  /* per column -> (1,m) */                                                \
  OP(T, col_mean, (Var<T> x)) /* per column -> (1,m) */                                                \
  /* log sum exp, shifted by the maximum (inputs near 1000 stay finite); a                            \
     maximum of +-inf is the result. Gradient softmax(x). */                                          \
  OP(T, logsumexp, (Var<T> x))     /* all -> (1,1) */                                                  \
  OP(T, row_logsumexp, (Var<T> x)) /* per row -> (n,1) */                                              \
  /* Per row -> (n,1). A row's gradient is split evenly among its tied maxima. */                     \
  OP(T, row_max, (Var<T> x))                                                                           \
  /* ---- structure */                                                                                \
  OP(T, concat_cols, (Var<T> a, Var<T> b)) /* [a b] */                                                 \
  OP(T, slice_cols, (Var<T> x, Eigen::Index start, Eigen::Index count))                                \
  OP(T, concat_rows, (Var<T> a, Var<T> b)) /* [a; b]: b's rows below a's */                           \
  OP(T, slice_rows, (Var<T> x, Eigen::Index start, Eigen::Index count))                                \
  OP(T, gather_rows, (Var<T> x, std::span<const int> index)) /* out(i) = x(i, index[i]) -> (n,1) */    \
  OP(T, detach, (Var<T> x))                                  /* same value, no gradient */             \
  /* ---- probability and losses */                                                                   \
  OP(T, log_softmax, (Var<T> x))                         /* per row, max-subtracted */                 \
  OP(T, mse_loss, (Var<T> pred, Var<T> target))          /* mean (pred - target)^2 */                  \
  OP(T, huber_loss, (Var<T> pred, Var<T> target, T delta)) /* mean Huber (PyTorch HuberLoss) */        \
  /* Sum over columns of log N(x; mean, exp(log_std)^2) -> (n,1). log_std is (n,m)                    \
     or (1,m) (a state-independent log sigma, broadcast over rows). */                                \
  OP(T, gaussian_log_prob, (Var<T> x, Var<T> mean, Var<T> log_std))                                    \
  /* Sum over columns of log(1 - tanh(u)^2) in the stable form                                        \
     2 (log 2 - u - softplus(-2u)) -> (n,1). log pi(tanh u) = log N(u) - this. */                     \
  OP(T, tanh_log_det_jacobian, (Var<T> u))                                                            \
  /* ---- normalisation and dropout (the layers of nn/layers.hpp record these). gain and bias          \
     are (1,m); eps is added to the variance inside the square root, as PyTorch does. */             \
  /* Per row over its m columns: (x - mean) / sqrt(var + eps) * gain + bias, with the                  \
     biased variance (PyTorch's LayerNorm over the last dimension). */                                \
  OP(T, layer_norm, (Var<T> x, Var<T> gain, Var<T> bias, T eps))                                       \
  /* Per column over the n rows (the batch): the same with the batch's mean and biased                \
     variance (PyTorch's BatchNorm1d in training). Needs n >= 2. When not null,                       \
     batch_mean and batch_var receive those (1,m) statistics, for the running ones. */                \
  OP(T, batch_norm_train,                                                                              \
     (Var<T> x, Var<T> gain, Var<T> bias, T eps, std::type_identity_t<Mat<T>>* batch_mean,             \
      std::type_identity_t<Mat<T>>* batch_var))                                                        \
  /* Per column with given statistics mean, var (1,m) (BatchNorm1d in evaluation):                    \
     (x - mean) / sqrt(var + eps) * gain + bias; every input gets its gradient. */                    \
  OP(T, batch_norm_eval, (Var<T> x, Var<T> gain, Var<T> bias, Var<T> mean, Var<T> var, T eps))          \
  /* Inverted dropout: each element kept with probability 1 - p and scaled by 1/(1 - p),             \
     else 0; one rng.uniform() per element in column-major order (kept when >= p). */                 \
  OP(T, dropout, (Var<T> x, T p, Rng& rng))

#define AG_DECLARE_OP(T, name, params) template <class T> Var<T> name params;
AG_OPS(AG_DECLARE_OP, T)
#undef AG_DECLARE_OP

// ---- operators for readable losses. All are elementwise, with the
// broadcasting of add/sub/mul/div: `a * b` is mul, never matmul. A scalar
// operand is a T: `x / s` is scale(x, 1 / s), so it may differ from dividing
// by s in the last bit.
template <class T> Var<T> operator+(Var<T> a, Var<T> b) { return add(a, b); }
template <class T> Var<T> operator-(Var<T> a, Var<T> b) { return sub(a, b); }
template <class T> Var<T> operator*(Var<T> a, Var<T> b) { return mul(a, b); }
template <class T> Var<T> operator/(Var<T> a, Var<T> b) { return div(a, b); }
template <class T> Var<T> operator-(Var<T> a) { return neg(a); }
template <class T> Var<T> operator*(Var<T> a, std::type_identity_t<T> s) { return scale(a, s); }
template <class T> Var<T> operator*(std::type_identity_t<T> s, Var<T> a) { return scale(a, s); }
template <class T> Var<T> operator/(Var<T> a, std::type_identity_t<T> s) { return scale(a, T(1) / s); }
template <class T> Var<T> operator+(Var<T> a, std::type_identity_t<T> s) { return shift(a, s); }
template <class T> Var<T> operator+(std::type_identity_t<T> s, Var<T> a) { return shift(a, s); }
template <class T> Var<T> operator-(Var<T> a, std::type_identity_t<T> s) { return shift(a, -s); }
template <class T> Var<T> operator-(std::type_identity_t<T> s, Var<T> a) { return shift(neg(a), s); }

}  // namespace ag
