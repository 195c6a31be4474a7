#pragma once
// The engine's facade: a Simulation owns the particles, the contact lists and the walls of one
// run, and advances them step by step. It knows nothing of files or sockets.

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/insertion_report.hpp"
#include "powderdem/state.hpp"
#include "powderdem/time_step.hpp"

namespace powderdem {

// The phases of a run, in the order a run goes through those it has (Simulation::phases()):
// "insertion", "settling", "relaxation", "spreading", "heating", "done". With a `phases` block
// (PhaseRules) they follow the state: docs/scenes.md, "Phases". Without one they follow the
// blade's timing: settling until blade.start_time_s, spreading while the blade travels, then
// heating (with heat transfer) or relaxation until the end time; without a blade, heating (with
// heat transfer) or settling. Insertion places every body before the first step, so it always
// ends at step 0. Done ends the run: Simulation::finished().
enum class Phase { kInsertion, kSettling, kRelaxation, kSpreading, kHeating, kDone };
std::string_view phase_name(Phase phase);
std::optional<Phase> phase_from_name(std::string_view name);

// Why the phase before a transition ended.
enum class PhaseCause {
  kStart,          // the run began (the first entry: insertion)
  kInserted,       // every body placed; value: the body count
  kMinTime,        // settling lasted phases.settling.min_time_s
  kKineticEnergy,  // value: the kinetic energy ratio, limit: the threshold
  kMaxTime,        // the phase lasted its max_time_s; value: last measure, limit: the threshold
  kBladeStart,     // the time reached blade.start_time_s (no phases block)
  kBladeStopped,   // the blade's front reached stop_x_m; value: its x
  kSteady,         // value: |dT_mean/dt| over the last window, limit: the threshold
  kEndTime,        // the time reached end_time_s
  kParameters,     // a parameter change (end_time_s raised past the time: the run goes on)
};

// "start", "inserted", "min_time", "kinetic_energy", "max_time", "blade_start", "blade_stopped",
// "steady", "end_time", "parameters".
std::string_view phase_cause_name(PhaseCause cause);

// One entry of the phase log: at `time_s`, after step `step`, the run left `from` for `phase`.
struct PhaseTransition {
  double time_s = 0.0;
  std::int64_t step = 0;
  Phase from = Phase::kInsertion;
  Phase phase = Phase::kInsertion;
  PhaseCause cause = PhaseCause::kStart;
  double value = 0.0;
  double limit = 0.0;
  // Why the phase before ended, in words, e.g. "relaxation ended: kinetic energy ratio 3.1e-07
  // <= 1e-06".
  std::string note() const;
};

// The force the bodies exert on one wall, summed over its contacts of the last force evaluation.
struct WallLoad {
  std::string name;  // the plane's name ("substrate", ...) or "blade"
  Vector3 force_n = Vector3::Zero();
  double heat_flow_w = 0.0;  // into the bodies through this wall, of the last thermal update
  double heat_in_j = 0.0;    // into the bodies through this wall since the start
};

// The heat books of a run with heat transfer, in J unless stated: nothing is created or lost, so
// content - initial content = from walls + from ambient - removed, to round-off.
struct HeatDiagnostics {
  double heat_content_j = 0.0;  // sum m (c_p T + L_f f(T)) over the bodies present
  double initial_heat_content_j = 0.0;
  double heat_from_walls_j = 0.0;    // through the walls, the substrate and the blade
  double heat_from_ambient_j = 0.0;  // by convection
  double heat_removed_j = 0.0;       // carried off by bodies that left the domain
  double substrate_heat_flow_w = 0.0;  // into the bodies, of the last thermal update
  double max_rate_per_s = 0.0;  // largest conductance / heat capacity of a body, last update
  std::int64_t updates = 0;     // thermal updates so far
  std::int64_t substeps = 0;    // extra parts of updates split for explicit stability
  bool mechanics_frozen = false;
  std::int64_t frozen_steps = 0;  // steps taken with mechanics frozen
  std::int64_t freezes = 0;

