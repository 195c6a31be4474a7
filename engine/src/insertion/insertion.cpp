#include "insertion/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "core/grid_dims.hpp"
#include "geometry/periodic_box.hpp"
#include "insertion/random.hpp"
#include "powderdem/cancellation.hpp"

namespace powderdem {
namespace {

double sphere_volume(double radius) { return 4.0 / 3.0 * units::pi * radius * radius * radius; }

// A uniformly distributed rotation (Shoemake's method).
Eigen::Quaterniond random_orientation(Random& random) {
  const double u1 = random.uniform();
  const double u2 = 2.0 * units::pi * random.uniform();
  const double u3 = 2.0 * units::pi * random.uniform();
  const double a = std::sqrt(1.0 - u1);
  const double b = std::sqrt(u1);
  return {a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3)};
}

// A body of the population with equivalent radius r at `centre`: a sphere, or a clump of a
// uniformly drawn shape in a uniformly random orientation. Sphere populations draw nothing more
// from `random`.
NewParticle new_body(const SimulationConfig& config, int population_index, const Vector3& centre,
                     double radius, Random& random) {
  const Population& population = config.populations[population_index];
  NewParticle p;
  p.population = population_index;
  p.position_m = centre;
  p.radius_m = radius;
  p.bounding_radius_m = radius;
  p.temperature_k = population.temperature_k;
  if (population.clumps()) {
    const auto count = static_cast<int>(population.shapes.size());
    p.shape = std::min(count - 1, static_cast<int>(random.uniform() * count));
    p.orientation = random_orientation(random);
    p.bounding_radius_m = 2.0 * radius * population.shapes[p.shape].bounding_radius;
  }
  return p;
}

// A uniform grid over the domain for overlap checks during random insertion.
class OccupancyGrid {
 public:
  OccupancyGrid(const PeriodicBox& box, double cell_m, double capacity,
                const std::vector<NewParticle>& placed)
      : box_(box), placed_(placed) {
    dims_ = grid_dims(box.length(), cell_m, kMaxInsertionCellsPerAxis,
                      max_insertion_grid_cells(capacity));
    for (int axis = 0; axis < 3; ++axis) width_[axis] = box.length()[axis] / dims_[axis];
    cells_.resize(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2]);
    for (std::size_t i = 0; i < placed.size(); ++i) add(static_cast<int>(i));
  }

  void add(int index) { cells_[flat(cell_of(placed_[index].position_m))].push_back(index); }

  bool overlaps(const Vector3& centre, double radius) const {
    const auto cell = cell_of(centre);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          std::array<int, 3> other{cell[0] + dx, cell[1] + dy, cell[2] + dz};
          bool inside = true;
          for (int axis = 0; axis < 3; ++axis) {
            if (other[axis] >= 0 && other[axis] < dims_[axis]) continue;
            if (box_.periodic(axis)) {
              other[axis] = (other[axis] + dims_[axis]) % dims_[axis];
            } else {
              inside = false;
            }
          }
          if (!inside) continue;
          for (int j : cells_[flat(other)]) {
            const Vector3 separation = placed_[j].position_m - centre;
            const double reach = radius + placed_[j].bounding_radius_m;
            if ((separation + box_.image_shift(separation)).squaredNorm() < reach * reach)
              return true;
          }
        }
      }
    }
    return false;
  }

 private:
  std::array<int, 3> cell_of(const Vector3& x) const {
    std::array<int, 3> cell{};
    for (int axis = 0; axis < 3; ++axis) {
      cell[axis] =
          std::clamp(static_cast<int>(std::floor((x[axis] - box_.lower()[axis]) / width_[axis])), 0,
                     dims_[axis] - 1);
    }
    return cell;
  }
  std::size_t flat(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0];
  }

  const PeriodicBox& box_;
  const std::vector<NewParticle>& placed_;
  std::array<int, 3> dims_{1, 1, 1};
  Vector3 width_ = Vector3::Ones();
  std::vector<std::vector<int>> cells_;
};

