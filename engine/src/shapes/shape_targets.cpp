#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "powderdem/shape_generator.hpp"

namespace powderdem {
namespace {

constexpr int kDegreeCount = EllipsoidTarget::kLastDegree + 1;
constexpr int kOrderCount = 2 * EllipsoidTarget::kLastDegree + 1;

// The surface triangulation: rings of constant polar angle, fine enough that its chords stay
// within 3e-4 of the radius of the true surface, far below the deviations it is used to measure.
constexpr int kSurfaceRings = 64;
constexpr int kSurfaceSegments = 128;
// The volume quadrature: the midpoint rule in polar and azimuthal angle, within 3e-6 of an
// ellipsoid's volume.
constexpr int kVolumeRings = 256;
constexpr int kVolumeSegments = 512;
// Below this share of the ellipsoid's radius a perturbed surface would pinch into narrow necks.
constexpr double kMinRadiusFactor = 0.2;

template <typename... Values>
std::string formatted(const char* format, Values... values) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, format, values...);
  return buffer;
}

double unit_interval(std::mt19937_64& generator) {
  return static_cast<double>(generator() >> 11) * 0x1.0p-53;
}

double factorial(int n) {
  double f = 1.0;
  for (int k = 2; k <= n; ++k) f *= k;
  return f;
}

Vector3 direction_at(double polar, double azimuth) {
  return Vector3(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                 std::cos(polar));
}

}  // namespace

EllipsoidTarget::EllipsoidTarget(const Vector3& semi_axes_m, double roughness, std::uint64_t seed)
    : semi_axes_m_(semi_axes_m), roughness_(roughness), seed_(seed) {
  if (!semi_axes_m.allFinite() || !(semi_axes_m.minCoeff() > 0.0))
    throw std::invalid_argument("ellipsoid semi-axes must be finite and > 0");
  if (semi_axes_m.maxCoeff() > kMaxAspectRatio * semi_axes_m.minCoeff()) {
    throw std::invalid_argument(
        formatted("ellipsoid semi-axes more than %g times apart: the thinnest would get too few "
                  "voxels",
                  kMaxAspectRatio));
  }
  if (!(roughness >= 0.0 && roughness <= kMaxRoughness)) {
    throw std::invalid_argument(
        formatted("ellipsoid roughness must be in [0, %g], not %g", kMaxRoughness, roughness));
  }
  draw_roughness();
  triangulate_surface();
  integrate_volume();
}

// Coefficients by degree, then order -l..l, each with the real harmonic's normalisation folded
// in; the raw draws set the RMS (the harmonics being orthonormal).
void EllipsoidTarget::draw_roughness() {
  coefficients_.assign(kDegreeCount * kOrderCount, 0.0);
  std::mt19937_64 generator(seed_);
  double sum_of_squares = 0.0;
  for (int l = kFirstDegree; l <= kLastDegree; ++l) {
    for (int m = -l; m <= l; ++m) {
      const double draw = (2.0 * unit_interval(generator) - 1.0) / l;
      sum_of_squares += draw * draw;
      const int order = std::abs(m);
      const double normalisation =
          std::sqrt((2 * l + 1) / (4.0 * units::pi) * factorial(l - order) / factorial(l + order)) *
          (order == 0 ? 1.0 : std::sqrt(2.0));
      coefficients_[l * kOrderCount + (m + kLastDegree)] = draw * normalisation;
    }
  }
  const double rms = std::sqrt(sum_of_squares / (4.0 * units::pi));
  for (double& c : coefficients_) c /= rms;
}

