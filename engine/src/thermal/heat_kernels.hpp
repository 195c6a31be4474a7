#pragma once
// The heat model's terms, one kernel each (docs/physics.md, "Heat transfer"). Every flow is the
// heat *into* the body (or sphere) it is computed for, in W, so heat runs from hot to cold: the
// paper's radiation terms, written as (T_i^4 - T_j^4), are the heat leaving i.

#include <algorithm>
#include <array>
#include <cmath>

#include "powderdem/units.hpp"

namespace powderdem::thermal {

inline constexpr double kStefanBoltzmann_w_per_m2_k4 = 5.670374419e-8;

// k = k_ph (E/E_ph)^(2/3): the softened modulus enlarges the contact area as E^(-2/3), the
// conductivity is scaled down to match                                  (paper, corrected k)
inline double corrected_conductivity(double physical_conductivity_w_per_m_k,
                                     double youngs_modulus_pa, double physical_youngs_modulus_pa) {
  return physical_conductivity_w_per_m_k *
         std::cbrt((youngs_modulus_pa / physical_youngs_modulus_pa) *
                   (youngs_modulus_pa / physical_youngs_modulus_pa));
}

// Two materials in series across one contact: the harmonic mean (k for one material; 0 if either
// insulates).
inline double contact_conductivity(double k_a, double k_b) {
  return k_a > 0.0 && k_b > 0.0 ? 2.0 * k_a * k_b / (k_a + k_b) : 0.0;
}

// G_uv = k s_uv / Delta_ij, s_uv = pi a^2                                (paper, Q^cond_ij)
inline double conduction_conductance_w_per_k(double conductivity_w_per_m_k,
                                             double contact_radius_m, double distance_m) {
  return conductivity_w_per_m_k * units::pi * contact_radius_m * contact_radius_m / distance_m;
}

// Where the shielding argument x = 16 (d - D50)/D50 leaves [-6, 6], erf(x) is +-1 in double
// precision: G is exactly 1 below and exactly 0 above. Pairs farther apart than this many D50
// exchange nothing, whatever the cut-off.
inline constexpr double kShieldingReachDiameters = 1.0 + 6.0 / 16.0;

// G(d) = 1/2 [1 - erf((d - D50)/(D50/16))]                               (paper, shielding)
// tabulated over x in [-6, 6] with cubic Hermite interpolation on G and its
// derivative -exp(-x^2)/sqrt(pi): within 1e-10 of the formula, at a fraction of erf's cost, for
// the many radiation pairs of every thermal update.
class ShieldingTable {
 public:
  ShieldingTable() {
    for (int k = 0; k <= kIntervals; ++k) {
      const double x = -kRange + k * kStep;
      value_[k] = 0.5 * (1.0 - std::erf(x));
      slope_[k] = -kStep * std::exp(-x * x) / std::sqrt(units::pi);  // dG/dk
    }
  }
  double operator()(double distance_m, double reference_diameter_m) const {
    const double x = 16.0 * (distance_m - reference_diameter_m) / reference_diameter_m;
    if (!(x > -kRange)) return 1.0;
    if (!(x < kRange)) return 0.0;
    const double position = (x + kRange) * (1.0 / kStep);
    const int k = std::min(static_cast<int>(position), kIntervals - 1);
    const double t = position - k;
    const double t2 = t * t;
    const double t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * value_[k] + (t3 - 2 * t2 + t) * slope_[k] +
           (-2 * t3 + 3 * t2) * value_[k + 1] + (t3 - t2) * slope_[k + 1];
  }

 private:
  static constexpr int kIntervals = 2048;
  static constexpr double kRange = 6.0;
  static constexpr double kStep = 2.0 * kRange / kIntervals;
  std::array<double, kIntervals + 1> value_{};
  std::array<double, kIntervals + 1> slope_{};
};

// sigma eps A (T_from^4 - T_to^4): the heat radiated from `from` to `to`   (paper, Q^rad)
inline double radiated_w(double emissivity, double area_m2, double from_k, double to_k) {
  const double from2 = from_k * from_k;
  const double to2 = to_k * to_k;
  return kStefanBoltzmann_w_per_m2_k4 * emissivity * area_m2 * (from2 * from2 - to2 * to2);
}

// Q = h_conv A_i (T_ambient - T_i)                                       (convection)
inline double convected_w(double coefficient_w_per_m2_k, double area_m2, double ambient_k,
                          double temperature_k) {
  return coefficient_w_per_m2_k * area_m2 * (ambient_k - temperature_k);
}

// The molten fraction f(T) = 1/2 [1 + tanh((T - T_m)/dT)], the same transition as the modulus's
// softening; the latent heat L_f f(T) is released or absorbed with it.
inline double molten_fraction(double temperature_k, double melting_k, double width_k) {
  return 0.5 * (1.0 + std::tanh((temperature_k - melting_k) / width_k));
}

// c_app = c_p + L_f df/dT = c_p + L_f / (2 dT cosh^2((T - T_m)/dT))      (apparent capacity)
inline double apparent_heat_capacity_j_per_kg_k(double heat_capacity_j_per_kg_k,
                                                double latent_heat_j_per_kg, double temperature_k,
                                                double melting_k, double width_k) {
  const double c = std::cosh((temperature_k - melting_k) / width_k);
  return heat_capacity_j_per_kg_k + latent_heat_j_per_kg / (2.0 * width_k * c * c);
}

}  // namespace powderdem::thermal
