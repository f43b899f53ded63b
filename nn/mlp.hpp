#pragma once
// Linear layers and multilayer perceptrons recorded on the tape.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>
#include <aerograd/nn/init.hpp>
#include <aerograd/random/rng.hpp>

#include <Eigen/Core>

#include <string>
#include <string_view>
#include <vector>

namespace ag::nn {

enum class Activation { none, relu, tanh, sigmoid };

// "none", "relu", "tanh", "sigmoid"; anything else throws std::invalid_argument
// naming the value and the allowed names.
Activation parse_activation(std::string_view name);
std::string_view activation_name(Activation a);

// y = x W + b with W (in x out) and b (1 x out), as one fused ag::linear node.
//
// The parameters are `mutable`: recording a layer on a tape accumulates into
// the parameters' gradients (state of the training step, not of the layer's
// identity), so a const Linear can be recorded without casts.
template <class T>
struct Linear {
  mutable Parameter<T> weight, bias;

  // Names "<name>.weight" and "<name>.bias"; both zero-initialised.
  // in, out > 0, else std::invalid_argument.
  Linear(int in, int out, std::string name);

  // The parameters join as t.param: gradients reach W, b and x.
  Var<T> operator()(Tape<T>& t, Var<T> x) const;
  // The parameters join as t.frozen: gradients reach x only.
  Var<T> frozen(Tape<T>& t, Var<T> x) const;

  int in() const { return static_cast<int>(weight.rows()); }
  int out() const { return static_cast<int>(weight.cols()); }
};

// sizes = {in, hidden..., out}, e.g. {16, 128, 128, 6}. Hidden layers use
// `hidden`, the last one `output`. Layers are named "<name>.<i>" (so the
// parameters are "<name>.0.weight", "<name>.0.bias", ...). Weights are drawn
// with `init` (orthogonal: gain sqrt(2) for hidden layers, 1 for the output
// layer, the SB3/CleanRL convention; re-initialise a head with init_orthogonal
// for another gain), biases start at zero (torch_default: PyTorch's nn.Linear default, which draws them too).
//
// Copying an MLP copies its parameters (a target network is a copy).
template <class T>
class MLP {
 public:
  MLP(std::vector<int> sizes, Activation hidden, Activation output, std::string name, Rng& rng,
      Init init = Init::he);

  // Parameters join as t.param.
  Var<T> forward(Tape<T>& t, Var<T> x);
  // Parameters join as t.frozen: gradients flow to x only (a critic held
  // fixed inside the actor's loss).
  Var<T> forward_frozen(Tape<T>& t, Var<T> x);

  // Tape-free inference, one or more rows (x is rows x sizes().front(), out
  // becomes rows x sizes().back()). Uses an internal mutable workspace: after
  // the first call with a given row count, nothing is allocated (pass an
  // `out` already of the right shape to keep it that way). Pass a Mat or a
  // column-contiguous block: one row of a column-major matrix is strided, so
  // Eigen::Ref copies it into a temporary. Not thread-safe on one MLP object
  // because of the workspace.
  void infer(const Eigen::Ref<const Mat<T>>& x, Mat<T>& out) const;

  std::vector<Parameter<T>*> parameters();
  long num_parameters() const;
  const std::vector<int>& sizes() const { return sizes_; }
  Linear<T>& layer(int i);
  const Linear<T>& layer(int i) const;
  int num_layers() const { return static_cast<int>(layers_.size()); }
  Activation hidden_activation() const { return hidden_; }
  Activation output_activation() const { return output_; }
  const std::string& name() const { return name_; }

 private:
  template <bool Frozen>
  Var<T> record(Tape<T>& t, Var<T> x);

  std::vector<int> sizes_;
  Activation hidden_, output_;
  std::string name_;
  std::vector<Linear<T>> layers_;
  mutable std::vector<Mat<T>> workspace_;  // one buffer per hidden layer, for infer
};

}  // namespace ag::nn
