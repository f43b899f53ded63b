// Linked into every benchmark binary (aerograd_bench): the output's context
// names the GEMM backend under the tape's products and the floors' products
// (autograd/gemm.hpp), e.g. "xsmm (libxsmm 1.17, target cpx)" or "eigen".
#include <aerograd/autograd/gemm.hpp>

#include <benchmark/benchmark.h>

namespace {
const bool kGemmContext = [] {
  benchmark::AddCustomContext("aerograd_gemm", ag::gemm::describe());
  return true;
}();
}  // namespace
