// Each op: check shapes, push a node, compute its value, and (when an input
// needs a gradient) record a backward closure that adds each input's share of
// the output gradient g. Closures capture node indices only.
#include <autograd/ops.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace ag {
namespace {

template <class T>
std::string shape(const Var<T>& v) {
  return "(" + std::to_string(v.rows()) + "x" + std::to_string(v.cols()) + ")";
}

template <class T>
[[noreturn]] void shape_error(const char* op, const Var<T>& a, const Var<T>& b, const char* rule) {
  throw std::invalid_argument(std::string(op) + ": shape mismatch " + shape(a) + " and " + shape(b) +
                              ": " + rule);
}

template <class T>
Tape<T>& tape_of(const char* op, const Var<T>& a) {
  if (!a.tape) throw std::invalid_argument(std::string(op) + ": input is an empty Var");
  a.tape->expect_live(a, op);
  return *a.tape;
}

template <class T>
Tape<T>& tape_of(const char* op, const Var<T>& a, const Var<T>& b) {
  Tape<T>& t = tape_of(op, a);
  if (&tape_of(op, b) != &t) throw std::invalid_argument(std::string(op) + ": inputs are on different tapes");
  return t;
}

template <class T>
bool same_shape(const Var<T>& a, const Var<T>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols();
}

template <class T>
bool is_scalar(const Var<T>& a) {
  return a.rows() == 1 && a.cols() == 1;
}

// For the elementwise binaries: same shape, one side 1x1, or (where
// `allow_column`) an (n x 1) column against an (n x m) matrix.
template <class T>
void check_elementwise(const char* op, const Var<T>& a, const Var<T>& b, bool allow_column) {
  if (same_shape(a, b) || is_scalar(a) || is_scalar(b)) return;
  if (allow_column && a.rows() == b.rows() && (a.cols() == 1 || b.cols() == 1)) return;
  shape_error(op, a, b,
              allow_column ? "need equal shapes, a 1x1 operand, or an (n x 1) column against (n x m)"
                           : "need equal shapes or a 1x1 operand");
}

// The shape of a broadcast elementwise result: the larger extent of each.
template <class T>
void resize_broadcast(Mat<T>& out, const Var<T>& a, const Var<T>& b) {
  out.resize(std::max(a.rows(), b.rows()), std::max(a.cols(), b.cols()));
}

// Unary elementwise op: value = f(x); dx = g * dfdx(x, out).
template <class T, class Forward, class Derivative>
Var<T> unary(const char* op, Var<T> x, Forward f, Derivative) {
  Tape<T>& t = tape_of(op, x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.noalias() = f(t.value(x.id).array()).matrix();
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      t.accumulate(x, (t.grad(o).array() * Derivative{}(t.value(x).array(), t.value(o).array())).matrix());
    });
  return {&t, o};
}

// The gradient arriving at a 1x1 node (a loss or a reduction), as a scalar.
template <class T>
T scalar_grad(Tape<T>& t, int o) {
  return t.grad(o)(0, 0);
}

}  // namespace

// ---------------------------------------------------------------- linear algebra

template <class T>
Var<T> matmul(Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of("matmul", a, b);
  if (a.cols() != b.rows()) shape_error("matmul", a, b, "columns of the first must equal rows of the second");
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  out.value.noalias() = t.value(a.id) * t.value(b.id);
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const Mat<T>& g = t.grad(o);
      if (t.requires_grad(a)) t.accumulate(a, g * t.value(b).transpose());
      if (t.requires_grad(b)) t.accumulate(b, t.value(a).transpose() * g);
    });
  return {&t, o};
}

// out = x w + b (b broadcast over rows). Eigen's `=` product zeroes its
// destination and then accumulates; a matrix-matrix product instead starts
// from the broadcast bias, which saves the zeroing pass and the bias pass.
// For depths up to Eigen's k-block (a few hundred) the kernel adds each
// complete dot product to the destination once, so the result is bit for bit
// that of x w + b. Products Eigen evaluates as matrix-vector
// (one row or one column) accumulate in several steps, so for those the bias
// is added afterwards, keeping the summation order of x w + b.
template <class T>
void affine(const Mat<T>& x, const Mat<T>& w, const Mat<T>& b, Mat<T>& out) {
  if (x.rows() > 1 && w.cols() > 1) {
    out = b.row(0).replicate(x.rows(), 1);
    out.noalias() += x * w;
  } else {
    out.noalias() = x * w;
    out.rowwise() += b.row(0);
  }
}

