#include "contact/modulus_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "contact/material_pairs.hpp"
#include "powderdem_test/assertions.hpp"

namespace powderdem::contact {
namespace {

using test::relatively_near;

TEST(EffectiveModulus, OneMaterialIsHalfThePlaneStrainModulus) {
  for (double nu : {0.0, 0.25, 0.4, 0.49}) {
    EXPECT_TRUE(relatively_near(effective_youngs_modulus(2.3e6, nu, 2.3e6, nu),
                                2.3e6 / (2.0 * (1.0 - nu * nu)), 1e-15));
  }
}

TEST(EffectiveModulus, TwoMaterialsAddTheirCompliances) {
  const double e1 = 2.3e6, nu1 = 0.4, e2 = 2.1e11, nu2 = 0.3;
  const double expected = 1.0 / ((1.0 - 0.16) / e1 + (1.0 - 0.09) / e2);
  EXPECT_TRUE(relatively_near(effective_youngs_modulus(e1, nu1, e2, nu2), expected, 1e-15));
  EXPECT_DOUBLE_EQ(effective_youngs_modulus(e1, nu1, e2, nu2),
                   effective_youngs_modulus(e2, nu2, e1, nu1));
}

// The paper's G*_T = kappa E*_T / 4, kappa = 2(1 - nu)/(2 - nu), holds for one material.
TEST(EffectiveShearModulus, OneMaterialIsKappaQuarterOfEStar) {
  for (double nu : {0.0, 0.25, 0.4, 0.49}) {
    const double kappa = 2.0 * (1.0 - nu) / (2.0 - nu);
    EXPECT_DOUBLE_EQ(stiffness_ratio(nu), kappa);
    const double e_star = 2.3e6 / (2.0 * (1.0 - nu * nu));
    EXPECT_TRUE(relatively_near(effective_shear_modulus(2.3e6, nu, 2.3e6, nu),
                                0.25 * kappa * e_star, 1e-14));
  }
  EXPECT_DOUBLE_EQ(stiffness_ratio(0.4), 0.75);
}

TEST(EffectiveShearModulus, TwoMaterialsFollowMindlin) {
  const double e1 = 2.3e6, nu1 = 0.4, e2 = 2.1e11, nu2 = 0.3;
  const double g1 = e1 / (2.0 * 1.4), g2 = e2 / (2.0 * 1.3);
  EXPECT_TRUE(relatively_near(effective_shear_modulus(e1, nu1, e2, nu2),
                              1.0 / (1.6 / g1 + 1.7 / g2), 1e-15));
}

TEST(SofteningFactor, FollowsTheTanhLawOfThePaper) {
  const double tm = 451.15, dt = 20.0, floor = 1e-2;
  EXPECT_DOUBLE_EQ(softening_factor(tm, tm, dt, floor), 0.5);
  EXPECT_TRUE(relatively_near(softening_factor(tm - dt, tm, dt, floor),
                              0.5 * (1.0 + std::tanh(1.0)), 1e-15));
  // T_in = 393 K of the paper: E*_T is 0.3% below E*_0.
  EXPECT_TRUE(relatively_near(softening_factor(393.0, tm, dt, floor), 0.99702, 1e-5));
  EXPECT_DOUBLE_EQ(softening_factor(0.0, tm, dt, floor), 1.0);
  // Symmetric about T_m while above the floor: f(T_m + x) + f(T_m - x) = 1.
  for (double x : {3.0, 17.0, 40.0}) {
    EXPECT_NEAR(softening_factor(tm + x, tm, dt, floor) + softening_factor(tm - x, tm, dt, floor),
                1.0, 1e-15);
  }
}

TEST(SofteningFactor, NeverDropsBelowTheFloor) {
  const double tm = 451.15, dt = 20.0;
  // tanh reaches 1 - 2 x 0.01 at T_m + dT artanh(0.98) = T_m + 45.95 K.
  const double onset = tm + dt * std::atanh(0.98);
  EXPECT_GT(softening_factor(onset - 1.0, tm, dt, 1e-2), 1e-2);
  EXPECT_DOUBLE_EQ(softening_factor(onset + 1.0, tm, dt, 1e-2), 1e-2);
  EXPECT_DOUBLE_EQ(softening_factor(2000.0, tm, dt, 1e-2), 1e-2);
  EXPECT_DOUBLE_EQ(softening_factor(2000.0, tm, dt, 0.0), 0.0);
}

TEST(EffectiveRadius, IsTheHarmonicHalf) {
  EXPECT_DOUBLE_EQ(effective_radius(15e-6, 15e-6), 7.5e-6);
  EXPECT_TRUE(relatively_near(effective_radius(10e-6, 30e-6), 7.5e-6, 1e-15));
  // A wall is the limit of a huge partner.
  EXPECT_TRUE(relatively_near(effective_radius(15e-6, 1e3), 15e-6, 1e-7));
}

TEST(MaterialPairTable, CombinesTwoMaterials) {
  Material a;
  Material b;
  b.youngs_modulus_pa = 5e6;
  b.poisson_ratio = 0.3;
  b.friction_coefficient = 0.3;
  b.normal_dissipation_s = 3e-7;
  b.surface_energy_j_per_m2 = 4e-5;
  b.melting_temperature_k = 431.15;
  b.transition_width_k = 10.0;
  const MaterialPairTable table({a, b});
  ASSERT_EQ(table.material_count(), 2);
  const PairParameters& p = table(0, 1);
  EXPECT_TRUE(relatively_near(p.youngs_modulus_pa, 1.0 / (0.84 / 2.3e6 + 0.91 / 5e6), 1e-15));
  const double g_a = 2.3e6 / 2.8, g_b = 5e6 / 2.6;
  EXPECT_TRUE(relatively_near(p.shear_to_youngs_ratio * p.youngs_modulus_pa,
                              1.0 / (1.6 / g_a + 1.7 / g_b), 1e-14));
  EXPECT_DOUBLE_EQ(p.friction_coefficient, 0.4);
  EXPECT_DOUBLE_EQ(p.dissipation_s, 0.5 * (1.85e-7 + 3e-7));
  EXPECT_TRUE(relatively_near(p.surface_energy_j_per_m2, 2e-5, 1e-15));
  EXPECT_DOUBLE_EQ(p.melting_temperature_k, 441.15);
  EXPECT_DOUBLE_EQ(p.transition_width_k, 15.0);
  EXPECT_DOUBLE_EQ(table(1, 0).youngs_modulus_pa, p.youngs_modulus_pa);
  // One material: G*_0 / E*_0 = kappa / 4.
  EXPECT_TRUE(relatively_near(table(0, 0).shear_to_youngs_ratio, 0.75 / 4.0, 1e-14));
}

}  // namespace
}  // namespace powderdem::contact
