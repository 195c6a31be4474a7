#pragma once
// The contact pass: for every listed sphere pair k and every sphere-wall candidate k, evaluate
// the contact law and write its results at index k of the list's ContactResults, and its own
// history. Nothing else is written, so the pass runs on any number of threads (or as a GPU
// kernel) without atomics; the reductions then gather the results per sphere and per body.

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "contact/contact_law.hpp"
#include "core/parallel_for.hpp"
#include "geometry/walls.hpp"
#include "neighbor/sphere_pairs.hpp"

namespace powderdem {

// Per-contact results, indexed like the list they belong to. For a wall contact the sphere is
// side b: force_on_b_n and torque_on_b_n_m act on it and torque_on_a_n_m is empty.
struct ContactResults {
  Eigen::Matrix3Xd force_on_b_n;
  Eigen::Matrix3Xd torque_on_a_n_m;  // about a's centre
  Eigen::Matrix3Xd torque_on_b_n_m;  // about b's centre
  Eigen::VectorXd contact_radius_m;  // a, from the law in force (Hertz or JKR): conduction needs it
  Eigen::VectorXd overlap_m;
  std::vector<std::uint8_t> touching;  // 0: the rest of entry k is stale

  void resize(Eigen::Index n, bool two_sided) {
    force_on_b_n.resize(3, n);
    torque_on_a_n_m.resize(3, two_sided ? n : 0);
    torque_on_b_n_m.resize(3, n);
    contact_radius_m.resize(n);
    overlap_m.resize(n);
    touching.assign(static_cast<std::size_t>(n), 0);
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
  int threads;
};

// The sphere-wall candidates of the last list rebuild, ordered by sphere.
struct WallCandidates {
  std::vector<std::int32_t> sphere;
  std::vector<std::int32_t> wall;  // index into the step's walls
  std::size_t size() const { return sphere.size(); }
};

template <class Law>
void evaluate_pair_contacts(const ContactInputs& in, const neighbor::SpherePairs& pairs,
                            std::vector<contact::ContactHistory>& history, ContactResults& out) {
  const double extra_reach = Law::adhesion ? in.adhesion_reach_m : 0.0;
  parallel_for(in.threads, static_cast<std::int64_t>(pairs.size()), [&](std::int64_t k) {
    const int a = pairs.a[k];
    const int b = pairs.b[k];
    const Vector3 separation =
        in.sphere_position_m.col(b) + pairs.shift_m[k] - in.sphere_position_m.col(a);
    const double ra = in.sphere_radius_m[a];
    const double rb = in.sphere_radius_m[b];
    const double reach = ra + rb + extra_reach;
    const double distance_squared = separation.squaredNorm();
    contact::ContactHistory& h = history[k];
    out.touching[k] = 0;
    if (distance_squared >= reach * reach) {
      if (h.in_contact) h = contact::ContactHistory{};
      return;
    }
    const double distance = std::sqrt(distance_squared);
    const Vector3 normal = separation / distance;
    const double overlap = ra + rb - distance;
    const int oa = in.sphere_owner[a];
    const int ob = in.sphere_owner[b];
    const Vector3 arm_a = (ra - 0.5 * overlap) * normal;
    const Vector3 arm_b = -(rb - 0.5 * overlap) * normal;
    const Vector3 velocity_a =
        in.sphere_velocity_m_per_s.col(a) + in.body_angular_velocity_rad_per_s.col(oa).cross(arm_a);
    const Vector3 velocity_b =
        in.sphere_velocity_m_per_s.col(b) + in.body_angular_velocity_rad_per_s.col(ob).cross(arm_b);
    const contact::ContactGeometry geometry{
        normal, overlap, velocity_b - velocity_a, ra * rb / (ra + rb),
        0.5 * (in.body_temperature_k[oa] + in.body_temperature_k[ob])};
    contact::ContactResult result;
    if (!Law::evaluate(geometry, in.pair_table(in.sphere_material[a], in.sphere_material[b]),
                       in.settings, in.dt_s, h, result)) {
      return;
    }
    out.force_on_b_n.col(k) = result.force_on_b_n;
    out.torque_on_b_n_m.col(k) = arm_b.cross(result.force_on_b_n);
    // -(a x F), not (-a) x F: the gather then adds exactly what subtracting a x F would.
    out.torque_on_a_n_m.col(k) = -(arm_a.cross(result.force_on_b_n));
    out.contact_radius_m[k] = result.contact_radius_m;
    out.overlap_m[k] = overlap;
    out.touching[k] = 1;
  });
}

template <class Law>
void evaluate_wall_contacts(const ContactInputs& in, const WallCandidates& candidates,
                            const std::vector<Wall>& walls,
                            std::vector<contact::ContactHistory>& history, ContactResults& out) {
  const double extra_reach = Law::adhesion ? in.adhesion_reach_m : 0.0;
  parallel_for(in.threads, static_cast<std::int64_t>(candidates.size()), [&](std::int64_t k) {
    const int s = candidates.sphere[k];
    const Wall& wall = walls[candidates.wall[k]];
    const Vector3 x = in.sphere_position_m.col(s);
    const double r = in.sphere_radius_m[s];
    const WallProximity near = wall_proximity(wall, x);
    contact::ContactHistory& h = history[k];
    out.touching[k] = 0;
    if (near.distance >= r + extra_reach) {
      if (h.in_contact) h = contact::ContactHistory{};
      return;
    }
    const double overlap = r - near.distance;
    const int owner = in.sphere_owner[s];
    const Vector3 arm = -(r - 0.5 * overlap) * near.normal;
    const Vector3 velocity = in.sphere_velocity_m_per_s.col(s) +
                             in.body_angular_velocity_rad_per_s.col(owner).cross(arm);
    const contact::ContactGeometry geometry{
        near.normal, overlap, velocity - wall.velocity_m_per_s, r,
        0.5 * (in.body_temperature_k[owner] + wall.temperature_k)};
    contact::ContactResult result;
    if (!Law::evaluate(geometry, in.pair_table(wall.material, in.sphere_material[s]), in.settings,
                       in.dt_s, h, result)) {
      return;
    }
    out.force_on_b_n.col(k) = result.force_on_b_n;
    out.torque_on_b_n_m.col(k) = arm.cross(result.force_on_b_n);
    out.contact_radius_m[k] = result.contact_radius_m;
    out.overlap_m[k] = overlap;
    out.touching[k] = 1;
  });
}

}  // namespace powderdem
