// A project outside the tree: one gradient through the installed library, and
// an op written here with the public op-writer API, gradchecked.
#include <aerograd/autograd/gradcheck.hpp>
#include <aerograd/autograd/op.hpp>
#include <aerograd/autograd/ops.hpp>

#include <cstdio>

namespace {
// y = x^3, defined outside the library.
template <class T>
ag::Var<T> cube(ag::Var<T> x) {
  return ag::record(
      "cube", {x}, [](auto& fw) { fw.value() = fw.in(0).array().cube().matrix(); },
      [](auto& bw) { bw.add(0, (3 * bw.in(0).array().square() * bw.grad().array()).matrix()); });
}
}  // namespace

int main() {
  ag::Tape<double> tape;
  ag::Parameter<double> w("w", ag::Mat<double>::Constant(1, 1, 3.0));
  const auto loss = ag::square(tape.param(w));  // d(w^2)/dw = 2w = 6
  tape.backward(loss);
  if (w.grad(0, 0) != 6.0) {
    std::puts("consumer wrong gradient");
    return 0;
  }
  ag::Mat<double> x(2, 3);
  x << 0.5, -1.25, 2.0, -0.75, 1.5, 0.3;
  const auto r = ag::gradcheck(
      [](ag::Tape<double>&, std::span<const ag::Var<double>> in) { return ag::mean(cube(ag::tanh(in[0]))); }, {x});
  std::puts(r.ok ? "consumer ok" : r.report.c_str());
  return 0;
}
