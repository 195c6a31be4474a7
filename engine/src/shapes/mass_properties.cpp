#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "powderdem/shape.hpp"

namespace powderdem {
namespace {

bool inside_any(const std::vector<Vector3>& centres, const std::vector<double>& radii,
                const Vector3& x, std::size_t except) {
  for (std::size_t v = 0; v < centres.size(); ++v) {
    if (v != except && (x - centres[v]).squaredNorm() < radii[v] * radii[v]) return true;
  }
  return false;
}

void check_spheres(const std::vector<Vector3>& centres, const std::vector<double>& radii) {
  if (centres.empty() || centres.size() != radii.size())
    throw std::invalid_argument("a clump needs one radius per sphere and at least one sphere");
  for (const double r : radii) {
    if (!(r > 0.0)) throw std::invalid_argument("a clump's sphere radii must be > 0");
  }
}

}  // namespace

MassProperties union_mass_properties(const std::vector<Vector3>& centres_m,
                                     const std::vector<double>& radii_m, int cells_per_axis) {
  check_spheres(centres_m, radii_m);
  if (cells_per_axis < 2 || cells_per_axis > 2048)
    throw std::invalid_argument("cells_per_axis must be in [2, 2048]");
  Vector3 lower = Vector3::Constant(INFINITY);
  Vector3 upper = Vector3::Constant(-INFINITY);
  for (std::size_t u = 0; u < centres_m.size(); ++u) {
    lower = lower.cwiseMin(centres_m[u] - Vector3::Constant(radii_m[u]));
    upper = upper.cwiseMax(centres_m[u] + Vector3::Constant(radii_m[u]));
  }
  const Vector3 cell = (upper - lower) / cells_per_axis;
  const double cell_volume = cell.prod();
  // First and second moments about the box's lower corner, accumulated per z layer so that
  // the sums stay well conditioned.
  double volume = 0.0;
  Vector3 first = Vector3::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (int k = 0; k < cells_per_axis; ++k) {
    double layer_volume = 0.0;
    Vector3 layer_first = Vector3::Zero();
    Eigen::Matrix3d layer_second = Eigen::Matrix3d::Zero();
    for (int j = 0; j < cells_per_axis; ++j) {
      for (int i = 0; i < cells_per_axis; ++i) {
        const Vector3 x = lower + cell.cwiseProduct(Vector3(i + 0.5, j + 0.5, k + 0.5));
        if (!inside_any(centres_m, radii_m, x, centres_m.size())) continue;
        const Vector3 r = x - lower;
        layer_volume += cell_volume;
        layer_first += cell_volume * r;
        layer_second += cell_volume * r * r.transpose();
      }
    }
    volume += layer_volume;
    first += layer_first;
    second += layer_second;
  }
  MassProperties p;
  p.volume_m3 = volume;
  const Vector3 centroid_from_lower = first / volume;
  p.centroid_m = lower + centroid_from_lower;
  // Second moment about the centroid, then I = tr(S) 1 - S; each voxel adds its own moment
  // (a box's: volume * size^2 / 12 per axis).
  Eigen::Matrix3d s = second - volume * centroid_from_lower * centroid_from_lower.transpose();
  s += (volume / 12.0) * cell.cwiseProduct(cell).asDiagonal().toDenseMatrix();
  p.inertia_per_density_m5 = s.trace() * Eigen::Matrix3d::Identity() - s;
  return p;
}

double union_surface_area_m2(const std::vector<Vector3>& centres_m,
                             const std::vector<double>& radii_m, int samples_per_sphere) {
  check_spheres(centres_m, radii_m);
  if (samples_per_sphere < 1 || samples_per_sphere > 10'000'000)
    throw std::invalid_argument("samples_per_sphere must be in [1, 10^7]");
  const double golden_angle = units::pi * (3.0 - std::sqrt(5.0));
  double area = 0.0;
  for (std::size_t u = 0; u < centres_m.size(); ++u) {
    int exposed = 0;
    for (int n = 0; n < samples_per_sphere; ++n) {
      const double z = 1.0 - (2.0 * n + 1.0) / samples_per_sphere;
      const double ring = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = golden_angle * n;
      const Vector3 x =
          centres_m[u] + radii_m[u] * Vector3(ring * std::cos(phi), ring * std::sin(phi), z);
      if (!inside_any(centres_m, radii_m, x, u)) ++exposed;
    }
    area += 4.0 * units::pi * radii_m[u] * radii_m[u] * exposed / samples_per_sphere;
  }
  return area;
}

PrincipalFrame principal_frame(const MassProperties& mass) {
  // Eigenvalues ascending; a reflection would mirror the shape, so the frame is made right-handed.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(mass.inertia_per_density_m5);
  PrincipalFrame frame;
  frame.centroid_m = mass.centroid_m;
  frame.axes = solver.eigenvectors();
  if (frame.axes.determinant() < 0.0) frame.axes.col(2) = -frame.axes.col(2);
  frame.principal_inertia_per_density_m5 = solver.eigenvalues();
  frame.scale_per_m = 1.0 / std::cbrt(6.0 * mass.volume_m3 / units::pi);
  return frame;
}

ClumpShape make_clump_shape(std::string name, const std::vector<Vector3>& centres_m,
                            const std::vector<double>& radii_m, int cells_per_axis,
                            int samples_per_sphere) {
  return make_clump_shape(std::move(name), centres_m, radii_m,
                          union_mass_properties(centres_m, radii_m, cells_per_axis),
                          samples_per_sphere);
}

ClumpShape make_clump_shape(std::string name, const std::vector<Vector3>& centres_m,
                            const std::vector<double>& radii_m, const MassProperties& mass,
                            int samples_per_sphere) {
  const double area = union_surface_area_m2(centres_m, radii_m, samples_per_sphere);
  const PrincipalFrame frame = principal_frame(mass);
  const double scale = frame.scale_per_m;
  ClumpShape shape;
  shape.name = std::move(name);
  shape.bounding_radius = 0.0;
  for (std::size_t u = 0; u < centres_m.size(); ++u) {
    const Vector3 offset = frame.to_principal(centres_m[u]);
    const double radius = scale * radii_m[u];
    shape.sphere_offset.push_back(offset);
    shape.sphere_radius.push_back(radius);
    shape.bounding_radius = std::max(shape.bounding_radius, offset.norm() + radius);
  }
  shape.volume = mass.volume_m3 * scale * scale * scale;
  shape.surface_area = area * scale * scale;
  shape.principal_inertia_per_density = frame.principal_inertia_per_density_m5 * std::pow(scale, 5);
  return shape;
}

}  // namespace powderdem
