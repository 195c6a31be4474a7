#pragma once
// The reductions after the contact pass: the sums of the spheres whose pairs the pass split
// completed from their incidence rows, every sphere's then onto its body, and the diagnostics
// combined from the pass's per-chunk scans in list order. Each sphere and each body is written by
// one thread, and each sums its terms in ascending contact order (pairs, then walls): the same
// additions in the same order as a serial scatter over the lists, for any thread count. The kernels
// here work on one body or one range; the step composes them into one parallel region with the
// second half kick (contact_forces.cpp).

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/cross.hpp"
#include "core/parallel_for.hpp"
#include "neighbor/sphere_pairs.hpp"
#include "pipeline/contact_pass.hpp"
#include "powderdem/state.hpp"

namespace powderdem {

// Where the loads of the contact pass are: the pass added the pair and wall loads of the spheres
// in one chunk (`chunks`) to the sphere arrays; the others' pair loads are in their incidence
// slots, their wall loads at the contacts.
struct ContactLoads {
  const Incidence& incidence;
  const ContactResults& pairs;
  const ContactResults& walls;
  const SphereChunks& chunks;
};

// A split sphere's sums completed: onto the loads of its first chunk's pairs, which the pass added
// to them, those in its later incidence slots and then its wall runs, in ascending contact order.
POWDERDEM_LOOP_BODY inline void sum_slot_loads(const ContactLoads& loads, SphereArrays& spheres,
                                               std::int32_t s) {
  Vector3 force = spheres.force_n.col(s);
  Vector3 torque = spheres.torque_n_m.col(s);
  for (std::int32_t slot = loads.incidence.pair_first[s] + loads.chunks.first_chunk_slots[s];
       slot < loads.incidence.pair_first[s + 1]; ++slot) {
    force += loads.pairs.force_n.col(slot);
    torque += loads.pairs.torque_n_m.col(slot);
  }
  for (std::int32_t k = loads.incidence.wall_first[s]; k < loads.incidence.wall_first[s + 1]; ++k) {
    force += loads.walls.force_n.col(k);
    torque += loads.walls.torque_n_m.col(k);
  }
  spheres.force_n.col(s) = force;
  spheres.torque_n_m.col(s) = torque;
}

// sum_slot_loads for each sphere in `range` whose pairs the pass split. Where every body is a
// sphere, a range of bodies is the range of their spheres.
inline void sum_split_sphere_loads(const ContactLoads& loads, SphereArrays& spheres,
                                   IndexRange range) {
  const std::vector<std::int32_t>& split = loads.chunks.split;
  for (auto s = std::lower_bound(split.begin(), split.end(), range.begin);
       s != split.end() && *s < range.end; ++s) {
    sum_slot_loads(loads, spheres, *s);
  }
}

// Force and torque on each sphere of body i, completed from its later slots and wall run where
// the pass split its pairs (sum_slot_loads, stored in the sphere arrays), then onto the body with
// gravity: torques about the body's centre. kOneSphereEach: every body is a sphere (no clump, not
// even of one sphere), sphere i (the loop over a body's spheres compiles away). kEverySphereSummed:
// the pass added every sphere's loads (SphereSums, one thread).
template <bool kOneSphereEach, bool kEverySphereSummed>
POWDERDEM_LOOP_BODY inline void reduce_onto_body(const ContactLoads& loads,
                                                 const Vector3& gravity_m_per_s2,
                                                 SphereArrays& spheres, BodyArrays& bodies,
                                                 std::int64_t i) {
  Vector3 body_force = bodies.mass_kg[i] * gravity_m_per_s2;
  Vector3 body_torque = Vector3::Zero();
  const int first = kOneSphereEach ? static_cast<int>(i) : bodies.first_sphere[i];
  const int count = kOneSphereEach ? 1 : bodies.sphere_count[i];
  // The torque of a sphere's force about its body's centre. A sphere body's sphere is at its
  // centre (the gather copies the position), so the arm is zero and, for a finite force, r x F is
  // +-0 component by component; a torque sum starts at +0 and so is never -0, and adding +-0 to it
  // changes no bit: such bodies skip reading the two positions.
  auto about_centre = [&](int s, const Vector3& torque, const Vector3& force) -> Vector3 {
    if constexpr (kOneSphereEach) return torque;
    return torque + cross(Vector3(spheres.position_m.col(s) - bodies.position_m.col(i)), force);
  };
  for (int s = first; s < first + count; ++s) {
    if (!kEverySphereSummed && !loads.chunks.in_one_chunk[s]) sum_slot_loads(loads, spheres, s);
    body_force += spheres.force_n.col(s);
    body_torque += about_centre(s, spheres.torque_n_m.col(s), spheres.force_n.col(s));
  }
  bodies.force_n.col(i) = body_force;
  bodies.torque_n_m.col(i) = body_torque;
}

// reduce_onto_body<true, true> over a range of bodies that are all spheres, their sums complete
// (sum_split_sphere_loads first where the pass ran split), each body then given its second half
// kick (half_kick_sphere): one sweep over the raw arrays, with a body's loads kept in registers
// from its sum to its kick. The arithmetic and its order are those two kernels' (a test compares
// the bits). Through Eigen's columns, as two sweeps, the same work took 1.6-1.9 times as long on
// one thread (docs/benchmarks.md, "Tenth pass"): the compiler reloads each array's address after
// every store, not knowing that the arrays do not overlap.
inline void reduce_and_kick_spheres(const Vector3& gravity_m_per_s2, SphereArrays& spheres,
                                    BodyArrays& bodies, IndexRange range, double half_dt_s) {
  double* __restrict velocity = bodies.velocity_m_per_s.data();
  double* __restrict angular_velocity = bodies.angular_velocity_rad_per_s.data();
  double* __restrict body_force = bodies.force_n.data();
  double* __restrict body_torque = bodies.torque_n_m.data();
  const double* __restrict mass = bodies.mass_kg.data();
  const double* __restrict inertia = bodies.principal_inertia_kg_m2.data();
  const double* __restrict sphere_force = spheres.force_n.data();
  const double* __restrict sphere_torque = spheres.torque_n_m.data();
  const Vector3 gravity = gravity_m_per_s2;
  for (std::int64_t i = range.begin; i < range.end; ++i) {
    const double kick = half_dt_s / mass[i];
    const double turn = half_dt_s / inertia[3 * i];
    for (int axis = 0; axis < 3; ++axis) {
      const std::int64_t k = 3 * i + axis;
      const double force = mass[i] * gravity[axis] + sphere_force[k];
      const double torque = 0.0 + sphere_torque[k];  // a sum from +0, as reduce_onto_body's
      body_force[k] = force;
      body_torque[k] = torque;
      velocity[k] += kick * force;
      angular_velocity[k] += turn * torque;
    }
  }
}

struct ContactSummary {
  std::int64_t contact_count = 0;        // sphere-sphere and sphere-wall contacts touching
  double max_overlap_ratio = 0.0;        // overlap / smaller radius
  std::int64_t max_overlap_sphere = -1;  // the first contact in list order to reach it: side a
  std::vector<Vector3> wall_force_n;     // the force the spheres exert on each wall
};

// The summary from the scans of consecutive ranges of pairs (in list order) and the wall
// contacts, into `summary` (its wall forces' storage reused: this runs every step).
void summarise_contacts(std::span<const OverlapScan> pair_scans, const WallCandidates& walls,
                        const ContactResults& wall_results, const Eigen::VectorXd& sphere_radius_m,
                        std::size_t wall_count, ContactSummary& summary);

}  // namespace powderdem
