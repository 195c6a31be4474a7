#include "powderdem/shape_generator.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

#include "shapes/distance_transform.hpp"

namespace powderdem {
namespace {

// A candidate sphere reaching less than this many voxels beyond a neighbour's sphere is left out:
// measured on a 2:1.4:1 ellipsoid, 0.25 keeps a tenth of the inside voxels and the same clumps,
// 0.5 already loses a percent of volume at 40 spheres.
constexpr double kContainmentSlack = 0.25;
// Empty voxels around the target, so that the distance transform always finds the outside.
constexpr int kPaddingVoxels = 2;
// Surface samples are random but always the same: the fidelity figures of a shape reproduce.
constexpr std::uint64_t kSurfaceSampleSeed = 20210601;

void check_options(const ClumpGeneratorOptions& o) {
  auto in_range = [](const char* name, long long value, long long low, long long high) {
    if (value < low || value > high) {
      throw std::invalid_argument(std::string(name) + " must be in [" + std::to_string(low) + ", " +
                                  std::to_string(high) + "], not " + std::to_string(value));
    }
  };
  in_range("the sphere count", o.max_spheres, 1, kMaxGeneratedSpheres);
  in_range("voxels per axis", o.voxels_per_axis, kMinVoxelsPerAxis, kMaxVoxelsPerAxis);
  in_range("surface samples", o.surface_samples, 1, kMaxSurfaceSamples);
  if (!(o.coverage_target > 0.0 && o.coverage_target <= 1.0)) {
    throw std::invalid_argument("the coverage target must be in (0, 1], not " +
                                std::to_string(o.coverage_target));
  }
}

VoxelGrid grid_around(const TriangleMesh& surface, int voxels_per_axis) {
  Vector3 lower = Vector3::Constant(INFINITY);
  Vector3 upper = Vector3::Constant(-INFINITY);
  for (const auto& t : surface.triangles) {
    for (const Vector3& corner : t) {
      lower = lower.cwiseMin(corner);
      upper = upper.cwiseMax(corner);
    }
  }
  const Vector3 extent = upper - lower;
  if (!extent.allFinite() || !(extent.minCoeff() > 0.0))
    throw std::invalid_argument("the target surface is flat or not finite");
  VoxelGrid grid;
  grid.voxel_m = extent.maxCoeff() / voxels_per_axis;
  for (int axis = 0; axis < 3; ++axis) {
    grid.count[axis] =
        static_cast<int>(std::ceil(extent[axis] / grid.voxel_m)) + 2 * kPaddingVoxels;
  }
  const Vector3 counts(grid.count[0], grid.count[1], grid.count[2]);
  grid.origin_m = 0.5 * (lower + upper) - 0.5 * grid.voxel_m * counts;
  grid.inside.assign(grid.size(), 0);
  return grid;
}

// The greedy placement (docs/shapes.md). A voxel's inscribed radius is its distance to the
// nearest outside voxel centre: the largest sphere centred there holding no outside voxel centre
// (with many such centres just beyond the surface, the nearest lies very close to it, so no half
// voxel is taken off). Candidates are the centres of spheres that are not, to within
// kContainmentSlack, inside a neighbour's sphere: about the voxels of the medial axis. Each new
// sphere is the candidate that adds the most uncovered inside voxels, found by lazy evaluation:
// a candidate's gain only falls as spheres are added, so a stale gain is an upper bound and only
// the candidates whose bound reaches the top are counted again.
class Placement {
 public:
  Placement(const VoxelGrid& grid, std::vector<float> squared_radius)
      : grid_(grid), squared_radius_(std::move(squared_radius)), uncovered_(grid.inside) {
    for (std::int64_t v = 0; v < grid.size(); ++v) {
      if (!grid.inside[v]) continue;
      centroid_ += position(v);
      ++inside_count_;
    }
    if (inside_count_ == 0)
      throw std::invalid_argument("no voxel centre lies inside the target: use more voxels");
    centroid_ /= static_cast<double>(inside_count_);
    for (std::int64_t v = 0; v < grid.size(); ++v) {
      if (!grid.inside[v] || !maximal(v)) continue;
      heap_.push_back({static_cast<double>(voxels_in_sphere(squared_radius_[v])),
                       squared_radius_[v], (position(v) - centroid_).squaredNorm(), v});
    }
    std::make_heap(heap_.begin(), heap_.end());
  }

  // The next sphere, or false when every inside voxel is covered.
  bool place_next(Vector3& centre_m, double& radius_m) {
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end());
      Candidate top = heap_.back();
      heap_.pop_back();
      top.gain = static_cast<double>(sweep_sphere(top.voxel, false));
      if (top.gain == 0.0) continue;
      if (!heap_.empty() && heap_.front().gain > top.gain) {
        heap_.push_back(top);
        std::push_heap(heap_.begin(), heap_.end());
        continue;
      }
      covered_count_ += sweep_sphere(top.voxel, true);
      centre_m = grid_.origin_m + grid_.voxel_m * position(top.voxel);
      radius_m = std::sqrt(double{squared_radius_[top.voxel]}) * grid_.voxel_m;
      return true;
    }
    return false;
  }

