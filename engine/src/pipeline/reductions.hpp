#pragma once
// The reductions after the contact pass: per-contact results gathered per sphere through an
// incidence list built at each list rebuild, then onto bodies, and the diagnostics scanned from
// the per-contact arrays in list order. Each sphere and each body is written by one thread, and
// each sums its terms in ascending contact order (pairs, then walls): the same additions in the
// same order as a serial scatter over the lists, for any thread count.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "neighbor/sphere_pairs.hpp"
#include "pipeline/contact_pass.hpp"
#include "powderdem/state.hpp"

namespace powderdem {

// For each sphere s (CSR): its pair entries pair_entry[pair_first[s] .. pair_first[s + 1]), each
// 2k + 1 where s is side b of pair k and 2k where it is side a, ascending in k; and its wall
// candidates [wall_first[s], wall_first[s + 1]), contiguous since that list is ordered by sphere.
struct Incidence {
  std::vector<std::int32_t> pair_first;
  std::vector<std::int32_t> pair_entry;
  std::vector<std::int32_t> wall_first;

  void build(std::int64_t sphere_count, const neighbor::SpherePairs& pairs,
             const WallCandidates& walls);
};

// Force and torque on each sphere, summed over its row of the incidence list.
void gather_sphere_loads(const Incidence& incidence, const ContactResults& pairs,
                         const ContactResults& walls, Eigen::Matrix3Xd& force_n,
                         Eigen::Matrix3Xd& torque_n_m, int threads);

// Gravity plus the sphere forces onto each body; torques about the body's centre.
void reduce_onto_bodies(const SphereArrays& spheres, const Vector3& gravity_m_per_s2,
                        BodyArrays& bodies, int threads);

struct ContactSummary {
  std::int64_t contact_count = 0;        // sphere-sphere and sphere-wall contacts touching
  double max_overlap_ratio = 0.0;        // overlap / smaller radius
  std::int64_t max_overlap_sphere = -1;  // the first contact in list order to reach it: side a
  std::vector<Vector3> wall_force_n;     // the force the spheres exert on each wall
};

ContactSummary summarise_contacts(const neighbor::SpherePairs& pairs,
                                  const ContactResults& pair_results, const WallCandidates& walls,
                                  const ContactResults& wall_results,
                                  const Eigen::VectorXd& sphere_radius_m, std::size_t wall_count,
                                  int threads);

}  // namespace powderdem
