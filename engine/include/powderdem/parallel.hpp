#pragma once
// How many threads the engine's passes may use. Results do not depend on it: every pass writes
// each output element from one thread in a fixed order, so any count gives the same bits.

namespace powderdem {

// The most threads a run may ask for: more than any machine has cores is a typo, not a request.
inline constexpr int kMaxThreads = 1024;

// OpenMP's default team size: OMP_NUM_THREADS when set, else every core. 1 without OpenMP.
int max_threads();

// `requested` threads, 0 meaning max_threads(); never fewer than 1.
int resolve_threads(int requested);

}  // namespace powderdem
