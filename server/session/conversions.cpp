#include "session/conversions.hpp"

#include <string>

namespace powderdem::server {

v1::Diagnostics to_proto(const Diagnostics& d) {
  v1::Diagnostics out;
  out.set_time_s(d.time_s);
  out.set_step(d.step);
  out.set_phase(std::string(phase_name(d.phase)));
  out.set_body_count(d.body_count);
  out.set_kinetic_energy_j(d.kinetic_energy_j);
  out.set_contact_count(d.contact_count);
  out.set_max_overlap_ratio(d.max_overlap_ratio);
  out.set_max_speed_m_per_s(d.max_speed_m_per_s);
  out.set_mean_temperature_k(d.mean_temperature_k);
  out.set_blade_front_x_m(d.blade_front_x_m);
  out.set_removed_past_end(d.removed_past_end);
  out.set_removed_outside(d.removed_outside);
  out.set_neighbor_rebuilds(d.neighbor_rebuilds);
  for (const WallLoad& load : d.wall_loads) {
    v1::WallLoad& wall = *out.add_wall_loads();
    wall.set_name(load.name);
    wall.mutable_force_n()->set_x(load.force_n.x());
    wall.mutable_force_n()->set_y(load.force_n.y());
    wall.mutable_force_n()->set_z(load.force_n.z());
  }
  return out;
}

}  // namespace powderdem::server
