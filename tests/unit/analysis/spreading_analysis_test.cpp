// The study's analyses on synthetic body sets whose answers are known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "powderdem/analysis/spreading.hpp"

namespace powderdem::analysis {
namespace {

constexpr double kD = 30e-6;  // body diameter
constexpr double kR = kD / 2.0;

// Appends one body (a single sphere of radius kR) of `population` at `position`.
void add_body(BodyArrays& bodies, SphereArrays& spheres, const Vector3& position, int population,
              const Vector3& velocity = Vector3::Zero(), double temperature_k = 393.0) {
  const Eigen::Index i = bodies.size();
  resize_fields(bodies, i + 1);
  bodies.id[i] = i;
  bodies.population[i] = population;
  bodies.position_m.col(i) = position;
  bodies.velocity_m_per_s.col(i) = velocity;
  bodies.equivalent_radius_m[i] = kR;
  bodies.temperature_k[i] = temperature_k;
  bodies.first_sphere[i] = static_cast<std::int32_t>(i);
  bodies.sphere_count[i] = 1;
  resize_fields(spheres, i + 1);
  spheres.owner[i] = static_cast<std::int32_t>(i);
  spheres.radius_m[i] = kR;
  spheres.position_m.col(i) = position;
}

SpreadingGeometry test_geometry(double blade_front_x_m, double width_y_m) {
  SpreadingGeometry g;
  g.substrate_z_m = 0.0;
  g.blade_front_x_m = blade_front_x_m;
  g.blade_back_x_m = blade_front_x_m - 100e-6;
  g.blade_bottom_z_m = 100e-6;
  g.blade_start_x_m = 0.5e-3;
  g.bed_end_x_m = 10e-3;
  g.lower_y_m = 0.0;
  g.width_y_m = width_y_m;
  g.periodic_y = true;
  g.d50_m = kD;
  return g;
}

TEST(DepositedLayer, UniformLayerGivesFlatDensitiesThatIntegrateToOne) {
  BodyArrays bodies;
  SphereArrays spheres;
  // A square lattice of touching spheres one layer thick, on the substrate, alternating between
  // two populations along x, over x in [1, 3) mm.
  const double spacing = kD;
  const int nx = 66, ny = 5;  // 66 * 30 um = 1.98 mm
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy)
      add_body(bodies, spheres, Vector3(1e-3 + (ix + 0.5) * spacing, (iy + 0.5) * spacing, kR),
               (ix + iy) % 2);
  const SpreadingGeometry g = test_geometry(5e-3, ny * spacing);
  LayerSettings settings;
  settings.x_begin_m = 1e-3;
  settings.x_end_m = 1e-3 + nx * spacing;
  settings.x_bin_m = 6 * spacing;  // 11 bins of 6 columns each
  const DepositedLayer layer = deposited_layer(bodies, &spheres, g, 2, settings);

  ASSERT_EQ(layer.populations.size(), 2u);
  EXPECT_EQ(layer.body_count, nx * ny);
  const double flat = 1.0 / (nx * spacing);
  for (const PopulationProfile& population : layer.populations) {
    ASSERT_EQ(population.p_x_per_m.size(), 11u);
    double integral = 0.0;
    for (const double p : population.p_x_per_m) {
      // Each bin holds 6 columns; the populations alternate, so 15 of 30 bodies each.
      EXPECT_NEAR(p, flat, 1e-9 * flat);
      integral += p * layer.x_bin_m;
    }
    EXPECT_NEAR(integral, 1.0, 1e-12);
    // Every centre sits at height r: P(z) is all in the bin holding r.
    const auto peak = static_cast<std::size_t>(kR / layer.z_bin_m);
    double z_integral = 0.0;
    for (std::size_t k = 0; k < population.p_z_per_m.size(); ++k) {
      if (k != peak) {
        EXPECT_EQ(population.p_z_per_m[k], 0.0) << k;
      }
      z_integral += population.p_z_per_m[k] * layer.z_bin_m;
    }
    EXPECT_NEAR(z_integral, 1.0, 1e-12);
  }
  // Thickness: every column's top is at 2r. Packing: one sphere per spacing^2 x 2r.
  EXPECT_NEAR(layer.thickness_m, kD, 1e-15);
  const double sphere_volume = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR;
  EXPECT_NEAR(layer.packing_fraction, sphere_volume / (spacing * spacing * kD), 1e-12);
}

TEST(DepositedLayer, CoordinationCountsTouchingBodiesAcrossThePeriodicWidth) {
  BodyArrays bodies;
  SphereArrays spheres;
  const double spacing = kD * (1.0 - 1e-6);  // just overlapping neighbours
  const int nx = 10, ny = 4;
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy)
      add_body(bodies, spheres, Vector3(1e-3 + (ix + 0.5) * spacing, (iy + 0.5) * spacing, kR), 0);
  const SpreadingGeometry g = test_geometry(5e-3, ny * spacing);
  LayerSettings settings;
  settings.x_begin_m = 1e-3;
  settings.x_end_m = 1e-3 + nx * spacing;
  const DepositedLayer layer = deposited_layer(bodies, &spheres, g, 1, settings);
  // Four neighbours in the plane (two in y through the periodic face), three at the x ends.
  EXPECT_NEAR(layer.coordination_number, (4.0 * (nx - 2) + 3.0 * 2) / nx, 1e-12);
  EXPECT_TRUE(std::isnan(deposited_layer(bodies, nullptr, g, 1, settings).coordination_number));
}

