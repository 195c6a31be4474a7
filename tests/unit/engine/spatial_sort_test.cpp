// Large scenes are re-sorted into the cell list's order at list rebuilds: every body keeps its own
// state under its id, and a checkpoint taken between two sorts still continues bit for bit.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <numeric>
#include <vector>

#include "insertion/random.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/scene_builder.hpp"
#include "powderdem_test/state_compare.hpp"

namespace powderdem {
namespace {

constexpr int kSide = 11;  // 11^3 = 1331 bodies: enough to be re-sorted

// What one body was given, so that every array can be checked after sorting.
struct Site {
  Vector3 position_m, velocity_m_per_s, angular_velocity_rad_per_s;
  double radius_m, temperature_k;
  int population;
};

// A lattice of spheres of assorted sizes, temperatures, spins and two materials, in random motion
// (0.2 m/s) so the lists are rebuilt every few dozen steps, listed in a shuffled order so that
// sorting them has work to do.
SimulationConfig moving_lattice(std::vector<Site>& sites) {
  test::SceneBuilder scene;
  const double spacing = 40e-6;
  scene.box(Vector3::Zero(), Vector3::Constant(kSide * spacing), true, true)
      .models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .time_step(5e-8);
  Material dense;
  dense.name = "dense";
  dense.density_kg_per_m3 = 1500.0;
  dense.youngs_modulus_pa = 4e6;
  const int second = scene.add_population(dense);
  Random random(3);
  std::vector<int> order(kSide * kSide * kSide);
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t k = order.size() - 1; k > 0; --k) {
    std::swap(order[k],
              order[static_cast<std::size_t>(random.uniform() * static_cast<double>(k + 1))]);
  }
  auto random_vector = [&](double a) {
    return Vector3(random.uniform(-a, a), random.uniform(-a, a), random.uniform(-a, a));
  };
  for (const int site : order) {
    const int i = site % kSide;
    const int j = site / kSide % kSide;
    const int k = site / (kSide * kSide);
    sites.push_back({spacing * Vector3(i + 0.5, j + 0.5, k + 0.5), random_vector(0.2),
                     random_vector(1e3), random.uniform(13e-6, 17e-6), random.uniform(380.0, 420.0),
                     site % 2 == 0 ? 0 : second});
    const Site& s = sites.back();
    scene.sphere(s.position_m, s.velocity_m_per_s, s.temperature_k, s.radius_m, s.population,
                 s.angular_velocity_rad_per_s);
  }
  scene.config().domain.periodic_x = true;
  return scene.build();
}

TEST(SpatialSort, BodiesKeepTheirStateUnderTheirIds) {
  std::vector<Site> sites;
  const SimulationConfig config = moving_lattice(sites);
  const Simulation simulation(config);
  const BodyArrays& b = simulation.bodies();
  const SphereArrays& s = simulation.spheres();
  ASSERT_EQ(b.size(), kSide * kSide * kSide);
  std::vector<std::int64_t> ids = b.id;
  EXPECT_FALSE(std::is_sorted(ids.begin(), ids.end())) << "the first rebuild sorts";
  std::sort(ids.begin(), ids.end());
  std::vector<std::int64_t> expected(ids.size());
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_EQ(ids, expected);
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    const Site& site = sites[b.id[i]];
    const int material = config.populations[site.population].material;
    const double r = site.radius_m;
    const double mass =
        config.materials[material].density_kg_per_m3 * 4.0 / 3.0 * units::pi * r * r * r;
    EXPECT_EQ(Vector3(b.position_m.col(i)), site.position_m);
    EXPECT_EQ(Vector3(b.velocity_m_per_s.col(i)), site.velocity_m_per_s);
    EXPECT_EQ(Vector3(b.angular_velocity_rad_per_s.col(i)), site.angular_velocity_rad_per_s);
    EXPECT_EQ(b.temperature_k[i], site.temperature_k);
    EXPECT_EQ(b.population[i], site.population);
    EXPECT_DOUBLE_EQ(b.mass_kg[i], mass);
    EXPECT_DOUBLE_EQ(b.principal_inertia_kg_m2(0, i), 0.4 * mass * r * r);
    ASSERT_EQ(b.sphere_count[i], 1);
    const int sphere = b.first_sphere[i];
    EXPECT_EQ(s.owner[sphere], i);
    EXPECT_EQ(s.radius_m[sphere], r);
    EXPECT_EQ(s.material[sphere], material);
  }
}

