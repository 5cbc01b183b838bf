// The threads' ranges of a parallel loop (include/soydem/thread_split.hpp): even at first, then
// in proportion to each thread's measured speed, so that both take equally long.
#include "soydem/thread_split.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;

namespace {

// One step of a loop over n items on `team` threads whose item costs (seconds) are cost[t]: each
// records its range's time, then the ranges are rebalanced. Returns the threads' times.
std::vector<double> one_step(ThreadSplit& split, int n, const std::vector<double>& cost) {
  const int team = static_cast<int>(cost.size());
  std::vector<double> seconds(cost.size());
  for (int t = 0; t < team; ++t) {
    const int items = split.begin(n, t + 1, team) - split.begin(n, t, team);
    seconds[t] = items * cost[t];
    split.record(t, team, seconds[t], items);
  }
  split.rebalance();
  return seconds;
}

}  // namespace

TEST(ThreadSplit, StartsEvenAndCoversAllItems) {
  ThreadSplit split;
  split.prepare(2);
  EXPECT_EQ(split.begin(1001, 0, 2), 0);
  EXPECT_EQ(split.begin(1001, 1, 2), 500);  // as share_begin
  EXPECT_EQ(split.begin(1001, 2, 2), 1001);
  // A team other than the one prepared for gets the even shares.
  EXPECT_EQ(split.begin(900, 1, 3), 300);
  EXPECT_EQ(split.begin(900, 2, 3), 600);
}

TEST(ThreadSplit, ASlowerThreadGetsAProportionallySmallerRange) {
  // Thread 0 takes 1.5 times as long per item as thread 1: balanced, it has 40 % of the items.
  ThreadSplit split;
  split.prepare(2);
  std::vector<double> seconds;
  for (int step = 0; step < 200; ++step) seconds = one_step(split, 10000, {3e-8, 2e-8});
  EXPECT_NEAR(split.boundary(1), 0.4, 0.002);
  EXPECT_NEAR(seconds[0] / seconds[1], 1.0, 0.01);
}

TEST(ThreadSplit, FollowsAChangeOfSpeedAndStaysPutWhenEven) {
  ThreadSplit split;
  split.prepare(2);
  for (int step = 0; step < 200; ++step) one_step(split, 10000, {2e-8, 2e-8});
  EXPECT_NEAR(split.boundary(1), 0.5, 1e-9);
  for (int step = 0; step < 300; ++step) one_step(split, 10000, {2e-8, 4e-8});  // thread 1 slows
  EXPECT_NEAR(split.boundary(1), 2.0 / 3.0, 0.003);
}

TEST(ThreadSplit, NoRangeFallsBelowAQuarterOfAnEvenShare) {
  ThreadSplit split;
  split.prepare(2);
  for (int step = 0; step < 300; ++step) one_step(split, 10000, {1e-6, 1e-9});
  // Shares 1/8 (the floor) and 1, renormalised: 1/9 and 8/9.
  EXPECT_NEAR(split.boundary(1), 1.0 / 9.0, 1e-3);
  EXPECT_GT(split.begin(10000, 1, 2), 0);
}

TEST(ThreadSplit, ThreeThreadsBalance) {
  ThreadSplit split;
  split.prepare(3);
  std::vector<double> seconds;
  for (int step = 0; step < 300; ++step) seconds = one_step(split, 30000, {1e-8, 2e-8, 4e-8});
  // Speeds 4 : 2 : 1 of 7.
  EXPECT_NEAR(split.boundary(1), 4.0 / 7.0, 0.003);
  EXPECT_NEAR(split.boundary(2), 6.0 / 7.0, 0.003);
  EXPECT_NEAR(seconds[0] / seconds[2], 1.0, 0.02);
}

TEST(ThreadSplit, AStepWithoutTimesOrItemsLeavesTheRanges) {
  ThreadSplit split;
  split.prepare(2);
  split.record(0, 2, 1e-3, 500);
  split.record(1, 2, 0.0, 500);  // no time measured
  split.rebalance();
  EXPECT_EQ(split.boundary(1), 0.5);
  split.record(0, 2, 1e-3, 0);  // an empty range
  split.record(1, 2, 1e-3, 1000);
  split.rebalance();
  EXPECT_EQ(split.boundary(1), 0.5);
  split.rebalance();  // nothing recorded since the last
  EXPECT_EQ(split.boundary(1), 0.5);
}
