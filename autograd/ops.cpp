// Each op: check shapes, then record (autograd/op.hpp) its forward value and
// the backward closure that adds each input's share of the output gradient.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/gemm.hpp>
#include <aerograd/autograd/op.hpp>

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

// Validates the inputs before the shape checks read them, so that a stale or
// foreign Var is reported with the op's name.
template <class T>
void expect_inputs(const char* op, const Var<T>& a) {
  if (!a.tape) throw std::invalid_argument(std::string(op) + ": input is an empty Var");
  a.tape->expect_live(a, op);
}

template <class T>
void expect_inputs(const char* op, const Var<T>& a, const Var<T>& b) {
  expect_inputs(op, a);
  expect_inputs(op, b);
  if (a.tape != b.tape) throw std::invalid_argument(std::string(op) + ": inputs are on different tapes");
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

// Unary elementwise op: value = f(x); dx = g * dfdx(x, y), the derivative
// given as a function of the input x and the output y.
template <class T, class Forward, class Derivative>
Var<T> unary(const char* op, Var<T> x, Forward f, Derivative) {
  return record(
      op, {x}, [&](auto& fw) { fw.value().noalias() = f(fw.in(0).array()).matrix(); },
      [](auto& bw) {
        bw.add(0, (bw.grad().array() * Derivative{}(bw.in(0).array(), bw.value().array())).matrix());
      });
}

}  // namespace

// ---------------------------------------------------------------- linear algebra

namespace {
// The backward of a product out = a b with upstream gradient g, written by
// the GEMM backend straight into the gradient buffers: da (+)= g b^T,
// db (+)= a^T g, each share complete before it is added (Write::add), so
// that a second backward pass adds exactly the same gradient again.
gemm::Write share(bool add) { return add ? gemm::Write::add : gemm::Write::assign; }

template <class T, std::size_t N, class G>
void add_product_shares(OpBackward<T, N>& bw, const G& g, std::size_t a, std::size_t b) {
  bw.add_with(a, [&](Mat<T>& dst, bool add) { gemm::nt(g, bw.in(b), dst, share(add)); });
  bw.add_with(b, [&](Mat<T>& dst, bool add) { gemm::tn(bw.in(a), g, dst, share(add)); });
}
}  // namespace

template <class T>
Var<T> matmul(Var<T> a, Var<T> b) {
  expect_inputs("matmul", a, b);
  if (a.cols() != b.rows()) shape_error("matmul", a, b, "columns of the first must equal rows of the second");
  return record(
      "matmul", {a, b}, [](auto& fw) { gemm::nn(fw.in(0), fw.in(1), fw.value()); },
      [](auto& bw) { add_product_shares(bw, bw.grad(), 0, 1); });
}

namespace {
template <class T>
void check_linear(const char* op, const Var<T>& x, const Var<T>& w, const Var<T>& b) {
  expect_inputs(op, x, w);
  expect_inputs(op, x, b);
  if (x.cols() != w.rows()) shape_error(op, x, w, "input columns must equal weight rows");
  if (b.rows() != 1 || b.cols() != w.cols()) shape_error(op, w, b, "bias must be (1 x weight columns)");
}
}  // namespace

template <class T>
Var<T> linear(Var<T> x, Var<T> w, Var<T> b) {
  check_linear("linear", x, w, b);
  return record(
      "linear", {x, w, b}, [](auto& fw) { gemm::affine(fw.in(0), fw.in(1), fw.in(2), fw.value()); },
      [](auto& bw) {
        add_product_shares(bw, bw.grad(), 0, 1);
        bw.add(2, bw.grad().colwise().sum());
      });
}

// A hidden layer as one node: the activation is applied in place and the
// backward masks the gradient once into the tape's scratch buffer, instead of a separate ReLU
// node with its own value and gradient buffers (the extra memory traffic is
// most of what a small network's update spends outside the products).
template <class T>
Var<T> linear_relu(Var<T> x, Var<T> w, Var<T> b) {
  check_linear("linear_relu", x, w, b);
  return record(
      "linear_relu", {x, w, b},
      [](auto& fw) {
        gemm::affine(fw.in(0), fw.in(1), fw.in(2), fw.value());
        fw.value() = fw.value().cwiseMax(T(0));
      },
      [](auto& bw) {
        const Mat<T>& g = bw.grad();
        auto masked = bw.scratch(g.rows(), g.cols());
        const T* y = bw.value().data();
        const T* gp = g.data();
        T* gm = masked.data();
        for (Eigen::Index i = 0; i < g.size(); ++i) gm[i] = y[i] > T(0) ? gp[i] : T(0);
        add_product_shares(bw, masked, 0, 1);
        bw.add(2, masked.colwise().sum());
      });
}

