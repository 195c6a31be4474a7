#pragma once
// The pairs of spheres (of different bodies) whose centres lie within the radiation cut-off plus
// a skin, as a half list: each pair once, with a < b, sorted by (a, b, shift). A pair's heat flow
// is computed from its lower index's side, and a sphere sums its flows in ascending order of
// its partners: neither depends on how or when the list was built (a pair beyond the cut-off
// contributes an exact zero), so restarts and rebuilds leave the bits alone.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/periodic_box.hpp"
#include "neighbor/cell_list.hpp"
#include "neighbor/sphere_pairs.hpp"
#include "thermal/heat_kernels.hpp"

namespace powderdem::thermal {

struct RadiationList {
  neighbor::SpherePairs pairs;
  // Sphere s's pairs are its_pairs[first_of_sphere[s] .. first_of_sphere[s + 1]], by ascending
  // partner: those where it is the higher index, then those where it is the lower; each entry
  // is 2 x (the pair's index) + 1 where s is the higher index. Only a list whose flows are
  // summed (the active pairs) is indexed.
  std::vector<std::int32_t> first_of_sphere;
  std::vector<std::uint32_t> its_pairs;
  Eigen::Matrix3Xd reference_position_m;  // the sphere positions it was built from
  std::int64_t updates_since_build = 0;

  // Lists the pairs of spheres of different owners whose centres are closer than reach_m, in
  // the list's order.
  void build(const Eigen::Matrix3Xd& position_m, const std::vector<std::int32_t>& owner,
             const PeriodicBox& box, double reach_m, int threads, neighbor::CellList& cells);
  // The same list after the spheres were renumbered or removed: old_sphere[j] is the former
  // index of sphere j, and pairs with a sphere that is gone are dropped. The list stays valid
  // for its reference positions, so it is not rebuilt when the bodies are re-sorted.
  void renumber(const std::vector<std::int32_t>& old_sphere);
  // After spheres were wrapped into the box along its periodic axes: each wrapped sphere's
  // reference moves with it and its pairs' shifts take up the jump, so the list stays valid
  // instead of seeming to need a search. Returns whether any sphere had wrapped.
  bool follow_wraps(const Eigen::Matrix3Xd& position_m, const PeriodicBox& box);
  // Puts `pairs` (after a search, or pairs restored from a checkpoint) in the list's order.
  void order();
  // The pairs of `from` whose centres are now closer than reach_m, in its order, indexed, with
  // position_m as the reference; source_pair[k] is pair k's index in `from`.
  void select(const RadiationList& from, const Eigen::Matrix3Xd& position_m, double reach_m,
              std::vector<std::int32_t>& source_pair);
  // Each sphere's runs, from pairs in the list's order.
  void index(std::int64_t sphere_count);
  std::size_t size() const { return pairs.size(); }

  // Scratch of order(), kept so that each rebuild sorts into memory it has used before.
  neighbor::SpherePairs scratch_pairs;
  std::vector<std::int32_t> scratch_order;

  // Sphere s's share of `heat_into_lower_w` (per pair, the heat into its lower index, W): added
  // to `sum` partner by partner, in ascending order, in one loop whose exit is the only branch.
  double add_sphere_heat(std::int32_t s, const double* heat_into_lower_w, double sum) const {
    for (std::int32_t j = first_of_sphere[s]; j < first_of_sphere[s + 1]; ++j) {
      const std::uint32_t entry = its_pairs[j];
      sum += negated_where(entry & 1u, heat_into_lower_w[entry >> 1]);  // s - q == s + (-q)
    }
    return sum;
  }
};

// What the radiation pass reads besides the list.
struct RadiationInputs {
  const Eigen::Matrix3Xd& sphere_position_m;
  const Eigen::VectorXd& sphere_fourth_power_k4;     // T_i^4 of the sphere's body
  const Eigen::VectorXd& pair_coefficient_w_per_k4;  // sigma eps_uv (A_u + A_v)/2, per pair
  const ShieldingTable& shielding;
  double reference_diameter_m;  // D50
  double cutoff_m;              // pairs at or beyond it exchange nothing
};

// sigma eps A_uv (T_j^4 - T_i^4), A_uv = (A_u + A_v)/2 G(|r_u - r_v|)      (paper, Q^rad_ij)
// for pairs [begin, end): the heat into each pair's lower index, W, written at the pair's index
// (the higher index receives its negative).
void radiation_pair_heat(const RadiationList& list, const RadiationInputs& in, std::int64_t begin,
                         std::int64_t end, double* heat_into_lower_w);

// Whether the processor runs AVX2, which the radiation pass uses for four pairs at a time.
bool avx2_available();

}  // namespace powderdem::thermal
