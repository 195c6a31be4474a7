#pragma once
#include <algorithm>
#include <cmath>

namespace powderdem::contact {

// rho = (4/3) E*_T sqrt(R*)                                   (paper, elastic constant)
inline double hertz_elastic_constant(double effective_modulus_pa, double effective_radius_m) {
  return (4.0 / 3.0) * effective_modulus_pa * std::sqrt(effective_radius_m);
}

// |F_n^el| = max(0, rho xi^{3/2} + (3/2) A_n rho sqrt(xi) dxi/dt)   (paper, Eq. Hertz_normal)
// Returned as a repulsive magnitude; the clamp keeps the viscous part from pulling.
inline double dissipative_hertz_force(double rho, double overlap_m, double overlap_rate_m_per_s,
                                      double dissipation_s) {
  const double root = std::sqrt(overlap_m);
  return std::max(0.0, rho * root * (overlap_m + 1.5 * dissipation_s * overlap_rate_m_per_s));
}

}  // namespace powderdem::contact