template <class T>
Var<T> linear(Var<T> x, Var<T> w, Var<T> b) {
  Tape<T>& t = tape_of("linear", x, w);
  tape_of("linear", x, b);
  if (x.cols() != w.rows()) shape_error("linear", x, w, "input columns must equal weight rows");
  if (b.rows() != 1 || b.cols() != w.cols()) shape_error("linear", w, b, "bias must be (1 x weight columns)");
  const int o = t.push(t.any_requires_grad(x, w, b));
  Node<T>& out = t.node(o);
  affine(t.value(x.id), t.value(w.id), t.value(b.id), out.value);
  if (out.requires_grad)
    out.backward.set([x = x.id, w = w.id, b = b.id, o](Tape<T>& t) {
      const Mat<T>& g = t.grad(o);
      if (t.requires_grad(x)) t.accumulate(x, g * t.value(w).transpose());
      if (t.requires_grad(w)) t.accumulate(w, t.value(x).transpose() * g);
      if (t.requires_grad(b)) t.accumulate(b, g.colwise().sum());
    });
  return {&t, o};
}

// A hidden layer as one node: the activation is applied in place and the
// backward masks the gradient once into the tape's scratch buffer, instead of a separate ReLU
// node with its own value and gradient buffers (the extra memory traffic is
// most of what a small network's update spends outside the products).
template <class T>
Var<T> linear_relu(Var<T> x, Var<T> w, Var<T> b) {
  Tape<T>& t = tape_of("linear_relu", x, w);
  tape_of("linear_relu", x, b);
  if (x.cols() != w.rows()) shape_error("linear_relu", x, w, "input columns must equal weight rows");
  if (b.rows() != 1 || b.cols() != w.cols()) shape_error("linear_relu", w, b, "bias must be (1 x weight columns)");
  const int o = t.push(t.any_requires_grad(x, w, b));
  Node<T>& out = t.node(o);
  affine(t.value(x.id), t.value(w.id), t.value(b.id), out.value);
  out.value = out.value.cwiseMax(T(0));
  if (out.requires_grad)
    out.backward.set([x = x.id, w = w.id, b = b.id, o](Tape<T>& t) {
      const Mat<T>& g = t.grad(o);
      auto masked = t.scratch(g.rows(), g.cols());
      const T* y = t.value(o).data();
      const T* gp = g.data();
      T* gm = masked.data();
      for (Eigen::Index i = 0; i < g.size(); ++i) gm[i] = y[i] > T(0) ? gp[i] : T(0);
      if (t.requires_grad(x)) t.accumulate(x, masked * t.value(w).transpose());
      if (t.requires_grad(w)) t.accumulate(w, t.value(x).transpose() * masked);
      if (t.requires_grad(b)) t.accumulate(b, masked.colwise().sum());
    });
  return {&t, o};
}

template <class T>
Var<T> add_rowwise(Var<T> x, Var<T> row) {
  Tape<T>& t = tape_of("add_rowwise", x, row);
  if (row.rows() != 1 || row.cols() != x.cols())
    shape_error("add_rowwise", x, row, "the row must be (1 x columns of the matrix)");
  const int o = t.push(t.any_requires_grad(x, row));
  Node<T>& out = t.node(o);
  out.value = t.value(x.id);
  out.value.rowwise() += t.value(row.id).row(0);
  if (out.requires_grad)
    out.backward.set([x = x.id, row = row.id, o](Tape<T>& t) {
      const Mat<T>& g = t.grad(o);
      if (t.requires_grad(x)) t.accumulate(x, g);
      if (t.requires_grad(row)) t.accumulate(row, g.colwise().sum());
    });
  return {&t, o};
}

// ---------------------------------------------------------------- elementwise binaries

// The gradient share of a broadcast operand is its elementwise share summed
// over the broadcast dimension: all of it for a 1x1 operand, along each row
// for a column; an operand of the output's shape takes its share as is.
#define AG_ACCUMULATE_SHARE(t, id, expr)                              \
  do {                                                                \
    if ((t).requires_grad(id)) {                                      \
      if (is_scalar_id((t), (id), o))                                 \
        (t).accumulate((id), Mat<T>::Constant(1, 1, (expr).sum()));   \
      else if (is_column_id((t), (id), o))                            \
        (t).accumulate((id), (expr).matrix().rowwise().sum());        \
      else                                                            \
        (t).accumulate((id), (expr).matrix());                        \
    }                                                                 \
  } while (0)

namespace {
// An operand is broadcast when it is 1x1 and the output is not ...
template <class T>
bool is_scalar_id(Tape<T>& t, int id, int o) {
  return t.value(id).size() == 1 && t.value(o).size() != 1;
}
// ... or when it is a column and the output has more columns.
template <class T>
bool is_column_id(Tape<T>& t, int id, int o) {
  return t.value(id).cols() == 1 && t.value(o).cols() != 1;
}

// The value of operand `id` as an array broadcast to the output's shape.
template <class T>
auto broadcast(Tape<T>& t, int id, int o) {
  const Mat<T>& v = t.value(id);
  const Mat<T>& out = t.value(o);
  return v.replicate(v.rows() == 1 && out.rows() != 1 ? out.rows() : 1,
                     v.cols() == 1 && out.cols() != 1 ? out.cols() : 1)
      .array();
}
}  // namespace

