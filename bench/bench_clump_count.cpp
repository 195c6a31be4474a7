// What shape fidelity costs (docs/shapes.md): the target of shapes/pa12/shape-05 fitted with
// N = 1, 3, 5, 10, 20, 40 spheres; for each N the fit's fidelity figures, the engine's time step
// (set by the smallest sphere) and the cost of a clump-second relative to a sphere, and a bed of
// such clumps settled on a substrate between four walls: its packing fraction, coordination
// number and sphere-steps per second.
//
//   bench_clump_count [--bodies N] [--settle-ms T] [--gravity G] [--threads N] [--spheres N,...]
//     --bodies N     clumps in the bed (default 2000)
//     --settle-ms T  simulated settling time (default 4; 0: fits and time steps only)
//     --gravity G    gravity in units of 9.81 m/s^2 (default 10: a bed settles in milliseconds
//                    instead of tens; without adhesion its packing hardly minds)
//     --threads N    threads for the passes (default 0: all cores)
//     --spheres      the sphere counts (default 1,3,5,10,20,40)
//
// PA12 of the paper's Table 1 without adhesion or thermal softening, equivalent diameter 30 um.
// The bodies start on a jittered lattice a little wider than their bounding spheres and fall.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "powderdem/shape_generator.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem/time_step.hpp"

namespace {

using namespace powderdem;
using Clock = std::chrono::steady_clock;

constexpr double kDiameter = 30e-6;
constexpr double kBedDepth = 8.0 * kDiameter;  // at a packing of 0.6
constexpr double kChunkTime = 2.5e-4;          // s between progress lines
constexpr int kPackingSamples = 200'000;
constexpr int kMaxBodies = 100'000;
constexpr double kMaxSettleMs = 100.0;

struct Options {
  int bodies = 2000;
  int threads = 0;
  double settle_ms = 4.0;
  double gravity = 10.0;
  std::vector<int> spheres{1, 3, 5, 10, 20, 40};
};

struct Bed {
  double side_m = 0.0;   // the square floor's side
  double packing = 0.0;  // in the measuring window
  double coordination = 0.0;
  double kinetic_per_weight = 0.0;  // mean kinetic energy / (m g d) at the end
  std::int64_t steps = 0;
  std::int64_t sphere_count = 0;
  double wall_s = 0.0;
};

// A lattice of `bodies` sites, layer on layer from the substrate, whose sites keep the clumps'
// bounding spheres apart and off the walls; the floor is sized for a settled bed kBedDepth deep.
SimulationConfig bed_config(const ClumpShape& shape, const Options& o) {
  SimulationConfig c;
  c.materials = {Material{}};
  c.models.adhesion = AdhesionModel::kNone;
  c.models.thermal_softening = false;
  Population clumps;
  clumps.name = "clumps";
  clumps.diameter_min_m = kDiameter;
  clumps.diameter_max_m = kDiameter;
  clumps.shapes = {shape};
  c.populations = {clumps};
  LatticeInsertion lattice;
  lattice.jitter_m = 0.02 * kDiameter;
  lattice.spacing_m = 2.04 * shape.bounding_radius * kDiameter + 2.0 * lattice.jitter_m;
  lattice.velocity_amplitude_m_per_s = 0.01;
  lattice.max_count = o.bodies;
  const double solid_m3 = o.bodies * units::pi / 6.0 * std::pow(kDiameter, 3);
  const int per_side = std::max(
      2,
      static_cast<int>(std::lround(std::sqrt(solid_m3 / (0.6 * kBedDepth)) / lattice.spacing_m)));
  const int layers = (o.bodies + per_side * per_side - 1) / (per_side * per_side);
  const double side_m = per_side * lattice.spacing_m;
  const double top_m = layers * lattice.spacing_m;
  lattice.region = {Vector3::Zero(), Vector3(side_m, side_m, top_m)};
  c.insertions = {lattice};
  c.domain.lower_m = Vector3::Zero();
  c.domain.upper_m = Vector3(side_m, side_m, top_m + 5.0 * kDiameter);
  c.domain.periodic_x = false;
  c.domain.periodic_y = false;
  c.planes = {{"substrate", Vector3::Zero(), Vector3::UnitZ(), 0, 393.0},
              {"x-", Vector3::Zero(), Vector3::UnitX(), 0, 393.0},
              {"x+", Vector3(side_m, 0, 0), -Vector3::UnitX(), 0, 393.0},
              {"y-", Vector3::Zero(), Vector3::UnitY(), 0, 393.0},
              {"y+", Vector3(0, side_m, 0), -Vector3::UnitY(), 0, 393.0}};
  c.gravity_m_per_s2 = Vector3(0.0, 0.0, -9.81 * o.gravity);
  // A free fall from the top of the lattice reaches about this speed.
  c.time_step.max_expected_speed_m_per_s = std::sqrt(2.0 * 9.81 * o.gravity * top_m);
  c.end_time_s = std::max(o.settle_ms, 1e-3) * 1e-3;
  return c;
}

// Spheres binned in cubic cells of the largest sphere diameter: neighbours of a point or sphere.
class SphereCells {
 public:
  SphereCells(const SphereArrays& s, const Vector3& upper_m) {
    cell_m_ = 2.0 * s.radius_m.maxCoeff();
    for (int a = 0; a < 3; ++a) count_[a] = std::max(1, static_cast<int>(upper_m[a] / cell_m_) + 1);
    cells_.resize(static_cast<std::size_t>(count_[0]) * count_[1] * count_[2]);
    for (Eigen::Index u = 0; u < s.size(); ++u) cells_[cell_of(s.position_m.col(u))].push_back(u);
  }

