#include "pipeline/simulation_impl.hpp"

namespace powderdem {

ContactInputs Simulation::Impl::contact_inputs() const {
  return {spheres.position_m,
          spheres.velocity_m_per_s,
          spheres.radius_m,
          spheres.owner,
          spheres.material,
          bodies.angular_velocity_rad_per_s,
          bodies.temperature_k,
          pair_table,
          settings,
          dt_s,
          adhesion_reach_m,
          team};
}

template <class Law>
void Simulation::Impl::contact_pass_with() {
  const ContactInputs inputs = contact_inputs();
  evaluate_pair_contacts<Law>(inputs, pairs, pair_history, pair_results);
  evaluate_wall_contacts<Law>(inputs, wall_candidates, walls, wall_history, wall_results);
}

void Simulation::Impl::reduce_contacts() {
  gather_sphere_loads(incidence, pair_results, wall_results, spheres.force_n, spheres.torque_n_m,
                      team);
  reduce_onto_bodies(spheres, config.gravity_m_per_s2, bodies, team);
  contacts = summarise_contacts(pairs, pair_results, wall_candidates, wall_results,
                                spheres.radius_m, walls.size(), team);
}

void Simulation::Impl::select_contact_law() {
  contact::with_contact_law(config.models,
                            [this]<class Law>() { contact_pass = &Impl::contact_pass_with<Law>; });
}

}  // namespace powderdem
