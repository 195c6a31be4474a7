#pragma once
// The contact pass: for every listed sphere pair k and every sphere-wall candidate k, evaluate
// the contact law and write its results (at index k, and a pair's loads at its two incidence
// slots) and its own history, and count the touching pairs of its chunk. Every value it writes
// has one writer, so the pass runs on any number of threads (or as a GPU kernel) without
// atomics; the reductions then sum the loads per sphere and per body. A sphere whose pairs and
// wall contacts all fall in one chunk has its loads added straight onto its sums instead
// (SphereChunks), as every sphere's are on one thread (SphereSums), in the order the reductions
// would add them.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "contact/contact_law.hpp"
#include "core/chunk_balance.hpp"
#include "core/cross.hpp"
#include "core/parallel_for.hpp"
#include "geometry/walls.hpp"
#include "neighbor/sphere_pairs.hpp"

namespace powderdem {

// Where the loads of each contact go. Every sphere has a row of slots, one per listed pair it
// belongs to, ascending in the pair index k (CSR: pair_first[s] .. pair_first[s + 1]); pair k
// writes the load on a into slot_of_a[k] and the load on b into slot_of_b[k] where the pass does
// not add it onto the sphere's sums (SphereChunks). Every slot has one writer, so the pass needs
// no atomics, and a sphere's loads lie side by side in memory for the reduction. Wall candidates
// are listed by sphere, so their rows are runs of the list itself (wall_first). Built at each list
// rebuild.
struct Incidence {
  std::vector<std::int32_t> pair_first;
  std::vector<std::int32_t> slot_of_a;
  std::vector<std::int32_t> slot_of_b;
  std::vector<std::int32_t> wall_first;

  void build(std::int64_t sphere_count, const neighbor::SpherePairs& pairs,
             const std::vector<std::int32_t>& wall_sphere);
};

// The results of the contact pass. Per contact k: contact radius, overlap, touching. Loads
// (force, and torque about the sphere's centre): for pairs per incidence slot, for wall contacts
// per contact (on the sphere). Loads of contacts that do not touch are zeros, so the reduction
// adds them without a branch: a sum that starts at +0 never becomes -0, so adding a zero leaves
// its bits alone.
struct ContactResults {
  Eigen::Matrix3Xd force_n;
  Eigen::Matrix3Xd torque_n_m;
  Eigen::VectorXd contact_radius_m;  // a, from the law in force (Hertz or JKR): conduction needs it
  Eigen::VectorXd overlap_m;
  std::vector<std::uint8_t> touching;

  void resize(Eigen::Index contacts, Eigen::Index load_columns) {
    force_n.setZero(3, load_columns);
    torque_n_m.setZero(3, load_columns);
    contact_radius_m.setZero(contacts);
    overlap_m.setZero(contacts);
    touching.assign(static_cast<std::size_t>(contacts), 0);
  }
  // Entry k no longer touches: its loads (in columns `first`, `second`) become zeros again.
  POWDERDEM_LOOP_BODY void clear(std::int64_t k, Eigen::Index first, Eigen::Index second) {
    if (!touching[k]) return;  // zeros already
    force_n.col(first).setZero();
    torque_n_m.col(first).setZero();
    force_n.col(second).setZero();
    torque_n_m.col(second).setZero();
    contact_radius_m[k] = 0.0;
    overlap_m[k] = 0.0;
    touching[k] = 0;
  }
};

// Contact count and largest overlap (relative to the smaller radius) of a run of contacts; the
// first contact in list order to reach the maximum wins.
struct OverlapScan {
  std::int64_t count = 0;
  double max_ratio = 0.0;
  std::int64_t max_sphere = -1;

