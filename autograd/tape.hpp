#pragma once
// The tape: reverse-mode automatic differentiation over Eigen matrices.
//
// Every op appends one node to a flat record, in creation order. Creation
// order is a topological order, so backward is one loop from the root down to
// node 0 calling each node's backward closure: no graph search, no recursion,
// no reference-counted node chains.
//
// Shapes: rows are the batch. A Var is a (tape, index, generation) handle; it
// is valid until the tape is cleared. clear() starts a new generation, so a
// handle kept across it throws instead of reading whatever node now sits at
// its index.
//
// Accumulation contract
// - backward() ADDS into gradients; it never overwrites them.
// - Parameters live off the tape (value, grad, optimiser state). Their grad
//   accumulates across backward() calls until someone zeroes it: the optimiser
//   (zero_grad) or the user. Call backward twice, get twice the gradient.
// - Gradients of intermediate nodes belong to one backward() call: each call
//   starts them afresh, so calling backward() twice on the same tape gives
//   every parameter exactly twice the gradient.
// - clear() forgets the nodes but keeps their memory, so a training loop that
//   records the same graph every step allocates nothing after the first step.
// - A parameter changed (version bumped, e.g. by an optimiser step) after a
//   node read it makes backward() throw instead of silently mixing values.
#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace ag {

template <class T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// A trainable tensor that outlives any tape. Optimisers keep their state
// (e.g. Adam's moments) in `state`, so one object holds all a checkpoint needs.
template <class T>
struct Parameter {
  std::string name;
  Mat<T> value;
  Mat<T> grad;
  std::vector<Mat<T>> state;  // optimiser state, sized by the optimiser
  std::uint64_t version = 0;  // bumped by every in-place change of `value`

  Parameter() = default;
  Parameter(std::string n, Mat<T> v)
      : name(std::move(n)), value(std::move(v)), grad(Mat<T>::Zero(value.rows(), value.cols())) {}

  void zero_grad() { grad.setZero(); }
  Eigen::Index rows() const { return value.rows(); }
  Eigen::Index cols() const { return value.cols(); }
  Eigen::Index size() const { return value.size(); }
};

template <class T>
class Tape;

// A handle to one node of a tape. Every accessor throws std::invalid_argument
// when the handle is empty or its tape has been cleared since it was made.
template <class T>
struct Var {
  Tape<T>* tape = nullptr;
  int id = -1;
  std::uint64_t generation = 0;  // the tape's generation when the node was recorded

  Var() = default;
  Var(Tape<T>* t, int i);  // a handle to node i of t's current recording

  const Mat<T>& value() const { return live("value()").value(id); }
  Eigen::Index rows() const { return value().rows(); }
  Eigen::Index cols() const { return value().cols(); }
  bool requires_grad() const { return live("requires_grad()").requires_grad(id); }
  // The gradient the last backward() gave this node, or zeros of its shape
  // when that pass did not reach it (never an older pass's value); for a
  // parameter leaf, the parameter's accumulated gradient.
  const Mat<T>& grad() const { return live("grad()").grad_or_zero(id); }
  T item() const;  // the value of a 1x1 node

 private:
  Tape<T>& live(const char* who) const;
};

namespace detail {

// A type-erased backward closure stored inline (no heap): captures must be
// small and trivially copyable (node indices and scalars).
template <class T>
class BackwardFn {
 public:
  static constexpr std::size_t kCapacity = 48;

  template <class F>
  void set(F f) {
    static_assert(sizeof(F) <= kCapacity, "backward closure captures too much");
    static_assert(std::is_trivially_copyable_v<F> && std::is_trivially_destructible_v<F>,
                  "backward closures capture indices and scalars only");
    ::new (static_cast<void*>(buf_)) F(f);
    call_ = [](const unsigned char* p, Tape<T>& t) { (*std::launder(reinterpret_cast<const F*>(p)))(t); };
  }
  void operator()(Tape<T>& t) const { call_(buf_, t); }
  explicit operator bool() const { return call_ != nullptr; }
  void reset() { call_ = nullptr; }

