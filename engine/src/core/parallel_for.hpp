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

// Below this many elements a loop stays on the calling thread: a team costs more than it saves.
inline constexpr std::int64_t kParallelFrom = 2048;

inline int team_size(int threads, std::int64_t n) { return n >= kParallelFrom ? threads : 1; }

// Calls body(i) for i in [0, n) on `threads` threads, statically scheduled.
template <class Body>
void parallel_for(int threads, std::int64_t n, Body&& body) {
#pragma omp parallel for schedule(static) num_threads(team_size(threads, n))
  for (std::int64_t i = 0; i < n; ++i) body(i);
}

// Splits [0, n) into contiguous chunks, one per thread, and calls
// body(chunk, begin, end); returns the chunk count so that the caller can combine per-chunk
// partial results in chunk order.
template <class Body>
int parallel_chunks(int threads, std::int64_t n, Body&& body) {
  const int chunks =
      std::max<int>(1, static_cast<int>(std::min<std::int64_t>(team_size(threads, n), n)));
#pragma omp parallel for schedule(static, 1) num_threads(chunks)
  for (int c = 0; c < chunks; ++c) body(c, n * c / chunks, n * (c + 1) / chunks);
  return chunks;
}

}  // namespace powderdem
