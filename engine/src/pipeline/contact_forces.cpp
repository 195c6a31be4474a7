#include <array>

#include "integrate/velocity_verlet.hpp"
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
          adhesion_reach_m};
}

template <class Law>
void Simulation::Impl::contact_pass_with() {
  const ContactInputs inputs = contact_inputs();
  const PairContacts pair_contacts{pairs, pair_history, pair_rolling.data(), pair_results};
  const WallContacts wall_contacts{wall_candidates, walls, wall_history, wall_rolling.data(),
                                   wall_results};
  const int chunks =
      chunk_count(team, static_cast<std::int64_t>(pairs.size() + wall_candidates.size()));
  // The scatter wherever the pass runs on one thread anyway (a team of one, or too few contacts
  // to split): the same sums without storing and re-reading the loads.
  pair_loads_in_spheres = chunks == 1;
  pair_scans.assign(static_cast<std::size_t>(chunks), OverlapScan{});
  // The spheres' sums start from zeros: the gather cleared them (or start()).
  if (pair_loads_in_spheres) {
    const std::array<std::int64_t, 2> whole_list{0, static_cast<std::int64_t>(pairs.size())};
    evaluate_contacts<Law>(inputs, pair_contacts, wall_contacts,
                           SphereSums{pair_results, spheres.force_n, spheres.torque_n_m},
                           pair_scans, whole_list, pass_balance);
    slot_loads_current = false;
  } else {
    // The slots hold zeros for every pair not touching; after serial steps, which leave them
    // alone, that holds again only once they are cleared.
    if (!slot_loads_current) {
      pair_results.force_n.setZero();
      pair_results.torque_n_m.setZero();
      slot_loads_current = true;
    }
    if (sphere_chunks.chunks != chunks) sort_sphere_chunks(chunks);
    const bool moved = evaluate_contacts<Law>(
        inputs, pair_contacts, wall_contacts,
        SlotLoads{incidence, pair_results, sphere_chunks, spheres.force_n, spheres.torque_n_m},
        pair_scans, sphere_chunks.pair_first, pass_balance);
    // The reductions still read the loads where this pass put them; the next pass (or the heat
    // stage) sorts the spheres for the new split.
    if (moved) sphere_chunks.chunks = 0;
  }
}

// The split of the bodies for the loops around the contact pass (the kick, drift and gather, and
// the reductions): by the pass's shares where they are for as many chunks (the pass's last split
// of that count), so that a thread the pass found slower gets fewer bodies too; else equal
// chunks. Two other rules were worse (docs/benchmarks.md, "Eighth pass"): timed on their own,
// these short loops' rates depended more on whose data a thread read than on its speed, and their
// splits swung from window to window; split where the pass's chunks of pairs start, a settling
// bed's bodies fell unevenly, as its pairs bunch along the traversal. Any split gives the same
// bits: each body is integrated and reduced on its own.
const std::vector<std::int64_t>& Simulation::Impl::split_bodies() {
  const std::int64_t body_count = bodies.size();
  const int chunks = chunk_count(team, body_count);
  body_first.resize(static_cast<std::size_t>(chunks) + 1);
  if (static_cast<int>(pass_balance.shares().size()) == chunks) {
    pass_balance.split_alike(body_count, body_first);
    return body_first;
  }
  for (int c = 0; c <= chunks; ++c) body_first[c] = chunk_range(body_count, c, chunks).begin;
  return body_first;
}

// The loads onto spheres and bodies, each body then given its second half kick when
// `then_kick`, and the diagnostics summed from the pass's scans: one parallel region. The
// diagnostics' scan runs in list order on one thread: on the first chunk, after its bodies, while
// the other chunks reduce theirs. On two threads those took longer (docs/benchmarks.md, "Eleventh
// pass"): most of the spheres whose loads are in slots lie just past the pass's split.
void Simulation::Impl::reduce_contacts(bool then_kick) {
  const ContactLoads loads{incidence, pair_results, wall_results, sphere_chunks};
  const std::vector<std::int64_t>& first_body = split_bodies();
  const double half_dt_s = 0.5 * dt_s;
  auto reduce_bodies = [&]<bool kOneSphereEach, bool kEverySphereSummed>(IndexRange range) {
    if constexpr (kOneSphereEach) {
      if (then_kick) {
        if constexpr (!kEverySphereSummed) sum_split_sphere_loads(loads, spheres, range);
        reduce_and_kick_spheres(config.gravity_m_per_s2, spheres, bodies, range, half_dt_s);
        return;
      }
    }
    for (std::int64_t i = range.begin; i < range.end; ++i) {
      reduce_onto_body<kOneSphereEach, kEverySphereSummed>(loads, config.gravity_m_per_s2, spheres,
                                                           bodies, i);
    }
    if (then_kick) {
      for (std::int64_t i = range.begin; i < range.end; ++i) half_kick_body(bodies, half_dt_s, i);
    }
  };
  auto reduce = [&]<bool kOneSphereEach, bool kEverySphereSummed>() {
    for_each_split_chunk(first_body, [&](int chunk, IndexRange bodies_range) {
      reduce_bodies.template operator()<kOneSphereEach, kEverySphereSummed>(bodies_range);
      if (chunk == 0) {
        summarise_contacts(pair_scans, wall_candidates, wall_results, spheres.radius_m,
                           walls.size(), contacts);
      }
    });
  };
  auto reduce_summed = [&]<bool kOneSphereEach>() {
    if (pair_loads_in_spheres) {
      reduce.template operator()<kOneSphereEach, true>();
    } else {
      reduce.template operator()<kOneSphereEach, false>();
    }
  };
  // Not merely one sphere per body: a clump of one sphere off its centre has an arm.
  if (every_body_a_sphere()) {
    reduce_summed.template operator()<true>();
  } else {
    reduce_summed.template operator()<false>();
  }
}

void Simulation::Impl::select_contact_law() {
  contact::with_contact_law(config.models,
                            [this]<class Law>() { contact_pass = &Impl::contact_pass_with<Law>; });
}

}  // namespace powderdem