  double covered_fraction() const {
    return static_cast<double>(covered_count_) / static_cast<double>(inside_count_);
  }

 private:
  struct Candidate {
    double gain;           // uncovered voxels in its sphere, or an upper bound on them
    float squared_radius;  // voxels^2
    double spread;         // squared distance from the centroid of the inside voxels, voxels^2
    std::int64_t voxel;

    // Larger gain first, then the larger sphere, then (as CLUMP does) the one farther from the
    // centroid, which sends equal spheres to the extremities, then the lower index.
    bool operator<(const Candidate& o) const {
      if (gain != o.gain) return gain < o.gain;
      if (squared_radius != o.squared_radius) return squared_radius < o.squared_radius;
      if (spread != o.spread) return spread < o.spread;
      return voxel > o.voxel;
    }
  };

  std::array<int, 3> cell(std::int64_t v) const {
    const std::int64_t layer = std::int64_t{grid_.count[0]} * grid_.count[1];
    return {static_cast<int>(v % grid_.count[0]), static_cast<int>((v % layer) / grid_.count[0]),
            static_cast<int>(v / layer)};
  }
  // The voxel centre in voxels from the grid's origin.
  Vector3 position(std::int64_t v) const {
    const auto [i, j, k] = cell(v);
    return Vector3(i + 0.5, j + 0.5, k + 0.5);
  }

  bool in_grid(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < grid_.count[0] && j < grid_.count[1] &&
           k < grid_.count[2];
  }

  bool maximal(std::int64_t v) const {
    const auto [i, j, k] = cell(v);
    const double radius = std::sqrt(double{squared_radius_[v]});
    for (int dk = -1; dk <= 1; ++dk) {
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          if (!in_grid(i + di, j + dj, k + dk)) continue;
          const std::int64_t n = grid_.index(i + di, j + dj, k + dk);
          if (n == v || !grid_.inside[n]) continue;
          const double step = std::sqrt(double(di * di + dj * dj + dk * dk));
          if (radius + step - kContainmentSlack <= std::sqrt(double{squared_radius_[n]}))
            return false;
        }
      }
    }
    return true;
  }

  // Lattice points strictly inside a sphere of this squared radius about a lattice point: the
  // gain of a sphere while nothing is covered.
  std::int64_t voxels_in_sphere(float squared_radius) {
    const auto r2 = static_cast<std::int64_t>(squared_radius);
    auto [known, fresh] = lattice_count_.try_emplace(r2, 0);
    if (!fresh) return known->second;
    const int reach = static_cast<int>(std::ceil(std::sqrt(double(r2))));
    for (std::int64_t dk = -reach; dk <= reach; ++dk) {
      for (std::int64_t dj = -reach; dj <= reach; ++dj) {
        const std::int64_t rest = r2 - dj * dj - dk * dk;
        if (rest > 0) known->second += 2 * half_row(rest) + 1;
      }
    }
    return known->second;
  }
  // The largest d with d^2 < rest (rest > 0).
  static int half_row(std::int64_t rest) {
    auto d = static_cast<std::int64_t>(std::sqrt(double(rest)));
    while (d * d >= rest) --d;
    while ((d + 1) * (d + 1) < rest) ++d;
    return static_cast<int>(d);
  }

  // Uncovered inside voxel centres strictly inside the sphere of voxel v, optionally covered.
  std::int64_t sweep_sphere(std::int64_t v, bool cover) {
    const auto centre = cell(v);
    const auto r2 = static_cast<std::int64_t>(squared_radius_[v]);
    const int reach = static_cast<int>(std::ceil(std::sqrt(double(r2))));
    std::int64_t count = 0;
    for (int dk = -reach; dk <= reach; ++dk) {
      const int k = centre[2] + dk;
      if (k < 0 || k >= grid_.count[2]) continue;
      for (int dj = -reach; dj <= reach; ++dj) {
        const int j = centre[1] + dj;
        const std::int64_t rest = r2 - std::int64_t{dj} * dj - std::int64_t{dk} * dk;
        if (j < 0 || j >= grid_.count[1] || rest <= 0) continue;
        const int half = half_row(rest);
        const int first = std::max(0, centre[0] - half);
        const int last = std::min(grid_.count[0] - 1, centre[0] + half);
        std::uint8_t* row = uncovered_.data() + grid_.index(0, j, k);
        count += std::count(row + first, row + last + 1, std::uint8_t{1});
        if (cover) std::fill(row + first, row + last + 1, std::uint8_t{0});
      }
    }
    return count;
  }

  const VoxelGrid& grid_;
  std::vector<float> squared_radius_;    // inscribed, in voxels^2 (integers)
  std::vector<std::uint8_t> uncovered_;  // inside and in no sphere yet
  std::vector<Candidate> heap_;
  std::map<std::int64_t, std::int64_t> lattice_count_;  // by squared radius
  Vector3 centroid_ = Vector3::Zero();                  // in voxels from the origin
  std::int64_t inside_count_ = 0;
  std::int64_t covered_count_ = 0;
};

