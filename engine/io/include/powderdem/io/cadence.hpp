#pragma once
// A periodic schedule in simulated time: output due at anchor + k x interval, k = 1, 2, ...
// Simulated time accumulates dt step by step, so it lands on a due time only to rounding; a due
// time counts as reached at the step nearest it (within half a step), as Simulation::finished()
// does for the end time. Shared by the run files' OutputRecorder and the server's stream.

#include <cstdint>
#include <limits>

namespace powderdem::io {

// The rounding rule for one target time: reached at the step nearest it.
inline bool reached(double target_s, double time_s, double dt_s) {
  return time_s + 0.5 * dt_s >= target_s;
}
// Steps from time_s to the step nearest target_s; >= 1 (also for a target already reached).
std::int64_t steps_until(double target_s, double time_s, double dt_s);

class Cadence {
 public:
  // interval_s > 0; infinity: never due.
  explicit Cadence(double interval_s = std::numeric_limits<double>::infinity())
      : interval_s_(interval_s) {}

  double interval_s() const { return interval_s_; }
  double next_s() const { return anchor_s_ + static_cast<double>(count_) * interval_s_; }
  bool due(double time_s, double dt_s) const { return reached(next_s(), time_s, dt_s); }
  // Steps from time_s until the next due time; >= 1.
  std::int64_t steps_until_due(double time_s, double dt_s) const {
    return steps_until(next_s(), time_s, dt_s);
  }
  // Counts anew from time_s, with a new interval.
  void restart(double time_s, double interval_s);
  // Output was written at time_s: the next due time is the first still ahead (due times a driver
  // stepped over are skipped; the state they would have shown is gone).
  void written(double time_s, double dt_s);

 private:
  double interval_s_;
  double anchor_s_ = 0.0;
  std::int64_t count_ = 1;
};

}  // namespace powderdem::io
