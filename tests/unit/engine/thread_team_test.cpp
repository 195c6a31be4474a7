// The thread team behind every parallel loop: each chunk runs once, on a thread of its own, chunk
// 0 on the caller; a loop inside a loop runs serially; members asleep after a pause wake for the
// next call; threads that lead teams of their own do not disturb each other.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/parallel_for.hpp"
#include "core/thread_team.hpp"

namespace powderdem {
namespace {

struct ChunkRecord {
  std::vector<int> runs;
  std::vector<std::thread::id> thread;
};

ChunkRecord run_chunks(int chunks) {
  ChunkRecord record{std::vector<int>(chunks, 0), std::vector<std::thread::id>(chunks)};
  for_each_chunk(chunks, [&](int chunk) {
    ++record.runs[chunk];
    record.thread[chunk] = std::this_thread::get_id();
  });
  return record;
}

TEST(ThreadTeam, RunsEveryChunkOnceEachOnAThreadOfItsOwnTheFirstOnTheCaller) {
  for (const int chunks : {2, 3, 5, 2}) {  // the team grows, and a smaller call after it
    const ChunkRecord record = run_chunks(chunks);
    EXPECT_EQ(record.runs, std::vector<int>(chunks, 1)) << chunks << " chunks";
    EXPECT_EQ(record.thread[0], std::this_thread::get_id());
    EXPECT_EQ(std::set<std::thread::id>(record.thread.begin(), record.thread.end()).size(),
              static_cast<std::size_t>(chunks));
  }
}

TEST(ThreadTeam, ManyCallsInARowEachSeeTheWorkOfTheOneBefore) {
  // Each call's chunks read what every chunk of the call before wrote: a missed hand-over
  // (a member running late, or a generation skipped) shows as a wrong sum.
  constexpr int kChunks = 3;
  std::vector<std::int64_t> value(kChunks, 1);
  for (int call = 0; call < 5000; ++call) {
    std::vector<std::int64_t> next(kChunks);
    for_each_chunk(kChunks, [&](int chunk) {
      std::int64_t sum = 0;
      for (const std::int64_t v : value) sum += v;
      next[chunk] = (sum + chunk) % 1000003;
    });
    value = next;
  }
  std::vector<std::int64_t> expected(kChunks, 1);
  for (int call = 0; call < 5000; ++call) {
    std::int64_t sum = 0;
    for (const std::int64_t v : expected) sum += v;
    for (int chunk = 0; chunk < kChunks; ++chunk) expected[chunk] = (sum + chunk) % 1000003;
  }
  EXPECT_EQ(value, expected);
}

TEST(ThreadTeam, WhatAChunkThrowsReachesTheCallerOnceEveryChunkHasRun) {
  // On a member (chunks 2 and 3: the first is rethrown) and on the caller (chunk 0, which wins);
  // the team then runs the next call as usual.
  for (const std::vector<int>& throwing : {std::vector<int>{2, 3}, std::vector<int>{0, 1}}) {
    std::vector<std::atomic<int>> runs(4);
    try {
      for_each_chunk(4, [&](int chunk) {
        ++runs[chunk];
        if (std::find(throwing.begin(), throwing.end(), chunk) != throwing.end()) {
          throw std::runtime_error("chunk " + std::to_string(chunk));
        }
      });
      ADD_FAILURE() << "nothing thrown";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "chunk " + std::to_string(throwing.front()));
    }
    for (int chunk = 0; chunk < 4; ++chunk) EXPECT_EQ(runs[chunk], 1) << "chunk " << chunk;
    EXPECT_EQ(run_chunks(4).runs, std::vector<int>(4, 1));
  }
}

TEST(ThreadTeam, MembersAsleepAfterAPauseWakeForTheNextCall) {
  run_chunks(2);
  for (int pause = 0; pause < 3; ++pause) {
    // Longer than any spin: the member sleeps, and the call must wake it.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(run_chunks(2).runs, std::vector<int>(2, 1));
  }
}

TEST(ThreadTeam, ALoopInsideALoopRunsSerially) {
  // On the caller (whose team is busy with the outer loop) and on the member alike, as OpenMP
  // runs nested regions by default.
  std::vector<std::vector<int>> inner(2, std::vector<int>(3, 0));
  for_each_chunk(2, [&](int outer) {
    const std::thread::id self = std::this_thread::get_id();
    for_each_chunk(3, [&](int chunk) {
      inner[outer][chunk] += std::this_thread::get_id() == self ? 1 : -100;
    });
  });
  EXPECT_EQ(inner, std::vector<std::vector<int>>(2, std::vector<int>(3, 1)));
  EXPECT_EQ(run_chunks(2).runs, std::vector<int>(2, 1));  // and the team works on after it
}

TEST(ThreadTeam, ThreadsLeadingTeamsOfTheirOwnGetTheirOwnResults) {
  constexpr std::int64_t kCount = 100000;
  std::vector<std::int64_t> sums(3, 0);
  std::vector<std::thread> leaders;
  for (int t = 0; t < 3; ++t) {
    leaders.emplace_back([&sums, t] {
      std::vector<std::int64_t> values(kCount);
      for (int repeat = 0; repeat < 200; ++repeat) {
        parallel_for(2, kCount, [&](std::int64_t i) { values[i] = i * (t + 1); });
      }
      for (const std::int64_t v : values) sums[t] += v;
    });  // each thread's team is joined as the thread ends
  }
  for (std::thread& leader : leaders) leader.join();
  for (int t = 0; t < 3; ++t) EXPECT_EQ(sums[t], (t + 1) * kCount * (kCount - 1) / 2);
}

}  // namespace
}  // namespace powderdem