// Area-uniform random points on the triangles.
std::vector<Vector3> surface_samples(const TriangleMesh& surface, int count) {
  std::vector<double> cumulative_area;
  cumulative_area.reserve(surface.triangles.size());
  double total = 0.0;
  for (const auto& t : surface.triangles) {
    total += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
    cumulative_area.push_back(total);
  }
  std::mt19937_64 generator(kSurfaceSampleSeed);
  auto unit = [&] { return static_cast<double>(generator() >> 11) * 0x1.0p-53; };
  std::vector<Vector3> samples;
  samples.reserve(count);
  for (int n = 0; n < count; ++n) {
    const auto chosen =
        std::upper_bound(cumulative_area.begin(), cumulative_area.end(), unit() * total);
    const auto& t = surface.triangles[std::min<std::size_t>(chosen - cumulative_area.begin(),
                                                            surface.triangles.size() - 1)];
    const double root = std::sqrt(unit());
    const double along = unit();
    samples.push_back((1.0 - root) * t[0] + root * (1.0 - along) * t[1] + root * along * t[2]);
  }
  return samples;
}

ShapeFidelity measure_fidelity(const ShapeTarget& target, const GeneratedClump& clump,
                               double clump_volume_m3, int sample_count) {
  ShapeFidelity f;
  f.volume_ratio = clump_volume_m3 / target.volume_m3();
  double sum = 0.0;
  for (const Vector3& p : surface_samples(target.surface(), sample_count)) {
    double nearest = INFINITY;
    for (std::size_t u = 0; u < clump.radii_m.size(); ++u)
      nearest = std::min(nearest, (p - clump.centres_m[u]).norm() - clump.radii_m[u]);
    const double deviation = std::abs(nearest) * clump.frame.scale_per_m;
    sum += deviation;
    f.max_surface_deviation = std::max(f.max_surface_deviation, deviation);
  }
  f.mean_surface_deviation = sum / sample_count;
  const ClumpShape& s = clump.shape;
  f.sphericity = std::cbrt(units::pi) * std::pow(6.0 * s.volume, 2.0 / 3.0) / s.surface_area;
  Vector3 extent;
  for (int axis = 0; axis < 3; ++axis) {
    double low = INFINITY;
    double high = -INFINITY;
    for (std::size_t u = 0; u < s.sphere_count(); ++u) {
      low = std::min(low, s.sphere_offset[u][axis] - s.sphere_radius[u]);
      high = std::max(high, s.sphere_offset[u][axis] + s.sphere_radius[u]);
    }
    extent[axis] = high - low;
  }
  std::sort(extent.data(), extent.data() + 3, std::greater<>());
  f.elongation = extent[1] / extent[0];
  f.flatness = extent[2] / extent[1];
  return f;
}

}  // namespace

GeneratedClump generate_clump(const ShapeTarget& target, std::string name,
                              const ClumpGeneratorOptions& options) {
  check_options(options);
  VoxelGrid grid = grid_around(target.surface(), options.voxels_per_axis);
  target.mark_inside(grid);
  Placement placement(grid, squared_distance_to_outside(grid.inside, grid.count));
  GeneratedClump clump;
  clump.voxel_m = grid.voxel_m;
  Vector3 centre_m;
  double radius_m = 0.0;
  while (static_cast<int>(clump.radii_m.size()) < options.max_spheres &&
         placement.place_next(centre_m, radius_m)) {
    clump.centres_m.push_back(centre_m);
    clump.radii_m.push_back(radius_m);
    clump.covered_fraction = placement.covered_fraction();
    if (options.on_sphere) {
      options.on_sphere(SpherePlaced{static_cast<int>(clump.radii_m.size()) - 1, radius_m,
                                     clump.covered_fraction});
    }
    if (clump.covered_fraction >= options.coverage_target) break;
  }

  const MassProperties mass =
      union_mass_properties(clump.centres_m, clump.radii_m, options.mass_cells_per_axis);
  clump.frame = principal_frame(mass);
  clump.shape = make_clump_shape(std::move(name), clump.centres_m, clump.radii_m, mass,
                                 options.area_samples_per_sphere);
  clump.fidelity = measure_fidelity(target, clump, mass.volume_m3, options.surface_samples);
  return clump;
}

}  // namespace powderdem
