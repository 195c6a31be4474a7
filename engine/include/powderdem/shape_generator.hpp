#pragma once
// Clump shapes fitted to a target solid (docs/shapes.md): the target is voxelised, the exact
// Euclidean distance transform gives every inside voxel the radius of the largest sphere centred
// there that stays inside, and such spheres are placed greedily, each the one that covers the most
// target voxels not yet covered, until there are enough of them or they cover enough of the
// target. In the spirit of the distance-transform generator of CLUMP (Angelidakis, Nadimi, Otsubo
// and Utili 2021).

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "powderdem/shape.hpp"
#include "powderdem/triangle_mesh.hpp"

namespace powderdem {

inline constexpr int kMaxGeneratedSpheres = 1000;
inline constexpr int kMinVoxelsPerAxis = 8;
// A grid has at most kMaxVoxelsPerAxis + 4 voxels a side: under 18 million voxels, about 300 MB
// of work arrays.
inline constexpr int kMaxVoxelsPerAxis = 256;
inline constexpr int kMaxSurfaceSamples = 10'000'000;

// Cubic voxels over a box. Voxel (i, j, k), x running fastest, has its centre at
// origin + voxel (i + 1/2, j + 1/2, k + 1/2).
struct VoxelGrid {
  Vector3 origin_m = Vector3::Zero();
  double voxel_m = 1.0;
  std::array<int, 3> count{0, 0, 0};
  std::vector<std::uint8_t> inside;  // 1 where the voxel's centre is inside the target

  std::int64_t size() const { return std::int64_t{count[0]} * count[1] * count[2]; }
  std::int64_t index(int i, int j, int k) const {
    return i + std::int64_t{count[0]} * (j + std::int64_t{count[1]} * k);
  }
  Vector3 centre_m(int i, int j, int k) const {
    return origin_m + voxel_m * Vector3(i + 0.5, j + 0.5, k + 0.5);
  }
};

// A closed solid to fit a clump to.
class ShapeTarget {
 public:
  virtual ~ShapeTarget() = default;
  // What a shape file's `target` says, e.g. "ellipsoid 1.6:1.2:1 roughness 0.1 seed 3".
  virtual std::string description() const = 0;
  virtual double volume_m3() const = 0;
  // A closed, outward-facing triangulation: the surface samples of the fidelity figures, and
  // something to draw.
  virtual const TriangleMesh& surface() const = 0;
  // Sets grid.inside at every voxel centre; the grid covers the surface's bounding box.
  virtual void mark_inside(VoxelGrid& grid) const = 0;
};

// An ellipsoid with semi-axes a, b, c along x, y, z, its radius along each direction u optionally
// perturbed: r(u) = r_ellipsoid(u) (1 + roughness f(u)). The field f is a sum of real spherical
// harmonics of degrees 2 to 5 (degree 0 would only resize, degree 1 only shift) with coefficients
// drawn uniformly from [-1/l, 1/l] by std::mt19937_64 seeded with `seed` (a generator whose
// sequence the C++ standard fixes, so a seed gives the same shape everywhere), scaled to a root
// mean square of 1 over the sphere: `roughness` is the RMS relative change of the radius.
class EllipsoidTarget final : public ShapeTarget {
 public:
  static constexpr int kFirstDegree = 2;
  static constexpr int kLastDegree = 5;
  static constexpr double kMaxRoughness = 0.3;
  static constexpr double kMaxAspectRatio = 20.0;  // beyond, the thin axis gets too few voxels

  EllipsoidTarget(const Vector3& semi_axes_m, double roughness = 0.0, std::uint64_t seed = 1);

  std::string description() const override;
  double volume_m3() const override { return volume_m3_; }
  const TriangleMesh& surface() const override { return surface_; }
  void mark_inside(VoxelGrid& grid) const override;

  // f(u), RMS 1 over the unit sphere; `direction` need not be normalised.
  double perturbation(const Vector3& direction) const;
  double radius_m(const Vector3& direction) const;

 private:
  void draw_roughness();
  void triangulate_surface();
  void integrate_volume();

  Vector3 semi_axes_m_;
  double roughness_;
  std::uint64_t seed_;
  std::vector<double> coefficients_;  // by degree l, then order m = -l..l
  double volume_m3_ = 0.0;
  TriangleMesh surface_;
};

// A closed, consistently oriented triangle mesh (check_closed_and_oriented); inside is decided by
// the parity of the surface crossings along a ray through each column of voxels.
class MeshTarget final : public ShapeTarget {
 public:
  MeshTarget(TriangleMesh mesh, std::string description);

  std::string description() const override { return description_; }
  double volume_m3() const override { return volume_m3_; }
  const TriangleMesh& surface() const override { return mesh_; }
  void mark_inside(VoxelGrid& grid) const override;

 private:
  TriangleMesh mesh_;
  std::string description_;
  double volume_m3_ = 0.0;
};

struct SpherePlaced {
  int index = 0;
  double radius_m = 0.0;
  double covered_fraction = 0.0;  // of the target's inside voxels, with this sphere
};

struct ClumpGeneratorOptions {
  int max_spheres = 10;  // [1, kMaxGeneratedSpheres]
  // (0, 1]: stop early once this share of the target's inside voxels lies in some sphere.
  double coverage_target = 1.0;
  // Voxels along the longest side of the target's bounding box.
  int voxels_per_axis = 100;
  int surface_samples = 20'000;          // target surface points for the surface deviations
  int mass_cells_per_axis = 160;         // union_mass_properties of the clump
  int area_samples_per_sphere = 20'000;  // union_surface_area_m2 of the clump
  std::function<void(const SpherePlaced&)> on_sphere;  // progress, optional
};

// How well a clump reproduces its target; lengths in units of the clump's equivalent diameter.
struct ShapeFidelity {
  double volume_ratio = 0.0;  // clump / target
  // Over the target surface samples, |distance to the clump's surface|: exact where a sample
  // lies outside the clump, where it lies inside the depth inside the deepest single sphere (a
  // lower bound; the spheres are inscribed, so samples inside are few and shallow).
  double mean_surface_deviation = 0.0;
  double max_surface_deviation = 0.0;
  double sphericity = 0.0;  // pi^(1/3) (6 V)^(2/3) / A of the clump
  double elongation = 0.0;  // b/a of the clump's extents a >= b >= c along its principal axes
  double flatness = 0.0;    // c/b
};

struct GeneratedClump {
  ClumpShape shape;
  ShapeFidelity fidelity;
  // The spheres in the target's frame and units, and the map from there to the shape's frame.
  std::vector<Vector3> centres_m;
  std::vector<double> radii_m;
  PrincipalFrame frame;
  double voxel_m = 0.0;
  double covered_fraction = 0.0;
};

GeneratedClump generate_clump(const ShapeTarget& target, std::string name,
                              const ClumpGeneratorOptions& options = {});

}  // namespace powderdem