template <class T>
Var<T> add(Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of("add", a, b);
  check_elementwise("add", a, b, true);
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  if (same_shape(a, b)) {
    out.value.noalias() = t.value(a.id) + t.value(b.id);
  } else if (is_scalar(a)) {
    out.value = (t.value(b.id).array() + t.value(a.id)(0, 0)).matrix();
  } else if (is_scalar(b)) {
    out.value = (t.value(a.id).array() + t.value(b.id)(0, 0)).matrix();
  } else {
    resize_broadcast(out.value, a, b);
    out.value = (broadcast(t, a.id, o) + broadcast(t, b.id, o)).matrix();
  }
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const auto g = t.grad(o).array();
      AG_ACCUMULATE_SHARE(t, a, g);
      AG_ACCUMULATE_SHARE(t, b, g);
    });
  return {&t, o};
}

template <class T>
Var<T> sub(Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of("sub", a, b);
  check_elementwise("sub", a, b, true);
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  if (same_shape(a, b)) {
    out.value.noalias() = t.value(a.id) - t.value(b.id);
  } else if (is_scalar(a)) {
    out.value = (t.value(a.id)(0, 0) - t.value(b.id).array()).matrix();
  } else if (is_scalar(b)) {
    out.value = (t.value(a.id).array() - t.value(b.id)(0, 0)).matrix();
  } else {
    resize_broadcast(out.value, a, b);
    out.value = (broadcast(t, a.id, o) - broadcast(t, b.id, o)).matrix();
  }
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const auto g = t.grad(o).array();
      AG_ACCUMULATE_SHARE(t, a, g);
      AG_ACCUMULATE_SHARE(t, b, -g);
    });
  return {&t, o};
}

template <class T>
Var<T> mul(Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of("mul", a, b);
  check_elementwise("mul", a, b, true);
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  if (same_shape(a, b)) {
    out.value.noalias() = t.value(a.id).cwiseProduct(t.value(b.id));
  } else if (is_scalar(a)) {
    out.value = t.value(b.id) * t.value(a.id)(0, 0);
  } else if (is_scalar(b)) {
    out.value = t.value(a.id) * t.value(b.id)(0, 0);
  } else {
    resize_broadcast(out.value, a, b);
    out.value = (broadcast(t, a.id, o) * broadcast(t, b.id, o)).matrix();
  }
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const auto g = t.grad(o).array();
      AG_ACCUMULATE_SHARE(t, a, g * broadcast(t, b, o));
      AG_ACCUMULATE_SHARE(t, b, g * broadcast(t, a, o));
    });
  return {&t, o};
}

// d(a/b)/da = 1/b and d(a/b)/db = -a/b^2 = -out/b.
template <class T>
Var<T> div(Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of("div", a, b);
  check_elementwise("div", a, b, true);
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  if (same_shape(a, b)) {
    out.value.noalias() = t.value(a.id).cwiseQuotient(t.value(b.id));
  } else {
    resize_broadcast(out.value, a, b);
    out.value = (broadcast(t, a.id, o) / broadcast(t, b.id, o)).matrix();
  }
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const auto g = t.grad(o).array();
      const auto bv = broadcast(t, b, o);
      AG_ACCUMULATE_SHARE(t, a, g / bv);
      AG_ACCUMULATE_SHARE(t, b, -g * t.value(o).array() / bv);
    });
  return {&t, o};
}

namespace {
// Shared by minimum and maximum: `a_share` is 1 where a is the chosen one and
// 1/2 at ties, the midpoint of the one-sided derivatives, which is also what
// a central difference measures there.
template <class T, bool kMin>
Var<T> min_or_max(const char* op, Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of(op, a, b);
  check_elementwise(op, a, b, false);
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  if (same_shape(a, b)) {
    if constexpr (kMin)
      out.value.noalias() = t.value(a.id).cwiseMin(t.value(b.id));
    else
      out.value.noalias() = t.value(a.id).cwiseMax(t.value(b.id));
  } else {
    resize_broadcast(out.value, a, b);
    if constexpr (kMin)
      out.value = broadcast(t, a.id, o).min(broadcast(t, b.id, o)).matrix();
    else
      out.value = broadcast(t, a.id, o).max(broadcast(t, b.id, o)).matrix();
  }
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const auto g = t.grad(o).array();
      const auto av = broadcast(t, a, o);
      const auto bv = broadcast(t, b, o);
      const auto a_share = (kMin ? (av < bv) : (av > bv)).template cast<T>() + T(0.5) * (av == bv).template cast<T>();
      AG_ACCUMULATE_SHARE(t, a, g * a_share);
      AG_ACCUMULATE_SHARE(t, b, g * (T(1) - a_share));
    });
  return {&t, o};
}
}  // namespace

template <class T>
Var<T> minimum(Var<T> a, Var<T> b) {
  return min_or_max<T, true>("minimum", a, b);
}
template <class T>
Var<T> maximum(Var<T> a, Var<T> b) {
  return min_or_max<T, false>("maximum", a, b);
}

