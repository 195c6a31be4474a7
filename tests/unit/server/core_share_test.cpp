#include "session/core_share.hpp"

#include <gtest/gtest.h>

namespace powderdem::server {
namespace {

TEST(ThreadsPerRun, AnEvenShareRoundedDownAtLeastOneAndAtMostTheCap) {
  struct Case {
    int cores, stepping_runs, cap, threads;
  };
  const Case cases[] = {
      {16, 1, 0, 16}, {16, 2, 0, 8}, {16, 3, 0, 5}, {16, 16, 0, 1},  // even, rounded down
      {4, 9, 0, 1},   {1, 2, 0, 1},  {4, 9, 2, 1},                   // never below one thread
      {8, 0, 0, 8},                                                  // none stepping yet: one
      {16, 1, 4, 4},  {16, 2, 4, 4}, {16, 8, 4, 2}, {2, 1, 4, 2},    // the cap
  };
  for (const Case& c : cases) {
    EXPECT_EQ(threads_per_run(c.cores, c.stepping_runs, c.cap), c.threads)
        << c.cores << " cores, " << c.stepping_runs << " stepping runs, cap " << c.cap;
  }
}

TEST(CoreShare, CountsEachSteppingSlotOnceUntilItGoes) {
  CoreShare share(8, 0);
  {
    SteppingSlot first(share);
    SteppingSlot second(share);
    SteppingSlot idle(share);
    first.hold(true);
    second.hold(true);
    second.hold(true);
    idle.hold(false);
    EXPECT_EQ(share.threads_per_run(), 4);
    second.hold(false);
    EXPECT_EQ(share.threads_per_run(), 8);
    second.hold(true);
  }  // runs that end while stepping hand their share back
  SteppingSlot later(share);
  later.hold(true);
  EXPECT_EQ(share.threads_per_run(), 8);
}

}  // namespace
}  // namespace powderdem::server
