#pragma once
// Weight initialisers. A weight here is (fan_in x fan_out): y = x W, rows are
// the batch. That is the transpose of PyTorch's (out x in) layout, so the
// fan names below refer to our rows and columns.
#include <aerograd/autograd/tape.hpp>
#include <aerograd/random/rng.hpp>

namespace ag::nn {

enum class Init { he, xavier, orthogonal, torch_default };

// N(0, 2 / fan_in) (Kaiming normal, fan_in mode, ReLU gain).
template <class T> void init_he(Parameter<T>& w, Rng& rng);
// U(-a, a) with a = sqrt(6 / (fan_in + fan_out)) (Glorot uniform).
template <class T> void init_xavier(Parameter<T>& w, Rng& rng);
// gain * Q from the QR factorisation of a standard Gaussian matrix, with the
// columns' signs corrected by sign(diag R) so the distribution is uniform
// over orthogonal matrices (as torch.nn.init.orthogonal_). For a tall W
// (fan_in >= fan_out) W^T W = gain^2 I; for a wide one W W^T = gain^2 I.
template <class T> void init_orthogonal(Parameter<T>& w, Rng& rng, T gain);

// PyTorch's nn.Linear default (kaiming_uniform_ with a = sqrt(5)): weight and
// bias both U(-1/sqrt(fan_in), 1/sqrt(fan_in)), fan_in = w's rows. The bias is
// drawn after the weight, each in column-major order.
template <class T> void init_torch_default(Parameter<T>& w, Parameter<T>& b, Rng& rng);

// Every initialiser bumps w.version (it changes the value in place) and
// throws std::invalid_argument for an empty w.

}  // namespace ag::nn
