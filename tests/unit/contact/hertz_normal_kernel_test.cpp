#include "contact/hertz_normal_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "powderdem_test/assertions.hpp"

namespace powderdem::contact {
namespace {

using test::relatively_near;

constexpr double kModulus = 2.3e6 / (2.0 * 0.84);  // E*_0 of two PA12 bodies
constexpr double kRadius = 7.5e-6;                 // R* of two 15 um spheres

TEST(HertzElasticConstant, MatchesThePapersOneMaterialForm) {
  // rho = 2 E sqrt(R*) / (3 (1 - nu^2)) for identical materials.
  EXPECT_TRUE(relatively_near(hertz_elastic_constant(kModulus, kRadius),
                              2.0 * 2.3e6 * std::sqrt(kRadius) / (3.0 * 0.84), 1e-15));
}

TEST(DissipativeHertzForce, IsElasticPlusViscous) {
  const double rho = hertz_elastic_constant(kModulus, kRadius);
  const double xi = 4e-8, rate = 0.02, a_n = 1.85e-7;
  EXPECT_TRUE(
      relatively_near(dissipative_hertz_force(rho, xi, 0.0, a_n), rho * std::pow(xi, 1.5), 1e-15));
  EXPECT_TRUE(relatively_near(dissipative_hertz_force(rho, xi, rate, a_n),
                              rho * std::pow(xi, 1.5) + 1.5 * a_n * rho * std::sqrt(xi) * rate,
                              1e-15));
  EXPECT_TRUE(relatively_near(dissipative_hertz_force(rho, xi, -rate, a_n),
                              rho * std::pow(xi, 1.5) - 1.5 * a_n * rho * std::sqrt(xi) * rate,
                              1e-14));
}

// The viscous term is A_n times the elastic stiffness: (3/2) A_n rho sqrt(xi) = A_n dF_el/dxi.
TEST(DissipativeHertzForce, ViscousCoefficientIsDissipationTimesStiffness) {
  const double rho = hertz_elastic_constant(kModulus, kRadius);
  const double xi = 4e-8, rate = 0.02, a_n = 1.85e-7, h = 1e-4 * xi;
  const double stiffness = (dissipative_hertz_force(rho, xi + h, 0.0, a_n) -
                            dissipative_hertz_force(rho, xi - h, 0.0, a_n)) /
                           (2.0 * h);
  const double viscous =
      dissipative_hertz_force(rho, xi, rate, a_n) - dissipative_hertz_force(rho, xi, 0.0, a_n);
  EXPECT_TRUE(relatively_near(viscous, a_n * stiffness * rate, 1e-7));
  // ... which is 2 E* a with the Hertz contact radius a = sqrt(R* xi), as the JKR law uses.
  EXPECT_TRUE(relatively_near(stiffness, 2.0 * kModulus * std::sqrt(kRadius * xi), 1e-7));
}

TEST(DissipativeHertzForce, ViscousTermNeverPulls) {
  const double rho = hertz_elastic_constant(kModulus, kRadius);
  const double xi = 4e-8, a_n = 1.85e-7;
  const double neutral_rate = -xi / (1.5 * a_n);  // elastic and viscous parts cancel here
  EXPECT_NEAR(dissipative_hertz_force(rho, xi, neutral_rate, a_n), 0.0,
              1e-12 * rho * std::pow(xi, 1.5));
  for (double factor : {1.0001, 2.0, 100.0}) {
    EXPECT_EQ(dissipative_hertz_force(rho, xi, factor * neutral_rate, a_n), 0.0);
  }
  EXPECT_GT(dissipative_hertz_force(rho, xi, 0.999 * neutral_rate, a_n), 0.0);
}

}  // namespace
}  // namespace powderdem::contact