  void note(double overlap_m, double smaller_radius_m, std::int64_t sphere) {
    ++count;
    const double ratio = overlap_m / smaller_radius_m;
    if (ratio > max_ratio) {
      max_ratio = ratio;
      max_sphere = sphere;
    }
  }
  // `later` covers contacts after this scan's: it wins only with a strictly larger overlap.
  void append(const OverlapScan& later) {
    count += later.count;
    if (later.max_ratio > max_ratio) {
      max_ratio = later.max_ratio;
      max_sphere = later.max_sphere;
    }
  }
};

// What the contact pass reads.
struct ContactInputs {
  const Eigen::Matrix3Xd& sphere_position_m;
  const Eigen::Matrix3Xd& sphere_velocity_m_per_s;
  const Eigen::VectorXd& sphere_radius_m;
  const std::vector<std::int32_t>& sphere_owner;
  const std::vector<std::int32_t>& sphere_material;
  const Eigen::Matrix3Xd& body_angular_velocity_rad_per_s;
  const Eigen::VectorXd& body_temperature_k;
  const contact::MaterialPairTable& pair_table;
  const contact::ContactSettings& settings;
  double dt_s;
  double adhesion_reach_m;  // how far past touching an adhesive contact can persist
};

// The sphere-wall candidates of the last list rebuild, ordered by sphere.
struct WallCandidates {
  std::vector<std::int32_t> sphere;
  std::vector<std::int32_t> wall;  // index into the step's walls
  std::size_t size() const { return sphere.size(); }
};

// The wall candidates chunk c of a pass over `pairs` split at `pair_first` (the first pair of
// each chunk, then the pair count) takes: those of the spheres from the first pair's a of chunk c
// on, to the first pair's a of chunk c + 1. The pairs run in the list's order, nearly ascending in
// a, so each chunk's walls belong to about the spheres its pairs do, and a sphere's pair and wall
// loads fall in the same chunk far more often than with the walls split by count.
inline IndexRange wall_chunk_range(const WallCandidates& walls, const neighbor::SpherePairs& pairs,
                                   std::span<const std::int64_t> pair_first, int chunk) {
  const int chunks = static_cast<int>(pair_first.size()) - 1;
  const auto wall_count = static_cast<std::int64_t>(walls.size());
  const auto pair_count = static_cast<std::int64_t>(pairs.size());
  if (pair_count == 0) return chunk_range(wall_count, chunk, chunks);
  auto first_wall = [&](int c) -> std::int64_t {
    if (c == 0) return 0;
    if (c == chunks || pair_first[c] == pair_count) return wall_count;
    const std::int32_t sphere = pairs.a[pair_first[c]];
    return std::lower_bound(walls.sphere.begin(), walls.sphere.end(), sphere) -
           walls.sphere.begin();
  };
  const std::int64_t begin = first_wall(chunk);
  return {begin, std::max(begin, first_wall(chunk + 1))};
}

// The spheres whose listed pairs and wall candidates all fall in one chunk of a parallel pass:
// that chunk alone adds their loads, pairs in ascending k and then walls, onto the spheres' sums
// (cleared before the pass, with the gather), the additions the serial scatter makes. The other
// spheres are split: on two threads those near the plane where the lists are split, 1.7 % of the
// settled bench-settle-20k bed and 4 % of the 5k one (CellList's traversal order makes that plane
// the box's smallest section). The first chunk with one of a split sphere's pairs adds that
// chunk's pair loads onto its sums too, as they come first in ascending k; the later chunks'
// pair loads go through its incidence slots, and its wall loads stay at their contacts, for the
// reductions to add in order.
struct SphereChunks {
  std::vector<std::uint8_t> in_one_chunk;  // per sphere
  std::vector<std::int32_t> split;         // the spheres not in one chunk, ascending
  // Per sphere: the first chunk with one of its pairs (-1: none), and how many of its incidence
  // slots (the first ones, as they ascend in k) that chunk's pairs fill.
  std::vector<std::int16_t> first_pair_chunk;
  std::vector<std::int32_t> first_chunk_slots;
  // Per chunk: the end of its first pairs that have a sphere whose first chunk is an earlier one
  // (those near where the chunk starts); past it, the chunk adds every pair's loads onto sums.
  std::vector<std::int64_t> shared_pairs_end;
  std::vector<std::int64_t> pair_first;  // the first pair of each chunk, then the pair count
  int chunks = 0;  // the pass's chunk count the spheres were sorted for; 0: not yet

