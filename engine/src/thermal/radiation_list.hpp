#pragma once
// The pairs of spheres (of different bodies) whose centres lie within the radiation cut-off plus
// a skin, as a half list with its incidence rows. Pair k's heat flow into a goes to slot_of_a[k],
// into b to slot_of_b[k]; a sphere's slots are ordered by its partner's index, not by the list's
// order, so the sum of a sphere's flows does not depend on when the list was built (a pair beyond
// the cut-off contributes an exact zero): restarts and rebuilds leave the bits alone.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "neighbor/cell_list.hpp"
#include "neighbor/sphere_pairs.hpp"

namespace powderdem::thermal {

struct RadiationList {
  neighbor::SpherePairs pairs;
  std::vector<std::int32_t> row_first;  // sphere s owns slots row_first[s] .. row_first[s + 1]
  std::vector<std::int32_t> slot_of_a;
  std::vector<std::int32_t> slot_of_b;
  Eigen::Matrix3Xd reference_position_m;  // the sphere positions it was built from
  std::int64_t updates_since_build = 0;

  // Lists the pairs of `query` whose centres are closer than reach_m; query.margin_m must let the
  // cell list reach that far for every pair.
  void build(const neighbor::PairQuery& query, double reach_m, neighbor::CellList& cells);
  // The rows from `pairs` (after a build, or pairs restored from a checkpoint).
  void index(std::int64_t sphere_count);
  std::size_t slot_count() const { return 2 * pairs.size(); }
};

}  // namespace powderdem::thermal