// ---------------------------------------------------------------- scalar and unary

template <class T>
Var<T> scale(Var<T> x, T s) {
  Tape<T>& t = tape_of("scale", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.noalias() = s * t.value(x.id);
  if (out.requires_grad) out.backward.set([x = x.id, o, s](Tape<T>& t) { t.accumulate(x, s * t.grad(o)); });
  return {&t, o};
}

template <class T>
Var<T> shift(Var<T> x, T s) {
  Tape<T>& t = tape_of("shift", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value = (t.value(x.id).array() + s).matrix();
  if (out.requires_grad) out.backward.set([x = x.id, o](Tape<T>& t) { t.accumulate(x, t.grad(o)); });
  return {&t, o};
}

template <class T>
Var<T> neg(Var<T> x) {
  return scale(x, T(-1));
}

// Derivatives of the unary ops, as functions of the input x and output y.
namespace {
struct TanhDerivative {
  template <class X, class Y>
  auto operator()(const X&, const Y& y) const { return 1 - y.square(); }
};
struct SigmoidDerivative {
  template <class X, class Y>
  auto operator()(const X&, const Y& y) const { return y * (1 - y); }
};
struct ExpDerivative {
  template <class X, class Y>
  auto operator()(const X&, const Y& y) const { return y; }
};
struct LogDerivative {
  template <class X, class Y>
  auto operator()(const X& x, const Y&) const { return x.inverse(); }
};
struct SoftplusDerivative {  // sigmoid(x)
  template <class X, class Y>
  auto operator()(const X& x, const Y&) const { return (1 + (-x).exp()).inverse(); }
};
struct SquareDerivative {
  template <class X, class Y>
  auto operator()(const X& x, const Y&) const { return 2 * x; }
};
struct SqrtDerivative {
  template <class X, class Y>
  auto operator()(const X&, const Y& y) const { return (2 * y).inverse(); }
};
}  // namespace

template <class T>
Var<T> relu(Var<T> x) {
  Tape<T>& t = tape_of("relu", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.noalias() = t.value(x.id).cwiseMax(T(0));
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      // The mask is y > 0 (exactly where x > 0), written as a loop: the hidden
      // layers' ReLU backward is the largest elementwise pass of an update.
      const T* y = t.value(o).data();
      const T* g = t.grad(o).data();
      t.accumulate_each(x, [y, g](Eigen::Index i) { return y[i] > T(0) ? g[i] : T(0); });
    });
  return {&t, o};
}
template <class T>
Var<T> tanh(Var<T> x) {
  return unary("tanh", x, [](const auto& v) { return v.tanh(); }, TanhDerivative{});
}
template <class T>
Var<T> sigmoid(Var<T> x) {
  // 1/(1+e^-x) overflows gracefully to 0 for very negative x; no NaN.
  return unary("sigmoid", x, [](const auto& v) { return (1 + (-v).exp()).inverse(); }, SigmoidDerivative{});
}
template <class T>
Var<T> exp(Var<T> x) {
  return unary("exp", x, [](const auto& v) { return v.exp(); }, ExpDerivative{});
}
template <class T>
Var<T> log(Var<T> x) {
  return unary("log", x, [](const auto& v) { return v.log(); }, LogDerivative{});
}
template <class T>
Var<T> softplus(Var<T> x) {
  // max(x, 0) + log1p(exp(-|x|)): never overflows.
  return unary("softplus", x, [](const auto& v) { return v.max(T(0)) + (-v.abs()).exp().log1p(); },
               SoftplusDerivative{});
}
template <class T>
Var<T> square(Var<T> x) {
  return unary("square", x, [](const auto& v) { return v.square(); }, SquareDerivative{});
}
template <class T>
Var<T> sqrt(Var<T> x) {
  return unary("sqrt", x, [](const auto& v) { return v.sqrt(); }, SqrtDerivative{});
}

template <class T>
Var<T> clamp(Var<T> x, T lo, T hi) {
  Tape<T>& t = tape_of("clamp", x);
  if (!(lo <= hi))
    throw std::invalid_argument("clamp: lo = " + std::to_string(lo) + " must not exceed hi = " + std::to_string(hi));
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value = t.value(x.id).cwiseMax(lo).cwiseMin(hi);
  if (out.requires_grad)
    out.backward.set([x = x.id, o, lo, hi](Tape<T>& t) {
      const auto xv = t.value(x).array();
      t.accumulate(x, (t.grad(o).array() * ((xv >= lo) && (xv <= hi)).template cast<T>()).matrix());
    });
  return {&t, o};
}

template <class T>
Var<T> abs(Var<T> x) {
  // sign(0) = 0: at the kink the midpoint of the slopes -1 and 1.
  return unary("abs", x, [](const auto& v) { return v.abs(); },
               [](const auto& xv, const auto&) { return xv.sign(); });
}

template <class T>
Var<T> pow(Var<T> x, T p) {
  Tape<T>& t = tape_of("pow", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  // std::pow per element (libm's, nearly correctly rounded) rather than
  // Eigen's vectorised pow: the results are those of the scalar formula.
  out.value = t.value(x.id).unaryExpr([p](T v) { return std::pow(v, p); });
  // x^0 = 1 everywhere, x = 0 included, where p x^(p-1) would be 0 * inf.
  if (out.requires_grad && p != T(0))
    out.backward.set([x = x.id, o, p](Tape<T>& t) {
      const auto slope = t.value(x).unaryExpr([p](T v) { return p * std::pow(v, p - T(1)); });
      t.accumulate(x, t.grad(o).cwiseProduct(slope));
    });
  return {&t, o};
}

// ---------------------------------------------------------------- reductions

template <class T>
Var<T> sum(Var<T> x) {
  Tape<T>& t = tape_of("sum", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.resize(1, 1);
  out.value(0, 0) = t.value(x.id).sum();
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      const Mat<T>& xv = t.value(x);
      t.accumulate(x, Mat<T>::Constant(xv.rows(), xv.cols(), scalar_grad(t, o)));
    });
  return {&t, o};
}

template <class T>
Var<T> mean(Var<T> x) {
  Tape<T>& t = tape_of("mean", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.resize(1, 1);
  out.value(0, 0) = t.value(x.id).mean();
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      const Mat<T>& xv = t.value(x);
      t.accumulate(x, Mat<T>::Constant(xv.rows(), xv.cols(), scalar_grad(t, o) / T(xv.size())));
    });
  return {&t, o};
}