TEST(DepositedLayer, DefaultBinsDivideTheLayerExactly) {
  BodyArrays bodies;
  SphereArrays spheres;
  const int nx = 21;  // 0.63 mm: seven bins of 0.09 mm, three columns each
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < 2; ++iy)
      add_body(bodies, spheres, Vector3(1e-3 + (ix + 0.5) * kD, (iy + 0.5) * kD, kR), 0);
  LayerSettings settings;
  settings.x_begin_m = 1e-3;
  settings.x_end_m = 1e-3 + nx * kD;
  const DepositedLayer layer =
      deposited_layer(bodies, &spheres, test_geometry(5e-3, 2 * kD), 1, settings);
  EXPECT_NEAR(layer.x_bin_m, 0.09e-3, 1e-15);
  ASSERT_EQ(layer.populations[0].p_x_per_m.size(), 7u);
  for (const double p : layer.populations[0].p_x_per_m) EXPECT_NEAR(p, 1.0 / (nx * kD), 1e-6);
}

TEST(DepositedLayer, LeavesOutBodiesAheadOfTheBladeAndPastTheBedEnd) {
  BodyArrays bodies;
  SphereArrays spheres;
  add_body(bodies, spheres, Vector3(1.0e-3, 1e-5, kR), 0);  // deposited
  add_body(bodies, spheres, Vector3(2.5e-3, 1e-5, kR), 0);  // ahead of the blade's back face
  const SpreadingGeometry g = test_geometry(2.55e-3, 1e-4);
  LayerSettings settings;
  settings.x_begin_m = 0.5e-3;
  settings.x_end_m = 10e-3;
  const DepositedLayer layer = deposited_layer(bodies, &spheres, g, 1, settings);
  EXPECT_EQ(layer.body_count, 1);
  EXPECT_DOUBLE_EQ(layer.x_end_m, g.blade_back_x_m);
}

// A wedge-shaped heap ahead of the blade: a lattice filling z < top(x) = h0 - tan(theta) (x - x0)
// down to a flat bed 3 diameters deep that runs on to the bed end.
struct Heap {
  BodyArrays bodies;
  SphereArrays spheres;
  SpreadingGeometry geometry = test_geometry(3e-3, 4 * kD);
  double angle_deg = 30.0;
  double length_m = 0.0;
};

Heap wedge_heap(const Vector3& velocity) {
  Heap heap;
  const double x0 = heap.geometry.blade_front_x_m;
  const double bed = 3 * kD;
  const double h0 = 20 * kD;
  const double slope = std::tan(heap.angle_deg * std::numbers::pi / 180.0);
  heap.length_m = (h0 - bed) / slope;
  for (int ix = 0; x0 + (ix + 0.5) * kD < 6e-3; ++ix) {
    const double x = x0 + (ix + 0.5) * kD;
    const double top = std::max(bed, h0 - slope * (x - x0));
    for (int iz = 0; (iz + 1) * kD <= top; ++iz)
      for (int iy = 0; iy < 4; ++iy) {
        const bool in_heap = x < x0 + heap.length_m;
        add_body(heap.bodies, heap.spheres, Vector3(x, (iy + 0.5) * kD, (iz + 0.5) * kD), 0,
                 in_heap ? velocity : Vector3::Zero());
      }
  }
  return heap;
}

TEST(SurfaceFlow, RigidlyTranslatingHeapGivesItsSpeed) {
  const Vector3 velocity(0.03, 0.0, -0.01);
  const Heap heap = wedge_heap(velocity);
  const SurfaceFlow flow = surface_flow(heap.bodies, heap.geometry);
  ASSERT_GT(flow.body_count, 0);
  EXPECT_NEAR(flow.mean_speed_m_per_s, velocity.norm(), 1e-12);
  EXPECT_DOUBLE_EQ(flow.spreading_length_m, 3e-3 - 0.5e-3);
  // The foot is found within a few columns of the wedge's end, the angle within the lattice's
  // stair-stepping, the height to one diameter.
  EXPECT_NEAR(flow.heap_length_m, heap.length_m, 6 * kD);
  EXPECT_NEAR(flow.heap_angle_deg, heap.angle_deg, 3.0);
  EXPECT_NEAR(flow.heap_height_m, 20 * kD, kD);
}

