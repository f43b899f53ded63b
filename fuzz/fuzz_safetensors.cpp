// libFuzzer target: the safetensors loader (nn/safetensors.hpp) on arbitrary
// bytes, as float and as double parameters, and its metadata reader.
#include "fuzz_support.hpp"

#include <aerograd/nn/safetensors.hpp>

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace {

// The parameters of the seed corpus (write_corpus.cpp): a 2x3 weight and a
// 1x3 bias. They start at a sentinel so that a refused load can be checked
// to have left them untouched, as the loader promises.
template <class T>
void load_as(std::string_view bytes) {
  constexpr T sentinel = T(7);
  ag::Parameter<T> w("w", ag::Mat<T>::Constant(2, 3, sentinel));
  ag::Parameter<T> b("b", ag::Mat<T>::Constant(1, 3, sentinel));
  const std::vector<ag::Parameter<T>*> params = {&w, &b};
  const bool ok = ag::fuzz::accepted([&] { ag::nn::load_safetensors_from_bytes(bytes, "fuzz input", params); });
  for (const ag::Parameter<T>* p : params) {
    ag::fuzz::require(p->rows() == (p == &w ? 2 : 1) && p->cols() == 3, "a load keeps every parameter's shape");
    if (ok) {
      ag::fuzz::require(p->value.allFinite(), "a successful load holds only finite values");
      ag::fuzz::require(p->version == 1, "a successful load bumps each parameter's version once");
    } else {
      ag::fuzz::require((p->value.array() == sentinel).all() && p->version == 0,
                        "a refused load leaves every parameter as it was");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  load_as<float>(bytes);
  load_as<double>(bytes);
  ag::fuzz::accepted([&] { (void)ag::nn::safetensors_metadata_from_bytes(bytes, "fuzz input"); });
  return 0;
}
