#pragma once
// Writing an op: its forward value and, beside it, one backward closure that
// adds each input's share of the output gradient (micrograd's _backward,
// flashlight's Variable(result, inputs, gradFunc)).
//
//   template <class T>
//   ag::Var<T> cube(ag::Var<T> x) {
//     return ag::record(
//         "cube", {x}, [](auto& fw) { fw.value() = fw.in(0).array().cube().matrix(); },
//         [](auto& bw) { bw.add(0, (3 * bw.in(0).array().square() * bw.grad().array()).matrix()); });
//   }
//
// fw is an OpForward, bw an OpBackward (below). Shape checks belong to the op,
// before record; docs/tape.md section 5 walks through it.
//
// `record` does once what every op needs: it checks that the inputs are live
// nodes of one tape, appends the output node, runs the forward, and keeps
// the backward only when some input needs a gradient (and never under a
// NoGradGuard). In the backward, `add` applies the accumulation rule: the
// first share of a pass is assigned, later ones are added, a parameter's is
// always added, and an input that needs no gradient is skipped. The backward
// is stored inline: it may capture scalars (an exponent, a clamp's bounds),
// nothing that owns memory.
#include <aerograd/autograd/tape.hpp>

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace ag {

// What a forward sees: the inputs' values and the output's buffers, which are
// reused by the next recording of the same graph (assign into them).
template <class T, std::size_t N>
class OpForward {
 public:
  OpForward(Tape<T>& t, const std::array<int, N>& in, int out) : t_(t), in_(in), out_(out) {}
  const Mat<T>& in(std::size_t k) const { return A::value(t_, in_[k]); }
  Mat<T>& value() { return A::node(t_, out_).value; }
  Mat<T>& saved() { return A::node(t_, out_).saved; }          // data for the backward
  std::vector<int>& index() { return A::node(t_, out_).index; }  // integer data for the backward

 private:
  using A = detail::TapeAccess<T>;
  Tape<T>& t_;
  const std::array<int, N>& in_;
  int out_;
};

// What a backward sees: the gradient arriving at the output, the values, and
// where each input's share goes.
template <class T, std::size_t N>
class OpBackward {
 public:
  OpBackward(Tape<T>& t, const std::array<int, N>& in, int out) : t_(t), in_(in), out_(out) {}
  const Mat<T>& grad() const { return A::grad(t_, out_); }
  const Mat<T>& value() const { return A::value(t_, out_); }
  const Mat<T>& in(std::size_t k) const { return A::value(t_, in_[k]); }
  Mat<T>& saved() { return A::node(t_, out_).saved; }
  const std::vector<int>& index() const { return A::node(t_, out_).index; }
  bool needs(std::size_t k) const { return A::requires_grad(t_, in_[k]); }

  // Adds g (an expression of input k's shape) to input k's gradient.
  template <class Expr>
  void add(std::size_t k, const Expr& g) {
    if (needs(k)) A::accumulate(t_, in_[k], g);
  }
  // Like add, for a share that write(Mat<T>& dst, bool add) computes into
  // input k's gradient buffer itself: assigns when add is false, else adds
  // (the matrix products, which the GEMM backend writes in place).
  template <class Write>
  void add_with(std::size_t k, Write write) {
    if (needs(k)) A::accumulate_with(t_, in_[k], write);
  }
  // Like add, element by element: f(i) is the share of element i (column-major).
  template <class F>
  void add_each(std::size_t k, F f) {
    if (needs(k)) A::accumulate_each(t_, in_[k], f);
  }
  // Input k's gradient buffer, zeroed on the pass's first contribution, for
  // shares that cover part of it (slices, gathers): add into it, never assign.
  Mat<T>& buffer(std::size_t k) { return A::grad_buffer(t_, in_[k]); }
  // A work matrix valid while this backward runs.
  typename Tape<T>::ScratchMap scratch(Eigen::Index rows, Eigen::Index cols) { return A::scratch(t_, rows, cols); }

 private:
  using A = detail::TapeAccess<T>;
  Tape<T>& t_;
  const std::array<int, N>& in_;
  int out_;
};

namespace detail {
template <class T, std::size_t N>
Tape<T>& tape_of(const char* op, const Var<T> (&in)[N], std::array<int, N>& ids) {
  static_assert(N > 0, "an op has at least one input");
  if (!in[0].tape) throw std::invalid_argument(std::string(op) + ": input is an empty Var");
  Tape<T>& t = *in[0].tape;
  for (std::size_t k = 0; k < N; ++k) {
    if (!in[k].tape) throw std::invalid_argument(std::string(op) + ": input is an empty Var");
    if (in[k].tape != &t) throw std::invalid_argument(std::string(op) + ": inputs are on different tapes");
    t.expect_live(in[k], op);
    ids[k] = in[k].id;
  }
  return t;
}
}  // namespace detail

// Records an op with inputs `in`: forward(OpForward&) writes the value,
// backward(OpBackward&) adds the inputs' shares.
template <class T, std::size_t N, class Forward, class Backward>
Var<T> record(const char* op, const Var<T> (&in)[N], Forward&& forward, Backward backward) {
  using A = detail::TapeAccess<T>;
  std::array<int, N> ids{};
  Tape<T>& t = detail::tape_of(op, in, ids);
  bool rg = false;
  for (int id : ids) rg = rg || A::requires_grad(t, id);
  const int o = A::push(t, rg);
  OpForward<T, N> f(t, ids, o);
  forward(f);
  if (A::requires_grad(t, o))
    A::node(t, o).backward.set([ids, o, backward](Tape<T>& tape) {
      OpBackward<T, N> b(tape, ids, o);
      backward(b);
    });
  return {&t, o};
}

// An op without a gradient (detach, a value computed under no gradient).
template <class T, std::size_t N, class Forward>
Var<T> record_constant(const char* op, const Var<T> (&in)[N], Forward&& forward) {
  std::array<int, N> ids{};
  Tape<T>& t = detail::tape_of(op, in, ids);
  const int o = detail::TapeAccess<T>::push(t, false);
  OpForward<T, N> f(t, ids, o);
  forward(f);
  return {&t, o};
}

}  // namespace ag