TEST(SurfaceFlow, ABedFarLongerThanItsBodiesIsRefusedBeforeItsColumnsAreLaid) {
  // 1 km in columns of two diameters: 1.7e7, over the limit of 2^22 (a vector of 133 MB).
  BodyArrays bodies;
  SphereArrays spheres;
  add_body(bodies, spheres, Vector3(1e-3, 0.0, kR), 0);
  SpreadingGeometry geometry = test_geometry(0.5e-3, 1e-3);
  geometry.bed_end_x_m = 1e3;
  EXPECT_THROW(surface_flow(bodies, geometry), std::length_error);
  geometry.bed_end_x_m = 0.1;  // 1,700 columns
  EXPECT_NO_THROW(surface_flow(bodies, geometry));
}

TEST(SurfaceFlow, OnlyTheLayerUnderTheSurfaceCounts) {
  Heap heap = wedge_heap(Vector3(0.02, 0.0, 0.0));
  // Bodies deep in the heap's tall part (at least 13 D under its top) must not count: giving them
  // a large speed leaves V_avg as it was.
  const SurfaceFlow before = surface_flow(heap.bodies, heap.geometry);
  const double tall_part_end = heap.geometry.blade_front_x_m + 0.4 * heap.length_m;
  for (Eigen::Index i = 0; i < heap.bodies.size(); ++i) {
    if (heap.bodies.position_m(2, i) < 2 * kD && heap.bodies.position_m(0, i) < tall_part_end)
      heap.bodies.velocity_m_per_s.col(i) << 5.0, 0, 0;
  }
  const SurfaceFlow after = surface_flow(heap.bodies, heap.geometry);
  EXPECT_EQ(before.body_count, after.body_count);
  EXPECT_DOUBLE_EQ(before.mean_speed_m_per_s, after.mean_speed_m_per_s);
}

TEST(BladeTemperature, MeanOfAKnownFieldOverTheRegion) {
  BodyArrays bodies;
  SphereArrays spheres;
  const SpreadingGeometry g = test_geometry(3e-3, 4 * kD);
  // T = 400 K + 2e4 K/m (x - xc), linear in x, on columns placed symmetrically about the middle
  // xc of the region [back - 4 D, front + 4 D]: the mean over the region is T(xc) = 400 K.
  const double x_region0 = g.blade_back_x_m - 4 * kD;
  const double x_region1 = g.blade_front_x_m + 4 * kD;
  const double xc = 0.5 * (x_region0 + x_region1);
  const int columns = 12;  // inside the 360 um region, 30 um apart, symmetric about xc
  for (int ix = 0; ix < columns; ++ix)
    for (int iz = 0; iz < 5; ++iz) {
      const double x = xc + (ix - (columns - 1) / 2.0) * kD;
      const double z = (iz + 0.5) * kD;
      add_body(bodies, spheres, Vector3(x, 1e-5, z), 0, Vector3::Zero(), 400.0 + 2e4 * (x - xc));
    }
  // Outside: too high, or too far ahead, at absurd temperatures that would show.
  add_body(bodies, spheres, Vector3(xc, 1e-5, 150e-6), 0, Vector3::Zero(), 1000.0);
  add_body(bodies, spheres, Vector3(x_region1 + kD, 1e-5, kR), 0, Vector3::Zero(), 1000.0);
  const BladeTemperature t = blade_temperature(bodies, g);
  // z up to the blade's bottom (100 um): layers at 15, 45, 75 um count, 105 and 135 do not.
  EXPECT_EQ(t.body_count, columns * 3);
  EXPECT_NEAR(t.mean_temperature_k, 400.0, 1e-9);
}

TEST(HeapAngle, SymmetricRidgeGivesItsFlankAngle) {
  BodyArrays bodies;
  SphereArrays spheres;
  // A ridge of 35-degree flanks, 30 diameters high, its crest at x = 2 mm.
  const double slope = std::tan(35.0 * std::numbers::pi / 180.0);
  const double crest = 2e-3, height = 30 * kD;
  for (int ix = 0; ix < 200; ++ix) {
    const double x = 1e-3 + (ix + 0.5) * kD;
    const double top = height - slope * std::abs(x - crest);
    for (int iz = 0; (iz + 1) * kD <= top; ++iz)
      add_body(bodies, spheres, Vector3(x, 1e-5, (iz + 0.5) * kD), 0);
  }
  const HeapAngle heap = heap_angle(bodies, 0.0, kD, 1e-3, 1e-3 + 200 * kD);
  EXPECT_NEAR(heap.left_angle_deg, 35.0, 2.0);
  EXPECT_NEAR(heap.right_angle_deg, 35.0, 2.0);
  EXPECT_NEAR(heap.peak_x_m, crest, 2 * kD);
  EXPECT_NEAR(heap.height_m, height, kD);
  EXPECT_TRUE(std::isnan(heap_angle(BodyArrays{}, 0.0, kD, 0.0, 1e-3).left_angle_deg));
}

TEST(SpreadingGeometry, MedianDiameter) {
  BodyArrays bodies;
  resize_fields(bodies, 3);
  bodies.equivalent_radius_m << 1.0, 3.0, 2.0;
  EXPECT_DOUBLE_EQ(median_diameter_m(bodies), 4.0);
  EXPECT_EQ(median_diameter_m(BodyArrays{}), 0.0);
}

}  // namespace
}  // namespace powderdem::analysis
