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

}  // namespace
}  // namespace powderdem