namespace {
// grouped_linear(_relu): the forward starts each block from its bias and adds
// the block's product onto it, as gemm::affine does for one layer, so each
// block has the bits of linear(x_i, w_i, b_i). The backward writes each
// block's shares into the matching block of the gradients: dx_i (+)= g_i w_i^T,
// dw_i (+)= x_i^T g_i, db = the column sums of g (masked by y > 0 with relu).
template <bool Relu, class T>
Var<T> grouped(const char* op, Var<T> x, Var<T> w, Var<T> b, Eigen::Index groups) {
  expect_inputs(op, x, w);
  expect_inputs(op, x, b);
  if (groups < 1) throw std::invalid_argument(std::string(op) + ": groups = " + std::to_string(groups) + " must be >= 1");
  if (x.cols() % groups != 0 || w.cols() % groups != 0)
    shape_error(op, x, w, "the columns of x and of w must split into `groups` equal blocks");
  if (x.cols() / groups != w.rows()) shape_error(op, x, w, "each input block's columns must equal the weight's rows");
  if (b.rows() != 1 || b.cols() != w.cols()) shape_error(op, w, b, "bias must be (1 x weight columns)");
  return record(
      op, {x, w, b},
      [groups](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        const Mat<T>& wv = fw.in(1);
        const Eigen::Index n = xv.rows(), k = wv.rows(), m = wv.cols() / groups;
        Mat<T>& y = fw.value();
        y = fw.in(2).row(0).replicate(n, 1);
        for (Eigen::Index i = 0; i < groups; ++i)
          gemm::product_into(gemm::Op::nn, xv.middleCols(i * k, k), wv.middleCols(i * m, m), y.data() + i * m * n,
                             gemm::Write::onto);
        if constexpr (Relu) y = y.cwiseMax(T(0));
      },
      [groups](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        const Mat<T>& wv = bw.in(1);
        const Eigen::Index n = xv.rows(), k = wv.rows(), m = wv.cols() / groups;
        auto shares = [&](const auto& g) {
          bw.add_with(0, [&](Mat<T>& dst, bool add) {
            if (!add) dst.resize(n, groups * k);
            for (Eigen::Index i = 0; i < groups; ++i)
              gemm::product_into(gemm::Op::nt, g.middleCols(i * m, m), wv.middleCols(i * m, m), dst.data() + i * k * n,
                                 share(add));
          });
          bw.add_with(1, [&](Mat<T>& dst, bool add) {
            if (!add) dst.resize(k, groups * m);
            for (Eigen::Index i = 0; i < groups; ++i)
              gemm::product_into(gemm::Op::tn, xv.middleCols(i * k, k), g.middleCols(i * m, m), dst.data() + i * m * k,
                                 share(add));
          });
          bw.add(2, g.colwise().sum());
        };
        if constexpr (Relu) {
          const Mat<T>& g = bw.grad();
          auto masked = bw.scratch(g.rows(), g.cols());
          const T* y = bw.value().data();
          const T* gp = g.data();
          T* gm = masked.data();
          for (Eigen::Index i = 0; i < g.size(); ++i) gm[i] = y[i] > T(0) ? gp[i] : T(0);
          shares(masked);
        } else {
          shares(bw.grad());
        }
      });
}
}  // namespace

template <class T>
Var<T> grouped_linear(Var<T> x, Var<T> w, Var<T> b, Eigen::Index groups) {
  return grouped<false>("grouped_linear", x, w, b, groups);
}

template <class T>
Var<T> grouped_linear_relu(Var<T> x, Var<T> w, Var<T> b, Eigen::Index groups) {
  return grouped<true>("grouped_linear_relu", x, w, b, groups);
}

template <class T>
Var<T> add_rowwise(Var<T> x, Var<T> row) {
  expect_inputs("add_rowwise", x, row);
  if (row.rows() != 1 || row.cols() != x.cols())
    shape_error("add_rowwise", x, row, "the row must be (1 x columns of the matrix)");
  return record(
      "add_rowwise", {x, row},
      [](auto& fw) {
        fw.value() = fw.in(0);
        fw.value().rowwise() += fw.in(1).row(0);
      },
      [](auto& bw) {
        bw.add(0, bw.grad());
        bw.add(1, bw.grad().colwise().sum());
      });
}

// ---------------------------------------------------------------- elementwise binaries

namespace {
// The shape of a broadcast elementwise result: the larger extent of each.
template <class T>
void resize_broadcast(Mat<T>& out, const Mat<T>& a, const Mat<T>& b) {
  out.resize(std::max(a.rows(), b.rows()), std::max(a.cols(), b.cols()));
}

// Operand v as an array of the output's shape: repeated along a dimension in
// which it has extent 1 and the output does not.
template <class T>
auto broadcast(const Mat<T>& v, const Mat<T>& out) {
  return v.replicate(v.rows() == 1 && out.rows() != 1 ? out.rows() : 1,
                     v.cols() == 1 && out.cols() != 1 ? out.cols() : 1)
      .array();
}

// Adds the elementwise share of input k. A broadcast operand's share is
// summed over the dimension it was repeated along: all of it for a 1x1
// operand (the output being larger), along each row for a column.
template <class T, std::size_t N, class Share>
void add_share(OpBackward<T, N>& bw, std::size_t k, const Share& share) {
  if (!bw.needs(k)) return;
  const Mat<T>& v = bw.in(k);
  const Mat<T>& out = bw.value();
  if (v.size() == 1 && out.size() != 1)
    bw.add(k, Mat<T>::Constant(1, 1, share.sum()));
  else if (v.cols() == 1 && out.cols() != 1)
    bw.add(k, share.matrix().rowwise().sum());
  else
    bw.add(k, share.matrix());
}

// The six binaries, written once: check the shapes, then record value =
// f(a, b) with the shares da(g, a, b, y) and db(g, a, b, y), each an array
// expression at the output's shape that add_share sums to its operand's
// shape. Operands of the output's shape are read as they are, a broadcast
// one (1x1, or an n x 1 column where `allow_column`) is repeated to it.
template <class T, class F, class ShareA, class ShareB>
Var<T> elementwise(const char* op, Var<T> a, Var<T> b, bool allow_column, F f, ShareA, ShareB) {
  expect_inputs(op, a, b);
  check_elementwise(op, a, b, allow_column);
  return record(
      op, {a, b},
      [&](auto& fw) {
        const Mat<T>& av = fw.in(0);
        const Mat<T>& bv = fw.in(1);
        if (av.rows() == bv.rows() && av.cols() == bv.cols()) {
          fw.value().noalias() = f(av.array(), bv.array()).matrix();
        } else {
          resize_broadcast(fw.value(), av, bv);
          fw.value() = f(broadcast(av, fw.value()), broadcast(bv, fw.value())).matrix();
        }
      },
      [](auto& bw) {
        const auto g = bw.grad().array();
        const auto av = broadcast(bw.in(0), bw.value());
        const auto bv = broadcast(bw.in(1), bw.value());
        const auto y = bw.value().array();
        add_share(bw, 0, ShareA{}(g, av, bv, y));
        add_share(bw, 1, ShareB{}(g, av, bv, y));
      });
}

// Shared by minimum and maximum: a's share is 1 where a is the chosen one and
// 1/2 at ties, the midpoint of the one-sided derivatives, which is also what
// a central difference measures there.
template <bool kMin, class A, class B>
auto chosen_share(const A& a, const B& b) {
  using T = typename A::Scalar;
  return (kMin ? (a < b) : (a > b)).template cast<T>() + T(0.5) * (a == b).template cast<T>();
}
}  // namespace

