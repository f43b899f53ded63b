#pragma once
// The ops of the tape. Each is a forward value plus a short backward closure,
// written next to each other in ops.cpp. All are instantiated for float
// (training) and double (gradient checks).
//
// Shape errors throw std::invalid_argument naming the op and both shapes.
#include <aerograd/autograd/tape.hpp>

#include <span>

namespace ag {

// ---- linear algebra
template <class T> Var<T> matmul(Var<T> a, Var<T> b);                  // (n,k)(k,m) -> (n,m)
template <class T> Var<T> linear(Var<T> x, Var<T> w, Var<T> b);        // x w + b, b is (1,m): one fused node
template <class T> Var<T> linear_relu(Var<T> x, Var<T> w, Var<T> b);   // relu(x w + b): one node, in place
template <class T> Var<T> add_rowwise(Var<T> x, Var<T> row);           // x + row broadcast over rows (bias)

// ---- elementwise binaries. Operands of equal shape, or one of them 1x1, or
// (add/sub/mul/div) an (n,1) column against an (n,m) matrix; the smaller one
// is broadcast and its gradient is the sum of its elementwise share.
template <class T> Var<T> add(Var<T> a, Var<T> b);
template <class T> Var<T> sub(Var<T> a, Var<T> b);
template <class T> Var<T> mul(Var<T> a, Var<T> b);
template <class T> Var<T> div(Var<T> a, Var<T> b);
template <class T> Var<T> minimum(Var<T> a, Var<T> b);  // ties give each side half (PyTorch)
template <class T> Var<T> maximum(Var<T> a, Var<T> b);
template <class T> Var<T> scale(Var<T> x, T s);          // s * x
template <class T> Var<T> shift(Var<T> x, T s);          // x + s
template <class T> Var<T> neg(Var<T> x);
template <class T> Var<T> relu(Var<T> x);
template <class T> Var<T> tanh(Var<T> x);
template <class T> Var<T> sigmoid(Var<T> x);
template <class T> Var<T> exp(Var<T> x);
template <class T> Var<T> log(Var<T> x);
template <class T> Var<T> softplus(Var<T> x);           // log(1 + e^x), stable form
template <class T> Var<T> square(Var<T> x);
template <class T> Var<T> sqrt(Var<T> x);
template <class T> Var<T> clamp(Var<T> x, T lo, T hi);  // gradient passes for lo <= x <= hi
template <class T> Var<T> abs(Var<T> x);                // gradient sign(x), 0 at x = 0
// x^p, elementwise; NaN where x < 0 and p is not an integer (as std::pow).
// Gradient p x^(p-1), and 0 everywhere when p = 0.
template <class T> Var<T> pow(Var<T> x, T p);

// ---- reductions
template <class T> Var<T> sum(Var<T> x);       // all -> (1,1)
template <class T> Var<T> mean(Var<T> x);      // all -> (1,1)
template <class T> Var<T> row_sum(Var<T> x);   // per row -> (n,1)
template <class T> Var<T> row_mean(Var<T> x);  // per row -> (n,1)
template <class T> Var<T> col_sum(Var<T> x);   // per column -> (1,m)
template <class T> Var<T> col_mean(Var<T> x);  // per column -> (1,m)
// log sum exp, shifted by the maximum (inputs near 1000 stay finite); a
// maximum of +-inf is the result. Gradient softmax(x).
template <class T> Var<T> logsumexp(Var<T> x);      // all -> (1,1)
template <class T> Var<T> row_logsumexp(Var<T> x);  // per row -> (n,1)
// Per row -> (n,1). A row's gradient is split evenly among its tied maxima.
template <class T> Var<T> row_max(Var<T> x);

// ---- structure
template <class T> Var<T> concat_cols(Var<T> a, Var<T> b);                     // [a b]
template <class T> Var<T> slice_cols(Var<T> x, Eigen::Index start, Eigen::Index count);
template <class T> Var<T> gather_rows(Var<T> x, std::span<const int> index);   // out(i) = x(i, index[i]) -> (n,1)
template <class T> Var<T> detach(Var<T> x);                                    // same value, no gradient

// ---- probability and losses
template <class T> Var<T> log_softmax(Var<T> x);                               // per row, max-subtracted
template <class T> Var<T> mse_loss(Var<T> pred, Var<T> target);                // mean (pred - target)^2
template <class T> Var<T> huber_loss(Var<T> pred, Var<T> target, T delta);     // mean Huber (PyTorch HuberLoss)
// Sum over columns of log N(x; mean, exp(log_std)^2) -> (n,1). log_std is (n,m)
// or (1,m) (a state-independent log sigma, broadcast over rows).
template <class T> Var<T> gaussian_log_prob(Var<T> x, Var<T> mean, Var<T> log_std);
// Sum over columns of log(1 - tanh(u)^2) in the stable form
// 2 (log 2 - u - softplus(-2u)) -> (n,1). log pi(tanh u) = log N(u) - this.
template <class T> Var<T> tanh_log_det_jacobian(Var<T> u);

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