template <class T>
Var<T> row_sum(Var<T> x) {
  Tape<T>& t = tape_of("row_sum", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.noalias() = t.value(x.id).rowwise().sum();
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      t.accumulate(x, t.grad(o).replicate(1, t.value(x).cols()));
    });
  return {&t, o};
}

template <class T>
Var<T> row_mean(Var<T> x) {
  return scale(row_sum(x), T(1) / T(x.cols()));
}

template <class T>
Var<T> col_sum(Var<T> x) {
  Tape<T>& t = tape_of("col_sum", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.noalias() = t.value(x.id).colwise().sum();
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      t.accumulate(x, t.grad(o).replicate(t.value(x).rows(), 1));
    });
  return {&t, o};
}

template <class T>
Var<T> col_mean(Var<T> x) {
  return scale(col_sum(x), T(1) / T(x.rows()));
}

namespace {
template <class T>
void expect_nonempty(const char* op, const Var<T>& x) {
  if (x.cols() == 0 || x.rows() == 0) throw std::invalid_argument(std::string(op) + ": input " + shape(x) + " is empty");
}

// exp(v - s) elementwise with libm's exp. The new ops use it instead of
// Eigen's vectorised exp because GCC 12, once more ops call that, emits
// Eigen's AVX-512 exp out of line and warns (falsely) inside it.
template <class V, class T>
auto exp_minus(const V& v, T s) {
  return v.unaryExpr([s](T e) { return std::exp(e - s); });
}

// log sum exp(v) = m + log sum exp(v - m) with m = max v: no term exceeds 1.
// An infinite maximum is the answer itself (v - m would be inf - inf).
template <class Row>
auto stable_logsumexp(const Row& v) {
  const auto m = v.maxCoeff();
  return std::isinf(m) ? m : m + std::log(exp_minus(v, m).sum());
}
}  // namespace

template <class T>
Var<T> logsumexp(Var<T> x) {
  Tape<T>& t = tape_of("logsumexp", x);
  expect_nonempty("logsumexp", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.resize(1, 1);
  out.value(0, 0) = stable_logsumexp(t.value(x.id));
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      // d/dx_j = exp(x_j - lse): the softmax, at most 1, so it cannot overflow.
      t.accumulate(x, exp_minus(t.value(x), t.value(o)(0, 0)) * scalar_grad(t, o));
    });
  return {&t, o};
}

template <class T>
Var<T> row_logsumexp(Var<T> x) {
  Tape<T>& t = tape_of("row_logsumexp", x);
  expect_nonempty("row_logsumexp", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  const Mat<T>& xv = t.value(x.id);
  out.value.resize(xv.rows(), 1);
  for (Eigen::Index i = 0; i < xv.rows(); ++i) out.value(i, 0) = stable_logsumexp(xv.row(i));
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      const Mat<T>& xv = t.value(x);
      const auto softmax =
          xv.binaryExpr(t.value(o).replicate(1, xv.cols()), [](T v, T lse) { return std::exp(v - lse); });
      t.accumulate(x, (softmax.array().colwise() * t.grad(o).col(0).array()).matrix());
    });
  return {&t, o};
}

