#include "contact/material_pairs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "contact/jkr_adhesion_kernel.hpp"
#include "contact/modulus_kernel.hpp"
#include "powderdem/errors.hpp"

namespace powderdem::contact {

MaterialPairTable::MaterialPairTable(const std::vector<Material>& materials)
    : count_(static_cast<int>(materials.size())), table_(materials.size() * materials.size()) {
  for (int a = 0; a < count_; ++a) {
    for (int b = 0; b < count_; ++b) {
      const Material& i = materials[static_cast<std::size_t>(a)];
      const Material& j = materials[static_cast<std::size_t>(b)];
      PairParameters& p = table_[static_cast<std::size_t>(a * count_ + b)];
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
    }
  }
}

double adhesion_reach_m(const SimulationConfig& config) {
  if (config.models.adhesion != AdhesionModel::kJkr) return 0.0;
  double largest_diameter = 0.0;
  for (const Population& p : config.populations)
    largest_diameter = std::max(largest_diameter, p.diameter_max_m);
  const double floor = config.models.thermal_softening ? config.models.modulus_floor_fraction : 1.0;
  const std::vector<Material>& materials = config.materials;
  double reach_m = 0.0;
  for (std::size_t a = 0; a < materials.size(); ++a) {
    for (std::size_t b = a; b < materials.size(); ++b) {
      const Material& i = materials[a];
      const Material& j = materials[b];
      const double surface_energy =
          std::sqrt(i.surface_energy_j_per_m2 * j.surface_energy_j_per_m2);
      if (surface_energy <= 0.0) continue;
      const double modulus = effective_youngs_modulus(i.youngs_modulus_pa, i.poisson_ratio,
                                                      j.youngs_modulus_pa, j.poisson_ratio);
      const double pair_reach_m =
          jkr_break_separation(0.5 * largest_diameter, surface_energy, floor * modulus);
      if (!(pair_reach_m <= kMaxAdhesionReachDiameters * largest_diameter)) {
        char text[256];
        std::snprintf(text, sizeof text,
                      "JKR contacts of materials %zu and %zu would hold on out to %.3g m, over "
                      "%.0f x the largest diameter (%.3g m): lower the surface energy, or raise "
                      "models.modulus_floor_fraction",
                      a, b, pair_reach_m, kMaxAdhesionReachDiameters, largest_diameter);
        throw ConfigError("materials[" + std::to_string(a) + "].surface_energy_j_per_m2", text);
      }
      reach_m = std::max(reach_m, pair_reach_m);
    }
  }
  return reach_m;
}

}  // namespace powderdem::contact
