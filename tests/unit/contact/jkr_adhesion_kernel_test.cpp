#include "contact/jkr_adhesion_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "contact/hertz_normal_kernel.hpp"
#include "powderdem_test/assertions.hpp"

namespace powderdem::contact {
namespace {

using test::relatively_near;
using units::pi;

// Two PA12 spheres of 15 um with the paper's gamma.
constexpr double kModulus = 2.3e6 / (2.0 * 0.84);
constexpr double kRadius = 7.5e-6;
constexpr double kGamma = 1e-5;

// The JKR relations in the paper's notation (work of adhesion 2 gamma), written out independently.
double overlap_of(double a) {
  return a * a / kRadius - std::sqrt(4.0 * pi * a * kGamma / kModulus);
}
// Contact radius at the displacement-controlled instability, where d xi / d a = 0.
double critical_radius() { return std::cbrt(pi * kGamma * kRadius * kRadius / (4.0 * kModulus)); }
double break_separation() { return 3.0 * std::pow(critical_radius(), 2) / kRadius; }

double contact_radius(double overlap) {
  return jkr_contact_radius(overlap, kRadius, jkr_adhesion_scale(kGamma, kModulus));
}
double net_force(double a) {
  return jkr_elastic_force(a, kRadius, kModulus) - jkr_adhesive_force(a, kGamma, kModulus);
}

std::vector<double> overlaps_from_break_to_large() {
  const double xi_t = break_separation();
  std::vector<double> xi = {-xi_t, -0.999999 * xi_t, -0.9 * xi_t, -0.5 * xi_t, -1e-3 * xi_t, 0.0};
  for (double f = 1e-3; f < 2e4; f *= 3.0) xi.push_back(f * xi_t);
  return xi;
}

TEST(JkrContactRadius, SolvesTheJkrRelationOnTheStableBranch) {
  const double a_c = critical_radius();
  for (double xi : overlaps_from_break_to_large()) {
    const double a = contact_radius(xi);
    // Relative to the largest term of the relation.
    EXPECT_LE(std::abs(overlap_of(a) - xi), 1e-12 * (a * a / kRadius)) << "xi = " << xi;
    EXPECT_GE(a, a_c * (1.0 - 1e-7)) << "unstable branch at xi = " << xi;
  }
  // At the break the two branches meet: a = a_c.
  EXPECT_TRUE(relatively_near(contact_radius(-break_separation()), a_c, 1e-6));
}

TEST(JkrContactRadius, ReducesToHertzWithoutAdhesion) {
  for (double xi : {1e-12, 1e-9, 3e-8, 1e-6}) {
    const double a = jkr_contact_radius(xi, kRadius, jkr_adhesion_scale(0.0, kModulus));
    EXPECT_TRUE(relatively_near(a, std::sqrt(kRadius * xi), 1e-14));
    EXPECT_TRUE(relatively_near(jkr_elastic_force(a, kRadius, kModulus),
                                hertz_elastic_constant(kModulus, kRadius) * std::pow(xi, 1.5),
                                1e-13));
    EXPECT_EQ(jkr_adhesive_force(a, 0.0, kModulus), 0.0);
  }
}

TEST(JkrBreakSeparation, IsTheDisplacementControlledInstability) {
  const double xi_t = jkr_break_separation(kRadius, kGamma, kModulus);
  EXPECT_TRUE(relatively_near(xi_t, break_separation(), 1e-14));
  // xi(a) has its minimum -xi_t at a_c: no equilibrium exists beyond it.
  const double a_c = critical_radius();
  EXPECT_TRUE(relatively_near(overlap_of(a_c), -xi_t, 1e-12));
  EXPECT_GT(overlap_of(a_c * (1.0 - 1e-3)), -xi_t);
  EXPECT_GT(overlap_of(a_c * (1.0 + 1e-3)), -xi_t);
  // The paper's form: xi_t = a_0^2 / (2 6^{1/3} R*) with the zero-load radius a_0^3 = 9 pi gamma
  // R*^2 / E*.
  const double a_0 = std::cbrt(9.0 * pi * kGamma * kRadius * kRadius / kModulus);
  EXPECT_TRUE(relatively_near(xi_t, a_0 * a_0 / (2.0 * std::cbrt(6.0) * kRadius), 1e-14));
}

TEST(JkrForce, SnapsInAtTouchWithEightThirdsPiGammaR) {
  EXPECT_TRUE(
      relatively_near(net_force(contact_radius(0.0)), -8.0 / 3.0 * pi * kGamma * kRadius, 1e-12));
}

TEST(JkrForce, VanishesAtTheZeroLoadRadius) {
  const double a_0 = std::cbrt(9.0 * pi * kGamma * kRadius * kRadius / kModulus);
  EXPECT_TRUE(relatively_near(contact_radius(overlap_of(a_0)), a_0, 1e-12));
  EXPECT_NEAR(net_force(a_0), 0.0, 1e-12 * jkr_adhesive_force(a_0, kGamma, kModulus));
}

TEST(JkrForce, PullOffIsThreePiGammaR) {
  // Most tensile at a_p^3 = 9 pi gamma R*^2 / (4 E*), which lies on the stable branch before the
  // break.
  const double a_p = std::cbrt(9.0 * pi * kGamma * kRadius * kRadius / (4.0 * kModulus));
  EXPECT_GT(a_p, critical_radius());
  EXPECT_TRUE(relatively_near(net_force(a_p), -3.0 * pi * kGamma * kRadius, 1e-13));
  double most_tensile = 0.0;
  const double xi_t = break_separation();
  for (int k = 0; k <= 3000; ++k)
    most_tensile = std::min(most_tensile, net_force(contact_radius(-xi_t + k * 1e-3 * xi_t)));
  EXPECT_TRUE(relatively_near(most_tensile, -3.0 * pi * kGamma * kRadius, 1e-5));
}

// JKR as energy: a Hertz contact of radius a, unloaded at fixed a like a flat punch of stiffness
// 2 E* a to the overlap xi, less the adhesion energy w pi a^2 with the work of adhesion w = 2
// gamma. The contact radius must make U stationary at fixed xi, and the force must be dU/dxi.
double jkr_energy(double a, double xi) {
  const double e = kModulus, r = kRadius;
  const double hertz_xi = a * a / r;
  return 8.0 / 15.0 * e * std::pow(a, 5) / (r * r) +
         4.0 * e * a * a * a / (3.0 * r) * (xi - hertz_xi) + e * a * std::pow(xi - hertz_xi, 2) -
         2.0 * kGamma * pi * a * a;
}

TEST(JkrForce, IsTheDerivativeOfTheJkrEnergyWithWorkOfAdhesionTwoGamma) {
  const double xi_t = break_separation();
  for (double xi : {-0.6 * xi_t, 0.0, 0.7 * xi_t, 5.0 * xi_t, 40.0 * xi_t}) {
    const double a = contact_radius(xi);
    const double da = 1e-5 * a;
    const double stationarity = (jkr_energy(a + da, xi) - jkr_energy(a - da, xi)) / (2.0 * da);
    EXPECT_LE(std::abs(stationarity), 1e-6 * 4.0 * pi * kGamma * a) << "xi = " << xi;

    const double h = 1e-4 * xi_t;
    const double force =
        (jkr_energy(contact_radius(xi + h), xi + h) - jkr_energy(contact_radius(xi - h), xi - h)) /
        (2.0 * h);
    EXPECT_NEAR(net_force(a), force, 1e-6 * 3.0 * pi * kGamma * kRadius) << "xi = " << xi;
  }
}

}  // namespace
}  // namespace powderdem::contact