template <class T>
Var<T> row_max(Var<T> x) {
  Tape<T>& t = tape_of("row_max", x);
  expect_nonempty("row_max", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value.noalias() = t.value(x.id).rowwise().maxCoeff();
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      // k tied maxima get 1/k each: the shares sum to the row's derivative
      // along a move of all of them together, and for k = 2 each equals the
      // midpoint of the one-sided derivatives 0 and 1, as for maximum().
      Node<T>& n = t.node(o);
      const Mat<T>& xv = t.value(x);
      const auto is_max = (xv.array() == n.value.replicate(1, xv.cols()).array()).template cast<T>();
      n.saved.noalias() = is_max.matrix().rowwise().sum();
      n.saved.array() = t.grad(o).array() / n.saved.array();
      t.accumulate(x, (is_max * n.saved.replicate(1, xv.cols()).array()).matrix());
    });
  return {&t, o};
}

// ---------------------------------------------------------------- structure

template <class T>
Var<T> concat_cols(Var<T> a, Var<T> b) {
  Tape<T>& t = tape_of("concat_cols", a, b);
  if (a.rows() != b.rows()) shape_error("concat_cols", a, b, "need the same number of rows");
  const int o = t.push(t.any_requires_grad(a, b));
  Node<T>& out = t.node(o);
  const Mat<T>& av = t.value(a.id);
  const Mat<T>& bv = t.value(b.id);
  out.value.resize(av.rows(), av.cols() + bv.cols());
  out.value.leftCols(av.cols()) = av;
  out.value.rightCols(bv.cols()) = bv;
  if (out.requires_grad)
    out.backward.set([a = a.id, b = b.id, o](Tape<T>& t) {
      const Mat<T>& g = t.grad(o);
      if (t.requires_grad(a)) t.accumulate(a, g.leftCols(t.value(a).cols()));
      if (t.requires_grad(b)) t.accumulate(b, g.rightCols(t.value(b).cols()));
    });
  return {&t, o};
}

template <class T>
Var<T> slice_cols(Var<T> x, Eigen::Index start, Eigen::Index count) {
  Tape<T>& t = tape_of("slice_cols", x);
  if (start < 0 || count < 0 || start + count > x.cols())
    throw std::invalid_argument("slice_cols: columns [" + std::to_string(start) + ", " +
                                std::to_string(start + count) + ") outside " + shape(x));
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.value = t.value(x.id).middleCols(start, count);
  if (out.requires_grad)
    out.backward.set([x = x.id, o, start, count](Tape<T>& t) {
      t.grad_buffer(x).middleCols(start, count) += t.grad(o);
    });
  return {&t, o};
}

template <class T>
Var<T> gather_rows(Var<T> x, std::span<const int> index) {
  Tape<T>& t = tape_of("gather_rows", x);
  if (static_cast<Eigen::Index>(index.size()) != x.rows())
    throw std::invalid_argument("gather_rows: " + std::to_string(index.size()) + " indices for " + shape(x));
  for (std::size_t i = 0; i < index.size(); ++i)
    if (index[i] < 0 || index[i] >= x.cols())
      throw std::invalid_argument("gather_rows: index[" + std::to_string(i) + "] = " + std::to_string(index[i]) +
                                  " outside [0, " + std::to_string(x.cols()) + ")");
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  out.index.assign(index.begin(), index.end());
  const Mat<T>& xv = t.value(x.id);
  out.value.resize(xv.rows(), 1);
  for (Eigen::Index i = 0; i < xv.rows(); ++i) out.value(i, 0) = xv(i, index[static_cast<std::size_t>(i)]);
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      Mat<T>& gx = t.grad_buffer(x);
      const Mat<T>& g = t.grad(o);
      const std::vector<int>& idx = t.node(o).index;
      for (Eigen::Index i = 0; i < g.rows(); ++i) gx(i, idx[static_cast<std::size_t>(i)]) += g(i, 0);
    });
  return {&t, o};
}

template <class T>
Var<T> detach(Var<T> x) {
  Tape<T>& t = tape_of("detach", x);
  const int o = t.push(false);
  t.node(o).value = t.value(x.id);
  return {&t, o};
}

// ---------------------------------------------------------------- probability and losses

template <class T>
Var<T> log_softmax(Var<T> x) {
  Tape<T>& t = tape_of("log_softmax", x);
  const int o = t.push(t.any_requires_grad(x));
  Node<T>& out = t.node(o);
  const Mat<T>& xv = t.value(x.id);
  out.value.resize(xv.rows(), xv.cols());
  for (Eigen::Index i = 0; i < xv.rows(); ++i) {
    const T m = xv.row(i).maxCoeff();
    const T lse = m + std::log((xv.row(i).array() - m).exp().sum());
    out.value.row(i) = (xv.row(i).array() - lse).matrix();
  }
  if (out.requires_grad)
    out.backward.set([x = x.id, o](Tape<T>& t) {
      // d/dx_j = g_j - softmax_j * sum_k g_k
      Node<T>& n = t.node(o);
      const Mat<T>& g = t.grad(o);
      n.saved.noalias() = g.rowwise().sum();
      t.accumulate(x, (g.array() - n.value.array().exp().colwise() * n.saved.col(0).array()).matrix());
    });
  return {&t, o};
}

