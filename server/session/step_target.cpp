#include "session/step_target.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "powderdem/io/cadence.hpp"
#include "protocol/status.hpp"
#include "protocol/validation.hpp"

namespace powderdem::server {

namespace {

// Phases in the order a run with a blade goes through them.
int rank(Phase phase) {
  switch (phase) {
    case Phase::kSettle: return 0;
    case Phase::kSpread: return 1;
    case Phase::kRelax: return 2;
    case Phase::kRun: return 3;
  }
  return 3;
}

}  // namespace

std::int64_t steps_until_time(const Simulation& sim, double time_s) {
  // The rounding rule of the run files' and the stream's due times.
  return io::steps_until(time_s, sim.time_s(), sim.dt_s());
}

StepTarget StepTarget::from_request(const v1::StepRequest& request, const Simulation& sim) {
  StepTarget target;
  switch (request.target_case()) {
    case v1::StepRequest::kSteps:
      if (request.steps() <= 0) {
        throw_invalid("step.steps", "must be > 0, got " + std::to_string(request.steps()));
      }
      if (request.steps() > std::numeric_limits<std::int64_t>::max() / 2 - sim.step_index()) {
        throw_invalid("step.steps", "too large");
      }
      target.kind_ = Kind::kSteps;
      target.end_step_ = sim.step_index() + request.steps();
      return target;
    case v1::StepRequest::kUntilTimeS:
      target.kind_ = Kind::kTime;
      target.time_s_ = require_finite(request.until_time_s(), "step.until_time_s");
      return target;
    case v1::StepRequest::kUntilPhaseEnd: {
      const bool has_blade = sim.config().blade.has_value();
      for (const Phase phase : {Phase::kSettle, Phase::kSpread, Phase::kRelax, Phase::kRun}) {
        if (request.until_phase_end() != phase_name(phase)) continue;
        if (has_blade == (phase == Phase::kRun)) {
          throw_invalid("step.until_phase_end",
                        has_blade ? "a scene with a blade has no phase 'run'"
                                  : "a scene without blade has only the phase 'run'");
        }
        target.kind_ = Kind::kPhaseEnd;
        target.phase_ = phase;
        return target;
      }
      throw_invalid("step.until_phase_end", "unknown phase '" + request.until_phase_end() +
                                                "': settle, spread, relax (with a blade) or run");
    }
    case v1::StepRequest::TARGET_NOT_SET: break;
  }
  throw_invalid("step", "give one of steps, until_time_s or until_phase_end");
}

bool StepTarget::reached(const Simulation& sim) const {
  switch (kind_) {
    case Kind::kSteps: return sim.step_index() >= end_step_;
    case Kind::kTime: return io::reached(time_s_, sim.time_s(), sim.dt_s());
    // "run" never ends by itself: the end time stops it.
    case Kind::kPhaseEnd: return phase_ != Phase::kRun && rank(sim.phase()) > rank(phase_);
  }
  return true;
}

std::int64_t StepTarget::steps_left(const Simulation& sim) const {
  constexpr std::int64_t kUnbounded = std::numeric_limits<std::int64_t>::max() / 2;
  switch (kind_) {
    case Kind::kSteps: return std::max<std::int64_t>(1, end_step_ - sim.step_index());
    case Kind::kTime: return steps_until_time(sim, time_s_);
    case Kind::kPhaseEnd: {
      const auto& blade = sim.config().blade;
      if (sim.phase() == Phase::kSettle) {
        // The blade starts at a known time; step to just before it, then singly.
        return std::max<std::int64_t>(1, steps_until_time(sim, blade->start_time_s) - 1);
      }
      if (sim.phase() == Phase::kSpread && phase_ == Phase::kSpread && blade->speed_m_per_s > 0.0) {
        const double to_stop_m = blade->stop_x_m - sim.blade_front_x_m();
        const double steps = std::floor(to_stop_m / (blade->speed_m_per_s * sim.dt_s())) - 1.0;
        return static_cast<std::int64_t>(std::clamp(steps, 1.0, static_cast<double>(kUnbounded)));
      }
      // Relax and run end only with the run, which the end time bounds.
      return kUnbounded;
    }
  }
  return 1;
}

std::string StepTarget::describe() const {
  std::ostringstream out;
  switch (kind_) {
    case Kind::kSteps: out << "step " << end_step_; break;
    case Kind::kTime: out << "t = " << time_s_ << " s"; break;
    case Kind::kPhaseEnd: out << "the end of phase " << phase_name(phase_); break;
  }
  return out.str();
}

}  // namespace powderdem::server