 private:
  alignas(std::max_align_t) unsigned char buf_[kCapacity];
  void (*call_)(const unsigned char*, Tape<T>&) = nullptr;
};

// One recorded op: its output and, when it needs a gradient, its closure.
template <class T>
struct Node {
  Mat<T> value;
  Mat<T> grad;
  Mat<T> saved;               // op-specific data kept for backward
  std::vector<int> index;     // op-specific integer data (gather indices)
  Parameter<T>* param = nullptr;  // leaf bound to an off-tape parameter
  std::uint64_t param_version = 0;
  bool requires_grad = false;
  bool has_grad = false;      // `grad` holds the last backward pass's gradient
  BackwardFn<T> backward;
};

// What op.hpp's record and gradcheck's traps build on: the nodes, pushing one,
// and the accumulation rule. Ops go through record instead, so none of this is
// the user's API; defined after Tape.
template <class T>
struct TapeAccess;

}  // namespace detail

template <class T>
class Tape {
 public:
  Tape() = default;
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  // A leaf holding a copy of `v` that receives no gradient (data, targets).
  template <class Derived>
  Var<T> constant(const Eigen::MatrixBase<Derived>& v) {
    const int o = push(false);
    node(o).value = v;
    return {this, o};
  }

  // A leaf that reads `p.value` in place and accumulates into `p.grad`.
  Var<T> param(Parameter<T>& p) { return bind(p, grad_enabled_); }
  // A leaf that reads `p.value` but receives no gradient: a network held
  // fixed inside another's loss (the critics in SAC's actor step).
  Var<T> frozen(Parameter<T>& p) { return bind(p, false); }

  // Reverse pass from a 1x1 root, seeded with 1.
  void backward(Var<T> root);
  // Reverse pass seeded with `seed` (same shape as the root): a vector-Jacobian product.
  void backward(Var<T> root, const Mat<T>& seed);

  // Forget every node, keep the memory for the next recording. Handles made
  // before are stale from here on.
  void clear() {
    size_ = 0;
    ++generation_;
  }
  int size() const { return size_; }
  std::uint64_t generation() const { return generation_; }
  bool grad_enabled() const { return grad_enabled_; }

  // Throws std::invalid_argument, naming `who`, unless v is a node of this
  // tape's current recording.
  void expect_live(const Var<T>& v, const char* who) const {
    if (v.tape == this && v.generation == generation_ && v.id >= 0 && v.id < size_) return;
    const std::string w(who);
    if (v.tape != this) throw std::invalid_argument(w + ": the Var belongs to another tape");
    if (v.generation != generation_)
      throw std::invalid_argument(w + ": the Var (node " + std::to_string(v.id) +
                                  ") was recorded before the tape's clear() (generation " +
                                  std::to_string(v.generation) + ", the tape is at " +
                                  std::to_string(generation_) + "); record it again");
    throw std::invalid_argument(w + ": node " + std::to_string(v.id) + " is not on the tape (" +
                                std::to_string(size_) + " nodes)");
  }

  // What OpBackward::scratch returns (autograd/op.hpp).
  using ScratchMap = Eigen::Map<Mat<T>, Eigen::AlignedMax>;

 private:
  template <class U>
  friend class NoGradGuard;
  friend struct Var<T>;
  friend struct detail::TapeAccess<T>;

  // ---- the node level, reached by op.hpp through detail::TapeAccess
  const Mat<T>& value(int id) const {
    const detail::Node<T>& n = node(id);
    return n.param ? n.param->value : n.value;
  }
  bool requires_grad(int id) const { return node(id).requires_grad; }
  const Mat<T>& grad(int id) const {
    const detail::Node<T>& n = node(id);
    return n.param ? n.param->grad : n.grad;
  }
  detail::Node<T>& node(int id) { return *nodes_[static_cast<std::size_t>(id)]; }
  const detail::Node<T>& node(int id) const { return *nodes_[static_cast<std::size_t>(id)]; }

  // What Var::grad() shows: zero where the last pass did not reach, so that a
  // stale buffer (kept for reuse) never passes for a gradient.
  const Mat<T>& grad_or_zero(int id) {
    detail::Node<T>& n = node(id);
    if (n.param) return n.param->grad;
    if (!n.has_grad) n.grad.setZero(n.value.rows(), n.value.cols());
    return n.grad;
  }

  // Appends a node (reusing an old one's memory) and returns its index.
  int push(bool requires_grad) {
    if (static_cast<std::size_t>(size_) == nodes_.size()) nodes_.push_back(std::make_unique<detail::Node<T>>());
    detail::Node<T>& n = node(size_);
    n.param = nullptr;
    n.requires_grad = requires_grad && grad_enabled_;
    n.has_grad = false;
    n.backward.reset();
    return size_++;
  }

