#include <aerograd/nn/mlp.hpp>

#include <aerograd/autograd/gemm.hpp>

#include <cmath>
#include <stdexcept>
#include <utility>

namespace ag::nn {

Activation parse_activation(std::string_view name) {
  if (name == "none") return Activation::none;
  if (name == "relu") return Activation::relu;
  if (name == "tanh") return Activation::tanh;
  if (name == "sigmoid") return Activation::sigmoid;
  throw std::invalid_argument("unknown activation '" + std::string(name) +
                              "'; allowed: none, relu, tanh, sigmoid");
}

std::string_view activation_name(Activation a) {
  switch (a) {
    case Activation::none: return "none";
    case Activation::relu: return "relu";
    case Activation::tanh: return "tanh";
    case Activation::sigmoid: return "sigmoid";
  }
  return "none";
}

namespace {

template <class T>
Var<T> activate(Activation a, Var<T> x) {
  switch (a) {
    case Activation::none: return x;
    case Activation::relu: return ag::relu(x);
    case Activation::tanh: return ag::tanh(x);
    case Activation::sigmoid: return ag::sigmoid(x);
  }
  return x;
}

// In place on a workspace buffer, same formulas as the tape's ops.
template <class T>
void activate_in_place(Activation a, Mat<T>& m) {
  switch (a) {
    case Activation::none: return;
    case Activation::relu: m = m.cwiseMax(T(0)); return;
    case Activation::tanh: m = m.array().tanh().matrix(); return;
    case Activation::sigmoid: m = (1 + (-m.array()).exp()).inverse().matrix(); return;
  }
}

}  // namespace

// ---------------------------------------------------------------- Linear

template <class T>
Linear<T>::Linear(int in, int out, std::string name)
    : weight(name + ".weight", Mat<T>::Zero(in > 0 ? in : 0, out > 0 ? out : 0)),
      bias(name + ".bias", Mat<T>::Zero(1, out > 0 ? out : 0)) {
  if (in <= 0 || out <= 0)
    throw std::invalid_argument("Linear '" + name + "': sizes in=" + std::to_string(in) +
                                " out=" + std::to_string(out) + "; both must be > 0");
}

template <class T>
Var<T> Linear<T>::operator()(Tape<T>& t, Var<T> x) const {
  return ag::linear(x, t.param(weight), t.param(bias));
}

template <class T>
Var<T> Linear<T>::frozen(Tape<T>& t, Var<T> x) const {
  return ag::linear(x, t.frozen(weight), t.frozen(bias));
}

// ---------------------------------------------------------------- MLP

template <class T>
MLP<T>::MLP(std::vector<int> sizes, Activation hidden, Activation output, std::string name, Rng& rng,
            Init init)
    : sizes_(std::move(sizes)), hidden_(hidden), output_(output), name_(std::move(name)) {
  if (sizes_.size() < 2)
    throw std::invalid_argument("MLP '" + name_ + "': sizes has " + std::to_string(sizes_.size()) +
                                " entries; need at least {in, out}");
  for (std::size_t i = 0; i < sizes_.size(); ++i)
    if (sizes_[i] <= 0)
      throw std::invalid_argument("MLP '" + name_ + "': sizes[" + std::to_string(i) +
                                  "] = " + std::to_string(sizes_[i]) + "; every size must be > 0");
  const std::size_t n = sizes_.size() - 1;
  layers_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    layers_.emplace_back(sizes_[i], sizes_[i + 1], name_ + "." + std::to_string(i));
    Parameter<T>& w = layers_.back().weight;
    switch (init) {
      case Init::he: init_he(w, rng); break;
      case Init::xavier: init_xavier(w, rng); break;
      case Init::orthogonal:
        init_orthogonal(w, rng, i + 1 < n ? static_cast<T>(std::sqrt(2.0)) : T(1));
        break;
      case Init::torch_default: init_torch_default(w, layers_.back().bias, rng); break;
    }
  }
  workspace_.resize(n - 1);
}

template <class T>
template <bool Frozen>
Var<T> MLP<T>::record(Tape<T>& t, Var<T> x) {
  Var<T> h = x;
  const int n = num_layers();
  for (int i = 0; i < n; ++i) {
    const Linear<T>& l = layers_[static_cast<std::size_t>(i)];
    const Activation a = i + 1 < n ? hidden_ : output_;
    if (a == Activation::relu) {  // the common hidden layer: one fused node
      h = Frozen ? ag::linear_relu(h, t.frozen(l.weight), t.frozen(l.bias))
                 : ag::linear_relu(h, t.param(l.weight), t.param(l.bias));
      continue;
    }
    h = Frozen ? l.frozen(t, h) : l(t, h);
    h = activate(a, h);
  }
  return h;
}

template <class T>
Var<T> MLP<T>::forward(Tape<T>& t, Var<T> x) {
  return record<false>(t, x);
}

template <class T>
Var<T> MLP<T>::forward_frozen(Tape<T>& t, Var<T> x) {
  return record<true>(t, x);
}

template <class T>
void MLP<T>::infer(const Eigen::Ref<const Mat<T>>& x, Mat<T>& out) const {
  if (x.cols() != sizes_.front())
    throw std::invalid_argument("MLP '" + name_ + "'::infer: input has " + std::to_string(x.cols()) +
                                " columns, the network takes " + std::to_string(sizes_.front()));
  const int n = num_layers();
  for (int i = 0; i < n; ++i) {
    const Linear<T>& l = layers_[static_cast<std::size_t>(i)];
    const bool last = i + 1 == n;
    Mat<T>& dst = last ? out : workspace_[static_cast<std::size_t>(i)];
    // The tape's linear forward (gemm::affine), so that inference and a
    // recorded forward agree to the bit.
    if (i == 0)
      gemm::affine(x, l.weight.value, l.bias.value, dst);
    else
      gemm::affine(workspace_[static_cast<std::size_t>(i - 1)], l.weight.value, l.bias.value, dst);
    activate_in_place<T>(last ? output_ : hidden_, dst);
  }
}

template <class T>
std::vector<Parameter<T>*> MLP<T>::parameters() {
  std::vector<Parameter<T>*> ps;
  ps.reserve(2 * layers_.size());
  for (Linear<T>& l : layers_) {
    ps.push_back(&l.weight);
    ps.push_back(&l.bias);
  }
  return ps;
}

template <class T>
long MLP<T>::num_parameters() const {
  long total = 0;
  for (const Linear<T>& l : layers_) total += static_cast<long>(l.weight.size() + l.bias.size());
  return total;
}

template <class T>
Linear<T>& MLP<T>::layer(int i) {
  return const_cast<Linear<T>&>(std::as_const(*this).layer(i));
}

template <class T>
const Linear<T>& MLP<T>::layer(int i) const {
  if (i < 0 || i >= num_layers())
    throw std::invalid_argument("MLP '" + name_ + "'::layer(" + std::to_string(i) + "): valid indices are 0.." +
                                std::to_string(num_layers() - 1));
  return layers_[static_cast<std::size_t>(i)];
}

template struct Linear<float>;
template struct Linear<double>;
template class MLP<float>;
template class MLP<double>;

}  // namespace ag::nn
