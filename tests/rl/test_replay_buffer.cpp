#include <aerograd/rl/replay_buffer.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <set>
#include <stdexcept>

#include <support/malloc_counter.hpp>

namespace {
using ag::rl::Batch;
using ag::rl::ReplayBuffer;

Eigen::VectorXd filled(Eigen::Index n, double v) { return Eigen::VectorXd::Constant(n, v); }

// Transition k: obs = k, action = 10 k, reward = 100 k, next_obs = k + 0.5.
void add_numbered(ReplayBuffer& rb, int k, bool terminated = false, bool truncated = false) {
  rb.add(filled(rb.obs_dim(), k), filled(rb.act_dim(), 10.0 * k), 100.0 * k, filled(rb.obs_dim(), k + 0.5),
         terminated, truncated);
}

TEST(ReplayBuffer, RingOverwritesOldestFirst) {
  ReplayBuffer rb(3, 2, 1);
  for (int k = 0; k < 5; ++k) add_numbered(rb, k);
  // Slots after 5 writes into 3: slot 0 <- 0 then 3, slot 1 <- 1 then 4, slot 2 <- 2.
  EXPECT_EQ(rb.size(), 3);
  EXPECT_EQ(rb.capacity(), 3);
  EXPECT_EQ(rb.next_slot(), 2);
  EXPECT_FLOAT_EQ(rb.reward()(0), 300.0f);
  EXPECT_FLOAT_EQ(rb.reward()(1), 400.0f);
  EXPECT_FLOAT_EQ(rb.reward()(2), 200.0f);
  EXPECT_FLOAT_EQ(rb.obs()(0, 1), 3.0f);
  EXPECT_FLOAT_EQ(rb.action()(1, 0), 40.0f);
  EXPECT_FLOAT_EQ(rb.next_obs()(2, 0), 2.5f);
  add_numbered(rb, 5);  // overwrites the oldest survivor, transition 2 in slot 2
  EXPECT_FLOAT_EQ(rb.reward()(2), 500.0f);
  EXPECT_EQ(rb.next_slot(), 0);
}

TEST(ReplayBuffer, SamplesOnlyFilledSlotsAndCopiesWholeRows) {
  ReplayBuffer rb(10, 3, 2);
  for (int k = 0; k < 4; ++k) add_numbered(rb, k);
  ag::Rng rng(7);
  Batch b = rb.make_batch(1000);
  rb.sample(1000, rng, b);
  int count[4] = {0, 0, 0, 0};
  for (Eigen::Index r = 0; r < b.size(); ++r) {
    const int slot = b.slot[static_cast<std::size_t>(r)];
    ASSERT_GE(slot, 0);
    ASSERT_LT(slot, 4) << "sampled an empty slot";
    ++count[slot];
    // Slot k holds transition k: every field of the row must come from it.
    EXPECT_FLOAT_EQ(b.obs(r, 2), static_cast<float>(slot));
    EXPECT_FLOAT_EQ(b.action(r, 1), 10.0f * slot);
    EXPECT_FLOAT_EQ(b.reward(r, 0), 100.0f * slot);
    EXPECT_FLOAT_EQ(b.next_obs(r, 0), slot + 0.5f);
    EXPECT_EQ(b.action_index[static_cast<std::size_t>(r)], -1);
  }
  // Uniform over 4 slots: 250 expected each, binomial sd ~13.7; 150 is > 7 sd away.
  for (int c : count) EXPECT_GT(c, 150);
}

TEST(ReplayBuffer, TerminatedAndTruncatedKeptApart) {
  ReplayBuffer rb(4, 1, 1);
  add_numbered(rb, 0, /*terminated=*/false, /*truncated=*/true);
  add_numbered(rb, 1, /*terminated=*/true, /*truncated=*/false);
  add_numbered(rb, 2, false, false);
  EXPECT_FLOAT_EQ(rb.terminated()(0), 0.0f);
  EXPECT_FLOAT_EQ(rb.truncated()(0), 1.0f);
  EXPECT_FLOAT_EQ(rb.terminated()(1), 1.0f);
  EXPECT_FLOAT_EQ(rb.truncated()(1), 0.0f);
  EXPECT_FLOAT_EQ(rb.terminated()(2), 0.0f);
  EXPECT_FLOAT_EQ(rb.truncated()(2), 0.0f);
  ag::Rng rng(3);
  Batch b = rb.make_batch(64);
  rb.sample(64, rng, b);
  for (Eigen::Index r = 0; r < b.size(); ++r) {
    const int slot = b.slot[static_cast<std::size_t>(r)];
    EXPECT_FLOAT_EQ(b.terminated(r, 0), slot == 1 ? 1.0f : 0.0f);
    EXPECT_FLOAT_EQ(b.truncated(r, 0), slot == 0 ? 1.0f : 0.0f);
  }
}

TEST(ReplayBuffer, SamplingIsDeterministicForASeed) {
  ReplayBuffer rb(100, 2, 3);
  for (int k = 0; k < 100; ++k) add_numbered(rb, k);
  ag::Rng r1(42), r2(42), r3(43);
  Batch b1 = rb.make_batch(64), b2 = rb.make_batch(64), b3 = rb.make_batch(64);
  rb.sample(64, r1, b1);
  rb.sample(64, r2, b2);
  rb.sample(64, r3, b3);
  EXPECT_EQ(b1.slot, b2.slot);
  EXPECT_EQ(b1.obs, b2.obs);
  EXPECT_EQ(b1.reward, b2.reward);
  EXPECT_NE(b1.slot, b3.slot);
}

TEST(ReplayBuffer, DiscreteActionsStoreTheIndexTwice) {
  ReplayBuffer rb(5, 2, 1);
  rb.add(filled(2, 1.0), 26, 1.0, filled(2, 2.0), false, false);
  EXPECT_FLOAT_EQ(rb.action()(0, 0), 26.0f);
  EXPECT_EQ(rb.action_index()[0], 26);
  ag::Rng rng(1);
  Batch b = rb.make_batch(8);
  rb.sample(8, rng, b);
  for (int idx : b.action_index) EXPECT_EQ(idx, 26);
  ReplayBuffer continuous(5, 2, 3);
  EXPECT_THROW(continuous.add(filled(2, 1.0), 3, 1.0, filled(2, 2.0), false, false), std::invalid_argument);
  EXPECT_THROW(rb.add(filled(2, 1.0), -1, 1.0, filled(2, 2.0), false, false), std::invalid_argument);
}

TEST(ReplayBuffer, SampleAllocatesNothingAfterConstruction) {
#if AG_COUNT_MALLOC
  ReplayBuffer rb(1000, 16, 3);
  ag::Rng rng(11);
  const Eigen::Matrix<double, 16, 1> obs = Eigen::Matrix<double, 16, 1>::Constant(0.25);
  const Eigen::Vector3d act(0.1, -0.2, 0.3);
  Batch b = rb.make_batch(64);
  const long before = ag::test::mallocs();
  for (int k = 0; k < 1500; ++k) {
    rb.add(obs, act, 1.0, obs, k % 7 == 0, k % 11 == 0);
    rb.sample(64, rng, b);
  }
  EXPECT_EQ(ag::test::mallocs() - before, 0);
  // Sanity: the counter does see an allocation.
  const long probe = ag::test::mallocs();
  Batch fresh = rb.make_batch(64);
  EXPECT_GT(ag::test::mallocs(), probe);
#else
  GTEST_SKIP() << "malloc is interposed by the sanitizer";
#endif
}

TEST(ReplayBuffer, BadInputThrows) {
  EXPECT_THROW(ReplayBuffer(0, 16, 3), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(10, 0, 3), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(10, 16, -1), std::invalid_argument);
  ReplayBuffer rb(10, 4, 2);
  ag::Rng rng(0);
  Batch b = rb.make_batch(4);
  EXPECT_THROW(rb.sample(4, rng, b), std::invalid_argument);  // empty
  EXPECT_THROW(rb.add(filled(3, 0), filled(2, 0), 0.0, filled(4, 0), false, false), std::invalid_argument);
  EXPECT_THROW(rb.add(filled(4, 0), filled(3, 0), 0.0, filled(4, 0), false, false), std::invalid_argument);
  EXPECT_THROW(rb.add(filled(4, 0), filled(2, 0), 0.0, Eigen::MatrixXd::Zero(2, 2), false, false),
               std::invalid_argument);
  add_numbered(rb, 1);
  EXPECT_THROW(rb.sample(0, rng, b), std::invalid_argument);
}
}  // namespace
