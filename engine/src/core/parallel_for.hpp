#pragma once
// The engine's loops over particles and contacts, spread over threads with OpenMP. Every loop
// writes each output element from exactly one iteration, and reductions combine per-chunk
// results in chunk order with operations that do not depend on grouping (integer sums, maxima
// with the first index winning ties): the bits never depend on the thread count.

#include <algorithm>
#include <cstdint>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace powderdem {

// Marks a loop body given to parallel_for to be inlined into the loop. Left to itself, GCC calls a
// large body once per element, which made the contact pass 1.5 times slower than a plain loop.
#define POWDERDEM_LOOP_BODY __attribute__((always_inline))

// Below this many elements a loop stays on the calling thread: a team costs more than it saves.
inline constexpr std::int64_t kParallelFrom = 2048;

inline int team_size(int threads, std::int64_t n) { return n >= kParallelFrom ? threads : 1; }

// Calls body(i) for i in [0, n) on `threads` threads, statically scheduled.
// On one thread the loop stays in the caller, where the compiler optimises it as a plain loop
// (an OpenMP region is outlined into a function of its own even for a team of one).
template <class Body>
void parallel_for(int threads, std::int64_t n, Body&& body) {
  const int team = team_size(threads, n);
  if (team == 1) {
    for (std::int64_t i = 0; i < n; ++i) body(i);
    return;
  }
#pragma omp parallel for schedule(static) num_threads(team)
  for (std::int64_t i = 0; i < n; ++i) body(i);
}

// How many chunks parallel_chunks splits n elements into.
inline int chunk_count(int threads, std::int64_t n) {
  return std::max<int>(1, static_cast<int>(std::min<std::int64_t>(team_size(threads, n), n)));
}

// Calls body(chunk) for chunk in [0, chunks), each on its own thread.
template <class Body>
void for_each_chunk(int chunks, Body&& body) {
  if (chunks == 1) {
    body(0);
    return;
  }
#pragma omp parallel for schedule(static, 1) num_threads(chunks)
  for (int chunk = 0; chunk < chunks; ++chunk) body(chunk);
}

// Splits [0, n) into chunk_count(threads, n) contiguous chunks and calls body(chunk, begin, end)
// for each; returns the chunk count, so that the caller can combine per-chunk partial results in
// chunk order.
template <class Body>
int parallel_chunks(int threads, std::int64_t n, Body&& body) {
  const int chunks = chunk_count(threads, n);
  for_each_chunk(chunks,
                 [&](int chunk) { body(chunk, n * chunk / chunks, n * (chunk + 1) / chunks); });
  return chunks;
}

}  // namespace powderdem
