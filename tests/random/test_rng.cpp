#include <aerograd/random/rng.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace {

TEST(Rng, SameSeedSameStream) {
  ag::Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    differs |= (x != c.next_u64());
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, StateRoundTripContinuesTheStream) {
  ag::Rng a(7);
  for (int i = 0; i < 10; ++i) a.next_u64();
  ag::Rng b(0);
  b.set_state(a.state());
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, UniformAndNormalMoments) {
  ag::Rng r(1);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
  }
  // Standard errors: uniform mean 0.29/sqrt(n) ~ 6.5e-4, normal mean 2.2e-3.
  EXPECT_NEAR(su / n, 0.5, 4e-3);
  EXPECT_NEAR(sn / n, 0.0, 1.2e-2);
  EXPECT_NEAR(sn2 / n, 1.0, 1.5e-2);
}

TEST(Rng, UniformIntCoversRangeWithoutBias) {
  ag::Rng r(3);
  int counts[27] = {};
  const int n = 27000;
  for (int i = 0; i < n; ++i) {
    const auto k = r.uniform_int(27);
    ASSERT_LT(k, 27u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 1000, 160);  // ~5 standard deviations
}

TEST(Rng, DerivedStreamsDiffer) {
  auto a = ag::Rng::derive(42, 0), b = ag::Rng::derive(42, 1);
  EXPECT_NE(a.next_u64(), b.next_u64());
}

}  // namespace
