// Results do not depend on the thread count: a bed large enough for every parallel loop to split
// (over 2,048 spheres and contacts), with the full PA12 law, walls, the moving blade, list
// rebuilds, a re-sort and removal, gives the same bytes on one and on two threads.

#include <gtest/gtest.h>

#include <vector>

#include "core/chunk_balance.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/parallel.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/scene_builder.hpp"
#include "powderdem_test/state_compare.hpp"

namespace powderdem {
namespace {

constexpr std::int64_t kSteps = 400;

SimulationConfig jostling_bed() {
  test::SceneBuilder scene;
  const double side = 0.48e-3;
  scene.models(TangentialModel::kMindlin, AdhesionModel::kJkr, true)
      .box(Vector3::Zero(), Vector3(side, side, 0.6e-3), false, true)
      .gravity(Vector3(0.0, 0.0, -9.81))
      .time_step(2e-8)
      .substrate(443.0);
  SimulationConfig& c = scene.config();
  c.domain.removal_x_m = 0.44e-3;  // the fastest bodies near the far wall leave
  Blade blade;
  blade.start_x_m = 0.069e-3;
  blade.gap_m = 60e-6;
  blade.speed_m_per_s = 0.5;
  c.blade = blade;
  LatticeInsertion lattice;
  lattice.region = {Vector3(0.07e-3, 0.0, 0.0), Vector3(side, side, 0.45e-3)};
  lattice.spacing_m = 29.9e-6;
  lattice.jitter_m = 0.2e-6;
  lattice.velocity_amplitude_m_per_s = 0.2;
  lattice.seed = 11;
  c.insertions.push_back(lattice);
  return scene.build();
}

struct Outcome {
  BodyArrays bodies;
  SphereArrays spheres;
  Diagnostics diagnostics;
};

Outcome run_on(int threads) {
  Simulation sim(jostling_bed());
  sim.set_threads(threads);
  sim.step(kSteps);
  return {sim.bodies(), sim.spheres(), sim.diagnostics()};
}

TEST(ThreadCount, OneAndTwoThreadsGiveTheSameBits) {
  const Outcome one = run_on(1);
  const Outcome two = run_on(2);
  // The scene exercises what it claims to.
  ASSERT_GT(one.bodies.size(), 2048);
  EXPECT_GT(one.diagnostics.contact_count, 2048);
  EXPECT_GT(one.diagnostics.neighbor_rebuilds, 2);
  EXPECT_GT(one.diagnostics.removed_past_end, 0);
  EXPECT_NE(one.diagnostics.wall_loads.back().force_n.norm(), 0.0);  // the blade pushes

  EXPECT_TRUE(test::identical_fields(one.bodies, two.bodies));
  EXPECT_TRUE(test::identical_fields(one.spheres, two.spheres));
  EXPECT_EQ(one.diagnostics.contact_count, two.diagnostics.contact_count);
  EXPECT_EQ(one.diagnostics.max_overlap_ratio, two.diagnostics.max_overlap_ratio);
  EXPECT_EQ(one.diagnostics.kinetic_energy_j, two.diagnostics.kinetic_energy_j);
  EXPECT_EQ(one.diagnostics.removed_past_end, two.diagnostics.removed_past_end);
  for (std::size_t w = 0; w < one.diagnostics.wall_loads.size(); ++w) {
    EXPECT_TRUE(test::bitwise_equal(one.diagnostics.wall_loads[w].force_n,
                                    two.diagnostics.wall_loads[w].force_n))
        << one.diagnostics.wall_loads[w].name;
  }
}

// Three chunks: the middle one's spheres near both of its ends meet pairs of the other chunks
// (the contact pass adds the loads of a sphere whose pairs all fall in one chunk straight onto
// its sums, the others' through slots).
TEST(ThreadCount, ThreeThreadsGiveTheSameBitsAsOne) {
  const Outcome one = run_on(1);
  const Outcome three = run_on(3);
  EXPECT_TRUE(test::identical_fields(one.bodies, three.bodies));
  EXPECT_TRUE(test::identical_fields(one.spheres, three.spheres));
  EXPECT_EQ(one.diagnostics.max_overlap_ratio, three.diagnostics.max_overlap_ratio);
}

// A server may change a run's thread count between any two steps, also between list rebuilds.
TEST(ThreadCount, ChangingTheCountBetweenStepsChangesNothing) {
  const Outcome steady = run_on(1);
  Simulation sim(jostling_bed());
  const int counts[] = {2, 1, 3, 2, 3, 1, 2, 3};
  for (std::int64_t done = 0, part = 0; done < kSteps; done += kSteps / 8, ++part) {
    sim.set_threads(counts[part % 8]);
    sim.step(kSteps / 8);
  }
  EXPECT_TRUE(test::identical_fields(sim.bodies(), steady.bodies));
  EXPECT_EQ(sim.diagnostics().contact_count, steady.diagnostics.contact_count);
}

// The contact pass's split follows its threads' measured speeds (core/chunk_balance.hpp), and the
// body loops around it follow the pass's. Shares forced far from equal and changed between steps
// move the splits at each list rebuild, where the pass sorts its spheres again.
TEST(ThreadCount, AnySplitOfTheLoopsGivesTheSameBits) {
  struct Unforce {
    ~Unforce() { ChunkBalance::force_shares({}); }
  } unforce;
  const Outcome one = run_on(1);
  const std::vector<std::vector<double>> shares{
      {0.15, 0.85}, {0.8, 0.2}, {0.1, 0.6, 0.3}, {0.35, 0.65}, {0.6, 0.15, 0.25}};
  Simulation sim(jostling_bed());
  for (std::int64_t done = 0, part = 0; done < kSteps; done += kSteps / 8, ++part) {
    const std::vector<double>& part_shares = shares[part % shares.size()];
    ChunkBalance::force_shares(part_shares);
    sim.set_threads(static_cast<int>(part_shares.size()));
    sim.step(kSteps / 8);
  }
  EXPECT_TRUE(test::identical_fields(sim.bodies(), one.bodies));
  EXPECT_TRUE(test::identical_fields(sim.spheres(), one.spheres));
  EXPECT_EQ(sim.diagnostics().contact_count, one.diagnostics.contact_count);
  EXPECT_EQ(sim.diagnostics().max_overlap_ratio, one.diagnostics.max_overlap_ratio);
  for (std::size_t w = 0; w < one.diagnostics.wall_loads.size(); ++w) {
    EXPECT_TRUE(test::bitwise_equal(sim.diagnostics().wall_loads[w].force_n,
                                    one.diagnostics.wall_loads[w].force_n));
  }
}

// The balance a benchmark prints is that of the last pass: none once the pass runs on one thread.
TEST(ThreadCount, TheLoadBalanceIsThatOfTheLastPass) {
  Simulation sim(jostling_bed());
  sim.set_threads(2);
  sim.step(2);
  const LoadBalance two = sim.load_balance();
  ASSERT_EQ(two.shares.size(), 2u);
  EXPECT_NEAR(two.shares[0] + two.shares[1], 1.0, 1e-12);
  sim.set_threads(1);
  sim.step(1);
  EXPECT_TRUE(sim.load_balance().shares.empty());
}

TEST(ThreadCount, RejectsACountOutOfBounds) {
  Simulation sim(jostling_bed());
  EXPECT_THROW(sim.set_threads(-1), ConfigError);
  EXPECT_THROW(sim.set_threads(kMaxThreads + 1), ConfigError);
  sim.set_threads(0);
  EXPECT_GE(sim.threads(), 1);
}

}  // namespace
}  // namespace powderdem
