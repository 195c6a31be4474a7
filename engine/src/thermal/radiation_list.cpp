#include "thermal/radiation_list.hpp"

#include <algorithm>
#include <array>

namespace powderdem::thermal {

void RadiationList::build(const neighbor::PairQuery& query, double reach_m,
                          neighbor::CellList& cells) {
  neighbor::SpherePairs found;
  cells.find_pairs(query, found);
  pairs.clear();
  const double reach_sq = reach_m * reach_m;
  for (std::size_t k = 0; k < found.size(); ++k) {
    const Vector3 separation =
        query.position_m.col(found.b[k]) + found.shift_m[k] - query.position_m.col(found.a[k]);
    if (separation.squaredNorm() < reach_sq) pairs.add(found.a[k], found.b[k], found.shift_m[k]);
  }
  reference_position_m = query.position_m;
  updates_since_build = 0;
  index(query.position_m.cols());
}

void RadiationList::index(std::int64_t sphere_count) {
  const auto n = static_cast<std::size_t>(sphere_count);
  row_first = neighbor::incidence_offsets(sphere_count, pairs);
  // Each slot as (partner, shift, pair k, side), sorted within its row by partner and shift.
  struct Entry {
    std::int32_t partner;
    std::array<double, 3> shift;
    std::int32_t pair;
    bool side_a;
  };
  std::vector<Entry> entries(slot_count());
  std::vector<std::int32_t> next(row_first.begin(), row_first.end() - 1);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Vector3& s = pairs.shift_m[k];
    const auto pair = static_cast<std::int32_t>(k);
    entries[next[pairs.a[k]]++] = {pairs.b[k], {s.x(), s.y(), s.z()}, pair, true};
    entries[next[pairs.b[k]]++] = {pairs.a[k], {-s.x(), -s.y(), -s.z()}, pair, false};
  }
  for (std::size_t s = 0; s < n; ++s) {
    std::sort(entries.begin() + row_first[s], entries.begin() + row_first[s + 1],
              [](const Entry& x, const Entry& y) {
                return x.partner != y.partner ? x.partner < y.partner : x.shift < y.shift;
              });
  }
  slot_of_a.resize(pairs.size());
  slot_of_b.resize(pairs.size());
  for (std::size_t slot = 0; slot < entries.size(); ++slot) {
    (entries[slot].side_a ? slot_of_a : slot_of_b)[entries[slot].pair] =
        static_cast<std::int32_t>(slot);
  }
}

}  // namespace powderdem::thermal