// Where a centre may go: the region shrunk by the radius, except along a periodic axis that the
// region spans completely (there the sphere may straddle the boundary).
Box centre_region(const Box& region, double radius, const PeriodicBox& box) {
  Box inner = region;
  for (int axis = 0; axis < 3; ++axis) {
    const bool spans =
        box.periodic(axis) && region.upper_m[axis] - region.lower_m[axis] >= box.length()[axis];
    if (!spans) {
      inner.lower_m[axis] += radius;
      inner.upper_m[axis] -= radius;
    }
  }
  return inner;
}

InsertionReport::Entry insert_random_box(const SimulationConfig& config,
                                         const RandomBoxInsertion& spec,
                                         std::vector<NewParticle>& placed) {
  const PeriodicBox box(config.domain);
  double largest = 0.0;  // bounding diameter: a sphere's own
  for (const Population& p : config.populations)
    largest = std::max(largest, p.bounding_diameter_max_m());
  OccupancyGrid grid(box, largest, random_box_capacity(config, spec, placed.size()), placed);
  Random random(spec.seed);

  std::vector<double> volume(spec.shares.size(), 0.0);
  double total = 0.0;
  std::int64_t count = 0;
  std::int64_t attempts = 0;
  while (total < spec.target_volume_m3 && attempts < spec.max_attempts) {
    throw_if_cancelled();
    // The share furthest below its fraction of the volume placed so far goes next.
    std::size_t share = 0;
    double lag = std::numeric_limits<double>::infinity();
    for (std::size_t s = 0; s < spec.shares.size(); ++s) {
      const double relative = volume[s] / spec.shares[s].volume_fraction;
      if (relative < lag) {
        lag = relative;
        share = s;
      }
    }
    const Population& population = config.populations[spec.shares[share].population];
    const double radius =
        0.5 * random.uniform(population.diameter_min_m, population.diameter_max_m);
    // A clump's shape and orientation are drawn with its size; its bounding sphere keeps it clear
    // of the others and of the region's faces.
    const NewParticle body =
        new_body(config, spec.shares[share].population, Vector3::Zero(), radius, random);
    const Box inner = centre_region(spec.region, body.bounding_radius_m, box);
    // Several tries at one size, so that a crowded region does not bias the size distribution.
    bool done = false;
    for (int trial = 0; trial < 64 && attempts < spec.max_attempts && !done; ++trial, ++attempts) {
      Vector3 centre;
      for (int axis = 0; axis < 3; ++axis)
        centre[axis] = random.uniform(inner.lower_m[axis], inner.upper_m[axis]);
      box.wrap(centre);
      if (grid.overlaps(centre, body.bounding_radius_m)) continue;
      placed.push_back(body);
      placed.back().position_m = centre;
      grid.add(static_cast<int>(placed.size()) - 1);
      volume[share] += sphere_volume(radius);
      total += sphere_volume(radius);
      ++count;
      done = true;
    }
  }
  std::vector<double> by_population(config.populations.size(), 0.0);
  for (std::size_t share = 0; share < spec.shares.size(); ++share)
    by_population[spec.shares[share].population] += volume[share];
  std::ostringstream outcome;
  if (total >= spec.target_volume_m3) {
    outcome << "target volume reached";
  } else {
    outcome << "stopped after " << attempts << " attempts with "
            << total / spec.target_volume_m3 * 100.0
            << "% of the target volume: the region is too full for random insertion (enlarge it)";
  }
  if (spec.shares.size() > 1) {
    outcome << "; volume fractions";
    for (std::size_t share = 0; share < spec.shares.size(); ++share) {
      const int p = spec.shares[share].population;
      outcome << (share ? ", " : " ") << config.populations[p].name << " "
              << volume[share] / std::max(total, 1e-300) << " (asked "
              << spec.shares[share].volume_fraction << ")";
    }
  }
  return {"random_box", count, total, outcome.str(), by_population};
}

