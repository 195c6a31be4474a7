// A loop's split follows the speed of the thread that runs each chunk: a window of calls later,
// each chunk's share of the elements is its thread's median rate over the window, so the chunks
// finish together. Calls slowed once in a while (a preempted thread) do not move it, moves
// smaller than the deadband are not made, and no thread is left without work.

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "core/chunk_balance.hpp"

namespace powderdem {
namespace {

constexpr std::int64_t kElements = 100'000;
constexpr int kWindow = 16;

// One call of a loop whose chunk c costs `seconds_per_element[c]` a element on its thread; the
// calls for which `slowed(call)` holds take `slowdown` times as long on chunk 0.
struct Feed {
  std::vector<double> seconds_per_element;
  int slowed_every = 0;  // every so many calls chunk 0 is slowed; 0: never
  double slowdown = 1.0;
  int call = 0;

  bool run(ChunkBalance& balance) {
    const int chunks = static_cast<int>(seconds_per_element.size());
    const std::vector<std::int64_t> first = balance.split(kElements, chunks);
    for (int c = 0; c < chunks; ++c) {
      double seconds = static_cast<double>(first[c + 1] - first[c]) * seconds_per_element[c];
      if (c == 0 && slowed_every > 0 && call % slowed_every == 0) seconds *= slowdown;
      balance.record(c, seconds);
    }
    ++call;
    return balance.update(first);
  }
  void run_windows(ChunkBalance& balance, int windows) {
    for (int k = 0; k < windows * kWindow; ++k) run(balance);
  }
};

TEST(ChunkBalance, StartsEqualAndMovesOnlyAtTheEndOfAWindow) {
  ChunkBalance balance(kWindow, 0.01);
  const std::vector<std::int64_t> first = balance.split(kElements, 2);
  EXPECT_EQ(first, (std::vector<std::int64_t>{0, kElements / 2, kElements}));
  Feed feed{{1e-9, 2e-9}};
  for (int k = 0; k < kWindow - 1; ++k) EXPECT_FALSE(feed.run(balance)) << k;
  EXPECT_TRUE(feed.run(balance));
  // Rates 1e9 and 5e8 elements a second: two thirds and one third.
  EXPECT_NEAR(balance.shares()[0], 2.0 / 3.0, 1e-12);
  EXPECT_EQ(balance.split(kElements, 2)[1], 66'667);
}

TEST(ChunkBalance, ChunksOnASlowerThreadGetFewerElementsUntilAllFinishTogether) {
  // Three threads, the second 1.3 times and the third 2 times slower than the first.
  ChunkBalance balance(kWindow, 0.01);
  Feed feed{{1e-9, 1.3e-9, 2e-9}};
  feed.run_windows(balance, 3);
  const std::vector<std::int64_t> first = balance.split(kElements, 3);
  std::vector<double> seconds(3);
  for (int c = 0; c < 3; ++c) {
    seconds[c] = static_cast<double>(first[c + 1] - first[c]) * feed.seconds_per_element[c];
  }
  EXPECT_NEAR(seconds[1] / seconds[0], 1.0, 1e-3);
  EXPECT_NEAR(seconds[2] / seconds[0], 1.0, 1e-3);
}

TEST(ChunkBalance, CallsSlowedNowAndThenDoNotMoveTheSplit) {
  // Chunk 0 three times slower in one call of four: the median call is a normal one.
  ChunkBalance balance(kWindow, 0.01);
  Feed feed{{1e-9, 1e-9}, 4, 3.0};
  feed.run_windows(balance, 4);
  EXPECT_DOUBLE_EQ(balance.shares()[0], 0.5);
}

TEST(ChunkBalance, MovesSmallerThanTheDeadbandAreNotMade) {
  ChunkBalance balance(kWindow, 0.02);
  Feed feed{{1e-9, 1.05e-9}};  // balanced: shares 0.5122 and 0.4878, 1.2 % from equal
  feed.run_windows(balance, 2);
  EXPECT_DOUBLE_EQ(balance.shares()[0], 0.5);
  Feed slower{{1e-9, 1.1e-9}};  // 2.4 % from equal
  slower.run_windows(balance, 1);
  EXPECT_NEAR(balance.shares()[0], 1.1 / 2.1, 1e-12);
}

TEST(ChunkBalance, AStalledThreadKeepsAQuarterOfAnEqualShare) {
  ChunkBalance balance(kWindow, 0.01);
  Feed feed{{1e-9, 1e-6}};
  feed.run_windows(balance, 2);
  EXPECT_DOUBLE_EQ(balance.shares()[1], 0.125);
  EXPECT_GT(balance.split(kElements, 2)[2] - balance.split(kElements, 2)[1], kElements / 10);
}

TEST(ChunkBalance, ANewChunkCountStartsEqualAgain) {
  ChunkBalance balance(kWindow, 0.01);
  Feed feed{{1e-9, 2e-9}};
  feed.run_windows(balance, 1);
  ASSERT_NE(balance.shares()[0], 0.5);
  EXPECT_EQ(balance.split(kElements, 3)[1], kElements / 3);
  EXPECT_EQ(balance.split(30, 1), (std::vector<std::int64_t>{0, 30}));
}

TEST(ChunkBalance, AnotherLoopIsSplitByTheSameShares) {
  ChunkBalance balance(kWindow, 0.01);
  Feed feed{{1e-9, 3e-9}};
  feed.run_windows(balance, 1);  // rates 1e9 and 3.3e8 elements a second: shares 0.75 and 0.25
  std::vector<std::int64_t> first(3);
  balance.split_alike(1000, first);
  EXPECT_EQ(first, (std::vector<std::int64_t>{0, 750, 1000}));
  EXPECT_EQ(balance.split(kElements, 2)[1], 75'000);  // its own split is left as it was
}

TEST(ChunkBalance, ACallWithAnEmptyChunkTellsNothing) {
  ChunkBalance balance(2, 0.01);
  const std::vector<std::int64_t> first = balance.split(1, 2);  // one element: one chunk has none
  balance.record(0, 0.0);
  balance.record(1, 1e-6);
  EXPECT_FALSE(balance.update(first));
  EXPECT_FALSE(balance.update(first));
  EXPECT_DOUBLE_EQ(balance.shares()[0], 0.5);
}

TEST(ChunkBalance, ACallOverAnotherChunkCountStartsItOverEqual) {
  // The contact pass may run a split made before the thread count last changed.
  ChunkBalance balance(2, 0.01);
  balance.split(100, 2);
  const std::vector<std::int64_t> three{0, 10, 50, 100};
  std::vector<std::int64_t> ran(3, 0);
  for (int call = 0; call < 2; ++call) {
    for_each_balanced_chunk(balance, three, [&](int chunk, IndexRange range) {
      ran[chunk] += range.end - range.begin;
    });
  }
  EXPECT_EQ(ran, (std::vector<std::int64_t>{20, 80, 100}));
  EXPECT_EQ(balance.shares().size(), 3U);
  EXPECT_FALSE(balance.update(std::vector<std::int64_t>{0, 100}));  // a split of another count
}

TEST(ChunkBalance, ForcedSharesOverrideTheMeasuredOnesForTheirChunkCount) {
  ChunkBalance balance(kWindow, 0.01);
  ChunkBalance::force_shares({0.1, 0.9});
  EXPECT_EQ(balance.split(1000, 2)[1], 100);
  EXPECT_EQ(balance.split(999, 3)[1], 333);  // another count: its own shares
  ChunkBalance::force_shares({});
  EXPECT_EQ(balance.split(1000, 2)[1], 500);
}

}  // namespace
}  // namespace powderdem
