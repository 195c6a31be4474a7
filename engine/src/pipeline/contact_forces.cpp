#include "pipeline/simulation_impl.hpp"

#include <algorithm>
#include <cmath>

namespace powderdem {

using contact::ContactGeometry;
using contact::ContactResult;

void Simulation::Impl::note_contact(double overlap_m, double smaller_radius_m, int sphere) {
  ++contact_count;
  const double ratio = overlap_m / smaller_radius_m;
  if (ratio > max_overlap_ratio) {
    max_overlap_ratio = ratio;
    max_overlap_body = bodies.id[spheres.owner[sphere]];
  }
}

template <class Law>
void Simulation::Impl::compute_forces_with() {
  spheres.force_n.setZero();
  spheres.torque_n_m.setZero();
  contact_count = 0;
  wall_force_n.assign(config.planes.size() + (config.blade ? 1 : 0), Vector3::Zero());
  max_overlap_ratio = 0.0;
  max_overlap_body = -1;
  const double extra_reach = Law::adhesion ? adhesion_reach_m : 0.0;
  ContactResult result;

  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int a = pairs.a[k];
    const int b = pairs.b[k];
    const Vector3 separation =
        spheres.position_m.col(b) + pairs.shift_m[k] - spheres.position_m.col(a);
    const double ra = spheres.radius_m[a];
    const double rb = spheres.radius_m[b];
    const double reach = ra + rb + extra_reach;
    const double distance_squared = separation.squaredNorm();
    ContactHistory& history = pair_history[k];
    if (distance_squared >= reach * reach) {
      if (history.in_contact) history = ContactHistory{};
      continue;
    }
    const double distance = std::sqrt(distance_squared);
    const Vector3 normal = separation / distance;
    const double overlap = ra + rb - distance;
    const int oa = spheres.owner[a];
    const int ob = spheres.owner[b];
    const Vector3 arm_a = (ra - 0.5 * overlap) * normal;
    const Vector3 arm_b = -(rb - 0.5 * overlap) * normal;
    const Vector3 velocity_a =
        spheres.velocity_m_per_s.col(a) + bodies.angular_velocity_rad_per_s.col(oa).cross(arm_a);
    const Vector3 velocity_b =
        spheres.velocity_m_per_s.col(b) + bodies.angular_velocity_rad_per_s.col(ob).cross(arm_b);
    const ContactGeometry geometry{normal, overlap, velocity_b - velocity_a, ra * rb / (ra + rb),
                                   0.5 * (bodies.temperature_k[oa] + bodies.temperature_k[ob])};
    if (!Law::evaluate(geometry, pair_table(spheres.material[a], spheres.material[b]), settings,
                       history, result)) {
      continue;
    }
    spheres.force_n.col(b) += result.force_on_b_n;
    spheres.force_n.col(a) -= result.force_on_b_n;
    spheres.torque_n_m.col(b) += arm_b.cross(result.force_on_b_n);
    spheres.torque_n_m.col(a) -= arm_a.cross(result.force_on_b_n);
    note_contact(overlap, std::min(ra, rb), a);
  }

  const int planes = static_cast<int>(config.planes.size());
  const BladeShape blade = config.blade ? blade_shape() : BladeShape{};
  const Vector3 blade_speed = blade_velocity();
  for (std::size_t k = 0; k < wall_sphere.size(); ++k) {
    const int s = wall_sphere[k];
    const int w = wall_index[k];
    const Vector3 x = spheres.position_m.col(s);
    const double r = spheres.radius_m[s];
    const WallProximity near =
        w < planes ? plane_proximity(config.planes[w], x) : blade_proximity(blade, x);
    ContactHistory& history = wall_history[k];
    if (near.distance >= r + extra_reach) {
      if (history.in_contact) history = ContactHistory{};
      continue;
    }
    const double overlap = r - near.distance;
    const int owner = spheres.owner[s];
    const Vector3 arm = -(r - 0.5 * overlap) * near.normal;
    const Vector3 velocity =
        spheres.velocity_m_per_s.col(s) + bodies.angular_velocity_rad_per_s.col(owner).cross(arm);
    const bool is_plane = w < planes;
    const Vector3 wall_velocity = is_plane ? Vector3::Zero() : blade_speed;
    const double wall_temperature =
        is_plane ? config.planes[w].temperature_k : config.blade->temperature_k;
    const int wall_material = is_plane ? config.planes[w].material : config.blade->material;
    const ContactGeometry geometry{near.normal, overlap, velocity - wall_velocity, r,
                                   0.5 * (bodies.temperature_k[owner] + wall_temperature)};
    if (!Law::evaluate(geometry, pair_table(wall_material, spheres.material[s]), settings, history,
                       result))
      continue;
    spheres.force_n.col(s) += result.force_on_b_n;
    spheres.torque_n_m.col(s) += arm.cross(result.force_on_b_n);
    wall_force_n[w] -= result.force_on_b_n;
    note_contact(overlap, r, s);
  }
  reduce_onto_bodies();
}

void Simulation::Impl::reduce_onto_bodies() {
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    Vector3 force = bodies.mass_kg[i] * config.gravity_m_per_s2;
    Vector3 torque = Vector3::Zero();
    const int first = bodies.first_sphere[i];
    for (int s = first; s < first + bodies.sphere_count[i]; ++s) {
      force += spheres.force_n.col(s);
      torque +=
          spheres.torque_n_m.col(s) +
          (spheres.position_m.col(s) - bodies.position_m.col(i)).cross(spheres.force_n.col(s));
    }
    bodies.force_n.col(i) = force;
    bodies.torque_n_m.col(i) = torque;
  }
}

void Simulation::Impl::select_contact_law() {
  contact::with_contact_law(
      config.models, [this]<class Law>() { compute_forces = &Impl::compute_forces_with<Law>; });
}

}  // namespace powderdem
