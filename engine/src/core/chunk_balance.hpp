#pragma once
// Contiguous chunks of a loop sized to how fast each thread of the team gets through its own.
// The two vCPUs of the benchmark VM were at times up to 30 % apart in speed (the same one-thread
// run, pinned to one or the other: docs/benchmarks.md, "Eighth pass"), and the cores a server
// shares between runs differ by whatever else runs on them: with equal chunks the faster thread
// waits for the slower every call. A balance times each chunk, and every window of calls moves
// the split so that each chunk's share of the elements follows its thread's median rate. Only the
// split changes: every loop split this way writes each element from one iteration and combines
// per-chunk results with operations whose outcome does not depend on where the chunks meet, so
// the bits are the same for any split (tests/unit/engine/thread_count_test.cpp).

#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "core/parallel_for.hpp"

namespace powderdem {

class ChunkBalance {
 public:
  // `window`: the calls whose rates decide each move; `deadband`: the smallest move of a share
  // worth making (a loop whose split costs work to change moves less often).
  ChunkBalance(int window, double deadband) : window_(window), deadband_(deadband) {}

  // The first element of each of `chunks` chunks of n, then n. The shares start equal and are
  // reset to equal when the chunk count changes.
  std::vector<std::int64_t> split(std::int64_t n, int chunks);
  // Another loop's n elements split by the same shares into `first`, for as many chunks.
  void split_alike(std::int64_t n, std::vector<std::int64_t>& first) const;

  // Before a call of `chunks` chunks: starts over, equal, if the count changed since.
  void prepare(int chunks) {
    if (static_cast<int>(shares_.size()) != chunks) reset(chunks);
  }
  // Chunk `chunk` of the call took `seconds`; each chunk records from its own thread.
  void record(int chunk, double seconds) {
    timings_[static_cast<std::size_t>(chunk)].seconds = seconds;
  }
  // After every chunk of a call over the split `first` (the split it ran, which need not be the
  // last one made) recorded: notes each chunk's rate, and once a window is full moves the shares
  // to the chunks' median rates. Returns whether the shares moved.
  bool update(std::span<const std::int64_t> first);

  const std::vector<double>& shares() const { return shares_; }
  std::int64_t moves() const { return moves_; }

  // Tests: every balance splits by these shares (for their chunk count) instead of its own;
  // empty restores measuring.
  static void force_shares(std::vector<double> shares);

 private:
  struct alignas(64) Timing {  // a cache line each: the chunks write theirs at the same time
    double seconds = 0.0;
  };
  void reset(int chunks);
  const std::vector<double>& shares_in_use() const;

  int window_;
  double deadband_;
  std::vector<double> shares_;              // per chunk, summing to 1
  std::vector<Timing> timings_;             // of the last call
  std::vector<std::vector<double>> rates_;  // per chunk, elements per second in this window
  int calls_ = 0;                           // noted in this window
  std::int64_t moves_ = 0;
};

// Runs body(chunk, range) on each chunk of a split `first` (the first element of each chunk,
// then the element count) on the caller's team.
template <class Body>
void for_each_split_chunk(std::span<const std::int64_t> first, const Body& body) {
  for_each_chunk(static_cast<int>(first.size()) - 1, [&](int chunk) {
    body(chunk, IndexRange{first[chunk], first[chunk + 1]});
  });
}

// Runs body(chunk, range) on each chunk of `first` (a split from ChunkBalance::split) on the
// caller's team, times each chunk into `balance`, and updates it; returns whether its shares
// moved. One chunk runs untimed and leaves the balance alone.
template <class Body>
bool for_each_balanced_chunk(ChunkBalance& balance, std::span<const std::int64_t> first,
                             const Body& body) {
  const int chunks = static_cast<int>(first.size()) - 1;
  if (chunks == 1) {
    body(0, IndexRange{first[0], first[1]});
    return false;
  }
  balance.prepare(chunks);
  for_each_chunk(chunks, [&](int chunk) {
    const auto start = std::chrono::steady_clock::now();
    body(chunk, IndexRange{first[chunk], first[chunk + 1]});
    balance.record(chunk,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  });
  return balance.update(first);
}

}  // namespace powderdem
