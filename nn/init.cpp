#include <aerograd/nn/init.hpp>

#include <Eigen/QR>

#include <cmath>
#include <stdexcept>

namespace ag::nn {
namespace {

template <class T>
void require_nonempty(const char* who, const Parameter<T>& w) {
  if (w.rows() == 0 || w.cols() == 0)
    throw std::invalid_argument(std::string(who) + ": parameter '" + w.name + "' is " +
                                std::to_string(w.rows()) + "x" + std::to_string(w.cols()) +
                                "; it needs at least one row and one column");
}

}  // namespace

template <class T>
void init_he(Parameter<T>& w, Rng& rng) {
  require_nonempty("init_he", w);
  const double stddev = std::sqrt(2.0 / static_cast<double>(w.rows()));
  // Fill in a fixed (column-major) order so a seed fixes every element.
  for (Eigen::Index j = 0; j < w.cols(); ++j)
    for (Eigen::Index i = 0; i < w.rows(); ++i) w.value(i, j) = static_cast<T>(rng.normal(0.0, stddev));
  ++w.version;
}

template <class T>
void init_xavier(Parameter<T>& w, Rng& rng) {
  require_nonempty("init_xavier", w);
  const double a = std::sqrt(6.0 / static_cast<double>(w.rows() + w.cols()));
  for (Eigen::Index j = 0; j < w.cols(); ++j)
    for (Eigen::Index i = 0; i < w.rows(); ++i) w.value(i, j) = static_cast<T>(rng.uniform(-a, a));
  ++w.version;
}

template <class T>
void init_orthogonal(Parameter<T>& w, Rng& rng, T gain) {
  require_nonempty("init_orthogonal", w);
  // Factorise the tall orientation in double; transpose back for a wide W.
  const bool wide = w.rows() < w.cols();
  const Eigen::Index n = wide ? w.cols() : w.rows();
  const Eigen::Index k = wide ? w.rows() : w.cols();
  Eigen::MatrixXd a(n, k);
  for (Eigen::Index j = 0; j < k; ++j)
    for (Eigen::Index i = 0; i < n; ++i) a(i, j) = rng.normal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(n, k);
  // Householder QR leaves the signs of R's diagonal arbitrary; flipping Q's
  // columns to make them positive gives the Haar (uniform) distribution.
  for (Eigen::Index j = 0; j < k; ++j)
    if (qr.matrixQR()(j, j) < 0) q.col(j) = -q.col(j);
  q *= static_cast<double>(gain);
  if (wide)
    w.value = q.transpose().cast<T>();
  else
    w.value = q.cast<T>();
  ++w.version;
}

template <class T>
void init_torch_default(Parameter<T>& w, Parameter<T>& b, Rng& rng) {
  require_nonempty("init_torch_default", w);
  require_nonempty("init_torch_default", b);
  const double a = 1.0 / std::sqrt(static_cast<double>(w.rows()));
  for (Parameter<T>* p : {&w, &b}) {
    for (Eigen::Index j = 0; j < p->cols(); ++j)
      for (Eigen::Index i = 0; i < p->rows(); ++i) p->value(i, j) = static_cast<T>(rng.uniform(-a, a));
    ++p->version;
  }
}

#define AG_NN_INSTANTIATE_INIT(T)                            \
  template void init_he<T>(Parameter<T>&, Rng&);             \
  template void init_xavier<T>(Parameter<T>&, Rng&);         \
  template void init_orthogonal<T>(Parameter<T>&, Rng&, T);  \
  template void init_torch_default<T>(Parameter<T>&, Parameter<T>&, Rng&);
AG_NN_INSTANTIATE_INIT(float)
AG_NN_INSTANTIATE_INIT(double)
#undef AG_NN_INSTANTIATE_INIT

}  // namespace ag::nn
