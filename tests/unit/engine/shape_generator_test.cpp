// The clump shape generator: the distance transform against brute force, targets (ellipsoids,
// their seeded roughness, meshes from STL and OBJ), the greedy placement on a sphere and its
// convergence on an ellipsoid, and the bounds on every input.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "powderdem/shape_generator.hpp"
#include "shapes/distance_transform.hpp"

namespace powderdem {
namespace {

template <typename Call>
std::string error_of(Call call) {
  try {
    call();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

std::filesystem::path scratch_file(const std::string& name) {
  return std::filesystem::path(::testing::TempDir()) / name;
}

// Corners at +-1 on the axes, faces counter-clockwise seen from outside: volume 4/3.
TriangleMesh octahedron() {
  const Vector3 px = Vector3::UnitX(), py = Vector3::UnitY(), pz = Vector3::UnitZ();
  TriangleMesh mesh;
  for (const double sx : {1.0, -1.0}) {
    for (const double sy : {1.0, -1.0}) {
      for (const double sz : {1.0, -1.0}) {
        std::array<Vector3, 3> t{sx * px, sy * py, sz * pz};
        if (sx * sy * sz < 0.0) std::swap(t[1], t[2]);
        mesh.triangles.push_back(t);
      }
    }
  }
  return mesh;
}

std::int64_t inside_count(const ShapeTarget& target, VoxelGrid& grid) {
  grid.inside.assign(grid.size(), 0);
  target.mark_inside(grid);
  std::int64_t n = 0;
  for (const auto flag : grid.inside) n += flag;
  return n;
}

TEST(DistanceTransform, MatchesBruteForceOnARandomGrid) {
  const std::array<int, 3> count{13, 11, 9};
  std::mt19937_64 generator(7);
  std::vector<std::uint8_t> inside(count[0] * count[1] * count[2]);
  for (auto& flag : inside) flag = generator() % 10 < 9;  // few outside voxels: long distances
  const std::vector<float> fast = squared_distance_to_outside(inside, count);
  for (int k = 0; k < count[2]; ++k) {
    for (int j = 0; j < count[1]; ++j) {
      for (int i = 0; i < count[0]; ++i) {
        double nearest = INFINITY;
        for (int c = 0; c < count[2]; ++c) {
          for (int b = 0; b < count[1]; ++b) {
            for (int a = 0; a < count[0]; ++a) {
              if (inside[a + count[0] * (b + count[1] * c)]) continue;
              nearest = std::min<double>(nearest,
                                         (a - i) * (a - i) + (b - j) * (b - j) + (c - k) * (c - k));
            }
          }
        }
        ASSERT_EQ(fast[i + count[0] * (j + count[1] * k)], nearest) << i << ' ' << j << ' ' << k;
      }
    }
  }
  const std::vector<float> none_outside =
      squared_distance_to_outside(std::vector<std::uint8_t>(27, 1), {3, 3, 3});
  EXPECT_TRUE(std::isinf(none_outside[13]));
}

TEST(EllipsoidTarget, VolumeAndSurfaceMatchTheAnalyticEllipsoid) {
  const EllipsoidTarget target(Vector3(2.0, 1.4, 1.0));
  const double exact = 4.0 / 3.0 * units::pi * 2.0 * 1.4 * 1.0;
  EXPECT_NEAR(target.volume_m3() / exact, 1.0, 1e-5);
  check_closed_and_oriented(target.surface(), "the ellipsoid's surface");
  EXPECT_NEAR(signed_volume_m3(target.surface()) / exact, 1.0, 2e-3);
  EXPECT_EQ(target.description(), "ellipsoid 2:1.4:1");
}

TEST(EllipsoidTarget, RoughnessIsDeterministicForASeedAndHasTheRequestedRms) {
  const Vector3 axes(1.5, 1.2, 1.0);
  const EllipsoidTarget rough(axes, 0.1, 3);
  const EllipsoidTarget same(axes, 0.1, 3);
  const EllipsoidTarget other(axes, 0.1, 4);
  double largest_change = 0.0;
  // The field's mean and RMS over the sphere, by the midpoint rule in both angles.
  double mean = 0.0, mean_square = 0.0;
  const int rings = 90, segments = 180;
  for (int r = 0; r < rings; ++r) {
    const double polar = (r + 0.5) * units::pi / rings;
    for (int s = 0; s < segments; ++s) {
      const double azimuth = (s + 0.5) * 2.0 * units::pi / segments;
      const Vector3 u(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                      std::cos(polar));
      ASSERT_EQ(rough.radius_m(u), same.radius_m(u));
      largest_change =
          std::max(largest_change, std::abs(rough.radius_m(u) / other.radius_m(u) - 1.0));
      const double weight = std::sin(polar) * (units::pi / rings) * (2.0 * units::pi / segments);
      const double f = rough.perturbation(u);
      mean += weight * f / (4.0 * units::pi);
      mean_square += weight * f * f / (4.0 * units::pi);
    }
  }
  EXPECT_GT(largest_change, 0.05);
  EXPECT_NEAR(mean, 0.0, 1e-4);
  EXPECT_NEAR(std::sqrt(mean_square), 1.0, 1e-4);
  EXPECT_EQ(rough.description(), "ellipsoid 1.5:1.2:1 roughness 0.1 seed 3");
  EXPECT_NE(std::abs(rough.volume_m3() / EllipsoidTarget(axes).volume_m3() - 1.0), 0.0);
}

TEST(ShapeGenerator, ASphereTargetGivesOneSphereWithinAVoxel) {
  const double radius = 15e-6;
  const EllipsoidTarget sphere(Vector3::Constant(radius));
  ClumpGeneratorOptions options;
  options.coverage_target = 0.9;
  options.voxels_per_axis = 60;
  const GeneratedClump clump = generate_clump(sphere, "sphere", options);
  ASSERT_EQ(clump.radii_m.size(), 1u);
  EXPECT_NEAR(clump.radii_m[0], radius, clump.voxel_m);
  EXPECT_LT(clump.centres_m[0].norm(), clump.voxel_m);
  EXPECT_GE(clump.covered_fraction, 0.9);
  EXPECT_NEAR(clump.fidelity.sphericity, 1.0, 1e-3);
  EXPECT_NEAR(clump.fidelity.elongation, 1.0, 1e-9);
  EXPECT_LT(clump.fidelity.max_surface_deviation, 2.0 * clump.voxel_m / (2.0 * radius));
  EXPECT_EQ(clump.shape.sphere_count(), 1u);
  EXPECT_NEAR(clump.shape.sphere_radius[0], 0.5, 1e-3);  // d from the integrated volume
}

// Volume and principal moments of the union against the ellipsoid's V = 4/3 pi abc and, about
// the a axis, I = rho V (b^2 + c^2) / 5: at the target's size, and at the shape file's unit
// equivalent diameter (the ellipsoid scaled to the same volume as the clump).
TEST(ShapeGenerator, AnEllipsoidsVolumeAndInertiaConvergeAsSpheresAreAdded) {
  const Vector3 axes(2.0e-3, 1.4e-3, 1.0e-3);
  const EllipsoidTarget target(axes);
  const double volume = 4.0 / 3.0 * units::pi * axes.prod();
  const Vector3 a2 = axes.cwiseProduct(axes);
  const Vector3 moments =
      volume / 5.0 * Vector3(a2[1] + a2[2], a2[0] + a2[2], a2[0] + a2[1]);  // ascending
  const Vector3 unit_moments = moments * std::pow(std::cbrt(6.0 * volume / units::pi), -5);
  double previous_volume_error = INFINITY;
  double previous_inertia_error = INFINITY;
  for (const int n : {1, 3, 10, 40}) {
    ClumpGeneratorOptions options;
    options.max_spheres = n;
    options.voxels_per_axis = 80;
    options.mass_cells_per_axis = 120;
    options.area_samples_per_sphere = 2000;
    options.surface_samples = 2000;
    const GeneratedClump clump = generate_clump(target, "ellipsoid", options);
    ASSERT_EQ(clump.radii_m.size(), static_cast<std::size_t>(n));
    auto largest_error = [](const Vector3& value, const Vector3& reference) {
      return (value - reference).cwiseQuotient(reference).cwiseAbs().maxCoeff();
    };
    const double volume_error = std::abs(clump.fidelity.volume_ratio - 1.0);
    const double inertia_error =
        largest_error(clump.frame.principal_inertia_per_density_m5, moments);
    const double unit_inertia_error =
        largest_error(clump.shape.principal_inertia_per_density, unit_moments);
    std::printf("N = %2d: volume %+.4f, moments %.4f (%.4f at equal volume), surface %.4f d\n", n,
                clump.fidelity.volume_ratio - 1.0, inertia_error, unit_inertia_error,
                clump.fidelity.mean_surface_deviation);
    EXPECT_LT(volume_error, previous_volume_error) << n;
    EXPECT_LT(inertia_error, previous_inertia_error) << n;
    previous_volume_error = volume_error;
    previous_inertia_error = inertia_error;
    if (n == 40) {
      // The spheres are inscribed: what they miss is a skin along the surface, 0.009 d thick.
      EXPECT_LT(volume_error, 0.06);
      EXPECT_LT(inertia_error, 0.10);
      EXPECT_LT(unit_inertia_error, 0.01);
      EXPECT_LT(clump.fidelity.mean_surface_deviation, 0.012);
      EXPECT_NEAR(clump.fidelity.elongation, 0.7, 0.03);
      EXPECT_NEAR(clump.fidelity.flatness, 1.0 / 1.4, 0.04);
    }
  }
}

TEST(ShapeGenerator, StopsAtTheCoverageTarget) {
  const EllipsoidTarget target(Vector3(1.6, 1.2, 1.0), 0.08, 5);
  ClumpGeneratorOptions options;
  options.max_spheres = 200;
  options.coverage_target = 0.8;
  options.voxels_per_axis = 48;
  options.area_samples_per_sphere = 500;
  int reported = 0;
  options.on_sphere = [&](const SpherePlaced& s) {
    EXPECT_EQ(s.index, reported++);
    EXPECT_GT(s.radius_m, 0.0);
  };
  const GeneratedClump clump = generate_clump(target, "rough", options);
  EXPECT_EQ(reported, static_cast<int>(clump.radii_m.size()));
  EXPECT_LT(clump.radii_m.size(), 200u);
  EXPECT_GE(clump.covered_fraction, 0.8);
  EXPECT_LT(clump.fidelity.volume_ratio, 1.0);
}

TEST(TriangleMesh, StlRoundTripsInBothEncodingsAndVoxelisesToItsVolume) {
  const TriangleMesh mesh = octahedron();
  for (const StlEncoding encoding : {StlEncoding::ascii, StlEncoding::binary}) {
    const auto path = scratch_file("octahedron.stl");
    write_stl(path, mesh, encoding);
    if (encoding == StlEncoding::binary) {
      EXPECT_EQ(std::filesystem::file_size(path), 84u + 50u * mesh.triangles.size());
    }
    const TriangleMesh read = read_mesh_file(path);
    ASSERT_EQ(read.triangles.size(), mesh.triangles.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(read.triangles[t][c], mesh.triangles[t][c]);
    }
    const MeshTarget target(read, "octahedron");
    EXPECT_NEAR(target.volume_m3(), 4.0 / 3.0, 1e-12);
    VoxelGrid grid;
    grid.count = {50, 50, 50};
    grid.voxel_m = 2.4 / 50;
    grid.origin_m = Vector3::Constant(-1.2);
    const double voxel_volume = inside_count(target, grid) * std::pow(grid.voxel_m, 3);
    // Within the volume of a layer of a tenth of a voxel over the surface (area 4 sqrt 3).
    EXPECT_NEAR(voxel_volume, 4.0 / 3.0, 0.1 * grid.voxel_m * 4.0 * std::sqrt(3.0));
  }
}

TEST(TriangleMesh, ObjPolygonsAndNegativeReferencesMakeAUnitCube) {
  const auto path = scratch_file("cube.obj");
  std::ofstream(path) << "# a unit cube of quads\n"
                         "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                         "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                         "vn 0 0 1\n"
                         "f 4 3 2 1\nf 5 6 7 8\nf 1 2 6 5\n"
                         "f 2/1 3/1 7/1 6/1\nf 3//1 4//1 8//1 7//1\nf -4 -1 -5 -8\n";
  const MeshTarget cube(read_mesh_file(path), "cube");
  EXPECT_NEAR(cube.volume_m3(), 1.0, 1e-12);
  ClumpGeneratorOptions options;
  options.max_spheres = 1;
  options.voxels_per_axis = 40;
  const GeneratedClump clump = generate_clump(cube, "cube", options);
  EXPECT_NEAR(clump.radii_m[0], 0.5, 1.0 / 40);
  EXPECT_NEAR(clump.fidelity.volume_ratio, units::pi / 6.0, 0.05);
}

TEST(TriangleMesh, OpenFlippedAndInsideOutMeshesAreTold) {
  TriangleMesh open = octahedron();
  open.triangles.pop_back();
  EXPECT_NE(error_of([&] { MeshTarget(open, "open.stl"); }).find("open.stl: not a closed surface"),
            std::string::npos);
  TriangleMesh flipped = octahedron();
  std::swap(flipped.triangles[2][1], flipped.triangles[2][2]);
  EXPECT_NE(error_of([&] {
              MeshTarget(flipped, "flipped.stl");
            }).find("flipped.stl: not a consistently oriented surface"),
            std::string::npos);
  TriangleMesh inside_out = octahedron();
  for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
  EXPECT_NEAR(MeshTarget(inside_out, "inside-out").volume_m3(), 4.0 / 3.0, 1e-12);
}

TEST(TriangleMesh, MalformedFilesAreToldWithTheirLine) {
  const auto stl = scratch_file("bad.stl");
  std::ofstream(stl) << "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 zero\n";
  EXPECT_NE(error_of([&] { read_mesh_file(stl); }).find("bad.stl:4: expected a finite number"),
            std::string::npos);
  const auto obj = scratch_file("bad.obj");
  std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nf 1 2 3\n";
  EXPECT_NE(error_of([&] {
              read_mesh_file(obj);
            }).find("bad.obj:3: vertex reference 3 with 2 vertices defined so far"),
            std::string::npos);
  const auto neither = scratch_file("neither.stl");
  std::ofstream(neither) << "hello";
  EXPECT_NE(error_of([&] { read_mesh_file(neither); }).find("not an STL file"), std::string::npos);
  EXPECT_NE(error_of([&] { read_mesh_file(scratch_file("missing.stl")); }).find("cannot read"),
            std::string::npos);
}

TEST(ShapeGenerator, InputsOutOfBoundsAreRefused) {
  const EllipsoidTarget target(Vector3(1.2, 1.1, 1.0));
  auto refused = [&](auto change) {
    ClumpGeneratorOptions options;
    change(options);
    return error_of([&] { generate_clump(target, "x", options); });
  };
  EXPECT_EQ(refused([](auto& o) { o.max_spheres = 0; }),
            "the sphere count must be in [1, 1000], not 0");
  EXPECT_EQ(refused([](auto& o) { o.max_spheres = 1001; }),
            "the sphere count must be in [1, 1000], not 1001");
  EXPECT_EQ(refused([](auto& o) { o.voxels_per_axis = 7; }),
            "voxels per axis must be in [8, 256], not 7");
  EXPECT_EQ(refused([](auto& o) { o.voxels_per_axis = 257; }),
            "voxels per axis must be in [8, 256], not 257");
  EXPECT_EQ(refused([](auto& o) { o.surface_samples = 0; }),
            "surface samples must be in [1, 10000000], not 0");
  EXPECT_NE(refused([](auto& o) { o.coverage_target = 0.0; }).find("coverage target must be in"),
            std::string::npos);
  EXPECT_NE(refused([](auto& o) { o.coverage_target = 1.5; }).find("coverage target must be in"),
            std::string::npos);
  EXPECT_EQ(error_of([] { EllipsoidTarget(Vector3(1.0, -1.0, 1.0)); }),
            "ellipsoid semi-axes must be finite and > 0");
  EXPECT_EQ(error_of([] { EllipsoidTarget(Vector3(25.0, 1.0, 1.0)); }),
            "ellipsoid semi-axes more than 20 times apart: the thinnest would get too few voxels");
  EXPECT_EQ(error_of([] { EllipsoidTarget(Vector3::Ones(), 0.5); }),
            "ellipsoid roughness must be in [0, 0.3], not 0.5");
}

}  // namespace
}  // namespace powderdem
