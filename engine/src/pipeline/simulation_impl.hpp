#pragma once
// The state and the step of one Simulation: the facade's implementation, shared by the files of
// the pipeline. simulation.cpp: set-up and the facade; step.cpp: the stages of a step;
// contact_lists.cpp: neighbour and wall lists with their histories; contact_forces.cpp: the
// contact pass and the reductions; simulation_state.cpp: checkpoints. The passes themselves
// (contact_pass.hpp, reductions.hpp, integrate/) take array views, not this struct.

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "contact/contact_law.hpp"
#include "contact/material_pairs.hpp"
#include "core/chunk_balance.hpp"
#include "geometry/blade.hpp"
#include "geometry/periodic_box.hpp"
#include "geometry/walls.hpp"
#include "insertion/insertion.hpp"
#include "neighbor/cell_list.hpp"
#include "pipeline/contact_pass.hpp"
#include "pipeline/reductions.hpp"
#include "powderdem/simulation.hpp"
#include "thermal/thermal_state.hpp"

namespace powderdem {

// Contacts are keyed by stable identities, so their history survives re-ordering, removal and
// list rebuilds: a sphere is (body id, index within the body), a wall is its index.
struct ContactKey {
  std::uint64_t first;
  std::uint64_t second;
  auto operator<=>(const ContactKey&) const = default;
};

using contact::ContactHistory;

struct Simulation::Impl {
  // One named stage of a step. It runs in the steps whose number (1 for the first step) is a
  // multiple of `every_steps`.
  struct Stage {
    std::string_view name;
    void (Impl::*run)();
    std::int64_t every_steps = 1;
  };

  SimulationConfig config;
  PeriodicBox box;
  contact::MaterialPairTable pair_table;
  contact::ContactSettings settings;
  TimeStepEstimate time_step;
  double dt_s = 0.0;
  double skin_m = 0.0;
  double adhesion_reach_m = 0.0;           // how far past touching an adhesive contact can persist
  void (Impl::*contact_pass)() = nullptr;  // set by select_contact_law
  std::vector<Stage> stages;               // set by build_stages

  BodyArrays bodies;
  SphereArrays spheres;
  std::int64_t next_id = 0;
  InsertionReport insertion;

  std::optional<PrescribedBlade> blade;
  std::vector<Wall> walls;  // the planes in scene order, then the blade
  std::vector<std::string> wall_names;

  neighbor::CellList cells;
  neighbor::SpherePairs pairs;
  std::vector<ContactKey> pair_keys;
  std::vector<ContactHistory> pair_history;
  std::vector<contact::RollingHistory> pair_rolling;  // with rolling resistance only, else empty
  ContactResults pair_results;
  WallCandidates wall_candidates;
  std::vector<ContactKey> wall_keys;
  std::vector<ContactHistory> wall_history;
  std::vector<contact::RollingHistory> wall_rolling;  // likewise
  ContactResults wall_results;
  Incidence incidence;
  SphereChunks sphere_chunks;  // sorted again after each rebuild, for the pass's split
  // The contact pass's split, sized to its threads' speeds; each move sorts the spheres again.
  ChunkBalance pass_balance{64, 0.02};
  std::vector<std::int64_t> body_first;  // the last split of the bodies (split_bodies)
  bool pair_loads_in_spheres = false;  // the last pass scattered them (SphereSums), not into slots
  bool slot_loads_current = true;  // the slots hold the last pass's loads (false after a scatter)
  Eigen::Matrix3Xd reference_position_m;  // sphere positions at the last rebuild
  // What the motion pass found: the first body outside the domain (the body count: none) and the
  // largest squared sphere displacement since the last rebuild; per chunk, then combined.
  struct MotionScan {
    std::int64_t first_leaving;
    double largest_displacement_sq_m2;
  };
  std::vector<MotionScan> motion_scans;
  MotionScan motion{0, 0.0};
  std::vector<OverlapScan> pair_scans;  // the contact pass's, one a chunk
  double reference_blade_x_m = 0.0;
  bool lists_stale = true;
  std::int64_t body_order = 0;  // counts re-orderings (and removals) of the bodies
  // Whether every body is a sphere (then sphere i is body i), for the body count and order it
  // was found for.
  struct SpheresOnly {
    Eigen::Index bodies = -1;
    std::int64_t body_order = -1;
    bool value = false;
  };
  SpheresOnly spheres_only;

  std::optional<thermal::ThermalState> heat;  // only with heat transfer on

  double time_s = 0.0;
  std::int64_t step = 0;
  std::int64_t removed_past_end = 0;
  std::int64_t removed_outside = 0;
  std::int64_t rebuilds = 0;
  ContactSummary contacts;  // of the last force evaluation
  int threads = 0;          // as requested: 0 is max_threads()
  int team = 1;             // resolved at each step
  bool profiling = false;
  std::vector<StageTime> profile;
  std::string failure;
  std::int64_t failure_body = -1;
  // The energy guard's reference (check_energy): taken when the guard arms, again whenever
  // energy may have entered (a blade's run, a parameter change); unarmed while energy enters.
  struct EnergyReference {
    bool armed = false;
    double mechanical_energy_j = 0.0;  // kinetic + gravitational potential at arming
    double scale_j = 0.0;  // max(kinetic energy at arming, sum m |g| d, sum m v_expected^2 / 2)
  };
  EnergyReference energy_reference;
  // The phase machine (phases.cpp): the phase it is in (done by the end time is not a state of
  // its own: a raised end time goes on), its measures and its log.
  struct PhaseState {
    Phase current = Phase::kInsertion;
    double started_s = 0.0;  // when `current` began
    std::int64_t started_step = 0;
    std::int64_t checked_step = 0;  // the last check's step: a step is checked once
    bool blade_released = false;    // with phases: relaxation has ended
    // Relaxation: the last measured kinetic energy ratio (NaN: none yet), and whether the last
    // check found it at or below the threshold and not grown since the check before.
    double kinetic_energy_ratio = std::numeric_limits<double>::quiet_NaN();
    bool calm = false;
    // Heating: the window's start (the step the temperatures were then integrated through: the
    // thermal update may run every n steps, or far apart while mechanics are frozen) and its
    // mean temperature, the last rate (NaN: none yet).
    std::int64_t window_start_step = 0;
    double window_start_temperature_k = 0.0;
    double temperature_rate_k_per_s = std::numeric_limits<double>::quiet_NaN();
    std::vector<PhaseTransition> log;
  };
  PhaseState phase_state;
  std::vector<Phase> phase_sequence;  // set by derive_parameters

