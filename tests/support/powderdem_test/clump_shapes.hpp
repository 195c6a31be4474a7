#pragma once
// Small clump shapes for tests, each with something to exercise: three distinct principal
// moments, an elongated rod, a compact tetrahedron.

#include <cmath>
#include <vector>

#include "powderdem/shape.hpp"

namespace powderdem::test {

// Three unequal spheres in an L: three distinct principal moments.
inline ClumpShape asymmetric_shape() {
  return make_clump_shape("l-shape", {Vector3(0, 0, 0), Vector3(18e-6, 0, 0), Vector3(0, 11e-6, 0)},
                          {10e-6, 8e-6, 6e-6}, 96, 4000);
}

// An elongated clump (aspect ratio about 2): four equal spheres in a row.
inline ClumpShape rod_shape() {
  std::vector<Vector3> centres;
  for (int k = 0; k < 4; ++k) centres.emplace_back(k * 7e-6, 0, 0);
  return make_clump_shape("rod", centres, std::vector<double>(4, 7e-6), 96, 4000);
}

// Four spheres on a tetrahedron: compact (bounding radius about 0.6 of the equivalent
// diameter), so that a lattice of them starts nearly touching.
inline ClumpShape tetrahedron_shape() {
  const double a = 5e-6 / std::sqrt(3.0);
  return make_clump_shape(
      "tetrahedron", {Vector3(a, a, a), Vector3(a, -a, -a), Vector3(-a, a, -a), Vector3(-a, -a, a)},
      std::vector<double>(4, 8e-6), 96, 4000);
}

}  // namespace powderdem::test
