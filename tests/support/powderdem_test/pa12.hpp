#pragma once
// PA12 from Table 1 of the paper, and the textbook relations the tests hold the engine to. They
// are written out here instead of being taken from the engine's kernels, so that a wrong kernel
// cannot produce its own expectation.

#include <algorithm>
#include <cmath>

#include "powderdem/collision.hpp"
#include "powderdem/units.hpp"

namespace powderdem::test {

inline constexpr double kRadius = 15e-6;  // D50 / 2
inline constexpr double kYoungs = 2.3e6;  // softened simulation modulus E
inline constexpr double kPoisson = 0.40;
inline constexpr double kDensity = 1000.0;       // kg/m^3
inline constexpr double kDissipation = 1.85e-7;  // A_n [s]
inline constexpr double kFriction = 0.50;
inline constexpr double kSurfaceEnergy = 1e-5;  // gamma [J/m^2]
inline constexpr double kMeltingTemperature = 451.15;
inline constexpr double kTransitionWidth = 20.0;
inline constexpr double kModulusFloor = 1e-2;  // ContactModels::modulus_floor_fraction default

// E*_0 of two bodies of the same material: E / (2 (1 - nu^2)).
inline double pa12_effective_modulus() { return kYoungs / (2.0 * (1.0 - kPoisson * kPoisson)); }

inline double sphere_mass(double radius_m, double density = kDensity) {
  return density * 4.0 / 3.0 * units::pi * radius_m * radius_m * radius_m;
}

// E*_T / E*_0 of the paper, held at the engine's floor.
inline double softening(double temperature_k, double floor = kModulusFloor) {
  const double factor =
      0.5 * (1.0 + std::tanh((kMeltingTemperature - temperature_k) / kTransitionWidth));
  return std::max(factor, floor);
}

// Two equal PA12 spheres of radius r: m* = m/2, R* = r/2.
inline CollisionPartners sphere_pair(double modulus_factor, double radius_m = kRadius) {
  return {0.5 * sphere_mass(radius_m), 0.5 * radius_m, modulus_factor * pa12_effective_modulus()};
}

// A PA12 sphere against a PA12 wall: m* = m, R* = r.
inline CollisionPartners sphere_wall(double modulus_factor, double radius_m = kRadius) {
  return {sphere_mass(radius_m), radius_m, modulus_factor * pa12_effective_modulus()};
}

}  // namespace powderdem::test
