// Large scenes are re-sorted into the cell list's order at list rebuilds: every body keeps its own
// state under its id, and a checkpoint taken between two sorts still continues bit for bit.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <vector>

#include "insertion/random.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

constexpr int kSide = 11;  // 11^3 = 1331 bodies: enough to be re-sorted

// A lattice of spheres in random motion (0.2 m/s), so the lists are rebuilt every few dozen steps,
// listed in a shuffled order, so that sorting them has work to do.
test::SceneBuilder moving_lattice(std::vector<Vector3>& positions, std::vector<Vector3>& velocities) {
  test::SceneBuilder scene;
  const double spacing = 40e-6;
  scene.box(Vector3::Zero(), Vector3::Constant(kSide * spacing), true, true)
      .models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .time_step(5e-8);
  Random random(3);
  std::vector<int> sites(kSide * kSide * kSide);
  std::iota(sites.begin(), sites.end(), 0);
  for (std::size_t k = sites.size() - 1; k > 0; --k) {
    std::swap(sites[k], sites[static_cast<std::size_t>(random.uniform() * static_cast<double>(k + 1))]);
  }
  for (const int site : sites) {
    const int i = site % kSide;
    const int j = site / kSide % kSide;
    const int k = site / (kSide * kSide);
    positions.emplace_back(spacing * (i + 0.5), spacing * (j + 0.5), spacing * (k + 0.5));
    velocities.emplace_back(random.uniform(-0.2, 0.2), random.uniform(-0.2, 0.2), random.uniform(-0.2, 0.2));
    scene.sphere(positions.back(), velocities.back());
  }
  scene.config().domain.periodic_x = true;
  return scene;
}

TEST(SpatialSort, BodiesKeepTheirStateUnderTheirIds) {
  std::vector<Vector3> positions, velocities;
  const Simulation simulation(moving_lattice(positions, velocities).build());
  const BodyArrays& b = simulation.bodies();
  ASSERT_EQ(b.size(), kSide * kSide * kSide);
  std::vector<std::int64_t> ids = b.id;
  EXPECT_FALSE(std::is_sorted(ids.begin(), ids.end())) << "the first rebuild sorts";
  std::sort(ids.begin(), ids.end());
  std::vector<std::int64_t> expected(ids.size());
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_EQ(ids, expected);
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    EXPECT_EQ(Vector3(b.position_m.col(i)), positions[b.id[i]]);
    EXPECT_EQ(Vector3(b.velocity_m_per_s.col(i)), velocities[b.id[i]]);
    EXPECT_EQ(simulation.spheres().owner[b.first_sphere[i]], i);
  }
}

TEST(SpatialSort, ACheckpointBeforeASortContinuesBitForBit) {
  std::vector<Vector3> positions, velocities;
  const SimulationConfig config = moving_lattice(positions, velocities).build();
  Simulation uninterrupted(config);
  uninterrupted.step(500);
  const StateArchive checkpoint = uninterrupted.save_state();
  const std::int64_t rebuilds_before = uninterrupted.diagnostics().neighbor_rebuilds;
  uninterrupted.step(3000);
  ASSERT_GE(uninterrupted.diagnostics().neighbor_rebuilds / 20, rebuilds_before / 20 + 1)
      << "the continuation must cross a sort";

  Simulation resumed(config, checkpoint);
  resumed.step(3000);
  const BodyArrays& a = uninterrupted.bodies();
  const BodyArrays& b = resumed.bodies();
  EXPECT_EQ(a.id, b.id);
  ASSERT_EQ(a.position_m.size(), b.position_m.size());
  EXPECT_EQ(std::memcmp(a.position_m.data(), b.position_m.data(), sizeof(double) * a.position_m.size()), 0);
  EXPECT_EQ(std::memcmp(a.velocity_m_per_s.data(), b.velocity_m_per_s.data(), sizeof(double) * a.velocity_m_per_s.size()), 0);
}

}  // namespace
}  // namespace powderdem
