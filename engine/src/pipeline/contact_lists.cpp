#include "pipeline/simulation_impl.hpp"

#include <algorithm>
#include <cmath>

#include "core/parallel_for.hpp"

namespace powderdem {
namespace {

// What the contacts alive at the last evaluation carry (their histories, or their rolling
// springs), sorted by key for the merge.
template <class Value>
class HistoryCarry {
 public:
  void collect(const std::vector<ContactKey>& keys, const std::vector<ContactHistory>& history,
               const std::vector<Value>& values) {
    entries_.clear();
    for (std::size_t k = 0; k < keys.size(); ++k) {
      if (history[k].in_contact) entries_.push_back({keys[k], values[k]});
    }
    std::sort(entries_.begin(), entries_.end(),
              [](const auto& x, const auto& y) { return x.first < y.first; });
  }
  Value find(const ContactKey& key) const {
    const auto it =
        std::lower_bound(entries_.begin(), entries_.end(), key,
                         [](const auto& entry, const ContactKey& k) { return entry.first < k; });
    return it != entries_.end() && it->first == key ? it->second : Value{};
  }

 private:
  std::vector<std::pair<ContactKey, Value>> entries_;
};

// A list's histories and (with rolling resistance) rolling springs, carried by key.
struct ListCarry {
  HistoryCarry<ContactHistory> history;
  HistoryCarry<contact::RollingHistory> rolling;
  bool rolls = false;