template <class T>
Var<T> mse_loss(Var<T> pred, Var<T> target) {
  Tape<T>& t = tape_of("mse_loss", pred, target);
  if (!same_shape(pred, target)) shape_error("mse_loss", pred, target, "need equal shapes");
  const int o = t.push(t.any_requires_grad(pred, target));
  Node<T>& out = t.node(o);
  out.value.resize(1, 1);
  out.value(0, 0) = (t.value(pred.id) - t.value(target.id)).squaredNorm() / T(pred.value().size());
  if (out.requires_grad)
    out.backward.set([p = pred.id, q = target.id, o](Tape<T>& t) {
      const T c = T(2) * scalar_grad(t, o) / T(t.value(p).size());
      if (t.requires_grad(p)) t.accumulate(p, c * (t.value(p) - t.value(q)));
      if (t.requires_grad(q)) t.accumulate(q, c * (t.value(q) - t.value(p)));
    });
  return {&t, o};
}

template <class T>
Var<T> huber_loss(Var<T> pred, Var<T> target, T delta) {
  Tape<T>& t = tape_of("huber_loss", pred, target);
  if (!same_shape(pred, target)) shape_error("huber_loss", pred, target, "need equal shapes");
  if (!(delta > 0)) throw std::invalid_argument("huber_loss: delta = " + std::to_string(delta) + " must be > 0");
  const int o = t.push(t.any_requires_grad(pred, target));
  Node<T>& out = t.node(o);
  const auto r = (t.value(pred.id) - t.value(target.id)).array();
  const auto a = r.abs();
  out.value.resize(1, 1);
  out.value(0, 0) = (a <= delta).select(T(0.5) * r.square(), delta * (a - T(0.5) * delta)).sum() /
                    T(pred.value().size());
  if (out.requires_grad)
    out.backward.set([p = pred.id, q = target.id, o, d = delta](Tape<T>& t) {
      const T c = scalar_grad(t, o) / T(t.value(p).size());
      const auto dr = (t.value(p) - t.value(q)).array().max(-d).min(d) * c;  // d huber / d r
      if (t.requires_grad(p)) t.accumulate(p, dr.matrix());
      if (t.requires_grad(q)) t.accumulate(q, (-dr).matrix());
    });
  return {&t, o};
}

template <class T>
Var<T> gaussian_log_prob(Var<T> x, Var<T> mean, Var<T> log_std) {
  Tape<T>& t = tape_of("gaussian_log_prob", x, mean);
  tape_of("gaussian_log_prob", x, log_std);
  if (!same_shape(x, mean)) shape_error("gaussian_log_prob", x, mean, "x and mean need equal shapes");
  const bool broadcast_std = log_std.rows() == 1 && x.rows() != 1;
  if (log_std.cols() != x.cols() || (!broadcast_std && log_std.rows() != x.rows()))
    shape_error("gaussian_log_prob", x, log_std, "log_std must match x or be one row");
  const int o = t.push(t.any_requires_grad(x, mean, log_std));
  Node<T>& out = t.node(o);
  const Mat<T>& xv = t.value(x.id);
  const Mat<T>& mv = t.value(mean.id);
  const Mat<T>& lv = t.value(log_std.id);
  // saved = z = (x - mean) / sigma, kept for backward.
  out.saved.resize(xv.rows(), xv.cols());
  for (Eigen::Index j = 0; j < xv.cols(); ++j)
    for (Eigen::Index i = 0; i < xv.rows(); ++i)
      out.saved(i, j) = (xv(i, j) - mv(i, j)) * std::exp(-lv(broadcast_std ? 0 : i, j));
  const T half_log_2pi = T(0.5) * std::log(T(2) * std::numbers::pi_v<T>);
  out.value.resize(xv.rows(), 1);
  for (Eigen::Index i = 0; i < xv.rows(); ++i) {
    T s = 0;
    for (Eigen::Index j = 0; j < xv.cols(); ++j)
      s += T(-0.5) * out.saved(i, j) * out.saved(i, j) - lv(broadcast_std ? 0 : i, j) - half_log_2pi;
    out.value(i, 0) = s;
  }
  if (out.requires_grad)
    out.backward.set([x = x.id, m = mean.id, l = log_std.id, o](Tape<T>& t) {
      const Mat<T>& z = t.node(o).saved;
      const Mat<T>& g = t.grad(o);
      const Mat<T>& lv = t.value(l);
      const bool bc = lv.rows() == 1 && z.rows() != 1;
      const bool gx = t.requires_grad(x), gm = t.requires_grad(m), gl = t.requires_grad(l);
      Mat<T>* dx = gx ? &t.grad_buffer(x) : nullptr;
      Mat<T>* dm = gm ? &t.grad_buffer(m) : nullptr;
      Mat<T>* dl = gl ? &t.grad_buffer(l) : nullptr;
      for (Eigen::Index j = 0; j < z.cols(); ++j)
        for (Eigen::Index i = 0; i < z.rows(); ++i) {
          const Eigen::Index li = bc ? 0 : i;
          const T dmean = g(i, 0) * z(i, j) * std::exp(-lv(li, j));  // d/dmean = z / sigma
          if (dx) (*dx)(i, j) -= dmean;
          if (dm) (*dm)(i, j) += dmean;
          if (dl) (*dl)(li, j) += g(i, 0) * (z(i, j) * z(i, j) - T(1));
        }
    });
  return {&t, o};
}