template <class T>
Var<T> add(Var<T> a, Var<T> b) {
  return elementwise(
      "add", a, b, true, [](const auto& x, const auto& y) { return x + y; },
      [](const auto& g, const auto&, const auto&, const auto&) { return g; },
      [](const auto& g, const auto&, const auto&, const auto&) { return g; });
}

template <class T>
Var<T> sub(Var<T> a, Var<T> b) {
  return elementwise(
      "sub", a, b, true, [](const auto& x, const auto& y) { return x - y; },
      [](const auto& g, const auto&, const auto&, const auto&) { return g; },
      [](const auto& g, const auto&, const auto&, const auto&) { return -g; });
}

template <class T>
Var<T> mul(Var<T> a, Var<T> b) {
  return elementwise(
      "mul", a, b, true, [](const auto& x, const auto& y) { return x * y; },
      [](const auto& g, const auto&, const auto& bv, const auto&) { return g * bv; },
      [](const auto& g, const auto& av, const auto&, const auto&) { return g * av; });
}

// d(a/b)/da = 1/b and d(a/b)/db = -a/b^2 = -out/b.
template <class T>
Var<T> div(Var<T> a, Var<T> b) {
  return elementwise(
      "div", a, b, true, [](const auto& x, const auto& y) { return x / y; },
      [](const auto& g, const auto&, const auto& bv, const auto&) { return g / bv; },
      [](const auto& g, const auto&, const auto& bv, const auto& y) { return -g * y / bv; });
}

template <class T>
Var<T> minimum(Var<T> a, Var<T> b) {
  return elementwise(
      "minimum", a, b, false, [](const auto& x, const auto& y) { return x.min(y); },
      [](const auto& g, const auto& av, const auto& bv, const auto&) { return g * chosen_share<true>(av, bv); },
      [](const auto& g, const auto& av, const auto& bv, const auto&) {
        return g * (T(1) - chosen_share<true>(av, bv));
      });
}

template <class T>
Var<T> maximum(Var<T> a, Var<T> b) {
  return elementwise(
      "maximum", a, b, false, [](const auto& x, const auto& y) { return x.max(y); },
      [](const auto& g, const auto& av, const auto& bv, const auto&) { return g * chosen_share<false>(av, bv); },
      [](const auto& g, const auto& av, const auto& bv, const auto&) {
        return g * (T(1) - chosen_share<false>(av, bv));
      });
}

// ---------------------------------------------------------------- scalar and unary

template <class T>
Var<T> scale(Var<T> x, T s) {
  return record(
      "scale", {x}, [s](auto& fw) { fw.value().noalias() = s * fw.in(0); },
      [s](auto& bw) { bw.add(0, s * bw.grad()); });
}

template <class T>
Var<T> shift(Var<T> x, T s) {
  return record(
      "shift", {x}, [s](auto& fw) { fw.value() = (fw.in(0).array() + s).matrix(); },
      [](auto& bw) { bw.add(0, bw.grad()); });
}

template <class T>
Var<T> neg(Var<T> x) {
  return scale(x, T(-1));
}

// The unary elementwise ops give their derivative beside the forward, as a
// function of the input x and the output y.
template <class T>
Var<T> relu(Var<T> x) {
  return record(
      "relu", {x}, [](auto& fw) { fw.value().noalias() = fw.in(0).cwiseMax(T(0)); },
      [](auto& bw) {
        // The mask is y > 0 (exactly where x > 0), written as a loop: the hidden
        // layers' ReLU backward is the largest elementwise pass of an update.
        const T* y = bw.value().data();
        const T* g = bw.grad().data();
        bw.add_each(0, [y, g](Eigen::Index i) { return y[i] > T(0) ? g[i] : T(0); });
      });
}
template <class T>
Var<T> tanh(Var<T> x) {
  return unary("tanh", x, [](const auto& v) { return v.tanh(); },
               [](const auto&, const auto& y) { return 1 - y.square(); });
}
template <class T>
Var<T> sigmoid(Var<T> x) {
  // 1/(1+e^-x) overflows gracefully to 0 for very negative x; no NaN.
  return unary("sigmoid", x, [](const auto& v) { return (1 + (-v).exp()).inverse(); },
               [](const auto&, const auto& y) { return y * (1 - y); });
}
template <class T>
Var<T> exp(Var<T> x) {
  return unary("exp", x, [](const auto& v) { return v.exp(); }, [](const auto&, const auto& y) { return y; });
}
template <class T>
Var<T> log(Var<T> x) {
  return unary("log", x, [](const auto& v) { return v.log(); },
               [](const auto& xv, const auto&) { return xv.inverse(); });
}
template <class T>
Var<T> softplus(Var<T> x) {
  // max(x, 0) + log1p(exp(-|x|)): never overflows. Its derivative is sigmoid(x).
  return unary("softplus", x, [](const auto& v) { return v.max(T(0)) + (-v.abs()).exp().log1p(); },
               [](const auto& xv, const auto&) { return (1 + (-xv).exp()).inverse(); });
}
template <class T>
Var<T> square(Var<T> x) {
  return unary("square", x, [](const auto& v) { return v.square(); },
               [](const auto& xv, const auto&) { return 2 * xv; });
}
template <class T>
Var<T> sqrt(Var<T> x) {
  return unary("sqrt", x, [](const auto& v) { return v.sqrt(); },
               [](const auto&, const auto& y) { return (2 * y).inverse(); });
}

