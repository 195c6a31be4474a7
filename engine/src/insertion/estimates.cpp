#include "powderdem/estimates.hpp"

#include <algorithm>
#include <cmath>

namespace powderdem {

double estimated_particle_count(const SimulationConfig& config) {
  // Mean of d^3 for d uniform in [a, b].
  auto mean_cube = [](double a, double b) {
    return b > a ? (std::pow(b, 4) - std::pow(a, 4)) / (4.0 * (b - a)) : a * a * a;
  };
  double count = 0.0;
  for (const Insertion& insertion : config.insertions) {
    if (const auto* box = std::get_if<RandomBoxInsertion>(&insertion)) {
      for (const auto& share : box->shares) {
        const Population& p = config.populations[share.population];
        const double volume = units::pi / 6.0 * mean_cube(p.diameter_min_m, p.diameter_max_m);
        count += share.volume_fraction * box->target_volume_m3 / volume;
      }
    } else if (const auto* lattice = std::get_if<LatticeInsertion>(&insertion)) {
      double sites = 1.0;
      for (int axis = 0; axis < 3; ++axis) {
        sites *= std::floor((lattice->region.upper_m[axis] - lattice->region.lower_m[axis]) /
                            lattice->spacing_m);
      }
      count += std::min(sites, static_cast<double>(lattice->max_count));
    } else {
      count += static_cast<double>(std::get<ExplicitInsertion>(insertion).particles.size());
    }
  }
  return count;
}

double estimated_memory_bytes(double particle_count) {
  constexpr double kBodyBytes = 170.0;
  constexpr double kSphereBytes = 140.0;
  constexpr double kPairsPerSphere = 8.0;
  constexpr double kPairBytes = 80.0;
  return particle_count * (kBodyBytes + kSphereBytes + kPairsPerSphere * kPairBytes);
}

}  // namespace powderdem