  // Calls visit(u) for every sphere in the 27 cells around x.
  template <typename Visit>
  void around(const Vector3& x, Visit visit) const {
    int base[3];
    for (int a = 0; a < 3; ++a) base[a] = clamp_cell(x[a], a);
    for (int k = std::max(0, base[2] - 1); k <= std::min(count_[2] - 1, base[2] + 1); ++k)
      for (int j = std::max(0, base[1] - 1); j <= std::min(count_[1] - 1, base[1] + 1); ++j)
        for (int i = std::max(0, base[0] - 1); i <= std::min(count_[0] - 1, base[0] + 1); ++i)
          for (const Eigen::Index u : cells_[index(i, j, k)]) visit(u);
  }

 private:
  int clamp_cell(double x, int axis) const {
    return std::clamp(static_cast<int>(std::floor(x / cell_m_)), 0, count_[axis] - 1);
  }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(count_[0]) * (j + count_[1] * k);
  }
  std::size_t cell_of(const Vector3& x) const {
    return index(clamp_cell(x[0], 0), clamp_cell(x[1], 1), clamp_cell(x[2], 2));
  }

  double cell_m_;
  int count_[3];
  std::vector<std::vector<Eigen::Index>> cells_;
};

// Packing fraction by random points in a window two diameters clear of the walls and the
// substrate and of the bed's surface (the 90th percentile of the body centres' heights), and the
// mean number of other bodies a body there touches.
void measure_bed(const Simulation& sim, Bed& bed) {
  const BodyArrays& b = sim.bodies();
  const SphereArrays& s = sim.spheres();
  std::vector<double> heights(b.size());
  for (Eigen::Index i = 0; i < b.size(); ++i) heights[i] = b.position_m(2, i);
  std::nth_element(heights.begin(), heights.begin() + heights.size() * 9 / 10, heights.end());
  const double top_m = heights[heights.size() * 9 / 10];
  const Vector3 lower = Vector3::Constant(2.0 * kDiameter);
  const Vector3 upper(bed.side_m - 2.0 * kDiameter, bed.side_m - 2.0 * kDiameter,
                      top_m - 2.0 * kDiameter);
  if ((upper - lower).minCoeff() <= 0.0)
    throw std::runtime_error("the bed is too small for a measuring window: use more bodies");
  const SphereCells cells(s, sim.config().domain.upper_m);
  std::mt19937_64 generator(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int solid = 0;
  for (int n = 0; n < kPackingSamples; ++n) {
    const Vector3 x =
        lower +
        (upper - lower).cwiseProduct(Vector3(unit(generator), unit(generator), unit(generator)));
    bool inside = false;
    cells.around(x, [&](Eigen::Index u) {
      inside = inside || (s.position_m.col(u) - x).squaredNorm() < s.radius_m[u] * s.radius_m[u];
    });
    solid += inside;
  }
  bed.packing = static_cast<double>(solid) / kPackingSamples;
  std::int64_t touching = 0;
  std::int64_t counted = 0;
  std::vector<std::int32_t> partners;
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    const Vector3 centre = b.position_m.col(i);
    if ((centre - lower).minCoeff() < 0.0 || (upper - centre).minCoeff() < 0.0) continue;
    partners.clear();
    for (int u = b.first_sphere[i]; u < b.first_sphere[i] + b.sphere_count[i]; ++u) {
      cells.around(s.position_m.col(u), [&](Eigen::Index v) {
        const double reach = s.radius_m[u] + s.radius_m[v];
        if (s.owner[v] != i &&
            (s.position_m.col(u) - s.position_m.col(v)).squaredNorm() < reach * reach)
          partners.push_back(s.owner[v]);
      });
    }
    std::sort(partners.begin(), partners.end());
    touching += std::unique(partners.begin(), partners.end()) - partners.begin();
    ++counted;
  }
  bed.coordination = counted > 0 ? static_cast<double>(touching) / counted : 0.0;
}

