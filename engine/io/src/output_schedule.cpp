#include "powderdem/io/output_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace powderdem::io {

namespace {

void require_valid(const OutputSettings& settings) {
  auto require = [](double interval_s, const char* name) {
    if (!(interval_s > 0.0)) {
      throw std::invalid_argument(std::string("output ") + name + " must be > 0 s, got " +
                                  std::to_string(interval_s));
    }
  };
  require(settings.snapshot_interval_s, "snapshot_interval_s");
  require(settings.series_interval_s, "series_interval_s");
}

// Simulated time accumulates dt step by step, so it lands on a due time only to rounding; half a
// step of slack picks the step nearest it, as Simulation::finished() does for the end time.
double reached_s(const Simulation& sim) { return sim.time_s() + 0.5 * sim.dt_s(); }

}  // namespace

double OutputRecorder::Cadence::next_s() const {
  return anchor_s + static_cast<double>(count) * interval_s;
}

bool OutputRecorder::Cadence::due(const Simulation& sim) const {
  return reached_s(sim) >= next_s();
}

std::int64_t OutputRecorder::Cadence::steps_until_due(const Simulation& sim) const {
  // An infinite interval is never due; the cap keeps the conversion defined.
  constexpr double kNever = static_cast<double>(std::numeric_limits<std::int64_t>::max() / 2);
  const double steps = std::ceil((next_s() - sim.time_s()) / sim.dt_s() - 0.5);
  return static_cast<std::int64_t>(std::clamp(steps, 1.0, kNever));
}

void OutputRecorder::Cadence::restart(double time_s) {
  anchor_s = time_s;
  count = 1;
}

void OutputRecorder::Cadence::written(const Simulation& sim) {
  last_step = sim.step_index();
  // Due times the driver stepped over are skipped: the state they would have shown is gone.
  const double reached = reached_s(sim);
  const double passed = std::floor((reached - anchor_s) / interval_s);
  if (passed >= static_cast<double>(count)) count = static_cast<std::int64_t>(passed);
  while (next_s() <= reached) ++count;
}

OutputRecorder::OutputRecorder(RunFile& file, OutputSettings settings) : file_(file) {
  require_valid(settings);
  snapshots_.interval_s = settings.snapshot_interval_s;
  series_.interval_s = settings.series_interval_s;
}

void OutputRecorder::start(const Simulation& sim) {
  started_ = true;
  last_time_s_ = sim.time_s();
  phase_ = sim.phase();
  file_.record_event(sim.time_s(), "phase", phase_name(phase_));
  snapshots_.restart(sim.time_s());
  series_.restart(sim.time_s());
  write_snapshot(sim);
  write_series(sim);
}

void OutputRecorder::observe(const Simulation& sim) {
  if (!started_) throw std::logic_error("OutputRecorder::observe() called before start()");
  last_time_s_ = sim.time_s();
  note_phase(sim);
  if (snapshots_.due(sim)) write_snapshot(sim);
  if (series_.due(sim)) write_series(sim);
}

std::int64_t OutputRecorder::steps_until_due(const Simulation& sim) const {
  return std::min(snapshots_.steps_until_due(sim), series_.steps_until_due(sim));
}

void OutputRecorder::set_settings(OutputSettings settings) {
  require_valid(settings);
  if (settings.snapshot_interval_s != snapshots_.interval_s) {
    snapshots_.interval_s = settings.snapshot_interval_s;
    snapshots_.restart(last_time_s_);
  }
  if (settings.series_interval_s != series_.interval_s) {
    series_.interval_s = settings.series_interval_s;
    series_.restart(last_time_s_);
  }
}

void OutputRecorder::finish(const Simulation& sim) {
  if (!started_) throw std::logic_error("OutputRecorder::finish() called before start()");
  last_time_s_ = sim.time_s();
  note_phase(sim);
  if (snapshots_.last_step != sim.step_index()) write_snapshot(sim);
  if (series_.last_step != sim.step_index()) write_series(sim);
  file_.flush();
}

void OutputRecorder::note_phase(const Simulation& sim) {
  if (sim.phase() == phase_) return;
  phase_ = sim.phase();
  file_.record_event(sim.time_s(), "phase", phase_name(phase_));
}

void OutputRecorder::write_snapshot(const Simulation& sim) {
  file_.write_snapshot(sim);
  snapshots_.written(sim);
}

void OutputRecorder::write_series(const Simulation& sim) {
  file_.append_series(sim.diagnostics());
  series_.written(sim);
}

}  // namespace powderdem::io
