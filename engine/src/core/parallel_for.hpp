#pragma once
// The engine's loops over particles and contacts, spread over the calling thread's team
// (core/thread_team.hpp). Every loop
// writes each output element from exactly one iteration, and reductions combine per-chunk
// results in chunk order with operations that do not depend on grouping (integer sums, maxima
// with the first index winning ties): the bits never depend on the thread count.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/thread_team.hpp"

namespace powderdem {

// Marks a loop body given to parallel_for to be inlined into the loop. Left to itself, GCC calls a
// large body once per element, which made the contact pass 1.5 times slower than a plain loop.
#define POWDERDEM_LOOP_BODY __attribute__((always_inline))

// Below this many elements a loop stays on the calling thread: a team costs more than it saves.
inline constexpr std::int64_t kParallelFrom = 2048;

inline int team_size(int threads, std::int64_t n) { return n >= kParallelFrom ? threads : 1; }

// Chunk `chunk` of [0, n) split into `chunks` contiguous parts.
struct IndexRange {
  std::int64_t begin;
  std::int64_t end;
};
inline IndexRange chunk_range(std::int64_t n, int chunk, int chunks) {
  return {n * chunk / chunks, n * (chunk + 1) / chunks};
}

// parallel_for calls body(i) for i in [0, n) on `threads` threads, statically scheduled. Each
// thread runs a plain loop over its own contiguous range, on its own copy of the body (a
// closure of references): GCC keeps the copy's references in registers, whereas a loop written
// inside an OpenMP region reached every capture through the region's shared data and ran 1.6
// times slower. One thread runs the loop in the caller.
template <class Body>
void run_range(Body body, IndexRange range) {
  for (std::int64_t i = range.begin; i < range.end; ++i) body(i);
}

// Calls body(chunk) for chunk in [0, chunks), each on its own thread of the caller's team.
template <class Body>
void for_each_chunk(int chunks, const Body& body) {
  ThreadTeam* team = chunks > 1 ? ThreadTeam::of_this_thread() : nullptr;
  if (team == nullptr) {
    for (int chunk = 0; chunk < chunks; ++chunk) body(chunk);
    return;
  }
  team->run(
      chunks,
      [](const void* context, int chunk) {
        Body own = *static_cast<const Body*>(context);  // see run_range
        own(chunk);
      },
      &body);
}

template <class Body>
void parallel_for(int threads, std::int64_t n, const Body& body) {
  const int team = team_size(threads, n);
  for_each_chunk(team, [&](int part) { run_range(body, chunk_range(n, part, team)); });
}

// How many chunks parallel_chunks splits n elements into.
inline int chunk_count(int threads, std::int64_t n) {
  return std::max<int>(1, static_cast<int>(std::min<std::int64_t>(team_size(threads, n), n)));
}

// Splits [0, n) into chunk_count(threads, n) contiguous chunks and calls body(chunk, begin, end)
// for each; returns the chunk count, so that the caller can combine per-chunk partial results in
// chunk order.
template <class Body>
int parallel_chunks(int threads, std::int64_t n, const Body& body) {
  const int chunks = chunk_count(threads, n);
  for_each_chunk(chunks, [&](int chunk) {
    const IndexRange range = chunk_range(n, chunk, chunks);
    body(chunk, range.begin, range.end);
  });
  return chunks;
}

// The smallest i in [0, n) for which test(i) holds, or n. Each chunk stops at its own first hit
// and the earliest chunk's hit wins: the same answer for any thread count.
template <class Test>
std::int64_t parallel_find_first(int threads, std::int64_t n, const Test& test) {
  auto first_in = [&test](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      if (test(i)) return i;
    }
    return end;
  };
  if (chunk_count(threads, n) == 1) return first_in(0, n);  // no scratch on the serial path
  std::vector<std::int64_t> hit(static_cast<std::size_t>(chunk_count(threads, n)), n);
  const int chunks =
      parallel_chunks(threads, n, [&](int chunk, std::int64_t begin, std::int64_t end) {
        const std::int64_t i = first_in(begin, end);
        if (i < end) hit[chunk] = i;
      });
  return *std::min_element(hit.begin(), hit.begin() + chunks);
}

}  // namespace powderdem
