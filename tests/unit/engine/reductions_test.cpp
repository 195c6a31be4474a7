// The spheres' reduction and second half kick in one sweep (reduce_and_kick_spheres, after
// sum_split_sphere_loads where the pass ran split) against the kernels it fuses, reduce_onto_body
// and half_kick_sphere, bit for bit: with every sphere's loads summed by the pass (one thread),
// and with a third of them in incidence slots and wall runs (a pass split between threads); some
// sums are -0, which the body's torque sum turns to +0.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "integrate/velocity_verlet.hpp"
#include "pass_spheres.hpp"
#include "pipeline/reductions.hpp"

namespace powderdem {
namespace {

constexpr int kSpheres = 24;
constexpr double kHalfDtS = 0.5e-7;

bool same_bits(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  return a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

struct Bed {
  BodyArrays bodies;
  SphereArrays spheres;
  neighbor::SpherePairs pairs;
  Incidence incidence;
  ContactResults pair_results;
  ContactResults wall_results;
  SphereChunks chunks;
  Vector3 gravity_m_per_s2{0.0, 0.0, -9.81};

  Bed() {
    std::mt19937_64 random(7);
    std::uniform_real_distribution<double> load(-1e-6, 1e-6);
    std::uniform_real_distribution<double> speed(-0.01, 0.01);
    std::uniform_real_distribution<double> scale(0.5, 2.0);
    auto fill = [&](Eigen::Matrix3Xd& m, std::uniform_real_distribution<double>& d) {
      for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = d(random);
    };
    resize_fields(bodies, kSpheres);
    resize_fields(spheres, kSpheres);
    fill(bodies.velocity_m_per_s, speed);
    fill(bodies.angular_velocity_rad_per_s, speed);
    fill(bodies.force_n, load);
    fill(bodies.torque_n_m, load);
    fill(spheres.force_n, load);
    fill(spheres.torque_n_m, load);
    for (int i = 0; i < kSpheres; ++i) {
      bodies.mass_kg[i] = 1.4e-11 * scale(random);
      bodies.principal_inertia_kg_m2.col(i).setConstant(3e-21 * scale(random));
    }
    // Sums of -0. The pass's sums never are (they start at +0), but the kernels must agree
    // whatever the sums hold.
    spheres.force_n.col(4).setConstant(-0.0);
    spheres.torque_n_m.col(4).setConstant(-0.0);
    spheres.torque_n_m.col(7).setConstant(-0.0);
    for (int a = 0; a < kSpheres; ++a) {
      for (int b = a + 1; b < kSpheres; b += 5) pairs.add(a, b, Vector3::Zero());
    }
    const std::vector<std::int32_t> wall_sphere{0, 3, 3, 9, 10, 21};
    incidence.build(kSpheres, pairs, wall_sphere);
    pair_results.resize(static_cast<Eigen::Index>(pairs.size()),
                        2 * static_cast<Eigen::Index>(pairs.size()));
    wall_results.resize(static_cast<Eigen::Index>(wall_sphere.size()),
                        static_cast<Eigen::Index>(wall_sphere.size()));
    fill(pair_results.force_n, load);
    fill(pair_results.torque_n_m, load);
    fill(wall_results.force_n, load);
    fill(wall_results.torque_n_m, load);
    chunks.in_one_chunk.assign(kSpheres, 1);
    for (int s = 0; s < kSpheres; s += 3) chunks.in_one_chunk[s] = 0;
    chunks.list_split();
    // A split sphere's first slot was its first chunk's, whose pass added it onto the sums.
    chunks.first_chunk_slots.assign(kSpheres, 0);
    for (const std::int32_t s : chunks.split) chunks.first_chunk_slots[s] = 1;
  }

  ContactLoads loads() const { return {incidence, pair_results, wall_results, chunks}; }
};

template <bool kEverySphereSummed>
void expect_the_kernels_bits() {
  Bed fused;
  Bed apart;
  // In two ranges, as two chunks would.
  for (const IndexRange range : {IndexRange{0, 10}, IndexRange{10, kSpheres}}) {
    if (!kEverySphereSummed) sum_split_sphere_loads(fused.loads(), fused.spheres, range);
    reduce_and_kick_spheres(fused.gravity_m_per_s2, fused.spheres, fused.bodies, range, kHalfDtS);
  }
  for (int i = 0; i < kSpheres; ++i) {
    reduce_onto_body<true, kEverySphereSummed>(apart.loads(), apart.gravity_m_per_s2, apart.spheres,
                                               apart.bodies, i);
    half_kick_sphere(apart.bodies, kHalfDtS, i);
  }
  EXPECT_TRUE(same_bits(fused.bodies.velocity_m_per_s, apart.bodies.velocity_m_per_s));
  EXPECT_TRUE(
      same_bits(fused.bodies.angular_velocity_rad_per_s, apart.bodies.angular_velocity_rad_per_s));
  EXPECT_TRUE(same_bits(fused.bodies.force_n, apart.bodies.force_n));
  EXPECT_TRUE(same_bits(fused.bodies.torque_n_m, apart.bodies.torque_n_m));
  EXPECT_TRUE(same_bits(fused.spheres.force_n, apart.spheres.force_n));
  EXPECT_TRUE(same_bits(fused.spheres.torque_n_m, apart.spheres.torque_n_m));
  // The loads did reach the velocities, and the -0 torque sums became +0 on their bodies.
  Bed before;
  EXPECT_NE(fused.bodies.velocity_m_per_s(2, 1), before.bodies.velocity_m_per_s(2, 1));
  EXPECT_NE(fused.bodies.angular_velocity_rad_per_s(0, 1),
            before.bodies.angular_velocity_rad_per_s(0, 1));
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_EQ(fused.bodies.torque_n_m(axis, 4), 0.0);
    EXPECT_FALSE(std::signbit(fused.bodies.torque_n_m(axis, 4)));
    EXPECT_FALSE(std::signbit(fused.bodies.torque_n_m(axis, 7)));
  }
}

TEST(ReduceAndKickSpheres, GivesTheBitsOfTheTwoKernelsItFusesWithEverySphereSummed) {
  expect_the_kernels_bits<true>();
}

TEST(ReduceAndKickSpheres, GivesTheBitsOfTheTwoKernelsItFusesWithLoadsInSlots) {
  expect_the_kernels_bits<false>();
}

// Each chunk sums its own split spheres only: another chunk's, outside its range, it leaves
// alone (another thread may be summing them).
TEST(ReduceAndKickSpheres, SumsTheSlotsOfTheSplitSpheresInItsRangeOnly) {
  Bed summed;
  const Bed before;
  sum_split_sphere_loads(summed.loads(), summed.spheres, IndexRange{4, 13});
  for (int s = 0; s < kSpheres; ++s) {
    const bool changes = s >= 4 && s < 13 && !summed.chunks.in_one_chunk[s];
    EXPECT_EQ(summed.spheres.force_n.col(s) != before.spheres.force_n.col(s), changes) << s;
    EXPECT_EQ(summed.spheres.torque_n_m.col(s) != before.spheres.torque_n_m.col(s), changes) << s;
  }
}

// The contact pass in three chunks, then the split spheres' sums completed, against the pass in
// one chunk (the serial scatter), bit for bit: a chain of spheres along x, each touching the next
// and a wall below it, with pairs to spheres further on that are out of reach, so that spheres
// near where the chunks meet have pairs, slots and walls in two chunks.
TEST(SplitPass, GivesTheSphereSumsOfThePassInOneChunk) {
  using Law = contact::ContactLaw<false, true, false>;  // Hertz, Mindlin, no adhesion
  constexpr int kChain = 300;
  constexpr double kRadius = 10e-6;
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> jitter(-0.2e-6, 0.2e-6);
  std::uniform_real_distribution<double> speed(-0.01, 0.01);
  PassSpheres chain(kChain, kRadius);
  for (int s = 0; s < kChain; ++s) {
    chain.position_m.col(s) = Vector3(s * (2 * kRadius - 0.3e-6), jitter(random), kRadius - 0.2e-6);
    for (int axis = 0; axis < 3; ++axis) {
      chain.velocity_m_per_s(axis, s) = speed(random);
      chain.angular_velocity_rad_per_s(axis, s) = 100.0 * speed(random);
    }
  }
  const ContactInputs inputs = chain.inputs(1e-8);
  neighbor::SpherePairs pairs;
  for (int a = 0; a < kChain; ++a) {
    for (const int step : {1, 3, 7}) {
      if (a + step < kChain) pairs.add(a, a + step, Vector3::Zero());
    }
  }
  WallCandidates walls;
  for (int s = 0; s < kChain; ++s) {
    walls.sphere.push_back(s);
    walls.wall.push_back(0);
  }
  const std::vector<Wall> wall_list{Wall{}};  // the plane z = 0, normal +z
  Incidence incidence;
  incidence.build(kChain, pairs, walls.sphere);
  const auto pair_count = static_cast<Eigen::Index>(pairs.size());
  const auto wall_count = static_cast<Eigen::Index>(walls.size());

  struct Pass {
    std::vector<contact::ContactHistory> pair_history;
    std::vector<contact::ContactHistory> wall_history;
    ContactResults pair_results;
    ContactResults wall_results;
    SphereArrays spheres;
  };
  auto fresh = [&] {
    Pass pass;
    pass.pair_history.assign(pairs.size(), contact::ContactHistory{});
    pass.wall_history.assign(walls.size(), contact::ContactHistory{});
    pass.pair_results.resize(pair_count, 2 * pair_count);
    pass.wall_results.resize(wall_count, wall_count);
    resize_fields(pass.spheres, kChain);
    pass.spheres.force_n.setZero();  // as the gather clears them
    pass.spheres.torque_n_m.setZero();
    return pass;
  };
  auto contacts = [&](Pass& pass) {
    return std::pair{PairContacts{pairs, pass.pair_history, nullptr, pass.pair_results},
                     WallContacts{walls, wall_list, pass.wall_history, nullptr, pass.wall_results}};
  };

  Pass serial = fresh();
  std::vector<OverlapScan> one_scan(1);
  ChunkBalance one_chunk(1, 0.0);
  const auto [serial_pairs, serial_walls] = contacts(serial);
  evaluate_contacts<Law>(
      inputs, serial_pairs, serial_walls,
      SphereSums{serial.pair_results, serial.spheres.force_n, serial.spheres.torque_n_m}, one_scan,
      std::vector<std::int64_t>{0, pair_count}, one_chunk);

  Pass split = fresh();
  const std::vector<std::int64_t> pair_first{0, pair_count / 3 + 5, 2 * pair_count / 3 - 4,
                                             pair_count};
  SphereChunks chunks;
  chunks.sort(kChain, pairs, walls, pair_first);
  ASSERT_GE(chunks.split.size(), 2u);
  ASSERT_GT(chunks.shared_pairs_end[1], pair_first[1]);
  ASSERT_LT(chunks.shared_pairs_end[1], pair_first[2]);
  std::vector<OverlapScan> three_scans(3);
  ChunkBalance three_chunks(1, 0.0);
  const auto [split_pairs, split_walls] = contacts(split);
  evaluate_contacts<Law>(inputs, split_pairs, split_walls,
                         SlotLoads{incidence, split.pair_results, chunks, split.spheres.force_n,
                                   split.spheres.torque_n_m},
                         three_scans, pair_first, three_chunks);
  // A later chunk leaves a split sphere's sums to its first chunk (they run at the same time) and
  // puts its loads in the sphere's slots: sphere 106, the last that chunk 0 reaches (through the
  // pair (99, 106), out of reach), touches 105 and 107 in chunk 1.
  int loaded_later_slots = 0;
  for (const std::int32_t s : chunks.split) {
    for (std::int32_t slot = incidence.pair_first[s] + chunks.first_chunk_slots[s];
         slot < incidence.pair_first[s + 1]; ++slot) {
      loaded_later_slots += split.pair_results.force_n.col(slot) != Vector3::Zero();
    }
  }
  EXPECT_GT(loaded_later_slots, 0);
  const ContactLoads loads{incidence, split.pair_results, split.wall_results, chunks};
  sum_split_sphere_loads(loads, split.spheres, IndexRange{0, kChain});

  EXPECT_TRUE(same_bits(split.spheres.force_n, serial.spheres.force_n));
  EXPECT_TRUE(same_bits(split.spheres.torque_n_m, serial.spheres.torque_n_m));
  // The loads are there: every sphere touches its neighbours and the wall.
  for (int s = 0; s < kChain; ++s) {
    ASSERT_NE(serial.spheres.force_n(2, s), 0.0) << s;
  }
}

}  // namespace
}  // namespace powderdem