  explicit Impl(SimulationConfig c) : config(std::move(c)) { derive_parameters(); }

  // set-up (simulation.cpp)
  void derive_parameters();
  void build_stages();
  void add_bodies(const std::vector<NewParticle>& particles);
  void start();

  // the stages (step.cpp), in their order
  void advance();
  void move_blade();
  void kick_drift_gather();
  void remove_escaped();
  void update_lists();
  void run_contact_pass() { (this->*contact_pass)(); }
  void reduce_and_kick();
  void advance_clock();
  void check_overlap();
  void check_state();
  bool energy_enters() const;  // the blade moves, softening follows temperatures, g is periodic
  double mechanical_energy_j() const;
  void arm_energy_guard();
  void check_energy();

  void gather();  // every sphere's position and velocity from its body
  POWDERDEM_LOOP_BODY void gather_body(std::int64_t i);
  void clear_sphere_loads(std::int64_t first, std::int64_t end);  // spheres [first, end)
  void sort_sphere_chunks(int chunks) {
    sphere_chunks.sort(spheres.size(), pairs, wall_candidates,
                       pass_balance.split(static_cast<std::int64_t>(pairs.size()), chunks));
  }
  void reduce_contacts(bool then_kick);
  const std::vector<std::int64_t>& split_bodies();
  bool every_body_a_sphere();
  double blade_x_m() const { return blade ? blade->front_x_m() : 0.0; }
  bool escaped(Eigen::Index body, bool& past_end) const;
  // Keeps the bodies at `order`, in that order, and their spheres; the lists go stale.
  void reorder_bodies(const std::vector<std::int32_t>& order);
  [[noreturn]] void fail(const std::string& what, std::int64_t body);

  // the phase machine (phases.cpp)
  void derive_phase_sequence();
  void begin_phases();   // at the start: insertion, then as far as the state allows
  void update_phases();  // the stage, also run while mechanics are frozen
  bool phase_ended(PhaseTransition& next);  // the current phase's end, measuring as it goes
  void enter_phase(const PhaseTransition& next);
  Phase next_phase() const;
  void measure_kinetic_energy_ratio();
  bool phase_check_due() const;
  bool finished_by_time() const { return time_s >= config.end_time_s - 0.5 * dt_s; }
  bool done() const { return phase_state.current == Phase::kDone; }
  Phase phase() const;
  std::int64_t steps_until_phase_may_change() const;
  bool freezing_allowed() const;  // with phases, mechanics freeze only in heating

  // heat transfer (heat.cpp)
  void configure_heat();  // from config.heat, keeping the temperatures' books
  double body_heat_capacity_j_per_k(std::int64_t i) const;  // m_i c, apparent with latent heat
  double body_heat_content_j(std::int64_t i) const;
  double heat_content_j() const;
  void update_heat();  // the stage
  void update_heat_through(std::int64_t through);
  void heat_update(double step_s);
  bool radiation_list_due(double moved_sq_m2) const;
  double radiation_reach_m() const;
  void list_radiation_pairs();
  void derive_radiation_coefficients();
  double radiation_cutoff_m() const;
  double largest_move_sq_m2(const Eigen::Matrix3Xd& reference_m) const;
  void renumber_radiation(const std::vector<std::int32_t>& old_sphere);
  void follow_radiation_wraps();
  bool active_radiation_due(double moved_sq_m2) const;
  void select_active_radiation();
  void evaluate_heat_flows();
  template <bool kOneSphereEach>
  double sum_body_heat(std::int64_t i);
  void book_heat(double step_s);
  std::int64_t advance_bodies(double step_s, std::int64_t begin, std::int64_t end,
                              Eigen::VectorXd& to);
  double melting_temperature_k(std::int64_t i) const;
  [[noreturn]] void fail_melted(std::int64_t i);
  // frozen mechanics
  bool blade_due() const;  // the blade moves in the next step
  void check_freeze();     // the stage
  void freeze();
  void thaw();  // mechanics resume from the next step
  std::int64_t frozen_update_interval() const;
  bool thermal_softening_moved() const;
  void advance_frozen();

  // contact lists (contact_lists.cpp)
  bool needs_rebuild() const;
  std::uint64_t sphere_key(int s) const;
  void rebuild_contacts();
  // The rolling springs beside the histories, zero, with rolling resistance; none without.
  void reset_rolling_springs();
  void lists_rebuilt();  // sizes the per-contact results and builds the incidence list

  // contact pass (contact_forces.cpp)
  void select_contact_law();  // points contact_pass at the instantiation the models select
  template <class Law>
  void contact_pass_with();
  ContactInputs contact_inputs() const;

  // checkpoints (simulation_state.cpp)
  StateArchive save() const;
  void restore(const StateArchive& a);
};

}  // namespace powderdem