InsertionReport::Entry insert_lattice(const SimulationConfig& config, const LatticeInsertion& spec,
                                      std::vector<NewParticle>& placed) {
  const Population& population = config.populations[spec.population];
  Random random(spec.seed);
  std::array<int, 3> sites{};
  for (int axis = 0; axis < 3; ++axis) {
    sites[axis] = static_cast<int>(
        std::floor((spec.region.upper_m[axis] - spec.region.lower_m[axis]) / spec.spacing_m));
  }
  std::int64_t count = 0;
  double total = 0.0;
  for (int k = 0; k < sites[2] && count < spec.max_count; ++k) {
    for (int j = 0; j < sites[1] && count < spec.max_count; ++j) {
      for (int i = 0; i < sites[0] && count < spec.max_count; ++i) {
        const double radius =
            0.5 * random.uniform(population.diameter_min_m, population.diameter_max_m);
        NewParticle p = new_body(config, spec.population, Vector3::Zero(), radius, random);
        if (p.shape >= 0 && spec.spacing_m - 2.0 * spec.jitter_m < 2.0 * p.bounding_radius_m) {
          throw std::invalid_argument(
              "lattice insertion: the spacing less twice the jitter is smaller than a clump's "
              "bounding diameter, so clumps could overlap");
        }
        const Vector3 site =
            spec.region.lower_m + spec.spacing_m * Vector3(i + 0.5, j + 0.5, k + 0.5);
        for (int axis = 0; axis < 3; ++axis) {
          p.position_m[axis] = site[axis] + random.uniform(-spec.jitter_m, spec.jitter_m);
          p.velocity_m_per_s[axis] =
              random.uniform(-spec.velocity_amplitude_m_per_s, spec.velocity_amplitude_m_per_s);
        }
        placed.push_back(p);
        total += sphere_volume(p.radius_m);
        ++count;
      }
    }
  }
  const bool capped = count >= spec.max_count;
  std::vector<double> by_population(config.populations.size(), 0.0);
  by_population[spec.population] = total;
  return {"lattice", count, total, capped ? "reached max_count" : "filled every lattice site",
          by_population};
}

InsertionReport::Entry insert_explicit(const SimulationConfig& config,
                                       const ExplicitInsertion& spec,
                                       std::vector<NewParticle>& placed) {
  double total = 0.0;
  std::vector<double> by_population(config.populations.size(), 0.0);
  for (const ExplicitParticle& e : spec.particles) {
    const Population& population = config.populations[e.population];
    NewParticle p;
    p.population = e.population;
    p.position_m = e.position_m;
    p.velocity_m_per_s = e.velocity_m_per_s;
    p.angular_velocity_rad_per_s = e.angular_velocity_rad_per_s;
    p.radius_m = e.radius_m;
    p.bounding_radius_m = e.radius_m;
    p.temperature_k = e.temperature_k;
    if (population.clumps()) {
      if (e.shape < 0 || e.shape >= static_cast<int>(population.shapes.size()))
        throw std::invalid_argument("explicit particle: shape index outside the population's");
      p.shape = e.shape;
      p.orientation = e.orientation.normalized();
      p.bounding_radius_m = 2.0 * e.radius_m * population.shapes[e.shape].bounding_radius;
    }
    placed.push_back(p);
    total += sphere_volume(e.radius_m);
    by_population[e.population] += sphere_volume(e.radius_m);
  }
  return {"explicit", static_cast<std::int64_t>(spec.particles.size()), total,
          "placed every listed particle", by_population};
}

}  // namespace

std::vector<NewParticle> insert_particles(const SimulationConfig& config, InsertionReport& report) {
  std::vector<NewParticle> placed;
  for (const Insertion& insertion : config.insertions) {
    report.entries.push_back(std::visit(
        [&](const auto& spec) {
          using Spec = std::decay_t<decltype(spec)>;
          if constexpr (std::is_same_v<Spec, RandomBoxInsertion>)
            return insert_random_box(config, spec, placed);
          if constexpr (std::is_same_v<Spec, LatticeInsertion>)
            return insert_lattice(config, spec, placed);
          if constexpr (std::is_same_v<Spec, ExplicitInsertion>)
            return insert_explicit(config, spec, placed);
        },
        insertion));
  }
  return placed;
}

}  // namespace powderdem
