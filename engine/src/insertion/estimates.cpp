#include "powderdem/estimates.hpp"

#include <algorithm>
#include <cmath>

#include "contact/material_pairs.hpp"
#include "core/grid_dims.hpp"
#include "insertion/insertion.hpp"
#include "neighbor/cell_list.hpp"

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

double cells(const std::array<int, 3>& dims) {
  return static_cast<double>(dims[0]) * dims[1] * dims[2];
}

Vector3 domain_length(const SimulationConfig& config) {
  return config.domain.upper_m - config.domain.lower_m;
}

// A dense bed lists about 8 pairs per sphere with the default skin of a tenth of a diameter; the
// listed shell grows with the cube of (diameter + skin + adhesive reach).
double pairs_per_sphere(const SimulationConfig& config, double largest_diameter_m) {
  constexpr double kDensePairs = 8.0;
  const double skin_m = config.skin_m > 0.0 ? config.skin_m : 0.1 * largest_diameter_m;
  const double shell =
      (largest_diameter_m + skin_m + contact::adhesion_reach_m(config, largest_diameter_m)) /
      (1.1 * largest_diameter_m);
  return kDensePairs * std::max(1.0, shell * shell * shell);
}

}  // namespace

double random_box_capacity(const SimulationConfig& config, const RandomBoxInsertion& spec,
                           double placed_before) {
  double smallest_volume_m3 = 0.0;
  for (const auto& share : spec.shares) {
    const double d = config.populations[share.population].diameter_min_m;
    const double volume = units::pi / 6.0 * d * d * d;
    smallest_volume_m3 = smallest_volume_m3 > 0.0 ? std::min(smallest_volume_m3, volume) : volume;
  }
  const double fitting = spec.target_volume_m3 / smallest_volume_m3 + 1.0;
  return placed_before + std::min(fitting, static_cast<double>(spec.max_attempts));
}

SceneSize estimated_size(const SimulationConfig& config) {
  SceneSize size;
  size.heat = config.heat.has_value();
  const double materials = static_cast<double>(config.materials.size());
  size.material_pairs = materials * materials;
  auto add = [&size, &config](int population, double bodies) {
    size.bodies += bodies;
    size.spheres += bodies * spheres_per_body(config.populations[population]);
  };
  double largest_bounding_m = 0.0;
  double largest_diameter_m = 0.0;
  for (const Population& p : config.populations) {
    largest_bounding_m = std::max(largest_bounding_m, p.bounding_diameter_max_m());
    largest_diameter_m = std::max(largest_diameter_m, p.diameter_max_m);
  }
  for (const Insertion& insertion : config.insertions) {
    if (const auto* box = std::get_if<RandomBoxInsertion>(&insertion)) {
      const double capacity = random_box_capacity(config, *box, size.bodies);
      size.insertion_grid_cells =
          std::max(size.insertion_grid_cells,
                   cells(grid_dims(domain_length(config), largest_bounding_m,
                                   kMaxInsertionCellsPerAxis, max_insertion_grid_cells(capacity))));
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
  if (largest_diameter_m > 0.0) {
    size.pairs_per_sphere = pairs_per_sphere(config, largest_diameter_m);
    const double skin_m = config.skin_m > 0.0 ? config.skin_m : 0.1 * largest_diameter_m;
    size.neighbour_grid_cells = cells(grid_dims(domain_length(config), largest_diameter_m + skin_m,
                                                neighbor::CellList::kMaxCellsPerAxis,
                                                neighbor::CellList::max_cells(size.spheres)));
  }
  return size;
}

double estimated_particle_count(const SimulationConfig& config) {
  return estimated_size(config).bodies;
}

double estimated_memory_bytes(const SceneSize& size) {
  constexpr double kBodyBytes = 250.0;
  // The sphere arrays (170 bytes) and the parallel contact pass's one-chunk flag (1).
  constexpr double kSphereBytes = 171.0;
  // List entry, key and history (80 bytes) and the contact pass's results (121 bytes).
  constexpr double kPairBytes = 200.0;
  // The pair table's entry (56 bytes) and, with heat, the conductivity and emissivity.
  constexpr double kMaterialPairBytes = 72.0;
  // A vector (24 bytes) per cell, and an index per body it holds.
  constexpr double kInsertionCellBytes = 24.0;
  // The cell starts and the per-thread counts of the binning, for up to 16 threads.
  constexpr double kNeighbourCellBytes = 4.0 * (1.0 + 16.0);
  // Radiation pairs, 16 a sphere at 80 bytes: a dense bed has 7.8 a sphere, each 80 bytes in the
  // list (indices, shift and coefficient, 44, and the sorting scratch the list keeps, 36) and,
  // for the seven in ten that are active, 60 more (its copy, source, coefficient, flow and two
  // run entries), besides the cell list. Per contact pair two slot flows, two conductances and
  // its entry in the list of touching pairs (36 bytes); per body five doubles and per sphere
  // four (T^4, the substrate's radiation, and the conduction's per-sphere sums).
  constexpr double kRadiationPairsPerSphere = 16.0;
  constexpr double kRadiationPairBytes = 80.0;
  const double pairs = size.spheres * size.pairs_per_sphere;
  const double grids = size.insertion_grid_cells * kInsertionCellBytes + size.bodies * 4.0 +
                       size.neighbour_grid_cells * kNeighbourCellBytes * (size.heat ? 2.0 : 1.0);
  const double heat_bytes = size.heat
                                ? size.spheres * kRadiationPairsPerSphere * kRadiationPairBytes +
                                      pairs * 36.0 + size.bodies * 40.0 + size.spheres * 32.0
                                : 0.0;
  return size.bodies * kBodyBytes + size.spheres * kSphereBytes + pairs * kPairBytes +
         size.material_pairs * kMaterialPairBytes + grids + heat_bytes;
}

}  // namespace powderdem
