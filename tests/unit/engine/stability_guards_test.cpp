// The guards against instabilities that the overlap and speed guards miss: energy that grows
// where nothing feeds it in, and bodies flung out of the domain far faster than the scene expects;
// and the cost estimate that decides, before anything is allocated, whether a scene fits.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>

#include "insertion/insertion.hpp"
#include "neighbor/cell_list.hpp"
#include "powderdem/collision.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/estimates.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/assertions.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

using test::contains;

// Two undamped spheres approaching head-on between two walls at dt = t_c / steps_per_contact: no
// gravity, no blade, no heat, so they bounce for ever on their initial energy.
SimulationConfig bouncing_pair(double steps_per_contact) {
  constexpr double kSpeed = 0.1;
  test::SceneBuilder scene;
  scene.dissipation(0.0).time_step(hertz_contact_time_s(test::sphere_pair(1.0), kSpeed) /
                                   steps_per_contact);
  scene.config().guards.check_interval_steps = 10;
  scene.config().planes.push_back({"left", Vector3(-0.2e-3, 0, 0), Vector3::UnitX(), 0, 393.0});
  scene.config().planes.push_back({"right", Vector3(0.2e-3, 0, 0), -Vector3::UnitX(), 0, 393.0});
  scene.sphere(Vector3(-50e-6, 0, 0), Vector3(0.5 * kSpeed, 0, 0));
  scene.sphere(Vector3(50e-6, 0, 0), Vector3(-0.5 * kSpeed, 0, 0));
  return scene.build();
}

// Steps until a guard trips, or `max_steps`; the failure's message, or "" when none came.
std::string failure_within(Simulation& simulation, std::int64_t max_steps) {
  try {
    for (std::int64_t k = 0; k < max_steps; ++k) simulation.step(1);
  } catch (const SimulationFailure& failure) {
    return failure.what();
  }
  return "";
}

TEST(EnergyGuard, GrowthWithNothingFeedingEnergyInStopsTheRun) {
  Simulation simulation(bouncing_pair(1.5));
  const std::string failure = failure_within(simulation, 2'000);
  EXPECT_TRUE(contains(failure, "energy grew")) << failure;
}

// At the stable limit and above, a thousand bounces stay within the guard.
TEST(EnergyGuard, StableStepsNeverTripIt) {
  Simulation simulation(bouncing_pair(kMinStepsPerContact));
  EXPECT_EQ(failure_within(simulation, 20'000), "");
  Simulation fine(bouncing_pair(50.0));
  EXPECT_EQ(failure_within(fine, 20'000), "");
}

// A blade that moves feeds energy in: the guard does not judge while it does (the same pair trips
// it within as many steps without the blade, above).
TEST(EnergyGuard, IsDisarmedWhileEnergyEnters) {
  SimulationConfig config = bouncing_pair(1.5);
  config.blade = Blade{};
  config.blade->start_x_m = -0.45e-3;
  config.blade->speed_m_per_s = 1e-3;
  config.blade->gap_m = 0.4e-3;
  config.blade->height_m = 0.05e-3;
  Simulation simulation(config);
  const std::string failure = failure_within(simulation, 2'000);
  EXPECT_FALSE(contains(failure, "energy grew")) << failure;
}

SimulationConfig leaving_at(double speed_m_per_s) {
  test::SceneBuilder scene;
  scene.sphere(Vector3(0.0, 0.0, 0.48e-3), Vector3(0.0, 0.0, speed_m_per_s));
  scene.sphere(Vector3(-0.3e-3, 0.0, 0.0), Vector3::Zero());
  return scene.build();
}

// The expected speed is time_step.max_expected_speed_m_per_s (0.1 m/s); ten times it is the bound.
TEST(EscapeGuard, ABodyFlungOutFarAboveTheExpectedSpeedFailsTheRun) {
  Simulation simulation(leaving_at(5.0));
  const std::string failure = failure_within(simulation, 2'000);
  EXPECT_TRUE(contains(failure, "left the domain at 5 m/s")) << failure;
  EXPECT_EQ(simulation.diagnostics().removed_outside, 0);
}

TEST(EscapeGuard, ABodyLeavingAtAnExpectedSpeedIsRemoved) {
  Simulation simulation(leaving_at(0.5));
  EXPECT_EQ(failure_within(simulation, 20'000), "");
  EXPECT_EQ(simulation.diagnostics().removed_outside, 1);
}

// A kilometre-wide box with ten spheres: the grids follow the particles, not the box.
SimulationConfig sparse_box() {
  test::SceneBuilder scene;
  scene.box(Vector3::Zero(), Vector3::Constant(1000.0), false, false);
  RandomBoxInsertion box;
  box.region = {Vector3::Zero(), Vector3::Constant(1e-3)};
  box.target_volume_m3 = 10.0 * 4.0 / 3.0 * units::pi * std::pow(test::kRadius, 3);
  box.shares = {{0, 1.0}};
  scene.config().insertions.push_back(box);
  return scene.build();
}

TEST(Estimates, GridsAreSizedByTheParticlesNotTheDomain) {
  const SimulationConfig config = sparse_box();
  const SceneSize size = estimated_size(config);
  EXPECT_LE(size.insertion_grid_cells,
            max_insertion_grid_cells(random_box_capacity(
                config, std::get<RandomBoxInsertion>(config.insertions[0]), 0.0)));
  EXPECT_LE(size.insertion_grid_cells, 4096.0);
  EXPECT_LE(size.neighbour_grid_cells, neighbor::CellList::max_cells(size.spheres));
  EXPECT_LT(estimated_memory_bytes(size), 100e6);
  Simulation simulation(config);  // inserts and lists them without asking for the box's cells
  EXPECT_GE(simulation.bodies().size(), 10);  // until the target volume is reached
  EXPECT_LE(simulation.bodies().size(), 11);
}

TEST(Estimates, CountTheMaterialPairTables) {
  SimulationConfig config = sparse_box();
  const double one = estimated_memory_bytes(estimated_size(config));
  config.materials.resize(1000);
  const SceneSize size = estimated_size(config);
  EXPECT_EQ(size.material_pairs, 1e6);
  EXPECT_GE(estimated_memory_bytes(size) - one, 1e6 * 56.0);  // a PairParameters per pair
}

}  // namespace
}  // namespace powderdem
