#pragma once
// Effective elastic moduli of a material pair and their softening with temperature.

#include <algorithm>
#include <cmath>

namespace powderdem::contact {

// E*_0 = ((1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j)^-1            (paper, effective modulus)
inline double effective_youngs_modulus(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / ((1.0 - nu_i * nu_i) / e_i + (1.0 - nu_j * nu_j) / e_j);
}

// G*_0 = ((2 - nu_i)/G_i + (2 - nu_j)/G_j)^-1, G = E/(2(1+nu)); equals kappa E*_0/4 for one
// material.
inline double effective_shear_modulus(double e_i, double nu_i, double e_j, double nu_j) {
  const double g_i = e_i / (2.0 * (1.0 + nu_i));
  const double g_j = e_j / (2.0 * (1.0 + nu_j));
  return 1.0 / ((2.0 - nu_i) / g_i + (2.0 - nu_j) / g_j);
}

// kappa = 2(1 - nu)/(2 - nu)                                  (paper, stiffness ratio)
inline double stiffness_ratio(double nu) { return 2.0 * (1.0 - nu) / (2.0 - nu); }

// E*_T = E*_0/2 [1 + tanh((T_m - T)/dT)], floored at floor_fraction x E*_0   (paper, Eq.
// functionModulus)
inline double softening_factor(double mean_temperature_k, double melting_temperature_k,
                               double transition_width_k, double floor_fraction) {
  const double factor =
      0.5 * (1.0 + std::tanh((melting_temperature_k - mean_temperature_k) / transition_width_k));
  return std::max(factor, floor_fraction);
}

// R* = R_1 R_2/(R_1 + R_2); a wall is the limit R_2 -> infinity.
inline double effective_radius(double r_1, double r_2) { return r_1 * r_2 / (r_1 + r_2); }

}  // namespace powderdem::contact