  double balance_error_j() const {
    return heat_content_j - initial_heat_content_j - heat_from_walls_j - heat_from_ambient_j +
           heat_removed_j;
  }
};

struct Diagnostics {
  double time_s = 0.0;
  std::int64_t step = 0;
  Phase phase = Phase::kSettling;
  double phase_start_time_s = 0.0;  // when the current phase began
  // With a phases block: the last relaxation check's (KE translational + rotational) /
  // (sum m |g| d_eq), and heating's last |dT_mean/dt| in K/s; NaN before the first.
  double kinetic_energy_ratio = std::numeric_limits<double>::quiet_NaN();
  double temperature_rate_k_per_s = std::numeric_limits<double>::quiet_NaN();
  std::int64_t body_count = 0;
  double kinetic_energy_j = 0.0;  // translational + rotational
  std::int64_t contact_count =
      0;  // sphere-sphere and sphere-wall contacts of the last force evaluation
  double max_overlap_ratio = 0.0;  // largest overlap / smaller radius
  double max_speed_m_per_s = 0.0;
  double mean_temperature_k = 0.0;
  double min_temperature_k = 0.0;
  double max_temperature_k = 0.0;
  double blade_front_x_m = 0.0;
  std::int64_t removed_past_end = 0;  // centres beyond Domain::removal_x_m
  std::int64_t removed_outside = 0;   // centres outside the non-periodic faces of the box
  std::int64_t neighbor_rebuilds = 0;
  std::vector<WallLoad> wall_loads;  // the planes in scene order, then the blade
  std::optional<HeatDiagnostics> heat;  // with heat transfer on
};

// Where a step's time goes: one entry per stage of the step.
struct StageTime {
  std::string name;
  double seconds = 0.0;
  std::int64_t runs = 0;
};

// How the contact pass's pairs are split between the threads, each thread's share sized to its
// measured speed (for the benchmarks): the shares in chunk order, and how often they moved. Empty
// where the last contact pass ran on one thread.
struct LoadBalance {
  std::vector<double> shares;
  std::int64_t moves = 0;
};

// Everything needed to continue a run bit for bit, as named flat arrays.
struct StateArchive {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> integers;
};

class Simulation {
 public:
  // Inserts the scene's particles; the config must have passed the scene validator.
  explicit Simulation(SimulationConfig config);
  // Continues a run saved with save_state(); `config` is the scene it ran with.
  Simulation(SimulationConfig config, const StateArchive& state);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // Advances `steps` time steps, or fewer when the phase machine reaches done (which ends the run;
  // further calls take no steps). Throws SimulationFailure when a guard trips; the simulation then
  // stays failed and refuses further steps.
  void step(std::int64_t steps);

  const SimulationConfig& config() const;
  double time_s() const;
  std::int64_t step_index() const;
  double dt_s() const;
  Phase phase() const;
  // The phases this run goes through, in order, from insertion to done (zero-length ones too).
  const std::vector<Phase>& phases() const;
  // Every phase entered so far, in order, from insertion at step 0; part of the saved state.
  const std::vector<PhaseTransition>& phase_transitions() const;
  // A bound for drivers that stop on a phase change: after fewer steps than this the phase is
  // certainly the current one; after exactly this many it may have changed. >= 1; about 2^62
  // when only the end time can end the phase.
  std::int64_t steps_until_phase_may_change() const;
  double blade_front_x_m() const;  // where the blade's front face is now
  // Time has reached config().end_time_s, or the phase machine reached done.
  bool finished() const;
  const TimeStepEstimate& time_step() const;
  const BodyArrays& bodies() const;
  const SphereArrays& spheres() const;
  Diagnostics diagnostics() const;
  const InsertionReport& insertion_report() const;

  // Applies parameters changed mid-run at the current step boundary. Only values that keep the
  // particle set intact may change (materials' properties, blade, walls' temperatures, gravity,
  // time step, guards, end time); anything else throws ConfigError naming the field.
  void update_parameters(const SimulationConfig& updated);

  StateArchive save_state() const;

  // Per-stage wall time since profiling was switched on, in stage order (for the benchmarks).
  void set_profiling(bool on);
  std::vector<StageTime> stage_profile() const;
  LoadBalance load_balance() const;

  // Threads this run's passes use, from the next step on; 0 (the default) means max_threads().
  // Throws ConfigError("threads") outside [0, kMaxThreads].
  // The results are bit-identical for any count, so a server may change it between steps.
  void set_threads(int threads);
  int threads() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace powderdem
