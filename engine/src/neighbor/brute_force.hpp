#pragma once
// The O(N^2) oracle the cell list is tested against.

#include "neighbor/sphere_pairs.hpp"

namespace powderdem::neighbor {

inline void find_pairs_brute_force(const PairQuery& q, SpherePairs& out) {
  out.clear();
  const auto n = static_cast<std::int32_t>(q.radius_m.size());
  for (std::int32_t i = 0; i < n; ++i) {
    for (std::int32_t j = i + 1; j < n; ++j) {
      if (q.owner[static_cast<std::size_t>(i)] == q.owner[static_cast<std::size_t>(j)]) continue;
      const Vector3 separation = q.position_m.col(j) - q.position_m.col(i);
      const Vector3 shift = q.box.image_shift(separation);
      const double reach = q.radius_m[i] + q.radius_m[j] + q.margin_m;
      if ((separation + shift).squaredNorm() < reach * reach) out.add(i, j, shift);
    }
  }
}

}  // namespace powderdem::neighbor