Bed settle(const SimulationConfig& config, const Options& o) {
  Bed bed;
  bed.side_m = config.domain.upper_m.x();
  Simulation sim(config);
  sim.set_threads(o.threads);
  if (sim.bodies().size() != o.bodies)
    throw std::runtime_error("the lattice took " + std::to_string(sim.bodies().size()) + " bodies");
  bed.sphere_count = sim.spheres().size();
  const auto chunk = static_cast<std::int64_t>(std::ceil(kChunkTime / sim.dt_s()));
  const auto start = Clock::now();
  while (!sim.finished()) {
    sim.step(std::min(chunk, static_cast<std::int64_t>(std::ceil(
                                 (config.end_time_s - sim.time_s()) / sim.dt_s() - 0.5))));
    const Diagnostics d = sim.diagnostics();
    std::fprintf(stderr, "\r  t = %.2f ms, %lld contacts, max speed %.3g m/s   ",
                 1e3 * sim.time_s(), static_cast<long long>(d.contact_count), d.max_speed_m_per_s);
  }
  std::fprintf(stderr, "\n");
  bed.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  bed.steps = sim.step_index();
  const double mass_kg = sim.bodies().mass_kg[0];
  bed.kinetic_per_weight =
      sim.diagnostics().kinetic_energy_j / o.bodies / (mass_kg * 9.81 * o.gravity * kDiameter);
  measure_bed(sim, bed);
  return bed;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (k + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
    const std::string value = argv[++k];
    if (arg == "--bodies") {
      o.bodies = std::stoi(value);
      if (o.bodies < 100 || o.bodies > kMaxBodies)
        throw std::invalid_argument("--bodies must be in [100, " + std::to_string(kMaxBodies) +
                                    "]");
    } else if (arg == "--settle-ms") {
      o.settle_ms = std::stod(value);
      if (!(o.settle_ms >= 0.0 && o.settle_ms <= kMaxSettleMs))
        throw std::invalid_argument("--settle-ms must be in [0, " + std::to_string(kMaxSettleMs) +
                                    "]");
    } else if (arg == "--threads") {
      o.threads = std::stoi(value);
    } else if (arg == "--gravity") {
      o.gravity = std::stod(value);
      if (!(o.gravity >= 1.0 && o.gravity <= 100.0))
        throw std::invalid_argument("--gravity must be in [1, 100]");
    } else if (arg == "--spheres") {
      o.spheres.clear();
      std::stringstream list(value);
      for (std::string item; std::getline(list, item, ',');) o.spheres.push_back(std::stoi(item));
      for (const int n : o.spheres) {
        if (n < 1 || n > kMaxGeneratedSpheres)
          throw std::invalid_argument("--spheres counts must be in [1, " +
                                      std::to_string(kMaxGeneratedSpheres) + "]");
      }
    } else {
      throw std::invalid_argument("unknown option " + arg);
    }
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    const EllipsoidTarget target(Vector3(1.65, 1.2, 1.0), 0.10, 6);  // shapes/pa12/shape-05
    std::printf("target %s; %d bodies of d = %.0f um, gravity %g g, %g ms settling\n",
                target.description().c_str(), o.bodies, kDiameter * 1e6, o.gravity, o.settle_ms);
    std::printf(
        "| N | volume ratio | mean dev. (d) | max dev. (d) | sphericity | b/a | c/b | fit (s) | dt "
        "(s) "
        "| cost / sphere's | packing | coordination | KE / (m g d) | sphere-steps/s |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    double sphere_dt_s = 0.0;
    for (const int n : o.spheres) {
      ClumpGeneratorOptions fit;
      fit.max_spheres = n;
      const auto fit_start = Clock::now();
      const GeneratedClump clump = generate_clump(target, "pa12-05-" + std::to_string(n), fit);
      const double fit_s = std::chrono::duration<double>(Clock::now() - fit_start).count();
      const SimulationConfig config = bed_config(clump.shape, o);
      const double dt_s = estimate_time_step(config).dt_s;
      if (sphere_dt_s == 0.0) {
        ClumpShape sphere = make_clump_shape("sphere", {Vector3::Zero()}, {0.5});
        sphere_dt_s = estimate_time_step(bed_config(sphere, o)).dt_s;
      }
      const ShapeFidelity& f = clump.fidelity;
      std::printf("| %d | %.3f | %.4f | %.4f | %.3f | %.3f | %.3f | %.2f | %.3g | %.1f |", n,
                  f.volume_ratio, f.mean_surface_deviation, f.max_surface_deviation, f.sphericity,
                  f.elongation, f.flatness, fit_s, dt_s, n * sphere_dt_s / dt_s);
      if (o.settle_ms > 0.0) {
        std::fflush(stdout);
        const Bed bed = settle(config, o);
        std::printf(
            " %.3f | %.2f | %.2g | %.3g |\n", bed.packing, bed.coordination, bed.kinetic_per_weight,
            static_cast<double>(bed.sphere_count) * static_cast<double>(bed.steps) / bed.wall_s);
      } else {
        std::printf(" - | - | - | - |\n");
      }
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_clump_count: %s\n", e.what());
    return 1;
  }
  return 0;
}
