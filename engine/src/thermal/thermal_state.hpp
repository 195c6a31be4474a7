#pragma once
// What a run with heat transfer keeps besides the body temperatures: the material tables of the
// heat model, the radiation list, the per-contact heat flows of the last update, the energy
// books, and the frozen-mechanics mode. A run without heat transfer has none of it.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "neighbor/cell_list.hpp"
#include "powderdem/config.hpp"
#include "thermal/heat_kernels.hpp"
#include "thermal/radiation_list.hpp"

namespace powderdem::thermal {

// Per material and material pair, precomputed whenever the materials change.
struct HeatTables {
  int materials = 0;
  std::vector<double> pair_conductivity_w_per_m_k;  // harmonic mean of the corrected k
  std::vector<double> pair_emissivity;              // arithmetic mean
  // A_i / R_i^2 per population and shape (4 pi for a sphere, 4 x the shape's area at d = 1):
  // a sphere u of radius r_u radiates from A_i r_u^2 / R_i^2             (paper, A_uv and A_u)
  std::vector<std::vector<double>> area_per_radius_sq;  // [population][shape + 1]
  std::vector<Material> population_material;            // each population's material

  HeatTables() = default;
  explicit HeatTables(const SimulationConfig& config);
  double conductivity(int a, int b) const { return pair_conductivity_w_per_m_k[a * materials + b]; }
  double emissivity(int a, int b) const { return pair_emissivity[a * materials + b]; }
  double area_ratio(int population, int shape) const {
    return area_per_radius_sq[population][shape + 1];
  }
};

// Heat that crossed the system's boundary since the start, in J, for the energy balance.
struct HeatBooks {
  std::vector<double> wall_heat_in_j;  // per wall (planes in scene order, then the blade)
  double ambient_heat_in_j = 0.0;      // convection
  double removed_heat_j = 0.0;         // the heat content of bodies that left
  double initial_content_j = 0.0;      // at the start of the run
  // Of the last update, in W: into the bodies through each wall.
  std::vector<double> wall_heat_flow_w;
};

struct FrozenState {
  bool active = false;
  std::int64_t thermal_every_steps = 1;  // while frozen, a thermal update every this many steps
  std::int64_t steps_to_update = 1;      // until the next one
  std::int64_t frozen_steps = 0;         // steps taken frozen since the start
  std::int64_t freezes = 0;
  Eigen::Matrix3Xd check_position_m;     // body positions at the last check (empty: none)
  std::int64_t check_order = -1;         // the body order they were taken in
  Eigen::VectorXd freeze_temperature_k;  // body temperatures when mechanics froze
};

// The skin of the active radiation pairs, in D50: small, since a selection is a cheap pass over
// the radiation list rather than a cell search.
inline constexpr double kActiveSkinDiameters = 0.05;

struct ThermalState {
  HeatTransfer settings;
  HeatTables tables;
  int substrate_wall = -1;  // index of the substrate among the walls, -1: none
  ShieldingTable shielding;
  neighbor::CellList radiation_cells;
  RadiationList radiation;
  bool radiation_listed = false;  // the list matches the current sphere order
  // The pairs of `radiation` within the cut-off plus kActiveSkinDiameters when last selected,
  // the only ones the pass visits: the others cannot come within the cut-off before a sphere has
  // moved half that skin. Which pairs these are changes no result (pairs beyond the cut-off
  // contribute exact zeros), so it is selected afresh after a restart rather than saved.
  RadiationList active_radiation;
  std::vector<std::int32_t> active_source_pair;  // each active pair's index in `radiation`
  Eigen::VectorXd active_coefficient_w_per_k4;
  // The spheres within the cut-off plus kActiveSkinDiameters of the substrate when last
  // selected; every other sphere's substrate radiation stays an exact zero until the next.
  std::vector<std::int32_t> substrate_candidates;
  bool active_selected = false;
  double active_offset_from_list_m = 0.0;  // the largest distance between their references
  // Derived from the list and the spheres whenever it is built or restored: per pair
  // sigma eps_uv A_uv / G, and per body an upper bound of its radiative conductance over T^3
  // (every listed pair and the substrate at G = 1), for the stability scan.
  Eigen::VectorXd radiation_pair_coefficient_w_per_k4;
  Eigen::VectorXd body_radiation_bound_w_per_k4;
  // Of the last update: per contact-pair incidence slot and per wall contact (heat into the
  // sphere, W), per radiation pair (heat into its lower index, W), and per body Q_i and the sum
  // of its conductances (W/K). The slots are zeros between updates: the touching pairs fill
  // theirs and the per-body sums clear them as they read them.
  Eigen::VectorXd pair_slot_heat_w;
  Eigen::VectorXd wall_contact_heat_w;
  Eigen::VectorXd radiation_pair_heat_w;
  Eigen::VectorXd pair_slot_conductance_w_per_k;
  std::vector<std::int32_t> touching_pair_scratch;  // each chunk's touching pairs, in its range
  // In scenes where every body is one sphere, for each sphere that SphereChunks::in_one_chunk
  // (sorted for the flows' chunk count) puts in one chunk, its conduction heat and conductances
  // instead of slots: that chunk adds them in ascending k, the sum the slots would give. (The rule
  // also asks for the sphere's wall candidates, which the contact pass sums and these do not.)
  // Zeros between updates: the per-body sums take them and clear them.
  Eigen::VectorXd sphere_conduction_heat_w;
  Eigen::VectorXd sphere_conductance_w_per_k;
  Eigen::VectorXd sphere_fourth_power_k4;  // T_i^4 of each sphere's body, once per update
  Eigen::VectorXd sphere_substrate_radiation_w;  // from the substrate into each sphere
  Eigen::VectorXd body_heat_w;
  Eigen::VectorXd body_substrate_radiation_w;
  Eigen::VectorXd body_convection_w;
  double max_rate_per_s = 0.0;  // largest (sum of conductances) / (m c) of the last update
  std::vector<double> chunk_max_rate_per_s;      // scratch: each chunk's largest
  std::vector<std::int64_t> chunk_first_melted;  // scratch: each chunk's first molten body
  Eigen::VectorXd one_step_temperature_k;        // scratch: the bodies a whole update ahead
  double hottest_k = 0.0;       // of the bodies and the walls, at the last update
  std::int64_t updated_through_step = 0;  // temperatures are those at the end of this step
  std::int64_t updates = 0;
  std::int64_t substeps = 0;  // updates split for stability, counted as their extra parts
  HeatBooks books;
  FrozenState frozen;
};

}  // namespace powderdem::thermal