// North pole, rings, south pole; each triangle counter-clockwise seen from outside.
void EllipsoidTarget::triangulate_surface() {
  std::vector<Vector3> points;
  points.push_back(radius_m(Vector3::UnitZ()) * Vector3::UnitZ());
  double smallest_factor = 1.0 + roughness_ * perturbation(Vector3::UnitZ());
  for (int ring = 1; ring < kSurfaceRings; ++ring) {
    for (int segment = 0; segment < kSurfaceSegments; ++segment) {
      const Vector3 u = direction_at(units::pi * ring / kSurfaceRings,
                                     2.0 * units::pi * segment / kSurfaceSegments);
      points.push_back(radius_m(u) * u);
      smallest_factor = std::min(smallest_factor, 1.0 + roughness_ * perturbation(u));
    }
  }
  points.push_back(radius_m(-Vector3::UnitZ()) * -Vector3::UnitZ());
  if (smallest_factor < kMinRadiusFactor) {
    throw std::invalid_argument(formatted(
        "ellipsoid roughness %g with seed %llu shrinks the radius to %.2f of the "
        "ellipsoid's somewhere (at least %.1f needed): use a smaller roughness",
        roughness_, static_cast<unsigned long long>(seed_), smallest_factor, kMinRadiusFactor));
  }
  auto ring_point = [&](int ring, int segment) -> const Vector3& {
    return points[1 + (ring - 1) * kSurfaceSegments + segment % kSurfaceSegments];
  };
  for (int segment = 0; segment < kSurfaceSegments; ++segment) {
    surface_.triangles.push_back(
        {points.front(), ring_point(1, segment), ring_point(1, segment + 1)});
    for (int ring = 1; ring + 1 < kSurfaceRings; ++ring) {
      surface_.triangles.push_back({ring_point(ring, segment), ring_point(ring + 1, segment),
                                    ring_point(ring + 1, segment + 1)});
      surface_.triangles.push_back({ring_point(ring, segment), ring_point(ring + 1, segment + 1),
                                    ring_point(ring, segment + 1)});
    }
    surface_.triangles.push_back({ring_point(kSurfaceRings - 1, segment), points.back(),
                                  ring_point(kSurfaceRings - 1, segment + 1)});
  }
}

// V = (1/3) integral of r^3 over the solid angle.
void EllipsoidTarget::integrate_volume() {
  const double polar_step = units::pi / kVolumeRings;
  const double azimuth_step = 2.0 * units::pi / kVolumeSegments;
  for (int ring = 0; ring < kVolumeRings; ++ring) {
    const double polar = (ring + 0.5) * polar_step;
    double ring_sum = 0.0;
    for (int segment = 0; segment < kVolumeSegments; ++segment) {
      const double r = radius_m(direction_at(polar, (segment + 0.5) * azimuth_step));
      ring_sum += r * r * r;
    }
    volume_m3_ += ring_sum * std::sin(polar) * polar_step * azimuth_step / 3.0;
  }
}

std::string EllipsoidTarget::description() const {
  const std::string axes =
      formatted("ellipsoid %g:%g:%g", semi_axes_m_.x(), semi_axes_m_.y(), semi_axes_m_.z());
  if (roughness_ == 0.0) return axes;
  return axes +
         formatted(" roughness %g seed %llu", roughness_, static_cast<unsigned long long>(seed_));
}

double EllipsoidTarget::perturbation(const Vector3& direction) const {
  const Vector3 u = direction.normalized();
  // Real harmonics without trigonometry: sin^m(theta) e^(i m phi) = (x + i y)^m, times a
  // polynomial in z = cos(theta) from the associated Legendre recurrences.
  const std::complex<double> step(u.x(), u.y());
  std::complex<double> power(1.0, 0.0);  // (x + i y)^m
  double diagonal = 1.0;                 // P_m^m / sin^m(theta) = (-1)^m (2m - 1)!!
  double sum = 0.0;
  for (int m = 0; m <= kLastDegree; ++m) {
    if (m > 0) {
      power *= step;
      diagonal *= -(2.0 * m - 1.0);
    }
    double previous = 0.0;
    double current = diagonal;  // P_l^m / sin^m(theta) at l = m
    for (int l = m; l <= kLastDegree; ++l) {
      if (l > m) {
        const double next =
            l == m + 1 ? u.z() * (2.0 * m + 1.0) * current
                       : ((2.0 * l - 1.0) * u.z() * current - (l + m - 1.0) * previous) / (l - m);
        previous = current;
        current = next;
      }
      if (l < kFirstDegree) continue;
      const double* row = &coefficients_[l * kOrderCount + kLastDegree];
      sum += current * (m == 0 ? row[0] : row[m] * power.real() + row[-m] * power.imag());
    }
  }
  return sum;
}

double EllipsoidTarget::radius_m(const Vector3& direction) const {
  const Vector3 u = direction.normalized();
  const double ellipsoid = 1.0 / u.cwiseQuotient(semi_axes_m_).norm();
  return roughness_ > 0.0 ? ellipsoid * (1.0 + roughness_ * perturbation(u)) : ellipsoid;
}

void EllipsoidTarget::mark_inside(VoxelGrid& grid) const {
  for (int k = 0; k < grid.count[2]; ++k) {
    for (int j = 0; j < grid.count[1]; ++j) {
      for (int i = 0; i < grid.count[0]; ++i) {
        const Vector3 x = grid.centre_m(i, j, k);
        const double distance = x.norm();
        grid.inside[grid.index(i, j, k)] = distance == 0.0 || distance < radius_m(x);
      }
    }
  }
}

