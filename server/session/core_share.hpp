#pragma once
// How the runs share the machine's cores. Each run that is stepping takes an even share, and
// looks again at each chunk of steps: a run's results do not depend on its thread count, so the
// share may follow the number of stepping runs as they start and stop.

#include <atomic>

namespace powderdem::server {

// floor(cores / stepping_runs), at least 1, and at most `cap` when cap > 0.
int threads_per_run(int cores, int stepping_runs, int cap);

// Shared by every worker; lock-free, so that no run waits on another to learn its share.
class CoreShare {
 public:
  // `cap` 0: no cap beyond the cores.
  CoreShare(int cores, int cap) : cores_(cores), cap_(cap) {}
  CoreShare(const CoreShare&) = delete;
  CoreShare& operator=(const CoreShare&) = delete;

  int threads_per_run() const;

 private:
  friend class SteppingSlot;

  const int cores_;
  const int cap_;
  std::atomic<int> stepping_runs_ = 0;
};

// Counts one run among the stepping runs while it holds the slot, and stops counting it when
// the slot goes, however the run ends.
class SteppingSlot {
 public:
  explicit SteppingSlot(CoreShare& share) : share_(share) {}
  ~SteppingSlot() { hold(false); }
  SteppingSlot(const SteppingSlot&) = delete;
  SteppingSlot& operator=(const SteppingSlot&) = delete;

  void hold(bool stepping);

 private:
  CoreShare& share_;
  bool held_ = false;
};

}  // namespace powderdem::server
