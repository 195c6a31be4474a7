#pragma once
// Parameters of every material pair, precomputed once per scene (and again when a parameter
// changes mid-run) so the contact loop only reads a table.

#include <vector>

#include "powderdem/config.hpp"

namespace powderdem::contact {

struct PairParameters {
  double youngs_modulus_pa = 0.0;        // E*_0
  double shear_to_youngs_ratio = 0.0;    // G*_0 / E*_0, so G*_T follows E*_T
  double friction_coefficient = 0.0;     // arithmetic mean of the two materials
  double dissipation_s = 0.0;            // A_n, arithmetic mean
  double surface_energy_j_per_m2 = 0.0;  // geometric mean (Berthelot)
  double melting_temperature_k = 0.0;    // arithmetic mean
  double transition_width_k = 1.0;       // arithmetic mean
  double density_a_kg_per_m3 = 0.0;      // of the first material (a wall's, against a wall)
  double density_b_kg_per_m3 = 0.0;      // of the second
};

// The pair of materials i and j (i the first, a wall's against a wall): the table's entries.
PairParameters pair_parameters(const Material& i, const Material& j);

class MaterialPairTable {
 public:
  MaterialPairTable() = default;
  explicit MaterialPairTable(const std::vector<Material>& materials);

  const PairParameters& operator()(int material_a, int material_b) const {
    return table_[static_cast<std::size_t>(material_a * count_ + material_b)];
  }
  int material_count() const { return count_; }

 private:
  int count_ = 0;
  std::vector<PairParameters> table_;
};

// How far beyond touching a JKR contact still holds (0 with JKR off). xi_t grows as E* falls
// and R* grows, so it is bounded with the floored modulus and a wall contact of the largest
// sphere (of diameter `largest_diameter_m`), over every pair of materials. Past
// kMaxAdhesionReachDiameters largest diameters it is a ConfigError on the material's surface
// energy: the pair search adds the reach to its skin, and every sphere would list nearly every
// other, the lists growing as the square of the bed.
constexpr double kMaxAdhesionReachDiameters = 10.0;
double adhesion_reach_m(const SimulationConfig& config, double largest_diameter_m);

}  // namespace powderdem::contact
