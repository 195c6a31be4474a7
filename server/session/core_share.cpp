#include "session/core_share.hpp"

#include <algorithm>

namespace powderdem::server {

int threads_per_run(int cores, int stepping_runs, int cap) {
  const int share = std::max(1, cores / std::max(1, stepping_runs));
  return cap > 0 ? std::min(share, cap) : share;
}

int CoreShare::threads_per_run() const {
  // Relaxed: a count a chunk late only makes one chunk's share a little off.
  return server::threads_per_run(cores_, stepping_runs_.load(std::memory_order_relaxed), cap_);
}

void SteppingSlot::hold(bool stepping) {
  if (stepping == held_) return;
  held_ = stepping;
  share_.stepping_runs_.fetch_add(stepping ? 1 : -1, std::memory_order_relaxed);
}

}  // namespace powderdem::server
