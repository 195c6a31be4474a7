#pragma once
// Rigid clumps of overlapping spheres: their geometry in the principal frame and the mass
// properties of the union of the spheres (never the sum of the sphere volumes).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "powderdem/units.hpp"

namespace powderdem {

// Volume, centre of mass and inertia tensor (about the centre of mass, per unit density) of a
// solid.
struct MassProperties {
  double volume_m3 = 0.0;
  Vector3 centroid_m = Vector3::Zero();
  Eigen::Matrix3d inertia_per_density_m5 = Eigen::Matrix3d::Zero();
};

// The mass properties of the union of spheres, integrated on a grid of `cells_per_axis`^3
// voxels over the spheres' bounding box (the voxel midpoint rule: the error falls as the square
// of the voxel size for smooth surfaces; 160 cells give about 0.1 % on two overlapping spheres).
MassProperties union_mass_properties(const std::vector<Vector3>& centres_m,
                                     const std::vector<double>& radii_m, int cells_per_axis);

// The exposed surface area of the union of spheres: each sphere's area times the share of
// `samples_per_sphere` evenly spread points (a Fibonacci lattice) on it that lie inside no other
// sphere.
double union_surface_area_m2(const std::vector<Vector3>& centres_m,
                             const std::vector<double>& radii_m, int samples_per_sphere);

// A clump shape in its principal frame: the centre of mass at the origin, the axes along the
// principal axes of inertia (right-handed, moments ascending), scaled to an equivalent diameter
// (the diameter of the sphere of the same volume) of 1 m. A body of equivalent diameter d uses
// offsets and radii times d, volume and area times d^3 and d^2, and inertia times rho d^5.
struct ClumpShape {
  std::string name;
  std::vector<Vector3> sphere_offset;  // at d = 1 m
  std::vector<double> sphere_radius;   // at d = 1 m
  double volume = units::pi / 6.0;     // at d = 1 m: pi/6 by construction
  double surface_area = units::pi;     // at d = 1 m (pi for a sphere)
  Vector3 principal_inertia_per_density = Vector3::Constant(units::pi / 60.0);  // at d = 1 m
  double bounding_radius = 0.5;  // the farthest sphere surface from the centre of mass, at d = 1 m

  std::size_t sphere_count() const { return sphere_radius.size(); }
};

// Where make_clump_shape puts a solid: its principal frame, scaled to the unit equivalent
// diameter.
struct PrincipalFrame {
  Vector3 centroid_m = Vector3::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns, moments ascending, right-handed
  Vector3 principal_inertia_per_density_m5 = Vector3::Zero();
  double scale_per_m = 1.0;  // 1 / the equivalent diameter

  // A point of the frame the solid was given in, in the principal frame at d = 1 m.
  Vector3 to_principal(const Vector3& x_m) const {
    return scale_per_m * (axes.transpose() * (x_m - centroid_m));
  }
};

PrincipalFrame principal_frame(const MassProperties& mass);

// The ClumpShape of spheres given in any frame and size: moved to the centre of mass, rotated
// into the principal frame and scaled to the unit equivalent diameter.
ClumpShape make_clump_shape(std::string name, const std::vector<Vector3>& centres_m,
                            const std::vector<double>& radii_m, int cells_per_axis = 160,
                            int samples_per_sphere = 20'000);

// The same from the union's mass properties when the caller has them already.
ClumpShape make_clump_shape(std::string name, const std::vector<Vector3>& centres_m,
                            const std::vector<double>& radii_m, const MassProperties& mass,
                            int samples_per_sphere = 20'000);

}  // namespace powderdem