template <class T>
Var<T> clamp(Var<T> x, T lo, T hi) {
  expect_inputs("clamp", x);
  if (!(lo <= hi))
    throw std::invalid_argument("clamp: lo = " + std::to_string(lo) + " must not exceed hi = " + std::to_string(hi));
  return record(
      "clamp", {x}, [lo, hi](auto& fw) { fw.value() = fw.in(0).cwiseMax(lo).cwiseMin(hi); },
      [lo, hi](auto& bw) {
        const auto xv = bw.in(0).array();
        bw.add(0, (bw.grad().array() * ((xv >= lo) && (xv <= hi)).template cast<T>()).matrix());
      });
}

template <class T>
Var<T> abs(Var<T> x) {
  // sign(0) = 0: at the kink the midpoint of the slopes -1 and 1.
  return unary("abs", x, [](const auto& v) { return v.abs(); },
               [](const auto& xv, const auto&) { return xv.sign(); });
}

template <class T>
Var<T> pow(Var<T> x, T p) {
  // std::pow per element (libm's, nearly correctly rounded) rather than
  // Eigen's vectorised pow: the results are those of the scalar formula.
  return record(
      "pow", {x}, [p](auto& fw) { fw.value() = fw.in(0).unaryExpr([p](T v) { return std::pow(v, p); }); },
      [p](auto& bw) {
        // x^0 = 1 everywhere, x = 0 included, where p x^(p-1) would be 0 * inf.
        if (p == T(0)) return;
        const auto slope = bw.in(0).unaryExpr([p](T v) { return p * std::pow(v, p - T(1)); });
        bw.add(0, bw.grad().cwiseProduct(slope));
      });
}

// ---------------------------------------------------------------- reductions

template <class T>
Var<T> sum(Var<T> x) {
  return record(
      "sum", {x},
      [](auto& fw) {
        fw.value().resize(1, 1);
        fw.value()(0, 0) = fw.in(0).sum();
      },
      [](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        bw.add(0, Mat<T>::Constant(xv.rows(), xv.cols(), bw.grad()(0, 0)));
      });
}

template <class T>
Var<T> mean(Var<T> x) {
  return record(
      "mean", {x},
      [](auto& fw) {
        fw.value().resize(1, 1);
        fw.value()(0, 0) = fw.in(0).mean();
      },
      [](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        bw.add(0, Mat<T>::Constant(xv.rows(), xv.cols(), bw.grad()(0, 0) / T(xv.size())));
      });
}

template <class T>
Var<T> row_sum(Var<T> x) {
  return record(
      "row_sum", {x}, [](auto& fw) { fw.value().noalias() = fw.in(0).rowwise().sum(); },
      [](auto& bw) { bw.add(0, bw.grad().replicate(1, bw.in(0).cols())); });
}

template <class T>
Var<T> row_mean(Var<T> x) {
  return scale(row_sum(x), T(1) / T(x.cols()));
}

template <class T>
Var<T> col_sum(Var<T> x) {
  return record(
      "col_sum", {x}, [](auto& fw) { fw.value().noalias() = fw.in(0).colwise().sum(); },
      [](auto& bw) { bw.add(0, bw.grad().replicate(bw.in(0).rows(), 1)); });
}

template <class T>
Var<T> col_mean(Var<T> x) {
  return scale(col_sum(x), T(1) / T(x.rows()));
}

