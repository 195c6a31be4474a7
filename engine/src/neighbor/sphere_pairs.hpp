#pragma once
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/periodic_box.hpp"

namespace powderdem::neighbor {

// A half list of sphere pairs: b's periodic image nearest a is at position[b] + shift.
struct SpherePairs {
  std::vector<std::int32_t> a;
  std::vector<std::int32_t> b;
  std::vector<Vector3> shift_m;

  std::size_t size() const { return a.size(); }
  void clear() {
    a.clear();
    b.clear();
    shift_m.clear();
  }
  void resize(std::size_t n) {
    a.resize(n);
    b.resize(n);
    shift_m.resize(n);
  }
  void reserve(std::size_t n) {
    a.reserve(n);
    b.reserve(n);
    shift_m.reserve(n);
  }
  void add(std::int32_t first, std::int32_t second, const Vector3& shift) {
    a.push_back(first);
    b.push_back(second);
    shift_m.push_back(shift);
  }
};

// CSR offsets of a pair list's incidence rows: sphere s owns entries first[s] .. first[s + 1],
// one for each pair it belongs to (as a or as b).
inline std::vector<std::int32_t> incidence_offsets(std::int64_t sphere_count,
                                                   const SpherePairs& pairs) {
  const auto n = static_cast<std::size_t>(sphere_count);
  std::vector<std::int32_t> first(n + 1, 0);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ++first[pairs.a[k] + 1];
    ++first[pairs.b[k] + 1];
  }
  for (std::size_t s = 0; s < n; ++s) first[s + 1] += first[s];
  return first;
}

// What the pair searches read: spheres, their owners (pairs within one body are skipped) and the
// margin added to r_a + r_b.
struct PairQuery {
  const Eigen::Matrix3Xd& position_m;
  const Eigen::VectorXd& radius_m;
  const std::vector<std::int32_t>& owner;
  const PeriodicBox& box;
  double margin_m;
  int threads = 1;  // for the cell list's binning and search; the pairs come out the same
};

}  // namespace powderdem::neighbor
