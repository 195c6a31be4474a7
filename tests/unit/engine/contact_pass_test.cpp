// The contact pass over more pairs than one of its blocks holds: pairs within reach get the law,
// pairs out of reach that were in contact (or touching at the last pass) are ended, the rest are
// left alone, wherever in a block they fall. The loads are checked against Hertz's law written
// out here.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pass_spheres.hpp"
#include "pipeline/contact_pass.hpp"

namespace powderdem {
namespace {

using Law = contact::ContactLaw<false, true, false>;  // Hertz, Mindlin, no adhesion

constexpr double kRadius = 10e-6;
constexpr double kApart = 1e-6;  // gap between the spheres of a pair out of reach

// Pairs (2i, 2i + 1) along x, 100 um apart, each pair's second sphere at +x. Pair i is in
// contact where i % 3 == 0, with overlap `overlap_of(i)`; the others are kApart apart.
struct PairRow : PassSpheres {
  static constexpr int kPairs = 2 * contact_pass::PairBlock::kPairs + 7;  // blocks: two and a bit
  static double overlap_of(int i) { return 0.1e-6 + 1e-10 * i; }
  static bool touches(int i) { return i % 3 == 0; }

  neighbor::SpherePairs pairs;

  PairRow() : PassSpheres(2 * kPairs, kRadius) {
    for (int i = 0; i < kPairs; ++i) {
      const double x = 100e-6 * i;
      const double centres = 2 * kRadius + (touches(i) ? -overlap_of(i) : kApart);
      position_m.col(2 * i) = Vector3(x, 0.0, 0.0);
      position_m.col(2 * i + 1) = Vector3(x + centres, 0.0, 0.0);
      pairs.add(2 * i, 2 * i + 1, Vector3::Zero());
    }
  }
  ContactInputs inputs() const { return PassSpheres::inputs(1e-8); }
};

struct PassOutput {
  std::vector<contact::ContactHistory> history;
  ContactResults results;
  Eigen::Matrix3Xd force_n;
  Eigen::Matrix3Xd torque_n_m;
  OverlapScan scan;
};

void run_pass(const PairRow& row, PassOutput& out) {
  const WallCandidates no_walls;
  const std::vector<Wall> walls;
  std::vector<contact::ContactHistory> wall_history;
  ContactResults wall_results;
  out.force_n.setZero(3, row.position_m.cols());
  out.torque_n_m.setZero(3, row.position_m.cols());
  std::vector<OverlapScan> scans(1);
  ChunkBalance one_chunk(1, 0.0);
  evaluate_contacts<Law>(row.inputs(), PairContacts{row.pairs, out.history, nullptr, out.results},
                         WallContacts{no_walls, walls, wall_history, nullptr, wall_results},
                         SphereSums{out.results, out.force_n, out.torque_n_m}, scans,
                         one_chunk.split(static_cast<std::int64_t>(row.pairs.size()), 1),
                         one_chunk);
  out.scan = scans[0];
}

PassOutput fresh(int pairs) {
  PassOutput out;
  out.history.assign(static_cast<std::size_t>(pairs), contact::ContactHistory{});
  out.results.resize(pairs, pairs);
  return out;
}

TEST(ContactPass, PairsInReachGetHertzsForceInEveryBlock) {
  const PairRow row;
  PassOutput out = fresh(PairRow::kPairs);
  run_pass(row, out);
  const contact::PairParameters& p = row.table(0, 0);
  const double effective_radius = 0.5 * kRadius;
  int touching = 0;
  for (int i = 0; i < PairRow::kPairs; ++i) {
    SCOPED_TRACE(i);
    const Vector3 on_b = out.force_n.col(2 * i + 1);
    EXPECT_EQ(out.force_n.col(2 * i), -on_b);
    if (!PairRow::touches(i)) {
      EXPECT_EQ(on_b, Vector3::Zero());
      EXPECT_EQ(out.results.touching[i], 0);
      EXPECT_FALSE(out.history[i].in_contact);
      continue;
    }
    ++touching;
    // At rest: F = (4/3) E* sqrt(R*) xi^(3/2) along the line of centres, and no friction.
    const double xi = PairRow::overlap_of(i);
    const double hertz =
        4.0 / 3.0 * p.youngs_modulus_pa * std::sqrt(effective_radius) * xi * std::sqrt(xi);
    EXPECT_NEAR(on_b.x(), hertz, 1e-9 * hertz);
    EXPECT_EQ(on_b.y(), 0.0);
    EXPECT_EQ(on_b.z(), 0.0);
    EXPECT_EQ(out.results.touching[i], 1);
    EXPECT_NEAR(out.results.overlap_m[i], xi, 1e-9 * xi);
    EXPECT_NEAR(out.results.contact_radius_m[i], std::sqrt(effective_radius * xi), 1e-9 * 1e-6);
    EXPECT_TRUE(out.history[i].in_contact);
  }
  EXPECT_EQ(out.scan.count, touching);
  EXPECT_GT(touching, contact_pass::PairBlock::kPairs / 2);  // more than one block's worth
}

// Pairs sliding past each other along y, some fast enough to slide and the others slow enough to
// stick, in every block: each gets the force and keeps the spring that the law in one piece gives
// it (the pass applies the Coulomb limit to the sliding ones in a sweep of their own).
TEST(ContactPass, EachPairSlidesOrSticksAsTheLawSaysInEveryBlock) {
  PairRow row;
  auto sliding_speed = [](int i) { return (i / 3) % 2 == 0 ? 0.5 + 1e-3 * i : 1e-7 * (1 + i); };
  for (int i = 0; i < PairRow::kPairs; ++i) {
    row.velocity_m_per_s.col(2 * i + 1) = Vector3(0.0, sliding_speed(i), 0.0);
  }
  PassOutput out = fresh(PairRow::kPairs);
  run_pass(row, out);
  const contact::PairParameters& p = row.table(0, 0);
  int slid = 0;
  int stuck = 0;
  for (int i = 0; i < PairRow::kPairs; i += 3) {
    SCOPED_TRACE(i);
    const contact::ContactGeometry geometry{Vector3::UnitX(), PairRow::overlap_of(i),
                                            Vector3(0.0, sliding_speed(i), 0.0), 0.5 * kRadius,
                                            300.0};
    contact::ContactHistory expected_history;
    contact::ContactResult expected{};
    ASSERT_TRUE(Law::evaluate(geometry, p, row.settings, 1e-8, expected_history, expected));
    const double normal = expected.normal_force_n;
    const double tangential = std::abs(expected.force_on_b_n.y());
    if (tangential >= p.friction_coefficient * normal * (1.0 - 1e-12)) {
      ++slid;
    } else {
      ++stuck;
    }
    const Vector3 on_b = out.force_n.col(2 * i + 1);
    EXPECT_NEAR(on_b.x(), expected.force_on_b_n.x(), 1e-9 * normal);
    EXPECT_NEAR(on_b.y(), expected.force_on_b_n.y(), 1e-9 * normal);
    EXPECT_NEAR(out.history[i].spring_n.y(), expected_history.spring_n.y(), 1e-9 * normal);
  }
  // Both kinds fall in every block.
  EXPECT_GT(slid, 3);
  EXPECT_GT(stuck, 3);
}

// Out of reach, a pair whose history says it was in contact (as after a list rebuild) starts
// afresh, and one that touched at the last pass has its results cleared and no load.
TEST(ContactPass, PairsThatLeftReachAreEndedInEveryBlock) {
  const PairRow row;
  PassOutput out = fresh(PairRow::kPairs);
  for (int i = 0; i < PairRow::kPairs; ++i) {
    if (i % 3 == 1) {
      out.history[i].in_contact = true;
      out.history[i].spring_n = Vector3(0.0, 1e-6, 0.0);
      out.history[i].contact_radius_m = 1e-7;
    }
    if (i % 3 == 2) {
      out.results.touching[i] = 1;
      out.results.overlap_m[i] = 1e-8;
      out.results.contact_radius_m[i] = 1e-7;
    }
  }
  run_pass(row, out);
  for (int i = 0; i < PairRow::kPairs; ++i) {
    if (PairRow::touches(i)) continue;
    SCOPED_TRACE(i);
    EXPECT_FALSE(out.history[i].in_contact);
    EXPECT_EQ(out.history[i].spring_n, Vector3::Zero());
    EXPECT_EQ(out.history[i].contact_radius_m, 0.0);
    EXPECT_EQ(out.results.touching[i], 0);
    EXPECT_EQ(out.results.overlap_m[i], 0.0);
    EXPECT_EQ(out.results.contact_radius_m[i], 0.0);
    EXPECT_EQ(out.force_n.col(2 * i + 1), Vector3::Zero());
  }
}

}  // namespace
}  // namespace powderdem