namespace {
template <class T>
void expect_nonempty(const char* op, const Var<T>& x) {
  expect_inputs(op, x);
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
  expect_nonempty("logsumexp", x);
  return record(
      "logsumexp", {x},
      [](auto& fw) {
        fw.value().resize(1, 1);
        fw.value()(0, 0) = stable_logsumexp(fw.in(0));
      },
      [](auto& bw) {
        // d/dx_j = exp(x_j - lse): the softmax, at most 1, so it cannot overflow.
        bw.add(0, exp_minus(bw.in(0), bw.value()(0, 0)) * bw.grad()(0, 0));
      });
}

template <class T>
Var<T> row_logsumexp(Var<T> x) {
  expect_nonempty("row_logsumexp", x);
  return record(
      "row_logsumexp", {x},
      [](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        fw.value().resize(xv.rows(), 1);
        for (Eigen::Index i = 0; i < xv.rows(); ++i) fw.value()(i, 0) = stable_logsumexp(xv.row(i));
      },
      [](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        const auto softmax =
            xv.binaryExpr(bw.value().replicate(1, xv.cols()), [](T v, T lse) { return std::exp(v - lse); });
        bw.add(0, (softmax.array().colwise() * bw.grad().col(0).array()).matrix());
      });
}

template <class T>
Var<T> row_max(Var<T> x) {
  expect_nonempty("row_max", x);
  return record(
      "row_max", {x}, [](auto& fw) { fw.value().noalias() = fw.in(0).rowwise().maxCoeff(); },
      [](auto& bw) {
        // k tied maxima get 1/k each: the shares sum to the row's derivative
        // along a move of all of them together, and for k = 2 each equals the
        // midpoint of the one-sided derivatives 0 and 1, as for maximum().
        const Mat<T>& xv = bw.in(0);
        const auto is_max = (xv.array() == bw.value().replicate(1, xv.cols()).array()).template cast<T>();
        Mat<T>& per_tie = bw.saved();
        per_tie.noalias() = is_max.matrix().rowwise().sum();
        per_tie.array() = bw.grad().array() / per_tie.array();
        bw.add(0, (is_max * per_tie.replicate(1, xv.cols()).array()).matrix());
      });
}

// ---------------------------------------------------------------- structure

template <class T>
Var<T> concat_cols(Var<T> a, Var<T> b) {
  expect_inputs("concat_cols", a, b);
  if (a.rows() != b.rows()) shape_error("concat_cols", a, b, "need the same number of rows");
  return record(
      "concat_cols", {a, b},
      [](auto& fw) {
        const Mat<T>& av = fw.in(0);
        const Mat<T>& bv = fw.in(1);
        fw.value().resize(av.rows(), av.cols() + bv.cols());
        fw.value().leftCols(av.cols()) = av;
        fw.value().rightCols(bv.cols()) = bv;
      },
      [](auto& bw) {
        bw.add(0, bw.grad().leftCols(bw.in(0).cols()));
        bw.add(1, bw.grad().rightCols(bw.in(1).cols()));
      });
}

template <class T>
Var<T> slice_cols(Var<T> x, Eigen::Index start, Eigen::Index count) {
  expect_inputs("slice_cols", x);
  if (start < 0 || count < 0 || start + count > x.cols())
    throw std::invalid_argument("slice_cols: columns [" + std::to_string(start) + ", " +
                                std::to_string(start + count) + ") outside " + shape(x));
  return record(
      "slice_cols", {x}, [start, count](auto& fw) { fw.value() = fw.in(0).middleCols(start, count); },
      [start, count](auto& bw) { bw.buffer(0).middleCols(start, count) += bw.grad(); });
}

template <class T>
Var<T> concat_rows(Var<T> a, Var<T> b) {
  expect_inputs("concat_rows", a, b);
  if (a.cols() != b.cols()) shape_error("concat_rows", a, b, "need the same number of columns");
  return record(
      "concat_rows", {a, b},
      [](auto& fw) {
        const Mat<T>& av = fw.in(0);
        const Mat<T>& bv = fw.in(1);
        fw.value().resize(av.rows() + bv.rows(), av.cols());
        fw.value().topRows(av.rows()) = av;
        fw.value().bottomRows(bv.rows()) = bv;
      },
      [](auto& bw) {
        bw.add(0, bw.grad().topRows(bw.in(0).rows()));
        bw.add(1, bw.grad().bottomRows(bw.in(1).rows()));
      });
}

template <class T>
Var<T> slice_rows(Var<T> x, Eigen::Index start, Eigen::Index count) {
  expect_inputs("slice_rows", x);
  if (start < 0 || count < 0 || start + count > x.rows())
    throw std::invalid_argument("slice_rows: rows [" + std::to_string(start) + ", " + std::to_string(start + count) +
                                ") outside " + shape(x));
  return record(
      "slice_rows", {x}, [start, count](auto& fw) { fw.value() = fw.in(0).middleRows(start, count); },
      [start, count](auto& bw) { bw.buffer(0).middleRows(start, count) += bw.grad(); });
}

template <class T>
Var<T> gather_rows(Var<T> x, std::span<const int> index) {
  expect_inputs("gather_rows", x);
  if (static_cast<Eigen::Index>(index.size()) != x.rows())
    throw std::invalid_argument("gather_rows: " + std::to_string(index.size()) + " indices for " + shape(x));
  for (std::size_t i = 0; i < index.size(); ++i)
    if (index[i] < 0 || index[i] >= x.cols())
      throw std::invalid_argument("gather_rows: index[" + std::to_string(i) + "] = " + std::to_string(index[i]) +
                                  " outside [0, " + std::to_string(x.cols()) + ")");
  return record(
      "gather_rows", {x},
      [index](auto& fw) {
        fw.index().assign(index.begin(), index.end());
        const Mat<T>& xv = fw.in(0);
        fw.value().resize(xv.rows(), 1);
        for (Eigen::Index i = 0; i < xv.rows(); ++i) fw.value()(i, 0) = xv(i, index[static_cast<std::size_t>(i)]);
      },
      [](auto& bw) {
        Mat<T>& gx = bw.buffer(0);
        const Mat<T>& g = bw.grad();
        const std::vector<int>& idx = bw.index();
        for (Eigen::Index i = 0; i < g.rows(); ++i) gx(i, idx[static_cast<std::size_t>(i)]) += g(i, 0);
      });
}

template <class T>
Var<T> detach(Var<T> x) {
  return record_constant("detach", {x}, [](auto& fw) { fw.value() = fw.in(0); });
}

// ---------------------------------------------------------------- probability and losses

template <class T>
Var<T> log_softmax(Var<T> x) {
  return record(
      "log_softmax", {x},
      [](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        Mat<T>& y = fw.value();
        y.resize(xv.rows(), xv.cols());
        for (Eigen::Index i = 0; i < xv.rows(); ++i) {
          const T m = xv.row(i).maxCoeff();
          const T lse = m + std::log((xv.row(i).array() - m).exp().sum());
          y.row(i) = (xv.row(i).array() - lse).matrix();
        }
      },
      [](auto& bw) {
        // d/dx_j = g_j - softmax_j * sum_k g_k
        const Mat<T>& g = bw.grad();
        Mat<T>& g_sum = bw.saved();
        g_sum.noalias() = g.rowwise().sum();
        bw.add(0, (g.array() - bw.value().array().exp().colwise() * g_sum.col(0).array()).matrix());
      });
}

template <class T>
Var<T> mse_loss(Var<T> pred, Var<T> target) {
  expect_inputs("mse_loss", pred, target);
  if (!same_shape(pred, target)) shape_error("mse_loss", pred, target, "need equal shapes");
  return record(
      "mse_loss", {pred, target},
      [](auto& fw) {
        fw.value().resize(1, 1);
        fw.value()(0, 0) = (fw.in(0) - fw.in(1)).squaredNorm() / T(fw.in(0).size());
      },
      [](auto& bw) {
        const T c = T(2) * bw.grad()(0, 0) / T(bw.in(0).size());
        bw.add(0, c * (bw.in(0) - bw.in(1)));
        bw.add(1, c * (bw.in(1) - bw.in(0)));
      });
}

template <class T>
Var<T> huber_loss(Var<T> pred, Var<T> target, T delta) {
  expect_inputs("huber_loss", pred, target);
  if (!same_shape(pred, target)) shape_error("huber_loss", pred, target, "need equal shapes");
  if (!(delta > 0)) throw std::invalid_argument("huber_loss: delta = " + std::to_string(delta) + " must be > 0");
  return record(
      "huber_loss", {pred, target},
      [delta](auto& fw) {
        const auto r = (fw.in(0) - fw.in(1)).array();
        const auto a = r.abs();
        fw.value().resize(1, 1);
        fw.value()(0, 0) = (a <= delta).select(T(0.5) * r.square(), delta * (a - T(0.5) * delta)).sum() /
                           T(fw.in(0).size());
      },
      [d = delta](auto& bw) {
        const T c = bw.grad()(0, 0) / T(bw.in(0).size());
        const auto dr = (bw.in(0) - bw.in(1)).array().max(-d).min(d) * c;  // d huber / d r
        bw.add(0, dr.matrix());
        bw.add(1, (-dr).matrix());
      });
}

template <class T>
Var<T> gaussian_log_prob(Var<T> x, Var<T> mean, Var<T> log_std) {
  expect_inputs("gaussian_log_prob", x, mean);
  expect_inputs("gaussian_log_prob", x, log_std);
  if (!same_shape(x, mean)) shape_error("gaussian_log_prob", x, mean, "x and mean need equal shapes");
  const bool broadcast_std = log_std.rows() == 1 && x.rows() != 1;
  if (log_std.cols() != x.cols() || (!broadcast_std && log_std.rows() != x.rows()))
    shape_error("gaussian_log_prob", x, log_std, "log_std must match x or be one row");
  return record(
      "gaussian_log_prob", {x, mean, log_std},
      [broadcast_std](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        const Mat<T>& mv = fw.in(1);
        const Mat<T>& lv = fw.in(2);
        // saved = z = (x - mean) / sigma, kept for backward.
        Mat<T>& z = fw.saved();
        z.resize(xv.rows(), xv.cols());
        for (Eigen::Index j = 0; j < xv.cols(); ++j)
          for (Eigen::Index i = 0; i < xv.rows(); ++i)
            z(i, j) = (xv(i, j) - mv(i, j)) * std::exp(-lv(broadcast_std ? 0 : i, j));
        const T half_log_2pi = T(0.5) * std::log(T(2) * std::numbers::pi_v<T>);
        Mat<T>& y = fw.value();
        y.resize(xv.rows(), 1);
        for (Eigen::Index i = 0; i < xv.rows(); ++i) {
          T s = 0;
          for (Eigen::Index j = 0; j < xv.cols(); ++j)
            s += T(-0.5) * z(i, j) * z(i, j) - lv(broadcast_std ? 0 : i, j) - half_log_2pi;
          y(i, 0) = s;
        }
      },
      [](auto& bw) {
        const Mat<T>& z = bw.saved();
        const Mat<T>& g = bw.grad();
        const Mat<T>& lv = bw.in(2);
        const bool bc = lv.rows() == 1 && z.rows() != 1;
        Mat<T>* dx = bw.needs(0) ? &bw.buffer(0) : nullptr;
        Mat<T>* dm = bw.needs(1) ? &bw.buffer(1) : nullptr;
        Mat<T>* dl = bw.needs(2) ? &bw.buffer(2) : nullptr;
        for (Eigen::Index j = 0; j < z.cols(); ++j)
          for (Eigen::Index i = 0; i < z.rows(); ++i) {
            const Eigen::Index li = bc ? 0 : i;
            const T dmean = g(i, 0) * z(i, j) * std::exp(-lv(li, j));  // d/dmean = z / sigma
            if (dx) (*dx)(i, j) -= dmean;
            if (dm) (*dm)(i, j) += dmean;
            if (dl) (*dl)(li, j) += g(i, 0) * (z(i, j) * z(i, j) - T(1));
          }
      });
}

template <class T>
Var<T> tanh_log_det_jacobian(Var<T> u) {
  return record(
      "tanh_log_det_jacobian", {u},
      [](auto& fw) {
        const auto uv = fw.in(0).array();
        const T log2 = std::numbers::ln2_v<T>;
        // softplus(-2u) = max(-2u, 0) + log1p(exp(-|2u|))
        fw.value().noalias() =
            (T(2) * (log2 - uv - ((T(-2) * uv).max(T(0)) + (T(-2) * uv.abs()).exp().log1p()))).matrix().rowwise().sum();
      },
      [](auto& bw) {
        // d/du 2(log 2 - u - softplus(-2u)) = -2 tanh(u)
        const auto uv = bw.in(0).array();
        bw.add(0, ((uv.tanh().colwise() * bw.grad().col(0).array()) * T(-2)).matrix());
      });
}
// ---------------------------------------------------------------- normalisation and dropout

namespace {
template <class T>
void check_gain_bias(const char* op, const Var<T>& x, const Var<T>& gain, const Var<T>& bias) {
  expect_inputs(op, x, gain);
  expect_inputs(op, x, bias);
  if (gain.rows() != 1 || gain.cols() != x.cols()) shape_error(op, x, gain, "gain must be (1 x columns of x)");
  if (bias.rows() != 1 || bias.cols() != x.cols()) shape_error(op, x, bias, "bias must be (1 x columns of x)");
}

template <class T>
void check_eps(const char* op, T eps) {
  if (!(eps > T(0)) || !std::isfinite(eps))
    throw std::invalid_argument(std::string(op) + ": eps = " + std::to_string(eps) + " must be finite and > 0");
}
}  // namespace

// Backward, with xhat = (x - mean) r the normalised input, r = 1/sqrt(var + eps)
// and gy = g * gain the gradient reaching xhat: dbias = sum g, dgain = sum g xhat
// over the rows, and per row dx = r (gy - mean(gy) - xhat mean(gy xhat)), the
// means over the row's m columns (the mean and the variance depend on every
// element of the row).
template <class T>
Var<T> layer_norm(Var<T> x, Var<T> gain, Var<T> bias, T eps) {
  check_gain_bias("layer_norm", x, gain, bias);
  check_eps("layer_norm", eps);
  if (x.cols() == 0) throw std::invalid_argument("layer_norm: input " + shape(x) + " has no columns");
  return record(
      "layer_norm", {x, gain, bias},
      [eps](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        const Mat<T>& gv = fw.in(1);
        const Mat<T>& bv = fw.in(2);
        const Eigen::Index m = xv.cols();
        // saved = [mean, r], one row per row of x.
        Mat<T>& s = fw.saved();
        s.resize(xv.rows(), 2);
        s.col(0).noalias() = xv.rowwise().sum() / T(m);
        Mat<T>& y = fw.value();
        y.noalias() = xv.colwise() - s.col(0);
        s.col(1).array() = (y.array().square().rowwise().sum() / T(m) + eps).rsqrt();
        for (Eigen::Index j = 0; j < m; ++j)
          y.col(j).array() = y.col(j).array() * s.col(1).array() * gv(0, j) + bv(0, j);
      },
      [](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        const Mat<T>& gv = bw.in(1);
        const Mat<T>& g = bw.grad();
        const Eigen::Index n = xv.rows(), m = xv.cols();
        const auto mean = bw.saved().col(0).array();
        const auto r = bw.saved().col(1).array();
        // work = [xhat (then dx), mean(gy), mean(gy xhat)]
        auto work = bw.scratch(n, m + 2);
        auto xhat = work.leftCols(m);
        for (Eigen::Index j = 0; j < m; ++j) xhat.col(j).array() = (xv.col(j).array() - mean) * r;
        bw.add(2, g.colwise().sum());
        bw.add(1, g.cwiseProduct(xhat).colwise().sum());
        if (!bw.needs(0)) return;
        auto gy_mean = work.col(m).array();
        auto gy_xhat_mean = work.col(m + 1).array();
        gy_mean.setZero();
        gy_xhat_mean.setZero();
        for (Eigen::Index j = 0; j < m; ++j) {
          gy_mean += g.col(j).array() * gv(0, j);
          gy_xhat_mean += g.col(j).array() * gv(0, j) * xhat.col(j).array();
        }
        gy_mean /= T(m);
        gy_xhat_mean /= T(m);
        for (Eigen::Index j = 0; j < m; ++j)
          xhat.col(j).array() = r * (g.col(j).array() * gv(0, j) - gy_mean - xhat.col(j).array() * gy_xhat_mean);
        bw.add(0, xhat);
      });
}

// The forward is y = x alpha + beta per column, alpha = r gain, beta = bias -
// mean alpha (as PyTorch's CPU kernel), r = 1/sqrt(var + eps). Backward per
// column, with xhat = (x - mean) r and the sums over the n rows dbias = sum g,
// dgain = sum g xhat: dx = r gain (g - dbias/n - xhat dgain/n).
template <class T>
Var<T> batch_norm_train(Var<T> x, Var<T> gain, Var<T> bias, T eps, std::type_identity_t<Mat<T>>* batch_mean,
                        std::type_identity_t<Mat<T>>* batch_var) {
  check_gain_bias("batch_norm_train", x, gain, bias);
  check_eps("batch_norm_train", eps);
  if (x.rows() < 2)
    throw std::invalid_argument("batch_norm_train: input " + shape(x) +
                                " has fewer than 2 rows; batch statistics need a batch of at least 2");
  return record(
      "batch_norm_train", {x, gain, bias},
      [eps, batch_mean, batch_var](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        const Mat<T>& gv = fw.in(1);
        const Mat<T>& bv = fw.in(2);
        const Eigen::Index n = xv.rows(), m = xv.cols();
        // saved rows: mean, biased variance, r; the backward's column sums dbias, dgain.
        Mat<T>& s = fw.saved();
        s.resize(5, m);
        Mat<T>& y = fw.value();
        y.resize(n, m);
        for (Eigen::Index j = 0; j < m; ++j) {
          const T mu = xv.col(j).sum() / T(n);
          const T var = (xv.col(j).array() - mu).square().sum() / T(n);
          const T r = T(1) / std::sqrt(var + eps);
          const T alpha = r * gv(0, j);
          const T beta = bv(0, j) - mu * alpha;
          s(0, j) = mu;
          s(1, j) = var;
          s(2, j) = r;
          y.col(j).array() = xv.col(j).array() * alpha + beta;
        }
        if (batch_mean) *batch_mean = s.row(0);
        if (batch_var) *batch_var = s.row(1);
      },
      [](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        const Mat<T>& gv = bw.in(1);
        const Mat<T>& g = bw.grad();
        Mat<T>& s = bw.saved();
        const Eigen::Index n = xv.rows(), m = xv.cols();
        for (Eigen::Index j = 0; j < m; ++j) {
          s(3, j) = g.col(j).sum();
          s(4, j) = (g.col(j).array() * (xv.col(j).array() - s(0, j))).sum() * s(2, j);
        }
        bw.add(2, s.row(3));
        bw.add(1, s.row(4));
        if (!bw.needs(0)) return;
        auto dx = bw.scratch(n, m);
        for (Eigen::Index j = 0; j < m; ++j) {
          const T r = s(2, j);
          dx.col(j).array() = r * gv(0, j) *
                              (g.col(j).array() - s(3, j) / T(n) - (xv.col(j).array() - s(0, j)) * r * (s(4, j) / T(n)));
        }
        bw.add(0, dx);
      });
}

// y = (x - mean) r gain + bias with r = 1/sqrt(var + eps), computed as x alpha
// + beta per column (alpha = r gain, beta = bias - mean alpha). Shares, summed
// over the rows: dx = g alpha, dgain = sum g (x - mean) r, dbias = sum g,
// dmean = -alpha sum g, dvar = -gain r^3 / 2 sum g (x - mean).
template <class T>
Var<T> batch_norm_eval(Var<T> x, Var<T> gain, Var<T> bias, Var<T> mean, Var<T> var, T eps) {
  check_gain_bias("batch_norm_eval", x, gain, bias);
  expect_inputs("batch_norm_eval", x, mean);
  expect_inputs("batch_norm_eval", x, var);
  if (mean.rows() != 1 || mean.cols() != x.cols())
    shape_error("batch_norm_eval", x, mean, "mean must be (1 x columns of x)");
  if (var.rows() != 1 || var.cols() != x.cols())
    shape_error("batch_norm_eval", x, var, "var must be (1 x columns of x)");
  check_eps("batch_norm_eval", eps);
  return record(
      "batch_norm_eval", {x, gain, bias, mean, var},
      [eps](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        const Mat<T>& gv = fw.in(1);
        const Mat<T>& bv = fw.in(2);
        const Mat<T>& mv = fw.in(3);
        const Mat<T>& vv = fw.in(4);
        // saved = r per column
        Mat<T>& r = fw.saved();
        r.resize(1, xv.cols());
        Mat<T>& y = fw.value();
        y.resize(xv.rows(), xv.cols());
        for (Eigen::Index j = 0; j < xv.cols(); ++j) {
          r(0, j) = T(1) / std::sqrt(vv(0, j) + eps);
          const T alpha = r(0, j) * gv(0, j);
          y.col(j).array() = xv.col(j).array() * alpha + (bv(0, j) - mv(0, j) * alpha);
        }
      },
      [](auto& bw) {
        const Mat<T>& xv = bw.in(0);
        const Mat<T>& gv = bw.in(1);
        const Mat<T>& mv = bw.in(3);
        const Mat<T>& g = bw.grad();
        const Mat<T>& r = bw.saved();
        const Eigen::Index m = xv.cols();
        // rows of the work: sum g, sum g (x - mean)
        auto sums = bw.scratch(2, m);
        for (Eigen::Index j = 0; j < m; ++j) {
          sums(0, j) = g.col(j).sum();
          sums(1, j) = (g.col(j).array() * (xv.col(j).array() - mv(0, j))).sum();
        }
        bw.add(1, sums.row(1).cwiseProduct(r));
        bw.add(2, sums.row(0));
        bw.add(3, -sums.row(0).cwiseProduct(r).cwiseProduct(gv));
        bw.add(4, (T(-0.5) * sums.row(1).array() * gv.array() * r.array().cube()).matrix());
        bw.add(0, g * r.cwiseProduct(gv).asDiagonal());
      });
}

template <class T>
Var<T> dropout(Var<T> x, T p, Rng& rng) {
  expect_inputs("dropout", x);
  if (!(p >= T(0) && p <= T(1)))
    throw std::invalid_argument("dropout: p = " + std::to_string(p) + " must be in [0, 1]");
  return record(
      "dropout", {x},
      [p, &rng](auto& fw) {
        const Mat<T>& xv = fw.in(0);
        // saved = the mask times the scale: 1/(1 - p) where kept, 0 where dropped
        // (p = 1 drops everything: no 1/0).
        const T keep_scale = p < T(1) ? T(1) / (T(1) - p) : T(0);
        Mat<T>& mask = fw.saved();
        mask.resize(xv.rows(), xv.cols());
        T* mp = mask.data();
        for (Eigen::Index i = 0; i < mask.size(); ++i) mp[i] = rng.uniform() >= double(p) ? keep_scale : T(0);
        fw.value().noalias() = xv.cwiseProduct(mask);
      },
      [](auto& bw) { bw.add(0, bw.grad().cwiseProduct(bw.saved())); });
}

// ---------------------------------------------------------------- instantiations

// Every op of AG_OPS (ops.hpp), for float and double.
#define AG_INSTANTIATE_OP(T, name, params) template Var<T> name params;
AG_OPS(AG_INSTANTIATE_OP, float)
AG_OPS(AG_INSTANTIATE_OP, double)
#undef AG_INSTANTIATE_OP

}  // namespace ag