template <class T>
Var<T> tanh_log_det_jacobian(Var<T> u) {
  Tape<T>& t = tape_of("tanh_log_det_jacobian", u);
  const int o = t.push(t.any_requires_grad(u));
  Node<T>& out = t.node(o);
  const auto uv = t.value(u.id).array();
  const T log2 = std::numbers::ln2_v<T>;
  // softplus(-2u) = max(-2u, 0) + log1p(exp(-|2u|))
  out.value.noalias() =
      (T(2) * (log2 - uv - ((T(-2) * uv).max(T(0)) + (T(-2) * uv.abs()).exp().log1p()))).matrix().rowwise().sum();
  if (out.requires_grad)
    out.backward.set([u = u.id, o](Tape<T>& t) {
      // d/du 2(log 2 - u - softplus(-2u)) = -2 tanh(u)
      const auto uv = t.value(u).array();
      t.accumulate(u, ((uv.tanh().colwise() * t.grad(o).col(0).array()) * T(-2)).matrix());
    });
  return {&t, o};
}

#undef AG_ACCUMULATE_SHARE

// ---------------------------------------------------------------- instantiations

#define AG_INSTANTIATE(T)                                                        \
  template Var<T> matmul(Var<T>, Var<T>);                                        \
  template Var<T> linear(Var<T>, Var<T>, Var<T>);                                \
  template Var<T> linear_relu(Var<T>, Var<T>, Var<T>);                           \
  template Var<T> add_rowwise(Var<T>, Var<T>);                                   \
  template Var<T> add(Var<T>, Var<T>);                                           \
  template Var<T> sub(Var<T>, Var<T>);                                           \
  template Var<T> mul(Var<T>, Var<T>);                                           \
  template Var<T> div(Var<T>, Var<T>);                                           \
  template Var<T> minimum(Var<T>, Var<T>);                                       \
  template Var<T> maximum(Var<T>, Var<T>);                                       \
  template Var<T> scale(Var<T>, T);                                              \
  template Var<T> shift(Var<T>, T);                                              \
  template Var<T> neg(Var<T>);                                                   \
  template Var<T> relu(Var<T>);                                                  \
  template Var<T> tanh(Var<T>);                                                  \
  template Var<T> sigmoid(Var<T>);                                               \
  template Var<T> exp(Var<T>);                                                   \
  template Var<T> log(Var<T>);                                                   \
  template Var<T> softplus(Var<T>);                                              \
  template Var<T> square(Var<T>);                                                \
  template Var<T> sqrt(Var<T>);                                                  \
  template Var<T> clamp(Var<T>, T, T);                                           \
  template Var<T> abs(Var<T>);                                                   \
  template Var<T> pow(Var<T>, T);                                                \
  template Var<T> sum(Var<T>);                                                   \
  template Var<T> mean(Var<T>);                                                  \
  template Var<T> row_sum(Var<T>);                                               \
  template Var<T> row_mean(Var<T>);                                              \
  template Var<T> col_sum(Var<T>);                                               \
  template Var<T> col_mean(Var<T>);                                              \
  template Var<T> logsumexp(Var<T>);                                             \
  template Var<T> row_logsumexp(Var<T>);                                         \
  template Var<T> row_max(Var<T>);                                               \
  template Var<T> concat_cols(Var<T>, Var<T>);                                   \
  template Var<T> slice_cols(Var<T>, Eigen::Index, Eigen::Index);                \
  template Var<T> gather_rows(Var<T>, std::span<const int>);                     \
  template Var<T> detach(Var<T>);                                                \
  template Var<T> log_softmax(Var<T>);                                           \
  template Var<T> mse_loss(Var<T>, Var<T>);                                      \
  template Var<T> huber_loss(Var<T>, Var<T>, T);                                 \
  template Var<T> gaussian_log_prob(Var<T>, Var<T>, Var<T>);                     \
  template Var<T> tanh_log_det_jacobian(Var<T>);

AG_INSTANTIATE(float)
AG_INSTANTIATE(double)
#undef AG_INSTANTIATE

}  // namespace ag
