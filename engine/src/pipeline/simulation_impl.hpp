#pragma once
// The state and the step of one Simulation: the facade's implementation, shared by the files of
// the pipeline. simulation.cpp: set-up and the facade; step.cpp: the step, removal and guards;
// contact_lists.cpp: neighbour and wall lists with their histories; contact_forces.cpp: the force
// loops; simulation_state.cpp: checkpoints.

#include <cstdint>
#include <string>
#include <vector>

#include "contact/contact_law.hpp"
#include "contact/material_pairs.hpp"
#include "geometry/periodic_box.hpp"
#include "geometry/walls.hpp"
#include "insertion/insertion.hpp"
#include "neighbor/cell_list.hpp"
#include "powderdem/simulation.hpp"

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
  SimulationConfig config;
  PeriodicBox box;
  contact::MaterialPairTable pair_table;
  contact::ContactSettings settings;
  TimeStepEstimate time_step;
  double skin_m = 0.0;
  double adhesion_reach_m = 0.0;  // how far past touching an adhesive contact can persist
  void (Impl::*compute_forces)() = nullptr;  // set by select_contact_law

  BodyArrays bodies;
  SphereArrays spheres;
  std::int64_t next_id = 0;
  InsertionReport insertion;

  neighbor::CellList cells;
  neighbor::SpherePairs pairs;
  std::vector<ContactKey> pair_keys;
  std::vector<ContactHistory> pair_history;
  std::vector<std::int32_t> wall_sphere;
  std::vector<std::int32_t> wall_index;  // < planes.size(): a plane; == planes.size(): the blade
  std::vector<ContactKey> wall_keys;
  std::vector<ContactHistory> wall_history;
  Eigen::Matrix3Xd reference_position_m;  // sphere positions at the last rebuild
  double reference_blade_x_m = 0.0;
  bool lists_stale = true;

  double time_s = 0.0;
  std::int64_t step = 0;
  double blade_x_m = 0.0;
  std::int64_t removed_past_end = 0;
  std::int64_t removed_outside = 0;
  std::int64_t rebuilds = 0;
  std::int64_t contact_count = 0;
  std::vector<Vector3> wall_force_n;  // on each wall (planes, then the blade), last evaluation
  double max_overlap_ratio = 0.0;
  std::int64_t max_overlap_body = -1;
  int threads = 0;  // resolved by parallel::resolve_threads at each step
  std::string failure;
  std::int64_t failure_body = -1;

  explicit Impl(SimulationConfig c) : config(std::move(c)) { derive_parameters(); }

  // set-up (simulation.cpp)
  void derive_parameters();
  void add_bodies(const std::vector<NewParticle>& particles);
  void resize_sphere_work();
  void start();

  // the step (step.cpp)
  void advance();
  void kick();
  void drift();
  bool blade_moving() const;
  Vector3 blade_velocity() const;
  BladeShape blade_shape() const;
  void gather();
  bool escaped(Eigen::Index body, bool& past_end) const;
  void remove_escaped();
  // Keeps the bodies at `order`, in that order, and their spheres; the lists go stale.
  void reorder_bodies(const std::vector<std::int32_t>& order);
  [[noreturn]] void fail(const std::string& what, std::int64_t body);
  void check_overlap();
  void check_state();
  Phase phase() const;

  // contact lists (contact_lists.cpp)
  bool needs_rebuild() const;
  ContactKey sphere_pair_key(int a, int b) const;
  std::uint64_t sphere_key(int s) const;
  void rebuild_contacts();

  // forces (contact_forces.cpp)
  void select_contact_law();  // points compute_forces at the instantiation the models select
  template <class Law>
  void compute_forces_with();
  void note_contact(double overlap_m, double smaller_radius_m, int sphere);
  void reduce_onto_bodies();

  // checkpoints (simulation_state.cpp)
  StateArchive save() const;
  void restore(const StateArchive& a);
};

}  // namespace powderdem
