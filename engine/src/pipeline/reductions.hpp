#pragma once
// The reductions after the contact pass: the loads in each sphere's incidence row summed, then
// onto bodies, and the diagnostics scanned from the per-contact arrays in list order. Each sphere
// and each body is written by one thread, and each sums its terms in ascending contact order
// (pairs, then walls): the same additions in the same order as a serial scatter over the lists,
// for any thread count.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "neighbor/sphere_pairs.hpp"
#include "pipeline/contact_pass.hpp"
#include "powderdem/state.hpp"

namespace powderdem {

// Force and torque on each sphere, summed over its row of the incidence list (stored in the
// sphere arrays), then onto its body with gravity: torques about the body's centre. One pass
// over the bodies, each body and its spheres written by one thread. `pair_loads_summed`: the
// contact pass already added the pair loads to the sphere arrays (SphereSums, one thread).
void reduce_contacts_onto_bodies(const Incidence& incidence, const ContactResults& pairs,
                                 const ContactResults& walls, const Vector3& gravity_m_per_s2,
                                 bool pair_loads_summed, SphereArrays& spheres, BodyArrays& bodies,
                                 int threads);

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
