// A project outside the tree: one gradient through the installed library.
#include <autograd/ops.hpp>

#include <cstdio>

int main() {
  ag::Tape<double> tape;
  ag::Parameter<double> w("w", ag::Mat<double>::Constant(1, 1, 3.0));
  const auto loss = ag::square(tape.param(w));  // d(w^2)/dw = 2w = 6
  tape.backward(loss);
  std::puts(w.grad(0, 0) == 6.0 ? "consumer ok" : "consumer wrong gradient");
  return 0;
}
