// Mixtures of spheres and clumps by volume fraction: random insertion places a few thousand bodies
// with no sphere of one body overlapping a sphere of another, and realises the asked fraction.

#include <gtest/gtest.h>

#include "powderdem/simulation.hpp"
#include "powderdem_test/clump_shapes.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

TEST(ClumpInsertion, AMixtureRealisesItsVolumeFractionWithoutOverlaps) {
  test::SceneBuilder scene;
  const double side = 0.6e-3;
  scene.models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .box(Vector3::Zero(), Vector3(side, side, 1.2e-3), false, true);
  const int clumps = scene.add_clump_population(
      {test::rod_shape(), test::asymmetric_shape(), test::tetrahedron_shape()});
  SimulationConfig& c = scene.config();
  c.populations[0].diameter_min_m = c.populations[clumps].diameter_min_m = 28e-6;
  c.populations[0].diameter_max_m = c.populations[clumps].diameter_max_m = 32e-6;
  RandomBoxInsertion insertion;
  insertion.region = {Vector3::Zero(), Vector3(side, side, 1.2e-3)};
  insertion.shares = {{0, 0.4}, {clumps, 0.6}};
  insertion.target_volume_m3 = 3000 * 4.0 / 3.0 * units::pi * std::pow(test::kRadius, 3);
  insertion.seed = 9;
  c.insertions.push_back(insertion);
  const Simulation sim(scene.build());

  const InsertionReport::Entry& entry = sim.insertion_report().entries.at(0);
  EXPECT_EQ(entry.outcome.rfind("target volume reached", 0), 0u) << entry.outcome;
  EXPECT_GT(entry.placed, 2500);
  ASSERT_EQ(entry.volume_by_population_m3.size(), 2u);
  const double alpha = entry.volume_by_population_m3[clumps] / entry.volume_m3;
  EXPECT_NEAR(alpha, 0.6, 0.02 * 0.6);
  EXPECT_NE(entry.outcome.find("clumps 0.6"), std::string::npos) << entry.outcome;

  // Every shape is used, and the bodies' volume adds up to the report's.
  std::vector<int> per_shape(3, 0);
  double volume = 0.0;
  for (Eigen::Index i = 0; i < sim.bodies().size(); ++i) {
    if (sim.bodies().shape[i] >= 0) ++per_shape[sim.bodies().shape[i]];
    volume += 4.0 / 3.0 * units::pi * std::pow(sim.bodies().equivalent_radius_m[i], 3);
  }
  for (const int n : per_shape) EXPECT_GT(n, 200);
  EXPECT_NEAR(volume / entry.volume_m3, 1.0, 1e-12);
  // No contact at all: no sphere touches a sphere of another body (nor, without walls, anything).
  EXPECT_EQ(sim.diagnostics().contact_count, 0);
  EXPECT_EQ(sim.diagnostics().max_overlap_ratio, 0.0);
}

}  // namespace
}  // namespace powderdem
