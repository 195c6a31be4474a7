#include "powderdem/estimates.hpp"

#include <algorithm>
#include <cmath>

namespace powderdem {

namespace {

// Spheres per body of a population: 1, or the mean over its shapes (drawn uniformly).
double spheres_per_body(const Population& p) {
  if (!p.clumps()) return 1.0;
  double total = 0.0;
  for (const ClumpShape& shape : p.shapes) total += static_cast<double>(shape.sphere_count());
  return total / static_cast<double>(p.shapes.size());
}

// Mean of d^3 for d uniform in [a, b].
double mean_cube(double a, double b) {
  return b > a ? (std::pow(b, 4) - std::pow(a, 4)) / (4.0 * (b - a)) : a * a * a;
}

}  // namespace

SceneSize estimated_size(const SimulationConfig& config) {
  SceneSize size;
  size.heat = config.heat.has_value();
  auto add = [&size, &config](int population, double bodies) {
    size.bodies += bodies;
    size.spheres += bodies * spheres_per_body(config.populations[population]);
  };
  for (const Insertion& insertion : config.insertions) {
    if (const auto* box = std::get_if<RandomBoxInsertion>(&insertion)) {
      for (const auto& share : box->shares) {
        const Population& p = config.populations[share.population];
        const double volume = units::pi / 6.0 * mean_cube(p.diameter_min_m, p.diameter_max_m);
        add(share.population, share.volume_fraction * box->target_volume_m3 / volume);
      }
    } else if (const auto* lattice = std::get_if<LatticeInsertion>(&insertion)) {
      double sites = 1.0;
      for (int axis = 0; axis < 3; ++axis) {
        sites *= std::floor((lattice->region.upper_m[axis] - lattice->region.lower_m[axis]) /
                            lattice->spacing_m);
      }
      add(lattice->population, std::min(sites, static_cast<double>(lattice->max_count)));
    } else {
      for (const ExplicitParticle& p : std::get<ExplicitInsertion>(insertion).particles)
        add(p.population, 1.0);
    }
  }
  return size;
}

double estimated_particle_count(const SimulationConfig& config) {
  return estimated_size(config).bodies;
}

double estimated_memory_bytes(const SceneSize& size) {
  constexpr double kBodyBytes = 250.0;
  constexpr double kSphereBytes = 170.0;
  constexpr double kPairsPerSphere = 8.0;
  // List entry, key and history (80 bytes) and the contact pass's results (121 bytes).
  constexpr double kPairBytes = 200.0;
  // Radiation pair: indices, shift, two slots, coefficient, two slot flows (64 bytes), and its
  // cell list; per contact pair two slot flows and two conductances; per body six doubles.
  constexpr double kRadiationPairsPerSphere = 16.0;
  constexpr double kRadiationPairBytes = 80.0;
  const double heat_bytes =
      size.heat ? size.spheres * (kRadiationPairsPerSphere * kRadiationPairBytes +
                                  kPairsPerSphere * 32.0) +
                      size.bodies * 48.0
                : 0.0;
  return size.bodies * kBodyBytes + size.spheres * (kSphereBytes + kPairsPerSphere * kPairBytes) +
         heat_bytes;
}

}  // namespace powderdem