  // With rolling resistance on, `r` is parallel to `keys`; without, it is empty.
  void collect(const std::vector<ContactKey>& keys, const std::vector<ContactHistory>& h,
               const std::vector<contact::RollingHistory>& r, bool with_rolling) {
    history.collect(keys, h, h);
    rolls = with_rolling;
    if (rolls) rolling.collect(keys, h, r);
  }
  // The carried state of `key` into entry k; `b_first` says how the pair is listed now. The
  // tangential spring (of the force on b) and the rolling spring (a torque on b) belong to b:
  // where a rebuild lists a live pair the other way round (a re-sort changed its spheres' index
  // order), both take the opposite sign.
  void find(const ContactKey& key, bool b_first, std::vector<ContactHistory>& h,
            std::vector<contact::RollingHistory>& r, std::int64_t k) const {
    h[k] = history.find(key);
    const bool flipped = h[k].in_contact && h[k].b_first != b_first;
    if (flipped) h[k].spring_n = -h[k].spring_n;
    if (rolls) {
      r[k] = rolling.find(key);
      if (flipped) r[k].rolling_spring_n_m = -r[k].rolling_spring_n_m;
    }
    h[k].b_first = b_first;
  }
};

// Bodies are re-sorted into the cell list's traversal order (cell by cell, the axis with the
// fewest cells fastest), so the pair loop walks memory nearly in sequence. That pays only where
// the arrays outgrow the caches: small scenes keep their insertion order.
constexpr Eigen::Index kSortFromBodies = 1024;
constexpr std::int64_t kSortEveryRebuilds = 20;

}  // namespace

bool Simulation::Impl::needs_rebuild() const {
  if (lists_stale) return true;
  const double moved = std::sqrt(motion.largest_displacement_sq_m2);
  const double blade_moved = std::abs(blade_x_m() - reference_blade_x_m);
  return 2.0 * moved >= skin_m || moved + blade_moved >= skin_m;
}

std::uint64_t Simulation::Impl::sphere_key(int s) const {
  const int owner = spheres.owner[s];
  return (static_cast<std::uint64_t>(bodies.id[owner]) << 16) |
         static_cast<std::uint64_t>(s - bodies.first_sphere[owner]);
}

void Simulation::Impl::rebuild_contacts() {
  ListCarry carry;
  const bool rolls = contact::rolling_resistance_on(config.models);
  carry.collect(pair_keys, pair_history, pair_rolling, rolls);
  // Binning needs finite coordinates; the periodic guard check may not have run yet.
  const Eigen::Index bad = parallel_find_first(team, bodies.size(), [this](std::int64_t i) {
    return !bodies.position_m.col(i).allFinite();
  });
  if (bad < bodies.size()) fail("non-finite position", bodies.id[bad]);
  parallel_for(team, bodies.size(), [&](std::int64_t i) { box.wrap(bodies.position_m.col(i)); });
  gather();
  if (heat && heat->radiation_listed) follow_radiation_wraps();
  const neighbor::PairQuery query{
      spheres.position_m, spheres.radius_m, spheres.owner, box, skin_m + adhesion_reach_m, team};
  cells.find_pairs(query, pairs);
  if (bodies.size() >= kSortFromBodies && rebuilds % kSortEveryRebuilds == 0) {
    std::vector<std::int32_t> order;
    std::vector<char> placed(bodies.size(), 0);
    for (const std::int32_t s : cells.traversal_order()) {
      const std::int32_t owner = spheres.owner[s];
      if (!placed[owner]) order.push_back(owner);
      placed[owner] = 1;
    }
    reorder_bodies(order);
    gather();
    cells.find_pairs(query, pairs);
  }
  pair_keys.resize(pairs.size());
  pair_history.resize(pairs.size());
  pair_rolling.resize(carry.rolls ? pairs.size() : 0);
  parallel_for(team, static_cast<std::int64_t>(pairs.size()), [&](std::int64_t k) {
    const std::uint64_t ka = sphere_key(pairs.a[k]);
    const std::uint64_t kb = sphere_key(pairs.b[k]);
    pair_keys[k] = ka < kb ? ContactKey{ka, kb} : ContactKey{kb, ka};
    carry.find(pair_keys[k], kb < ka, pair_history, pair_rolling, k);
  });

  // Each chunk of spheres lists its wall candidates; the lists are joined in sphere order.
  carry.collect(wall_keys, wall_history, wall_rolling, rolls);
  const int wall_count = static_cast<int>(walls.size());
  std::vector<WallCandidates> found(static_cast<std::size_t>(std::max(1, team)));
  const int search_chunks =
      parallel_chunks(team, spheres.size(), [&](int chunk, std::int64_t begin, std::int64_t end) {
        for (std::int64_t s = begin; s < end; ++s) {
          const Vector3 x = spheres.position_m.col(s);
          const double reach = spheres.radius_m[s] + skin_m + adhesion_reach_m;
          for (int w = 0; w < wall_count; ++w) {
            if (wall_proximity(walls[w], x).distance >= reach) continue;
            found[chunk].sphere.push_back(static_cast<std::int32_t>(s));
            found[chunk].wall.push_back(w);
          }
        }
      });
  wall_candidates.sphere.clear();
  wall_candidates.wall.clear();
  for (int chunk = 0; chunk < search_chunks; ++chunk) {
    wall_candidates.sphere.insert(wall_candidates.sphere.end(), found[chunk].sphere.begin(),
                                  found[chunk].sphere.end());
    wall_candidates.wall.insert(wall_candidates.wall.end(), found[chunk].wall.begin(),
                                found[chunk].wall.end());
  }
  wall_keys.resize(wall_candidates.size());
  wall_history.resize(wall_candidates.size());
  wall_rolling.resize(carry.rolls ? wall_candidates.size() : 0);
  parallel_for(team, static_cast<std::int64_t>(wall_candidates.size()), [&](std::int64_t k) {
    wall_keys[k] = {sphere_key(wall_candidates.sphere[k]),
                    static_cast<std::uint64_t>(wall_candidates.wall[k])};
    carry.find(wall_keys[k], false, wall_history, wall_rolling, k);  // the sphere is always b
  });
  reference_position_m = spheres.position_m;
  reference_blade_x_m = blade_x_m();
  lists_stale = false;
  ++rebuilds;
  lists_rebuilt();
}

void Simulation::Impl::reset_rolling_springs() {
  const bool rolls = contact::rolling_resistance_on(config.models);
  pair_rolling.assign(rolls ? pair_history.size() : 0, contact::RollingHistory{});
  wall_rolling.assign(rolls ? wall_history.size() : 0, contact::RollingHistory{});
}

void Simulation::Impl::lists_rebuilt() {
  const auto pair_count = static_cast<Eigen::Index>(pairs.size());
  const auto wall_count = static_cast<Eigen::Index>(wall_candidates.size());
  pair_results.resize(pair_count, 2 * pair_count);
  slot_loads_current = true;
  wall_results.resize(wall_count, wall_count);
  incidence.build(spheres.size(), pairs, wall_candidates.sphere);
  sphere_chunks.chunks = 0;
}

}  // namespace powderdem
