#include "powderdem/collision.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "powderdem_test/assertions.hpp"
#include "powderdem_test/pa12.hpp"

namespace powderdem {
namespace {

using test::relatively_near;

constexpr double kSpeed = 0.05;  // the paper's reference impact speed

// Schwager & Poeschel's small-dissipation series, e = 1 - C1 b + C2 b^2 (+ O(b^3)).
constexpr double kC1 = 1.15344;
constexpr double kC2 = 0.79826;

// The A_n whose scaled dissipation is beta for two PA12 spheres at kSpeed.
double dissipation_for_beta(double beta) {
  return beta / scaled_dissipation(1.0, test::sphere_pair(1.0), kSpeed);
}

TEST(ScaledDissipation, IsDissipationTimesTheHertzRate) {
  const CollisionPartners p = test::sphere_pair(1.0);
  const double rho = 4.0 / 3.0 * p.effective_modulus_pa * std::sqrt(p.effective_radius_m);
  EXPECT_TRUE(relatively_near(
      scaled_dissipation(1.85e-7, p, kSpeed),
      1.85e-7 * std::pow(rho / p.effective_mass_kg, 0.4) * std::pow(kSpeed, 0.2), 1e-14));
}

// The series holds for the force rho (xi^{3/2} + b sqrt(xi) xi') with b = (3/2) beta: our A_n is
// the coefficient of (3/2) rho sqrt(xi) xi', so its b carries the 3/2.
TEST(RestitutionCoefficient, FollowsTheSchwagerPoeschelSeriesWithBThreeHalvesBeta) {
  const CollisionPartners p = test::sphere_pair(1.0);
  for (double beta : {1e-4, 1e-3, 3e-3, 1e-2}) {
    const double b = 1.5 * beta;
    const double e = restitution_coefficient(dissipation_for_beta(beta), p, kSpeed);
    EXPECT_NEAR(e, 1.0 - kC1 * b + kC2 * b * b, 1e-5) << "beta = " << beta;
    // Without the 3/2 the series misses by (C1/2) beta.
    if (beta >= 1e-3) {
      EXPECT_GT(std::abs(e - (1.0 - kC1 * beta + kC2 * beta * beta)), 50.0 * 1e-5);
    }
  }
  // The small-beta slope: d e / d beta = -(3/2) C1 = -1.73016.
  const double beta = 1e-5;
  EXPECT_TRUE(
      relatively_near((1.0 - restitution_coefficient(dissipation_for_beta(beta), p, kSpeed)) / beta,
                      1.5 * kC1, 1e-3));
}

TEST(RestitutionCoefficient, IsOneWithoutDissipation) {
  EXPECT_NEAR(restitution_coefficient(0.0, test::sphere_pair(1.0), kSpeed), 1.0, 1e-9);
}

// The ODE depends on A_n, v, m*, R* and E* only through beta: e falls with impact speed as v^{1/5}.
TEST(RestitutionCoefficient, DependsOnSpeedOnlyThroughBeta) {
  const CollisionPartners p = test::sphere_pair(1.0);
  const CollisionPartners wall = test::sphere_wall(0.5);
  const double e = restitution_coefficient(1.85e-7, p, kSpeed);
  const double beta = scaled_dissipation(1.85e-7, p, kSpeed);
  EXPECT_NEAR(restitution_coefficient(1.85e-7 * std::pow(10.0, -0.2), p, 10.0 * kSpeed), e, 1e-12);
  EXPECT_NEAR(restitution_coefficient(beta / scaled_dissipation(1.0, wall, 0.5), wall, 0.5), e,
              1e-12);
  EXPECT_LT(restitution_coefficient(1.85e-7, p, 10.0 * kSpeed), e);
}

TEST(DissipationForRestitution, InvertsRestitutionCoefficient) {
  const CollisionPartners p = test::sphere_pair(1.0);
  // A strongly damped target, and e = 0.7 for two 30 um PA12 spheres at 50 mm/s, whose A_n is
  // a regression value (quoted in docs/physics.md); the round trips are the real check.
  EXPECT_NEAR(restitution_coefficient(dissipation_for_restitution(0.3, p, kSpeed), p, kSpeed), 0.3,
              1e-8);
  const double a_n = dissipation_for_restitution(0.7, p, kSpeed);
  EXPECT_TRUE(relatively_near(a_n, 4.613e-7, 1e-3));
  EXPECT_NEAR(restitution_coefficient(a_n, p, kSpeed), 0.7, 1e-8);
  EXPECT_THROW(dissipation_for_restitution(1.0, p, kSpeed), std::invalid_argument);
  EXPECT_THROW(dissipation_for_restitution(0.0, p, kSpeed), std::invalid_argument);
}

// The solve is bounded: bisection in the bracket beta in [0, kMaxScaledDissipation], where the
// ODE is resolved; the smallest target it reaches round-trips, smaller ones are refused at once.
TEST(DissipationForRestitution, ReachesDownToTheSmallestResolvedRestitution) {
  const CollisionPartners p = test::sphere_pair(1.0);
  EXPECT_TRUE(relatively_near(minimum_restitution(), 3.085e-4, 1e-3)) << minimum_restitution();
  const double a_n = dissipation_for_restitution(minimum_restitution(), p, kSpeed);
  EXPECT_TRUE(relatively_near(scaled_dissipation(a_n, p, kSpeed), kMaxScaledDissipation, 1e-8));
  const double e = 2.0 * minimum_restitution();
  EXPECT_TRUE(relatively_near(
      restitution_coefficient(dissipation_for_restitution(e, p, kSpeed), p, kSpeed), e, 1e-6));
  EXPECT_THROW(dissipation_for_restitution(0.5 * minimum_restitution(), p, kSpeed),
               std::invalid_argument);
  EXPECT_THROW(dissipation_for_restitution(1e-300, p, kSpeed), std::invalid_argument);
}

TEST(RestitutionCoefficient, RefusesDissipationBeyondTheResolvedRange) {
  EXPECT_THROW(restitution_coefficient(dissipation_for_beta(2.0 * kMaxScaledDissipation),
                                       test::sphere_pair(1.0), kSpeed),
               std::invalid_argument);
  EXPECT_THROW(restitution_coefficient(1e300, test::sphere_pair(1.0), kSpeed),
               std::invalid_argument);
}

TEST(HertzContactTime, MatchesTheAnalyticDuration) {
  for (const CollisionPartners& p :
       {test::sphere_pair(1.0), test::sphere_wall(1.0), test::sphere_pair(0.01)}) {
    for (double v : {0.005, 0.05, 0.5}) {
      const double t =
          2.868 *
          std::pow(p.effective_mass_kg * p.effective_mass_kg /
                       (p.effective_radius_m * p.effective_modulus_pa * p.effective_modulus_pa * v),
                   0.2);
      EXPECT_TRUE(relatively_near(hertz_contact_time_s(p, v), t, 2e-4)) << "v = " << v;
    }
  }
}

}  // namespace
}  // namespace powderdem