  // Adds `g` (an Eigen matrix expression of the node's shape) to node id's
  // gradient; the first contribution of a pass is assigned, so intermediate
  // gradients need no zeroing pass.
  template <class Expr>
  void accumulate(int id, const Expr& g) {
    detail::Node<T>& n = node(id);
    if (n.param) {
      n.param->grad.noalias() += g;
    } else if (n.has_grad) {
      n.grad.noalias() += g;
    } else {
      n.grad.noalias() = g;
      n.has_grad = true;
    }
  }

  // Like accumulate, for a share that `write(dst, add)` computes straight
  // into the gradient buffer (a matrix product with beta 0 or 1): it must
  // assign the share to dst (resizing it) when `add` is false and add it to
  // dst, which then has the node's shape, when true.
  template <class Write>
  void accumulate_with(int id, Write write) {
    detail::Node<T>& n = node(id);
    if (n.param) {
      write(n.param->grad, true);
    } else if (n.has_grad) {
      write(n.grad, true);
    } else {
      write(n.grad, false);
      n.has_grad = true;
    }
  }

  // Like accumulate, for a gradient given element by element: f(i) is the
  // contribution to element i (column-major). A plain loop, for masks that
  // Eigen's comparison-and-cast expressions would evaluate one scalar at a
  // time but the compiler vectorises.
  template <class F>
  void accumulate_each(int id, F f) {
    detail::Node<T>& n = node(id);
    Mat<T>* dst = n.param ? &n.param->grad : &n.grad;
    const bool assign = !n.param && !n.has_grad;
    if (assign) {
      const Mat<T>& v = n.value;
      n.grad.resize(v.rows(), v.cols());
      n.has_grad = true;
    }
    T* d = dst->data();
    const Eigen::Index size = dst->size();
    if (assign)
      for (Eigen::Index i = 0; i < size; ++i) d[i] = f(i);
    else
      for (Eigen::Index i = 0; i < size; ++i) d[i] += f(i);
  }

  // Node id's gradient buffer for ops that scatter into part of it (slices,
  // gathers): zeroed on the first contribution of a pass.
  Mat<T>& grad_buffer(int id) {
    detail::Node<T>& n = node(id);
    if (n.param) return n.param->grad;
    if (!n.has_grad) {
      const Mat<T>& v = n.value;
      n.grad.setZero(v.rows(), v.cols());
      n.has_grad = true;
    }
    return n.grad;
  }

  // A work matrix for one backward closure (e.g. a masked gradient), shared
  // by all nodes: closures run one at a time, and one buffer instead of one
  // per node keeps the pass's memory, and so its cache footprint, small. It
  // only grows, so a graph recorded again allocates nothing. Valid until the
  // next call; the contents are unspecified.
  ScratchMap scratch(Eigen::Index rows, Eigen::Index cols) {
    const auto n = static_cast<std::size_t>(rows * cols);
    if (scratch_.size() < n) scratch_.resize(n);
    return ScratchMap(scratch_.data(), rows, cols);
  }

  // ---- the reverse pass

  const Mat<T>& root_value(Var<T> root) const;
  // `seed` is any Eigen expression of the root's shape, so the unit seed of a
  // scalar root is a constant expression and the pass allocates nothing.
  template <class Seed>
  void run_backward(Var<T> root, const Seed& seed);

  Var<T> bind(Parameter<T>& p, bool rg) {
    if (p.grad.rows() != p.value.rows() || p.grad.cols() != p.value.cols())
      p.grad.setZero(p.value.rows(), p.value.cols());
    const int o = push(rg);
    detail::Node<T>& n = node(o);
    n.param = &p;
    n.param_version = p.version;
    return {this, o};
  }

  // One allocation per node, made once: a node's address never changes as
  // the record grows (closures and ops hold references to earlier nodes), and
  // reaching node i is one load, not a deque's block arithmetic.
  std::vector<std::unique_ptr<detail::Node<T>>> nodes_;
  std::vector<T, Eigen::aligned_allocator<T>> scratch_;
  int size_ = 0;
  std::uint64_t generation_ = 0;
  bool grad_enabled_ = true;
};

