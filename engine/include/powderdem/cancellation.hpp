#pragma once
// Stopping a long construction from another thread. A server builds a Simulation on a run's own
// thread; inserting particles can take long (a random box that cannot reach its target volume
// tries max_attempts times), and a client deleting the run, or the server stopping, must not
// wait for it. The caller puts a flag in scope on the constructing thread; insertion looks at it
// between attempts and throws CancelledError once it is set. Without a scope nothing is checked.

#include <atomic>
#include <stdexcept>

namespace powderdem {

class CancelledError : public std::runtime_error {
 public:
  CancelledError() : std::runtime_error("cancelled") {}
};

// While alive, work on this thread stops at its next check once `cancelled` is true.
class CancellationScope {
 public:
  explicit CancellationScope(const std::atomic<bool>& cancelled);
  ~CancellationScope();
  CancellationScope(const CancellationScope&) = delete;
  CancellationScope& operator=(const CancellationScope&) = delete;

 private:
  const std::atomic<bool>* outer_;
};

// Throws CancelledError when the innermost scope on this thread has been cancelled.
void throw_if_cancelled();

}  // namespace powderdem
