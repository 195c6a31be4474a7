#include "contact/material_pairs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "contact/jkr_adhesion_kernel.hpp"
#include "contact/modulus_kernel.hpp"
#include "powderdem/errors.hpp"

namespace powderdem::contact {

PairParameters pair_parameters(const Material& i, const Material& j) {
  PairParameters p;
  p.youngs_modulus_pa = effective_youngs_modulus(i.youngs_modulus_pa, i.poisson_ratio,
                                                 j.youngs_modulus_pa, j.poisson_ratio);
  p.shear_to_youngs_ratio = effective_shear_modulus(i.youngs_modulus_pa, i.poisson_ratio,
                                                    j.youngs_modulus_pa, j.poisson_ratio) /
                            p.youngs_modulus_pa;
  p.friction_coefficient = 0.5 * (i.friction_coefficient + j.friction_coefficient);
  p.dissipation_s = 0.5 * (i.normal_dissipation_s + j.normal_dissipation_s);
  p.surface_energy_j_per_m2 = std::sqrt(i.surface_energy_j_per_m2 * j.surface_energy_j_per_m2);
  p.melting_temperature_k = 0.5 * (i.melting_temperature_k + j.melting_temperature_k);
  p.transition_width_k = 0.5 * (i.transition_width_k + j.transition_width_k);
  p.density_a_kg_per_m3 = i.density_kg_per_m3;
  p.density_b_kg_per_m3 = j.density_kg_per_m3;
  return p;
}

MaterialPairTable::MaterialPairTable(const std::vector<Material>& materials)
    : count_(static_cast<int>(materials.size())), table_(materials.size() * materials.size()) {
  for (std::size_t a = 0; a < materials.size(); ++a) {
    for (std::size_t b = 0; b < materials.size(); ++b) {
      table_[a * materials.size() + b] = pair_parameters(materials[a], materials[b]);
    }
  }
}

double adhesion_reach_m(const SimulationConfig& config, double largest_diameter_m) {
  if (config.models.adhesion != AdhesionModel::kJkr) return 0.0;
  const double floor = config.models.thermal_softening ? config.models.modulus_floor_fraction : 1.0;
  const std::vector<Material>& materials = config.materials;
  double reach_m = 0.0;
  // A pair's E* and surface energy do not depend on its order.
  for (std::size_t a = 0; a < materials.size(); ++a) {
    for (std::size_t b = a; b < materials.size(); ++b) {
      const PairParameters p = pair_parameters(materials[a], materials[b]);
      if (p.surface_energy_j_per_m2 <= 0.0) continue;
      const double pair_reach_m = jkr_break_separation(
          0.5 * largest_diameter_m, p.surface_energy_j_per_m2, floor * p.youngs_modulus_pa);
      if (!(pair_reach_m <= kMaxAdhesionReachDiameters * largest_diameter_m)) {
        char text[256];
        std::snprintf(text, sizeof text,
                      "JKR contacts of materials %zu and %zu would hold on out to %.3g m, over "
                      "%.0f x the largest diameter (%.3g m): lower the surface energy, or raise "
                      "models.modulus_floor_fraction",
                      a, b, pair_reach_m, kMaxAdhesionReachDiameters, largest_diameter_m);
        throw ConfigError("materials[" + std::to_string(a) + "].surface_energy_j_per_m2", text);
      }
      reach_m = std::max(reach_m, pair_reach_m);
    }
  }
  return reach_m;
}

}  // namespace powderdem::contact
