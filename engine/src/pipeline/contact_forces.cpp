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
  // The scatter wherever the pairs would run on one thread anyway (a team of one, or too few
  // pairs to split): the same sums without storing and re-reading the loads.
  pair_loads_in_spheres = team_size(team, static_cast<std::int64_t>(pairs.size())) == 1;
  if (pair_loads_in_spheres) {
    spheres.force_n.setZero();
    spheres.torque_n_m.setZero();
    evaluate_pair_contacts<Law>(inputs, pairs, pair_history, pair_results,
                                SphereSums{pair_results, spheres.force_n, spheres.torque_n_m});
    slot_loads_current = false;
  } else {
    // The slots hold zeros for every pair not touching; after serial steps, which leave them
    // alone, that holds again only once they are cleared.
    if (!slot_loads_current) {
      pair_results.force_n.setZero();
      pair_results.torque_n_m.setZero();
      slot_loads_current = true;
    }
    evaluate_pair_contacts<Law>(inputs, pairs, pair_history, pair_results,
                                SlotLoads{incidence, pair_results});
  }
  evaluate_wall_contacts<Law>(inputs, wall_candidates, walls, wall_history, wall_results);
}

void Simulation::Impl::reduce_contacts() {
  reduce_contacts_onto_bodies(incidence, pair_results, wall_results, config.gravity_m_per_s2,
                              pair_loads_in_spheres, spheres, bodies, team);
  contacts = summarise_contacts(pairs, pair_results, wall_candidates, wall_results,
                                spheres.radius_m, walls.size(), team);
}

void Simulation::Impl::select_contact_law() {
  contact::with_contact_law(config.models,
                            [this]<class Law>() { contact_pass = &Impl::contact_pass_with<Law>; });
}

}  // namespace powderdem