TEST(SpatialSort, ACheckpointBeforeASortContinuesBitForBit) {
  std::vector<Site> sites;
  const SimulationConfig config = moving_lattice(sites);
  Simulation uninterrupted(config);
  uninterrupted.step(1000);
  ASSERT_GT(uninterrupted.diagnostics().contact_count, 0)
      << "the checkpoint must carry contact histories";
  const StateArchive checkpoint = uninterrupted.save_state();
  const std::int64_t rebuilds_before = uninterrupted.diagnostics().neighbor_rebuilds;
  uninterrupted.step(3000);
  // The rebuild that completes count r sorts when (r - 1) is a multiple of 20.
  const std::int64_t rebuilds_after = uninterrupted.diagnostics().neighbor_rebuilds;
  ASSERT_GT((rebuilds_after - 1) / 20, (rebuilds_before - 1) / 20)
      << "the continuation must cross a sort";

  Simulation resumed(config, checkpoint);
  resumed.step(3000);
  EXPECT_TRUE(test::identical_bodies(resumed.bodies(), uninterrupted.bodies()));
  EXPECT_TRUE(test::bitwise_equal(resumed.spheres().radius_m, uninterrupted.spheres().radius_m));
  EXPECT_EQ(resumed.spheres().material, uninterrupted.spheres().material);
  EXPECT_EQ(resumed.diagnostics().contact_count, uninterrupted.diagnostics().contact_count);
}

// The tangential spring of a contact, as the force on the sphere of the larger key feels it: the
// engine keeps it for the pair's second-listed sphere, which a re-sort may swap.
std::map<std::pair<std::int64_t, std::int64_t>, std::pair<Vector3, bool>> springs_by_key(
    const StateArchive& state) {
  const std::vector<std::int64_t>& key_state = state.integers.at("pair.key_state");
  const std::vector<double>& history = state.reals.at("pair.history");
  std::map<std::pair<std::int64_t, std::int64_t>, std::pair<Vector3, bool>> springs;
  for (std::size_t k = 0; 3 * k < key_state.size(); ++k) {
    const std::int64_t flags = key_state[3 * k + 2];
    if ((flags & 1) == 0) continue;  // not in contact
    const bool b_first = (flags & 2) != 0;
    const Vector3 spring(history[4 * k], history[4 * k + 1], history[4 * k + 2]);
    springs[{key_state[3 * k], key_state[3 * k + 1]}] = {b_first ? Vector3(-spring) : spring,
                                                         b_first};
  }
  return springs;
}

TEST(SpatialSort, ASortThatListsAPairTheOtherWayRoundKeepsItsFrictionSpring) {
  std::vector<Site> sites;
  Simulation sim(moving_lattice(sites));
  int relisted = 0, kept = 0, compared = 0;
  // The rebuild that completes count r sorts when (r - 1) is a multiple of 20: compare the
  // springs of the step before each of the next sorts with those of the step after it, and with
  // those of the step before that, for how fast each spring is changing.
  for (std::int64_t sorted_at = 21; sorted_at <= 101; sorted_at += 20) {
    while (sim.diagnostics().neighbor_rebuilds < sorted_at - 2) sim.step(10);
    StateArchive earlier;
    std::int64_t earlier_step = -1;
    StateArchive before = sim.save_state();
    std::int64_t before_step = sim.step_index();
    while (sim.diagnostics().neighbor_rebuilds < sorted_at) {
      earlier = std::move(before);
      earlier_step = before_step;
      before = sim.save_state();
      before_step = sim.step_index();
      sim.step(1);
    }
    ASSERT_EQ(earlier_step + 1, before_step) << "a step between the two states before the sort";
    const auto earlier_springs = springs_by_key(earlier);
    const auto old_springs = springs_by_key(before);
    const auto new_springs = springs_by_key(sim.save_state());
    for (const auto& [key, old_spring] : old_springs) {
      const auto found = new_springs.find(key);
      const auto earlier_found = earlier_springs.find(key);
      if (found == new_springs.end() || earlier_found == earlier_springs.end()) continue;
      ++compared;
      const auto& [spring, b_first] = found->second;
      // Listed as before, or not yet loaded.
      if (b_first == old_spring.second || old_spring.first.isZero()) continue;
      // A spring being unloaded through zero turns round in a step, sorted or not: only those
      // that changed by less than half their size in the step before count.
      if ((old_spring.first - earlier_found->second.first).norm() >= 0.5 * old_spring.first.norm())
        continue;
      ++relisted;
      // In one step a spring turns with the contact and may shrink to a lower Coulomb cap, but it
      // does not turn round as the contact's spheres feel it; listed the wrong way round, it would.
      if (spring.dot(old_spring.first) > 0.0) ++kept;
    }
  }
  std::printf("%d contacts compared across sorts, %d loaded ones listed the other way round\n",
              compared, relisted);
  ASSERT_GT(relisted, 0) << "the sorts must list some touching pairs the other way round";
  EXPECT_EQ(kept, relisted);
}

}  // namespace
}  // namespace powderdem
