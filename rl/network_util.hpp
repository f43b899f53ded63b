#pragma once
// Small pieces the actor-critic agents share.
#include <aerograd/autograd/tape.hpp>

#include <vector>

namespace ag::rl {

// {in, hidden..., out}: the layer sizes of an MLP.
inline std::vector<int> layer_sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> sizes{in};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(out);
  return sizes;
}

// a followed by b: one list for an optimiser or a target update over two networks.
inline std::vector<Parameter<float>*> concat_params(std::vector<Parameter<float>*> a,
                                                    const std::vector<Parameter<float>*>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace ag::rl
