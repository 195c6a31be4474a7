// Mass properties of unions of spheres against an independent computation: two overlapping
// spheres (a lens-shaped overlap) integrated as a solid of revolution by Simpson's rule.

#include <cmath>

#include <gtest/gtest.h>

#include "powderdem/shape.hpp"

namespace powderdem {
namespace {

// Two spheres of radius R at z = -d/2 and +d/2: volume and principal moments (per unit density)
// of their union from its cross-section radius rho(z), as a stack of discs.
struct AxisymmetricReference {
  double volume;
  double axial_moment;  // about z: integral of (pi/2) rho^4
  double
      transverse_moment;  // about x through the centroid: integral of (pi/4 rho^4 + pi rho^2 z^2)
};

AxisymmetricReference two_sphere_union(double radius, double distance) {
  const double top = 0.5 * distance + radius;
  const int intervals = 200'000;  // even
  const double h = 2.0 * top / intervals;
  AxisymmetricReference ref{0.0, 0.0, 0.0};
  for (int n = 0; n <= intervals; ++n) {
    const double z = -top + n * h;
    const double to_nearer = std::abs(z) - 0.5 * distance;  // from the nearer centre
    const double rho2 = std::max(0.0, radius * radius - to_nearer * to_nearer);
    const double weight = (n == 0 || n == intervals) ? 1.0 : (n % 2 == 1 ? 4.0 : 2.0);
    ref.volume += weight * units::pi * rho2;
    ref.axial_moment += weight * 0.5 * units::pi * rho2 * rho2;
    ref.transverse_moment += weight * (0.25 * units::pi * rho2 * rho2 + units::pi * rho2 * z * z);
  }
  ref.volume *= h / 3.0;
  ref.axial_moment *= h / 3.0;
  ref.transverse_moment *= h / 3.0;
  return ref;
}

TEST(ClumpMassProperties, TwoOverlappingSpheresMatchTheSolidOfRevolutionToHalfAPercent) {
  const double r = 15e-6;
  const double d = 18e-6;
  const AxisymmetricReference ref = two_sphere_union(r, d);
  // The lens formula as a check on the reference itself.
  const double lens = units::pi * (4.0 * r + d) * (2.0 * r - d) * (2.0 * r - d) / 12.0;
  ASSERT_NEAR(ref.volume, 2.0 * 4.0 / 3.0 * units::pi * r * r * r - lens, 1e-9 * ref.volume);

  // Tilted and shifted, so that the principal frame has to be found.
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(0.7, Vector3(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  const Vector3 shift(3e-6, -7e-6, 11e-6);
  const std::vector<Vector3> centres{shift + turn * Vector3(0, 0, -0.5 * d),
                                     shift + turn * Vector3(0, 0, 0.5 * d)};
  const std::vector<double> radii{r, r};
  const MassProperties p = union_mass_properties(centres, radii, 160);
  EXPECT_NEAR(p.volume_m3 / ref.volume, 1.0, 0.005);
  EXPECT_LT((p.centroid_m - shift).norm(), 0.005 * r);
  const Eigen::Matrix3d in_frame = turn.transpose() * p.inertia_per_density_m5 * turn;
  EXPECT_NEAR(in_frame(2, 2) / ref.axial_moment, 1.0, 0.005);
  EXPECT_NEAR(in_frame(0, 0) / ref.transverse_moment, 1.0, 0.005);
  EXPECT_NEAR(in_frame(1, 1) / ref.transverse_moment, 1.0, 0.005);
  EXPECT_LT(std::abs(in_frame(0, 1)) / ref.axial_moment, 0.005);

  const ClumpShape shape = make_clump_shape("pair", centres, radii);
  const double d_eq = std::cbrt(6.0 * ref.volume / units::pi);
  EXPECT_NEAR(shape.volume, units::pi / 6.0, 0.005 * units::pi / 6.0);
  // Principal frame: moments ascending, the symmetry axis (the smallest moment) along x.
  const Vector3 moments = shape.principal_inertia_per_density * std::pow(d_eq, 5);
  EXPECT_NEAR(moments[0] / ref.axial_moment, 1.0, 0.005);
  EXPECT_NEAR(moments[2] / ref.transverse_moment, 1.0, 0.005);
  EXPECT_NEAR(std::abs(shape.sphere_offset[0].x()) * d_eq, 0.5 * d, 0.005 * d);
  EXPECT_NEAR(shape.sphere_offset[0].y(), 0.0, 1e-3);
  EXPECT_NEAR((shape.sphere_offset[0] + shape.sphere_offset[1]).norm(), 0.0, 1e-3);
  EXPECT_NEAR(shape.bounding_radius * d_eq, 0.5 * d + r, 0.005 * r);
  // Surface: two spheres less the two caps inside each other (cap area 2 pi r h).
  const double cap_height = r - 0.5 * d;
  const double area = 2.0 * (4.0 * units::pi * r * r - 2.0 * units::pi * r * cap_height);
  EXPECT_NEAR(shape.surface_area * d_eq * d_eq / area, 1.0, 0.005);
}

TEST(ClumpMassProperties, OneSphereIsASphere) {
  const ClumpShape shape = make_clump_shape("sphere", {Vector3(1e-6, 2e-6, 3e-6)}, {10e-6});
  EXPECT_NEAR(shape.sphere_radius[0], 0.5, 0.002);
  EXPECT_LT(shape.sphere_offset[0].norm(), 0.002);
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_NEAR(shape.principal_inertia_per_density[axis] / (units::pi / 60.0), 1.0, 0.005);
  EXPECT_NEAR(shape.surface_area / units::pi, 1.0, 1e-3);
}

TEST(ClumpMassProperties, RefusesEmptyOrNonPositiveSpheres) {
  EXPECT_THROW(union_mass_properties({}, {}, 10), std::invalid_argument);
  EXPECT_THROW(union_mass_properties({Vector3::Zero()}, {0.0}, 10), std::invalid_argument);
  EXPECT_THROW(union_mass_properties({Vector3::Zero()}, {1.0}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace powderdem