MeshTarget::MeshTarget(TriangleMesh mesh, std::string description)
    : mesh_(std::move(mesh)), description_(std::move(description)) {
  if (mesh_.triangles.size() > static_cast<std::size_t>(kMaxMeshTriangles)) {
    throw std::invalid_argument(description_ + ": more than " + std::to_string(kMaxMeshTriangles) +
                                " triangles");
  }
  check_closed_and_oriented(mesh_, description_);
  volume_m3_ = signed_volume_m3(mesh_);
  if (volume_m3_ < 0.0) {  // consistently inward-facing: turned outward
    for (auto& t : mesh_.triangles) std::swap(t[1], t[2]);
    volume_m3_ = -volume_m3_;
  }
  if (!(volume_m3_ > 0.0)) throw std::invalid_argument(description_ + ": encloses no volume");
}

void MeshTarget::mark_inside(VoxelGrid& grid) const {
  // Rays along +x through the voxel centres of each (y, z) column, shifted by a tiny fixed amount
  // that makes them miss the mesh's edges and corners (on a regular mesh a ray through the voxel
  // centres could run exactly along a diagonal and be counted twice or not at all).
  const double offset_y = 1.37e-4 * grid.voxel_m;
  const double offset_z = 2.91e-4 * grid.voxel_m;
  const int ny = grid.count[1];
  const int nz = grid.count[2];
  std::vector<std::vector<double>> crossings(static_cast<std::size_t>(ny) * nz);
  auto first_column = [&](double low, int axis, double offset) {
    return std::max(
        0, static_cast<int>(std::ceil((low - grid.origin_m[axis] - offset) / grid.voxel_m - 0.5)));
  };
  auto last_column = [&](double high, int axis, double offset, int count) {
    return std::min(
        count - 1,
        static_cast<int>(std::floor((high - grid.origin_m[axis] - offset) / grid.voxel_m - 0.5)));
  };
  for (const auto& t : mesh_.triangles) {
    const double y_low = std::min({t[0].y(), t[1].y(), t[2].y()});
    const double y_high = std::max({t[0].y(), t[1].y(), t[2].y()});
    const double z_low = std::min({t[0].z(), t[1].z(), t[2].z()});
    const double z_high = std::max({t[0].z(), t[1].z(), t[2].z()});
    for (int k = first_column(z_low, 2, offset_z); k <= last_column(z_high, 2, offset_z, nz); ++k) {
      for (int j = first_column(y_low, 1, offset_y); j <= last_column(y_high, 1, offset_y, ny);
           ++j) {
        const Vector3 centre = grid.centre_m(0, j, k);
        const double y = centre.y() + offset_y;
        const double z = centre.z() + offset_z;
        // Twice the signed areas, in the yz plane, of the ray point with each edge: the
        // barycentric weights of the corner opposite.
        auto edge = [&](const Vector3& a, const Vector3& b) {
          return (a.y() - y) * (b.z() - z) - (a.z() - z) * (b.y() - y);
        };
        const double w0 = edge(t[1], t[2]);
        const double w1 = edge(t[2], t[0]);
        const double w2 = edge(t[0], t[1]);
        const bool hit = (w0 > 0.0 && w1 > 0.0 && w2 > 0.0) || (w0 < 0.0 && w1 < 0.0 && w2 < 0.0);
        if (!hit) continue;
        const double x = (w0 * t[0].x() + w1 * t[1].x() + w2 * t[2].x()) / (w0 + w1 + w2);
        crossings[static_cast<std::size_t>(k) * ny + j].push_back(x);
      }
    }
  }
  std::fill(grid.inside.begin(), grid.inside.end(), 0);
  std::int64_t odd_columns = 0;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      std::vector<double>& xs = crossings[static_cast<std::size_t>(k) * ny + j];
      if (xs.size() % 2 != 0) {
        ++odd_columns;
        continue;
      }
      std::sort(xs.begin(), xs.end());
      for (std::size_t c = 0; c < xs.size(); c += 2) {
        const int first = first_column(xs[c], 0, 0.0);
        const int last = last_column(xs[c + 1], 0, 0.0, grid.count[0]);
        for (int i = first; i <= last; ++i) grid.inside[grid.index(i, j, k)] = 1;
      }
    }
  }
  if (odd_columns > 0) {
    throw std::invalid_argument(description_ + ": rays through " + std::to_string(odd_columns) +
                                " voxel columns cross the surface an odd number of times (a ray "
                                "grazing an edge, or a self-intersecting surface)");
  }
}

}  // namespace powderdem