  // For the pass's chunks of pairs split at `first_pairs` (chunk count + 1 entries).
  void sort(std::int64_t sphere_count, const neighbor::SpherePairs& pairs,
            const WallCandidates& walls, std::span<const std::int64_t> first_pairs);
  // `split` from `in_one_chunk`.
  void list_split();
  IndexRange pair_range(int chunk) const { return {pair_first[chunk], pair_first[chunk + 1]}; }
};

// Where a pair's loads go on one chunk of a parallel pass (SphereChunks): onto the sums of a
// sphere whose first chunk this is, else into its incidence slot. kShared: the chunk's first
// pairs, where a sphere may have an earlier first chunk; past them every sphere's first chunk is
// this one, and the loads go onto sums without a test (made in every pair, it cost the pass in two
// chunks 3 % over the one-thread pass, both on one core: docs/benchmarks.md, "Twelfth pass").
template <bool kShared>
struct ChunkLoads {
  const Incidence& incidence;
  ContactResults& out;
  const SphereChunks& chunks;
  Eigen::Matrix3Xd& force_n;  // the spheres' sums
  Eigen::Matrix3Xd& torque_n_m;
  int chunk;

  POWDERDEM_LOOP_BODY bool onto_sums(int s) const {
    return !kShared || chunks.first_pair_chunk[s] == chunk;
  }
  POWDERDEM_LOOP_BODY void add(std::int64_t k, int a, int b, const Vector3& force_on_b,
                               const Vector3& torque_on_a, const Vector3& torque_on_b) {
    if (onto_sums(a)) {
      force_n.col(a) -= force_on_b;
      torque_n_m.col(a) -= torque_on_a;
    } else {
      // -F and -(a x F): the reduction then adds exactly what subtracting F and a x F from a's
      // sums would.
      const Eigen::Index slot_a = incidence.slot_of_a[k];
      out.force_n.col(slot_a) = -force_on_b;
      out.torque_n_m.col(slot_a) = -torque_on_a;
    }
    if (onto_sums(b)) {
      force_n.col(b) += force_on_b;
      torque_n_m.col(b) += torque_on_b;
    } else {
      const Eigen::Index slot_b = incidence.slot_of_b[k];
      out.force_n.col(slot_b) = force_on_b;
      out.torque_n_m.col(slot_b) = torque_on_b;
    }
  }
  // Both slots, whichever way the loads went: a later split may read either.
  POWDERDEM_LOOP_BODY void clear(std::int64_t k) {
    out.clear(k, incidence.slot_of_a[k], incidence.slot_of_b[k]);
  }
  // A split sphere's wall loads stay at their contacts: the reductions add each one's run after
  // its slots.
  POWDERDEM_LOOP_BODY void add_wall(int s, const Vector3& force, const Vector3& torque) {
    if (!chunks.in_one_chunk[s]) return;
    force_n.col(s) += force;
    torque_n_m.col(s) += torque;
  }
};

// Where a pair's loads go. On any number of threads, as each chunk's ChunkLoads say (SlotLoads);
// or, on one thread, straight onto the two spheres' sums (SphereSums) as the pairs are evaluated
// in ascending k, and then the walls': the additions the reduction of the slots and wall runs
// would make, in the same order, without storing and reading the loads back. Each hands a chunk's
// pairs to `evaluate(loads, pairs)` in ascending runs, and gives the loads for its walls.
struct SlotLoads {
  const Incidence& incidence;
  ContactResults& out;
  const SphereChunks& chunks;
  Eigen::Matrix3Xd& force_n;
  Eigen::Matrix3Xd& torque_n_m;

