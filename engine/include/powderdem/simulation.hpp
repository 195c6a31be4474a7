#pragma once
// The engine's facade: a Simulation owns the particles, the contact lists and the walls of one
// run, and advances them step by step. It knows nothing of files or sockets.

#include <cstdint>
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

// Settle: before the blade starts. Spread: the blade moves. Relax: after it stops. Run: no blade.
enum class Phase { kSettle, kSpread, kRelax, kRun };
std::string_view phase_name(Phase phase);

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
  Phase phase = Phase::kRun;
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

  // Advances `steps` time steps. Throws SimulationFailure when a guard trips; the simulation then
  // stays failed and refuses further steps.
  void step(std::int64_t steps);

  const SimulationConfig& config() const;
  double time_s() const;
  std::int64_t step_index() const;
  double dt_s() const;
  Phase phase() const;
  double blade_front_x_m() const;  // where the blade's front face is now
  bool finished() const;           // time has reached config().end_time_s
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
