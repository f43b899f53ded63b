#pragma once
// What every fuzz target shares: how an input that the code refuses is told
// apart from a bug.
//
// The loaders refuse bad input with std::invalid_argument or
// std::runtime_error (the project's convention): that is them working, so a
// target catches exactly those two. Any other exception escapes to libFuzzer
// and is reported as a crash, as are sanitizer reports, leaks, and a broken
// promise checked with require().
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace ag::fuzz {

// Runs `load`; true when it returned, false when it refused the input.
template <class Load>
bool accepted(Load&& load) {
  try {
    load();
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  } catch (const std::runtime_error&) {
    return false;
  }
}

// A property the code under test promises; abort() makes libFuzzer keep the
// input as a crash artifact.
inline void require(bool holds, const char* promise) {
  if (!holds) {
    std::fprintf(stderr, "fuzz: broken promise: %s\n", promise);
    std::abort();
  }
}

}  // namespace ag::fuzz