  template <bool kShared>
  ChunkLoads<kShared> of_chunk(int chunk) const {
    return {incidence, out, chunks, force_n, torque_n_m, chunk};
  }
  template <class Evaluate>
  POWDERDEM_LOOP_BODY void for_pairs(int chunk, IndexRange range, const Evaluate& evaluate) const {
    const std::int64_t shared_end =
        std::clamp(chunks.shared_pairs_end[chunk], range.begin, range.end);
    ChunkLoads<true> shared = of_chunk<true>(chunk);
    evaluate(shared, IndexRange{range.begin, shared_end});
    ChunkLoads<false> own = of_chunk<false>(chunk);
    evaluate(own, IndexRange{shared_end, range.end});
  }
  ChunkLoads<true> for_walls(int chunk) const { return of_chunk<true>(chunk); }
};

struct SphereSums {
  ContactResults& out;
  Eigen::Matrix3Xd& force_n;
  Eigen::Matrix3Xd& torque_n_m;

  POWDERDEM_LOOP_BODY void add(std::int64_t, int a, int b, const Vector3& force_on_b,
                               const Vector3& torque_on_a, const Vector3& torque_on_b) {
    force_n.col(b) += force_on_b;
    force_n.col(a) -= force_on_b;
    torque_n_m.col(b) += torque_on_b;
    torque_n_m.col(a) -= torque_on_a;
  }
  POWDERDEM_LOOP_BODY void clear(std::int64_t k) {
    if (!out.touching[k]) return;
    out.contact_radius_m[k] = 0.0;
    out.overlap_m[k] = 0.0;
    out.touching[k] = 0;
  }
  // After all the pairs (the pass runs the walls second): the reductions' order, pairs then walls.
  POWDERDEM_LOOP_BODY void add_wall(int s, const Vector3& force, const Vector3& torque) {
    force_n.col(s) += force;
    torque_n_m.col(s) += torque;
  }
  template <class Evaluate>
  POWDERDEM_LOOP_BODY void for_pairs(int, IndexRange range, const Evaluate& evaluate) {
    evaluate(*this, range);
  }
  SphereSums& for_walls(int) { return *this; }
};

namespace contact_pass {

// Pairs are evaluated a block at a time. The first sweep, free of branches, finds the separation
// of every pair in the block and lists those within reach, and those out of reach that were in
// contact or touching. In a packed bed about half the candidates are within reach, in a pattern
// that repeats from step to step: as one branch per pair, the benchmark machine's predictor
// learnt it for the settled 5k bed's 17,600 candidates but not for the 20k bed's 70,000, whose
// pass cost a quarter more per candidate (docs/benchmarks.md, "Sixth pass"). The pairs within
// reach then take three sweeps: the law up to the Coulomb limit, listing the contacts that slide
// (a third of a settled bed's, too many for the predictor to learn which); the limit for those
// listed; and every touching pair's loads, in ascending k. With the limit as a branch in the law,
// the settled beds' pass took 9 % (5k) and 20 % (20k) more per touching contact than where nothing
// slides ("Ninth pass"). The block (13 KB) is small enough for each sweep to find the last one's
// lists and its pairs' data in the first-level cache (48 KB).
//
// What a within-reach pair's law left, up to the Coulomb limit, for the block's later sweeps.
struct PendingContact {
  contact::ContactResult result;  // its force without the tangential part
  contact::TangentialTrial tangential;
  Vector3 arm_a;
  Vector3 arm_b;
  double overlap_m;
  bool touching;
};

struct PairBlock {
  static constexpr int kPairs = 64;
  std::array<std::int32_t, kPairs> within;   // pair indices k within reach, ascending
  std::array<Vector3, kPairs> separation_m;  // of within[i]
  std::array<double, kPairs> distance_squared_m2;
  std::array<std::int32_t, kPairs> ended;  // out of reach, and in contact or touching before
  std::array<PendingContact, kPairs> pending;  // of within[i]
  std::array<std::int32_t, kPairs> sliding;    // the i of the touching contacts that slide
  int within_count = 0;
  int ended_count = 0;
};

// The first sweep over pairs [begin, end) (at most PairBlock::kPairs).
template <class Law>
POWDERDEM_LOOP_BODY inline void sort_by_reach(const ContactInputs& in,
                                              const neighbor::SpherePairs& pairs,
                                              const std::vector<contact::ContactHistory>& history,
                                              const ContactResults& out, std::int64_t begin,
                                              std::int64_t end, PairBlock& block) {
  int within = 0;
  int ended = 0;
  for (std::int64_t k = begin; k < end; ++k) {
    const int a = pairs.a[k];
    const int b = pairs.b[k];
    const Vector3 separation =
        in.sphere_position_m.col(b) + pairs.shift_m[k] - in.sphere_position_m.col(a);
    const double reach =
        in.sphere_radius_m[a] + in.sphere_radius_m[b] + (Law::adhesion ? in.adhesion_reach_m : 0.0);
    const double distance_squared = separation.squaredNorm();
    // Written whether or not the pair counts: the count decides which entries are kept.
    block.within[within] = static_cast<std::int32_t>(k);
    block.separation_m[within] = separation;
    block.distance_squared_m2[within] = distance_squared;
    const unsigned in_reach = distance_squared < reach * reach;
    within += static_cast<int>(in_reach);
    block.ended[ended] = static_cast<std::int32_t>(k);
    ended += static_cast<int>((in_reach ^ 1u) &
                              (static_cast<unsigned>(history[k].in_contact) | out.touching[k]));
  }
  block.within_count = within;
  block.ended_count = ended;
}

// A pair out of reach: its contact ends, and its results and loads become zeros.
template <class Law, class Loads>
POWDERDEM_LOOP_BODY inline void end_pair(contact::ContactHistory& h,
                                         contact::RollingHistory* rolling, Loads& loads,
                                         std::int64_t k) {
  if constexpr (Law::rolling) rolling += k;
  if (h.in_contact) Law::forget(h, rolling);
  loads.clear(k);
}

// A pair within reach, its separation from the first sweep: its law up to the Coulomb limit,
// into `pending`. `rolling`: the list's rolling springs (laws with rolling resistance only; else
// null). Returns whether the contact touches and slides.
template <class Law, class Loads>
POWDERDEM_LOOP_BODY inline int law_before_slip(const ContactInputs& in,
                                               const neighbor::SpherePairs& pairs,
                                               contact::ContactHistory& h,
                                               contact::RollingHistory* rolling, Loads& loads,
                                               std::int64_t k, const Vector3& separation,
                                               double distance_squared, PendingContact& pending) {
  if constexpr (Law::rolling) rolling += k;
  const int a = pairs.a[k];
  const int b = pairs.b[k];
  const double ra = in.sphere_radius_m[a];
  const double rb = in.sphere_radius_m[b];
  const double distance = std::sqrt(distance_squared);
  const Vector3 normal = separation / distance;
  const double overlap = ra + rb - distance;
  const int oa = in.sphere_owner[a];
  const int ob = in.sphere_owner[b];
  const Vector3 arm_a = (ra - 0.5 * overlap) * normal;
  const Vector3 arm_b = -(rb - 0.5 * overlap) * normal;
  const Vector3 velocity_a =
      in.sphere_velocity_m_per_s.col(a) + cross(in.body_angular_velocity_rad_per_s.col(oa), arm_a);
  const Vector3 velocity_b =
      in.sphere_velocity_m_per_s.col(b) + cross(in.body_angular_velocity_rad_per_s.col(ob), arm_b);
  contact::ContactGeometry geometry{normal, overlap, velocity_b - velocity_a, ra * rb / (ra + rb),
                                    0.5 * (in.body_temperature_k[oa] + in.body_temperature_k[ob])};
  const contact::PairParameters& parameters =
      in.pair_table(in.sphere_material[a], in.sphere_material[b]);
  if constexpr (Law::rolling) {
    geometry.relative_angular_velocity_rad_per_s =
        in.body_angular_velocity_rad_per_s.col(ob) - in.body_angular_velocity_rad_per_s.col(oa);
    geometry.rolling_inertia_kg_m2 = contact::reduced_inertia(
        contact::contact_point_inertia(parameters.density_a_kg_per_m3, ra),
        contact::contact_point_inertia(parameters.density_b_kg_per_m3, rb));
  }
  // Into locals first: the law's arithmetic stays in registers, and `pending` is written once.
  contact::ContactResult result;
  contact::TangentialTrial tangential;
  if (!Law::evaluate_before_slip(geometry, parameters, in.settings, in.dt_s, h, result, tangential,
                                 rolling)) {
    pending.touching = false;
    loads.clear(k);
    return 0;
  }
  pending = {result, tangential, arm_a, arm_b, overlap, true};
  return static_cast<int>(tangential.slides());
}

// A touching pair's law completed (its Coulomb limit applied where it slides): its loads and
// results, and it is noted in `scan`.
template <class Law, class Loads>
POWDERDEM_LOOP_BODY inline void pair_loads(const ContactInputs& in,
                                           const neighbor::SpherePairs& pairs, ContactResults& out,
                                           Loads& loads, OverlapScan& scan, std::int64_t k,
                                           const PendingContact& pending) {
  const int a = pairs.a[k];
  const int b = pairs.b[k];
  contact::ContactResult result = pending.result;
  Law::finish(result, pending.tangential);
  Vector3 torque_on_a = cross(pending.arm_a, result.force_on_b_n);
  Vector3 torque_on_b = cross(pending.arm_b, result.force_on_b_n);
  if constexpr (Law::rolling) {
    // A pure torque, equal and opposite: `torque_on_a` is what a loses (see SlotLoads).
    torque_on_a += result.torque_on_b_n_m;
    torque_on_b += result.torque_on_b_n_m;
  }
  loads.add(k, a, b, result.force_on_b_n, torque_on_a, torque_on_b);
  out.contact_radius_m[k] = result.contact_radius_m;
  out.overlap_m[k] = pending.overlap_m;
  out.touching[k] = 1;
  scan.note(pending.overlap_m, std::min(in.sphere_radius_m[a], in.sphere_radius_m[b]), a);
}

// Pairs [range) a block at a time: the out-of-reach pairs' ends, then the within-reach pairs'
// laws up to the Coulomb limit, the limit for those that slide, and their loads, each in
// ascending k (the loads of a sphere are added in the order of one sweep over k).
template <class Law, class Loads>
POWDERDEM_LOOP_BODY inline void pairs_in_blocks(const ContactInputs& in,
                                                const neighbor::SpherePairs& list,
                                                std::vector<contact::ContactHistory>& history,
                                                contact::RollingHistory* rolling,
                                                ContactResults& out, Loads& loads,
                                                OverlapScan& scan, IndexRange range) {
  PairBlock block;
  for (std::int64_t begin = range.begin; begin < range.end; begin += PairBlock::kPairs) {
    const std::int64_t end = std::min<std::int64_t>(begin + PairBlock::kPairs, range.end);
    sort_by_reach<Law>(in, list, history, out, begin, end, block);
    for (int i = 0; i < block.ended_count; ++i) {
      const std::int64_t k = block.ended[i];
      end_pair<Law>(history[k], rolling, loads, k);
    }
    int sliding = 0;
    for (int i = 0; i < block.within_count; ++i) {
      const std::int64_t k = block.within[i];
      block.sliding[sliding] = i;
      sliding +=
          law_before_slip<Law>(in, list, history[k], rolling, loads, k, block.separation_m[i],
                               block.distance_squared_m2[i], block.pending[i]);
    }
    for (int j = 0; j < sliding; ++j) {
      const int i = block.sliding[j];
      Law::slip(history[block.within[i]], block.pending[i].tangential);
    }
    for (int i = 0; i < block.within_count; ++i) {
      if (block.pending[i].touching) {
        pair_loads<Law>(in, list, out, loads, scan, block.within[i], block.pending[i]);
      }
    }
  }
}

template <class Law, class Loads>
POWDERDEM_LOOP_BODY inline void wall(const ContactInputs& in, const WallCandidates& candidates,
                                     const std::vector<Wall>& walls, contact::ContactHistory& h,
                                     contact::RollingHistory* rolling, ContactResults& out,
                                     Loads& loads, std::int64_t k) {
  if constexpr (Law::rolling) rolling += k;
  const int s = candidates.sphere[k];
  const Wall& wall = walls[candidates.wall[k]];
  const double r = in.sphere_radius_m[s];
  const WallProximity near = wall_proximity(wall, in.sphere_position_m.col(s));
  if (near.distance >= r + (Law::adhesion ? in.adhesion_reach_m : 0.0)) {
    if (h.in_contact) Law::forget(h, rolling);
    out.clear(k, k, k);
    return;
  }
  const double overlap = r - near.distance;
  const int owner = in.sphere_owner[s];
  const Vector3 arm = -(r - 0.5 * overlap) * near.normal;
  const Vector3 velocity =
      in.sphere_velocity_m_per_s.col(s) + cross(in.body_angular_velocity_rad_per_s.col(owner), arm);
  contact::ContactGeometry geometry{near.normal, overlap, velocity - wall.velocity_m_per_s, r,
                                    0.5 * (in.body_temperature_k[owner] + wall.temperature_k)};
  const contact::PairParameters& parameters = in.pair_table(wall.material, in.sphere_material[s]);
  if constexpr (Law::rolling) {
    // Walls do not turn; the sphere is b.
    geometry.relative_angular_velocity_rad_per_s = in.body_angular_velocity_rad_per_s.col(owner);
    geometry.rolling_inertia_kg_m2 =
        contact::contact_point_inertia(parameters.density_b_kg_per_m3, r);
  }
  contact::ContactResult result;
  if (!Law::evaluate(geometry, parameters, in.settings, in.dt_s, h, result, rolling)) {
    out.clear(k, k, k);
    return;
  }
  out.force_n.col(k) = result.force_on_b_n;
  out.torque_n_m.col(k) = cross(arm, result.force_on_b_n);
  if constexpr (Law::rolling) out.torque_n_m.col(k) += result.torque_on_b_n_m;
  loads.add_wall(s, out.force_n.col(k), out.torque_n_m.col(k));
  out.contact_radius_m[k] = result.contact_radius_m;
  out.overlap_m[k] = overlap;
  out.touching[k] = 1;
}

}  // namespace contact_pass

// The pass's lists and what it writes for them. `rolling` is the rolling springs, parallel to the
// histories, with rolling resistance (else null).
struct PairContacts {
  const neighbor::SpherePairs& pairs;
  std::vector<contact::ContactHistory>& history;
  contact::RollingHistory* rolling;
  ContactResults& results;
};
struct WallContacts {
  const WallCandidates& candidates;
  const std::vector<Wall>& walls;
  std::vector<contact::ContactHistory>& history;
  contact::RollingHistory* rolling;
  ContactResults& results;
};

// The contact pass over pairs and wall candidates, in chunks of pairs split at `pair_first` (one
// thread each, in one parallel region, timed into `balance`): each chunk evaluates its pairs,
// then its share of the walls. Chunk c's pairs touching are counted in `pair_scans[c]` (the
// chunks' ranges follow the list's order, so appending the scans gives the scan of the whole
// list). SphereSums needs one chunk. Returns whether the balance moved its shares.
template <class Law, class Loads>
bool evaluate_contacts(const ContactInputs& in, const PairContacts& pairs,
                       const WallContacts& walls, Loads loads, std::span<OverlapScan> pair_scans,
                       std::span<const std::int64_t> pair_first, ChunkBalance& balance) {
  return for_each_balanced_chunk(balance, pair_first, [&](int chunk, IndexRange range) {
    OverlapScan scan;
    loads.for_pairs(chunk, range, [&](auto& run_loads, IndexRange run) POWDERDEM_LOOP_BODY {
      contact_pass::pairs_in_blocks<Law>(in, pairs.pairs, pairs.history, pairs.rolling,
                                         pairs.results, run_loads, scan, run);
    });
    pair_scans[chunk] = scan;
    auto wall_loads = loads.for_walls(chunk);
    run_range(
        [&](std::int64_t k) POWDERDEM_LOOP_BODY {
          contact_pass::wall<Law>(in, walls.candidates, walls.walls, walls.history[k],
                                  walls.rolling, walls.results, wall_loads, k);
        },
        wall_chunk_range(walls.candidates, pairs.pairs, pair_first, chunk));
  });
}

}  // namespace powderdem