namespace detail {
template <class T>
struct TapeAccess {
  static const Mat<T>& value(const Tape<T>& t, int id) { return t.value(id); }
  static bool requires_grad(const Tape<T>& t, int id) { return t.requires_grad(id); }
  static const Mat<T>& grad(const Tape<T>& t, int id) { return t.grad(id); }
  static Node<T>& node(Tape<T>& t, int id) { return t.node(id); }
  static int push(Tape<T>& t, bool requires_grad) { return t.push(requires_grad); }
  template <class Expr>
  static void accumulate(Tape<T>& t, int id, const Expr& g) {
    t.accumulate(id, g);
  }
  template <class F>
  static void accumulate_each(Tape<T>& t, int id, F f) {
    t.accumulate_each(id, f);
  }
  template <class Write>
  static void accumulate_with(Tape<T>& t, int id, Write write) {
    t.accumulate_with(id, write);
  }
  static Mat<T>& grad_buffer(Tape<T>& t, int id) { return t.grad_buffer(id); }
  static typename Tape<T>::ScratchMap scratch(Tape<T>& t, Eigen::Index rows, Eigen::Index cols) {
    return t.scratch(rows, cols);
  }
};
}  // namespace detail

// RAII: while alive, ops on `tape` record values only (no gradient, no
// closures): for target computations and evaluation.
template <class T>
class NoGradGuard {
 public:
  explicit NoGradGuard(Tape<T>& t) : tape_(t), previous_(t.grad_enabled_) { t.grad_enabled_ = false; }
  ~NoGradGuard() { tape_.grad_enabled_ = previous_; }
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  Tape<T>& tape_;
  bool previous_;
};

template <class T>
Var<T>::Var(Tape<T>* t, int i) : tape(t), id(i), generation(t ? t->generation() : 0) {}

template <class T>
Tape<T>& Var<T>::live(const char* who) const {
  if (!tape) throw std::invalid_argument(std::string(who) + ": the Var is empty (default-constructed)");
  tape->expect_live(*this, who);
  return *tape;
}

template <class T>
T Var<T>::item() const {
  const Mat<T>& v = value();
  if (v.rows() != 1 || v.cols() != 1)
    throw std::invalid_argument("item(): node is " + std::to_string(v.rows()) + "x" +
                                std::to_string(v.cols()) + ", expected 1x1");
  return v(0, 0);
}

template <class T>
const Mat<T>& Tape<T>::root_value(Var<T> root) const {
  expect_live(root, "backward()");
  return value(root.id);
}

template <class T>
void Tape<T>::backward(Var<T> root) {
  const Mat<T>& v = root_value(root);
  if (v.rows() != 1 || v.cols() != 1)
    throw std::invalid_argument("backward(): root is " + std::to_string(v.rows()) + "x" +
                                std::to_string(v.cols()) +
                                "; a non-scalar root needs an explicit seed gradient");
  run_backward(root, Mat<T>::Ones(1, 1));
}

template <class T>
void Tape<T>::backward(Var<T> root, const Mat<T>& seed) {
  const Mat<T>& v = root_value(root);
  if (seed.rows() != v.rows() || seed.cols() != v.cols())
    throw std::invalid_argument("backward(): seed is " + std::to_string(seed.rows()) + "x" +
                                std::to_string(seed.cols()) + " but the root is " +
                                std::to_string(v.rows()) + "x" + std::to_string(v.cols()));
  run_backward(root, seed);
}

template <class T>
template <class Seed>
void Tape<T>::run_backward(Var<T> root, const Seed& seed) {
  // Frozen leaves are checked too: their values are read by the backward
  // closures of the ops that consumed them (a critic's weights in the actor's
  // gradient), so a changed frozen parameter would mix values just as silently.
  for (int i = 0; i <= root.id; ++i) {
    detail::Node<T>& n = node(i);
    if (n.param && n.param->version != n.param_version)
      throw std::logic_error("backward(): parameter '" + n.param->name +
                             "' changed after the tape read it; record the graph again");
  }
  // Nodes after the root are cleared too: an earlier pass from a later root
  // reached them, and this one does not.
  for (int i = 0; i < size_; ++i) node(i).has_grad = false;
  if (!requires_grad(root.id)) return;
  accumulate(root.id, seed);
  for (int i = root.id; i >= 0; --i) {
    detail::Node<T>& n = node(i);
    if (n.has_grad && n.backward) n.backward(*this);
  }
}

}  // namespace ag
