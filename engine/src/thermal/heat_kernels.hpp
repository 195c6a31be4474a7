#pragma once
// The heat model's terms, one kernel each (docs/physics.md, "Heat transfer"). Every flow is the
// heat *into* the body (or sphere) it is computed for, in W, so heat runs from hot to cold: the
// paper's radiation terms, written as (T_i^4 - T_j^4), are the heat leaving i.

#include <algorithm>
#include <array>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
// Code for processors with AVX2, compiled whatever the build's target and run only where the
// processor has it (thermal::avx2_available). Not FMA: a fused multiply-add rounds once where
// the scalar code rounds twice, and the lanes must give the scalar code's bits.
#define POWDERDEM_AVX2 __attribute__((target("avx2")))
#endif

#include "core/branchless.hpp"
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
// tabulated with cubic Hermite interpolation on G and its derivative, within 1e-10 of the
// formula at a fraction of erf's cost: over x = 16 (d - D50)/D50 in [-6, 6] for a height above
// the substrate, and over u = (d/D50)^2 in [0.625^2, 1.375^2] for a pair of spheres, whose
// squared distance needs neither a square root nor a division on the way into the table (the
// radiation pass's longest chain of dependent instructions).
class ShieldingTable {
 public:
  ShieldingTable() {
    // dG/dx = -exp(-x^2)/sqrt(pi), and dx/du = 8/sqrt(u)
    for (int k = 0; k <= kIntervals; ++k) {
      const double x = -kRange + k * kStep;
      of_distance_[k] = {0.5 * (1.0 - std::erf(x)),
                         -kStep * std::exp(-x * x) / std::sqrt(units::pi)};
      const double u = kFirstSquare + k * kSquareStep;
      const double xu = 16.0 * (std::sqrt(u) - 1.0);
      of_square_[k] = {0.5 * (1.0 - std::erf(xu)), -kSquareStep * std::exp(-xu * xu) /
                                                       std::sqrt(units::pi) * 8.0 / std::sqrt(u)};
    }
  }
  double operator()(double distance_m, double reference_diameter_m) const {
    const double x = 16.0 * (distance_m - reference_diameter_m) / reference_diameter_m;
    return interpolate(of_distance_, (x + kRange) * (1.0 / kStep));
  }
  // G at the squared distance d^2, given 1/D50^2.
  double of_squared_distance(double distance_sq_m2, double inverse_reference_diameter_sq) const {
    return interpolate(of_square_, (distance_sq_m2 * inverse_reference_diameter_sq - kFirstSquare) *
                                       (1.0 / kSquareStep));
  }

#if defined(__SSE2__)
  // Two squared distances at once: lane by lane the operations of of_squared_distance, in its
  // order, so the same bits.
  __m128d of_squared_distances(__m128d distance_sq_m2,
                               __m128d inverse_reference_diameter_sq) const {
    const __m128d unclamped =
        _mm_mul_pd(_mm_sub_pd(_mm_mul_pd(distance_sq_m2, inverse_reference_diameter_sq),
                              _mm_set1_pd(kFirstSquare)),
                   _mm_set1_pd(1.0 / kSquareStep));
    const __m128d position = _mm_min_pd(_mm_max_pd(unclamped, _mm_setzero_pd()),
                                        _mm_set1_pd(static_cast<double>(kIntervals)));
    __m128i k = _mm_cvttpd_epi32(position);
    k = _mm_add_epi32(k, _mm_cmpeq_epi32(k, _mm_set1_epi32(kIntervals)));  // the last interval
    const __m128d t = _mm_sub_pd(position, _mm_cvtepi32_pd(k));
    const Node& from0 = of_square_[_mm_cvtsi128_si32(k)];
    const Node& from1 = of_square_[_mm_cvtsi128_si32(_mm_srli_si128(k, 4))];
    const Node& to0 = (&from0)[1];
    const Node& to1 = (&from1)[1];
    const __m128d t2 = _mm_mul_pd(t, t);
    const __m128d t3 = _mm_mul_pd(t2, t);
    const __m128d two = _mm_set1_pd(2.0);
    const __m128d three = _mm_set1_pd(3.0);
    const __m128d h00 =
        _mm_add_pd(_mm_sub_pd(_mm_mul_pd(two, t3), _mm_mul_pd(three, t2)), _mm_set1_pd(1.0));
    const __m128d h10 = _mm_add_pd(_mm_sub_pd(t3, _mm_mul_pd(two, t2)), t);
    const __m128d h01 = _mm_add_pd(_mm_mul_pd(_mm_set1_pd(-2.0), t3), _mm_mul_pd(three, t2));
    const __m128d h11 = _mm_sub_pd(t3, t2);
    __m128d g = _mm_add_pd(_mm_mul_pd(h00, _mm_set_pd(from1.value, from0.value)),
                           _mm_mul_pd(h10, _mm_set_pd(from1.slope, from0.slope)));
    g = _mm_add_pd(g, _mm_mul_pd(h01, _mm_set_pd(to1.value, to0.value)));
    return _mm_add_pd(g, _mm_mul_pd(h11, _mm_set_pd(to1.slope, to0.slope)));
  }
#endif
#if defined(POWDERDEM_AVX2)
  // Four squared distances at once, lane by lane the operations of of_squared_distance.
  POWDERDEM_AVX2 __m256d of_squared_distances(__m256d distance_sq_m2,
                                              __m256d inverse_reference_diameter_sq) const {
    const __m256d unclamped =
        _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(distance_sq_m2, inverse_reference_diameter_sq),
                                    _mm256_set1_pd(kFirstSquare)),
                      _mm256_set1_pd(1.0 / kSquareStep));
    const __m256d position = _mm256_min_pd(_mm256_max_pd(unclamped, _mm256_setzero_pd()),
                                           _mm256_set1_pd(static_cast<double>(kIntervals)));
    __m128i k = _mm256_cvttpd_epi32(position);
    k = _mm_add_epi32(k, _mm_cmpeq_epi32(k, _mm_set1_epi32(kIntervals)));  // the last interval
    const __m256d t = _mm256_sub_pd(position, _mm256_cvtepi32_pd(k));
    // Each lane's two nodes, {value, slope} at k and k + 1, are 32 contiguous bytes.
    const __m256d n0 = _mm256_loadu_pd(&of_square_[_mm_cvtsi128_si32(k)].value);
    const __m256d n1 = _mm256_loadu_pd(&of_square_[_mm_extract_epi32(k, 1)].value);
    const __m256d n2 = _mm256_loadu_pd(&of_square_[_mm_extract_epi32(k, 2)].value);
    const __m256d n3 = _mm256_loadu_pd(&of_square_[_mm_extract_epi32(k, 3)].value);
    const __m256d values01 = _mm256_unpacklo_pd(n0, n1);
    const __m256d slopes01 = _mm256_unpackhi_pd(n0, n1);
    const __m256d values23 = _mm256_unpacklo_pd(n2, n3);
    const __m256d slopes23 = _mm256_unpackhi_pd(n2, n3);
    const __m256d from_value = _mm256_permute2f128_pd(values01, values23, 0x20);
    const __m256d to_value = _mm256_permute2f128_pd(values01, values23, 0x31);
    const __m256d from_slope = _mm256_permute2f128_pd(slopes01, slopes23, 0x20);
    const __m256d to_slope = _mm256_permute2f128_pd(slopes01, slopes23, 0x31);
    const __m256d t2 = _mm256_mul_pd(t, t);
    const __m256d t3 = _mm256_mul_pd(t2, t);
    const __m256d two = _mm256_set1_pd(2.0);
    const __m256d three = _mm256_set1_pd(3.0);
    const __m256d h00 = _mm256_add_pd(
        _mm256_sub_pd(_mm256_mul_pd(two, t3), _mm256_mul_pd(three, t2)), _mm256_set1_pd(1.0));
    const __m256d h10 = _mm256_add_pd(_mm256_sub_pd(t3, _mm256_mul_pd(two, t2)), t);
    const __m256d h01 =
        _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0), t3), _mm256_mul_pd(three, t2));
    const __m256d h11 = _mm256_sub_pd(t3, t2);
    __m256d g = _mm256_add_pd(_mm256_mul_pd(h00, from_value), _mm256_mul_pd(h10, from_slope));
    g = _mm256_add_pd(g, _mm256_mul_pd(h01, to_value));
    return _mm256_add_pd(g, _mm256_mul_pd(h11, to_slope));
  }
#endif

 private:
  static constexpr int kIntervals = 2048;
  static constexpr double kRange = 6.0;
  static constexpr double kStep = 2.0 * kRange / kIntervals;
  static constexpr double kFirstSquare = 0.625 * 0.625;  // x = -6
  static constexpr double kSquareStep = (1.375 * 1.375 - kFirstSquare) / kIntervals;
  struct Node {
    double value;
    double slope;  // dG/dk, per interval
  };
  using Nodes = std::array<Node, kIntervals + 1>;

  // Branch-free: outside the table the position is clamped to its ends, whose entries are
  // exactly 1 and 0.
  static double interpolate(const Nodes& nodes, double unclamped_position) {
    const double position =
        clamp_branchless(unclamped_position, 0.0, static_cast<double>(kIntervals));
    const int k = std::min(static_cast<int>(position), kIntervals - 1);
    const double t = position - k;
    const double t2 = t * t;
    const double t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * nodes[k].value + (t3 - 2 * t2 + t) * nodes[k].slope +
           (-2 * t3 + 3 * t2) * nodes[k + 1].value + (t3 - t2) * nodes[k + 1].slope;
  }

  Nodes of_distance_{};
  Nodes of_square_{};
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
