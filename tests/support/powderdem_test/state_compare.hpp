#pragma once
// Byte-for-byte comparison of particle state, for restart and re-ordering tests.

#include <gtest/gtest.h>

#include <cstring>

#include "powderdem/state.hpp"

namespace powderdem::test {

template <class Dense>
bool bitwise_equal(const Dense& x, const Dense& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), sizeof(*x.data()) * x.size()) == 0;
}

// Every array of the bodies, byte for byte.
inline ::testing::AssertionResult identical_bodies(const BodyArrays& x, const BodyArrays& y) {
  const bool same =
      x.id == y.id && x.population == y.population && x.first_sphere == y.first_sphere &&
      x.sphere_count == y.sphere_count && bitwise_equal(x.position_m, y.position_m) &&
      bitwise_equal(x.velocity_m_per_s, y.velocity_m_per_s) &&
      bitwise_equal(x.angular_velocity_rad_per_s, y.angular_velocity_rad_per_s) &&
      bitwise_equal(x.force_n, y.force_n) && bitwise_equal(x.torque_n_m, y.torque_n_m) &&
      bitwise_equal(x.mass_kg, y.mass_kg) &&
      bitwise_equal(x.moment_of_inertia_kg_m2, y.moment_of_inertia_kg_m2) &&
      bitwise_equal(x.temperature_k, y.temperature_k);
  if (same) return ::testing::AssertionSuccess();
  if (x.position_m.size() != y.position_m.size())
    return ::testing::AssertionFailure() << "different body counts";
  return ::testing::AssertionFailure()
         << "largest position difference " << (x.position_m - y.position_m).cwiseAbs().maxCoeff()
         << " m";
}

}  // namespace powderdem::test
