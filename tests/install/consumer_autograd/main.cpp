// Only the tape: the gradient of a small loss, from the installed autograd
// component, with nothing of nn, env, rl or stats on the include path.
#include <aerograd/autograd/ops.hpp>
#include <aerograd/autograd/tape.hpp>

#include <cstdio>

int main() {
  ag::Tape<double> tape;
  ag::Parameter<double> w("w", ag::Mat<double>::Constant(1, 2, 0.5));
  // d/dw sum(w * w + 3 w) = 2 w + 3 = 4 at w = 0.5, exactly in binary.
  const ag::Var<double> v = tape.param(w);
  tape.backward(ag::sum(ag::add(ag::mul(v, v), ag::scale(v, 3.0))));
  const bool ok = w.grad(0, 0) == 4.0 && w.grad(0, 1) == 4.0;
  std::puts(ok ? "autograd consumer ok" : "autograd consumer wrong gradient");
  return 0;
}
