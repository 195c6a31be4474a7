// The thermal stage: heat flows per contact, per radiation pair and per sphere, summed per body
// in a fixed order, then the explicit update T_i += dt Q_i / (m_i c). Also the frozen-mechanics
// mode, in which this stage runs alone on the contact network of the last mechanical step.

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "contact/modulus_kernel.hpp"
#include "core/branchless.hpp"
#include "core/parallel_for.hpp"
#include "pipeline/simulation_impl.hpp"
#include "thermal/heat_kernels.hpp"

namespace powderdem {
namespace thermal {

HeatTables::HeatTables(const SimulationConfig& config)
    : materials(static_cast<int>(config.materials.size())) {
  std::vector<double> corrected;
  for (const Material& m : config.materials) {
    corrected.push_back(corrected_conductivity(m.thermal_conductivity_w_per_m_k,
                                               m.youngs_modulus_pa, m.physical_youngs_modulus_pa));
  }
  for (int a = 0; a < materials; ++a) {
    for (int b = 0; b < materials; ++b) {
      pair_conductivity_w_per_m_k.push_back(contact_conductivity(corrected[a], corrected[b]));
      pair_emissivity.push_back(
          0.5 * (config.materials[a].emissivity + config.materials[b].emissivity));
    }
  }
  for (const Population& p : config.populations) {
    population_material.push_back(config.materials[p.material]);
    std::vector<double> ratios{4.0 * units::pi};
    for (const ClumpShape& shape : p.shapes) ratios.push_back(4.0 * shape.surface_area);
    area_per_radius_sq.push_back(std::move(ratios));
  }
}

}  // namespace thermal

namespace {

// The explicit update is split once dt x (largest rate) exceeds this (stability needs <= 1).
constexpr double kThermalStabilityMargin = 0.5;
// An update that would need more parts than this fails the run instead of stalling it.
constexpr double kMaxThermalParts = 1e4;

}  // namespace

void Simulation::Impl::configure_heat() {
  if (!config.heat) {
    heat.reset();
    return;
  }
  if (!heat) heat.emplace();
  thermal::ThermalState& h = *heat;
  const HeatTransfer& rule = *config.heat;
  const bool same_reach =
      rule.radiation_cutoff_diameters == h.settings.radiation_cutoff_diameters &&
      rule.radiation_skin_diameters == h.settings.radiation_skin_diameters &&
      rule.reference_diameter_m == h.settings.reference_diameter_m;
  h.settings = rule;
  h.tables = thermal::HeatTables(config);
  h.substrate_wall = !config.planes.empty() && config.planes.front().name == "substrate" ? 0 : -1;
  h.books.wall_heat_in_j.resize(walls.size(), 0.0);
  h.books.wall_heat_flow_w.resize(walls.size(), 0.0);
  // A change that leaves the list's reach alone (the update interval, say) keeps the list, a
  // search of tens of milliseconds on a large bed; materials and walls may have changed.
  h.active_selected = false;
  if (!same_reach) {
    h.radiation_listed = false;
  } else if (h.radiation_listed) {
    derive_radiation_coefficients();
  }
}

double Simulation::Impl::body_heat_capacity_j_per_k(std::int64_t i) const {
  const Material& m = heat->tables.population_material[bodies.population[i]];
  const double c = heat->settings.latent_heat
                       ? thermal::apparent_heat_capacity_j_per_kg_k(
                             m.heat_capacity_j_per_kg_k, m.latent_heat_j_per_kg,
                             bodies.temperature_k[i], m.melting_temperature_k, m.transition_width_k)
                       : m.heat_capacity_j_per_kg_k;
  return bodies.mass_kg[i] * c;
}

double Simulation::Impl::body_heat_content_j(std::int64_t i) const {
  const Material& m = heat->tables.population_material[bodies.population[i]];
  double per_kg = m.heat_capacity_j_per_kg_k * bodies.temperature_k[i];
  if (heat->settings.latent_heat) {
    per_kg += m.latent_heat_j_per_kg * thermal::molten_fraction(bodies.temperature_k[i],
                                                                m.melting_temperature_k,
                                                                m.transition_width_k);
  }
  return bodies.mass_kg[i] * per_kg;
}

double Simulation::Impl::heat_content_j() const {
  double total = 0.0;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) total += body_heat_content_j(i);
  return total;
}

// Brings the temperatures to the end of mechanical step `through`, from where the last update left
// them.
void Simulation::Impl::update_heat_through(std::int64_t through) {
  const std::int64_t elapsed = through - heat->updated_through_step;
  heat->updated_through_step = through;
  if (elapsed > 0) heat_update(static_cast<double>(elapsed) * dt_s);
}

// The stage runs before the clock advances: it brings the temperatures to the end of this step.
void Simulation::Impl::update_heat() { update_heat_through(step + 1); }

// Pairs beyond the cut-off, or beyond where G is exactly 0, exchange nothing.
double Simulation::Impl::radiation_cutoff_m() const {
  const HeatTransfer& rule = heat->settings;
  return std::min(rule.radiation_cutoff_diameters, thermal::kShieldingReachDiameters) *
         rule.reference_diameter_m;
}

// The radiation list reaches the cut-off plus the skin.
double Simulation::Impl::radiation_reach_m() const {
  const HeatTransfer& rule = heat->settings;
  return radiation_cutoff_m() + rule.radiation_skin_diameters * rule.reference_diameter_m;
}

// The largest squared distance of a sphere from `reference_m`. A NaN position (which the state
// guard fails) counts as no move.
double Simulation::Impl::largest_move_sq_m2(const Eigen::Matrix3Xd& reference_m) const {
  auto move_sq = [&](std::int64_t s) {
    return (spheres.position_m.col(s) - reference_m.col(s)).squaredNorm();
  };
  std::vector<double> largest(static_cast<std::size_t>(chunk_count(team, spheres.size())), 0.0);
  const int chunks =
      parallel_chunks(team, spheres.size(), [&](int chunk, std::int64_t begin, std::int64_t end) {
        // Two running maxima, so that the chain of maxsd does not set the pace.
        double even = 0.0;
        double odd = 0.0;
        std::int64_t s = begin;
        for (; s + 1 < end; s += 2) {
          even = std::max(even, move_sq(s));
          odd = std::max(odd, move_sq(s + 1));
        }
        if (s < end) even = std::max(even, move_sq(s));
        largest[chunk] = std::max(even, odd);
      });
  return *std::max_element(largest.begin(), largest.begin() + chunks);
}

void Simulation::Impl::list_radiation_pairs() {
  thermal::ThermalState& h = *heat;
  h.active_selected = false;
  h.radiation.build(spheres.position_m, spheres.owner, box, radiation_reach_m(), team,
                    h.radiation_cells);
  h.radiation_listed = true;
  derive_radiation_coefficients();
}

// A re-sort or a removal renumbers the spheres: the radiation list follows instead of being
// searched afresh (which pairs it holds, within its reach, changes no result).
void Simulation::Impl::renumber_radiation(const std::vector<std::int32_t>& old_sphere) {
  thermal::ThermalState& h = *heat;
  h.radiation.renumber(old_sphere);
  derive_radiation_coefficients();
  h.active_selected = false;
}

void Simulation::Impl::follow_radiation_wraps() {
  thermal::ThermalState& h = *heat;
  if (h.radiation.follow_wraps(spheres.position_m, box)) h.active_selected = false;
}

bool Simulation::Impl::active_radiation_due(double moved_sq_m2) const {
  const thermal::ThermalState& h = *heat;
  const double half_skin = 0.5 * thermal::kActiveSkinDiameters * h.settings.reference_diameter_m;
  return !h.active_selected || moved_sq_m2 >= half_skin * half_skin;
}

void Simulation::Impl::select_active_radiation() {
  thermal::ThermalState& h = *heat;
  const double reach =
      radiation_cutoff_m() + thermal::kActiveSkinDiameters * h.settings.reference_diameter_m;
  h.active_radiation.select(h.radiation, spheres.position_m, reach, h.active_source_pair);
  // How far the list's reference lies from this one: a bound on the spheres' moves since the
  // list was built, for radiation_list_due.
  h.active_offset_from_list_m = std::sqrt(largest_move_sq_m2(h.radiation.reference_position_m));
  const auto count = static_cast<Eigen::Index>(h.active_source_pair.size());
  h.active_coefficient_w_per_k4.resize(count);
  for (Eigen::Index k = 0; k < count; ++k) {
    h.active_coefficient_w_per_k4[k] =
        h.radiation_pair_coefficient_w_per_k4[h.active_source_pair[k]];
  }
  h.substrate_candidates.clear();
  h.sphere_substrate_radiation_w.setZero(spheres.size());
  if (h.substrate_wall >= 0) {
    const Wall& substrate = walls[h.substrate_wall];
    for (Eigen::Index s = 0; s < spheres.size(); ++s) {
      if (wall_proximity(substrate, spheres.position_m.col(s)).distance < reach)
        h.substrate_candidates.push_back(static_cast<std::int32_t>(s));
    }
  }
  h.active_selected = true;
}

// sigma eps_uv (A_u + A_v)/2 per pair, A_u = (A_i/R_i^2) r_u^2; and each body's bound
// 4 T^3 x (its pairs' coefficients + sigma eps A_u of its spheres near the substrate).
void Simulation::Impl::derive_radiation_coefficients() {
  thermal::ThermalState& h = *heat;
  const thermal::HeatTables& tables = h.tables;
  auto radiating_area = [&](int s) {
    const int owner = spheres.owner[s];
    const double r = spheres.radius_m[s];
    return tables.area_ratio(bodies.population[owner], bodies.shape[owner]) * r * r;
  };
  const thermal::RadiationList& list = h.radiation;
  h.radiation_pair_coefficient_w_per_k4.resize(static_cast<Eigen::Index>(list.pairs.size()));
  h.body_radiation_bound_w_per_k4.setZero(bodies.size());
  for (std::size_t k = 0; k < list.pairs.size(); ++k) {
    const int a = list.pairs.a[k];
    const int b = list.pairs.b[k];
    const double coefficient = thermal::kStefanBoltzmann_w_per_m2_k4 *
                               tables.emissivity(spheres.material[a], spheres.material[b]) * 0.5 *
                               (radiating_area(a) + radiating_area(b));
    h.radiation_pair_coefficient_w_per_k4[static_cast<Eigen::Index>(k)] = coefficient;
    h.body_radiation_bound_w_per_k4[spheres.owner[a]] += 4.0 * coefficient;
    h.body_radiation_bound_w_per_k4[spheres.owner[b]] += 4.0 * coefficient;
  }
  if (h.substrate_wall < 0) return;
  const Wall& substrate = walls[h.substrate_wall];
  for (Eigen::Index s = 0; s < spheres.size(); ++s) {
    // The positions the list was built from: the same bound after a restart.
    if (wall_proximity(substrate, list.reference_position_m.col(s)).distance >=
        radiation_reach_m())
      continue;
    h.body_radiation_bound_w_per_k4[spheres.owner[s]] +=
        4.0 * thermal::kStefanBoltzmann_w_per_m2_k4 *
        tables.emissivity(substrate.material, spheres.material[s]) *
        radiating_area(static_cast<int>(s));
  }
}

// moved_sq_m2: the largest squared move of a sphere since the active pairs were selected.
bool Simulation::Impl::radiation_list_due(double moved_sq_m2) const {
  const thermal::ThermalState& h = *heat;
  if (!h.radiation_listed) return true;
  const std::int64_t interval = h.settings.radiation_list_interval;
  if (interval > 0) return h.radiation.updates_since_build >= interval;
  const double half_skin =
      0.5 * h.settings.radiation_skin_diameters * h.settings.reference_diameter_m;
  // A sphere is at most (its move since the selection) + (the selection's offset from the
  // list's reference) from where the list saw it: the list's own scan only once that bound,
  // shrunk for rounding, reaches half the skin.
  if (h.active_selected &&
      std::sqrt(moved_sq_m2) + h.active_offset_from_list_m < (1.0 - 1e-9) * half_skin)
    return false;
  return largest_move_sq_m2(h.radiation.reference_position_m) >= half_skin * half_skin;
}

// Every contact's and radiation pair's heat flow (one writer per slot or pair), in one parallel
// region.
void Simulation::Impl::evaluate_heat_flows() {
  thermal::ThermalState& h = *heat;
  const thermal::HeatTables& tables = h.tables;
  const auto pair_count = static_cast<std::int64_t>(pairs.size());
  const auto wall_count = static_cast<std::int64_t>(wall_candidates.size());
  const auto radiation_count = static_cast<std::int64_t>(h.active_radiation.size());
  const auto substrate_count =
      h.substrate_wall >= 0 ? static_cast<std::int64_t>(h.substrate_candidates.size()) : 0;
  const bool conduction = h.settings.conduction;
  const bool radiation = h.settings.radiation;
  const double d50 = h.settings.reference_diameter_m;
  const double cutoff = radiation_cutoff_m();
  const thermal::RadiationInputs radiation_inputs{spheres.position_m,
                                                  h.sphere_fourth_power_k4,
                                                  h.active_coefficient_w_per_k4,
                                                  h.shielding,
                                                  d50,
                                                  cutoff};
  // The contact slots hold zeros between updates (the per-body sums clear what they read), so
  // only the touching pairs write theirs; every wall contact and radiation pair is written below,
  // zeros for those that exchange nothing.
  if (conduction) {
    if (h.pair_slot_heat_w.size() != 2 * pair_count) {
      h.pair_slot_heat_w.setZero(2 * pair_count);
      h.pair_slot_conductance_w_per_k.setZero(2 * pair_count);
    }
    h.touching_pair_scratch.resize(static_cast<std::size_t>(pair_count));
    h.wall_contact_heat_w.resize(wall_count);
  }
  if (radiation) h.radiation_pair_heat_w.resize(radiation_count);
  const Eigen::VectorXd& temperature = bodies.temperature_k;
  const int chunks =
      chunk_count(team, std::max({pair_count, wall_count, radiation_count, substrate_count}));
  const bool sphere_sums = conduction && spheres.size() == bodies.size();
  if (sphere_sums) {
    if (sphere_chunks.chunks != chunks) sort_sphere_chunks(chunks);
    if (h.sphere_conduction_heat_w.size() != spheres.size()) {
      h.sphere_conduction_heat_w.setZero(spheres.size());
      h.sphere_conductance_w_per_k.setZero(spheres.size());
    }
  }
  for_each_chunk(chunks, [&](int chunk) {
    if (conduction) {
      // Only the touching pairs exchange heat, about half of those listed, in no predictable
      // order: the chunk lists them first, a branch-free pass over the flags, and the law runs
      // on those alone. Every other pair adds an exact zero to its spheres' sums, whose slots
      // stay cleared (sum_body_heat clears each slot it reads).
      // Where spheres take sums, the pairs are split as the spheres were sorted for.
      const IndexRange range =
          sphere_sums ? sphere_chunks.pair_range(chunk) : chunk_range(pair_count, chunk, chunks);
      std::int32_t* touching_pairs = h.touching_pair_scratch.data() + range.begin;
      std::int64_t touching_count = 0;
      for (std::int64_t k = range.begin; k < range.end; ++k) {
        touching_pairs[touching_count] = static_cast<std::int32_t>(k);
        touching_count += pair_results.touching[k];
      }
      run_range(
          [&](std::int64_t j) POWDERDEM_LOOP_BODY {
            const std::int64_t k = touching_pairs[j];
            const std::int32_t slot_a = incidence.slot_of_a[k];
            const std::int32_t slot_b = incidence.slot_of_b[k];
            const int a = pairs.a[k];
            const int b = pairs.b[k];
            const int oa = spheres.owner[a];
            const int ob = spheres.owner[b];
            // Delta_ij: between the bodies' centres of mass, in the pair's periodic image.
            const double distance =
                (bodies.position_m.col(ob) + pairs.shift_m[k] - bodies.position_m.col(oa)).norm();
            const double conductance = thermal::conduction_conductance_w_per_k(
                tables.conductivity(spheres.material[a], spheres.material[b]),
                pair_results.contact_radius_m[k], distance);
            const double into_a = conductance * (temperature[ob] - temperature[oa]);
            if (sphere_sums && sphere_chunks.in_one_chunk[a]) {
              h.sphere_conduction_heat_w[a] += into_a;
              h.sphere_conductance_w_per_k[a] += conductance;
            } else {
              h.pair_slot_heat_w[slot_a] = into_a;
              h.pair_slot_conductance_w_per_k[slot_a] = conductance;
            }
            if (sphere_sums && sphere_chunks.in_one_chunk[b]) {
              h.sphere_conduction_heat_w[b] -= into_a;
              h.sphere_conductance_w_per_k[b] += conductance;
            } else {
              h.pair_slot_heat_w[slot_b] = -into_a;
              h.pair_slot_conductance_w_per_k[slot_b] = conductance;
            }
          },
          IndexRange{0, touching_count});
      run_range(
          [&](std::int64_t k) POWDERDEM_LOOP_BODY {
            if (!wall_results.touching[k]) {
              h.wall_contact_heat_w[k] = 0.0;
              return;
            }
            const int s = wall_candidates.sphere[k];
            const Wall& wall = walls[wall_candidates.wall[k]];
            const int owner = spheres.owner[s];
            // The wall is isothermal: Delta is from the body's centre of mass to the contact
            // point on the wall's surface, the body's half of a particle-particle path.
            const WallProximity near = wall_proximity(wall, spheres.position_m.col(s));
            const Vector3 contact_point = spheres.position_m.col(s) - near.distance * near.normal;
            const double distance = (contact_point - bodies.position_m.col(owner)).norm();
            const double conductance = thermal::conduction_conductance_w_per_k(
                tables.conductivity(wall.material, spheres.material[s]),
                wall_results.contact_radius_m[k], distance);
            h.wall_contact_heat_w[k] = conductance * (wall.temperature_k - temperature[owner]);
          },
          chunk_range(wall_count, chunk, chunks));
    }
    if (radiation) {
      const IndexRange range = chunk_range(radiation_count, chunk, chunks);
      thermal::radiation_pair_heat(h.active_radiation, radiation_inputs, range.begin, range.end,
                                   h.radiation_pair_heat_w.data());
      run_range(
          [&](std::int64_t k) POWDERDEM_LOOP_BODY {
            const int s = h.substrate_candidates[k];
            const Wall& substrate = walls[h.substrate_wall];
            const int owner = spheres.owner[s];
            // z_u: the height of the sphere's centre above the substrate.
            const double height = wall_proximity(substrate, spheres.position_m.col(s)).distance;
            const double r = spheres.radius_m[s];
            const double area = tables.area_ratio(bodies.population[owner], bodies.shape[owner]) *
                                r * r * h.shielding(height, d50);
            const double emissivity = tables.emissivity(substrate.material, spheres.material[s]);
            h.sphere_substrate_radiation_w[s] = value_where_below(
                thermal::radiated_w(emissivity, area, substrate.temperature_k, temperature[owner]),
                height, cutoff);
          },
          chunk_range(substrate_count, chunk, chunks));
    }
  });
}

// Q_i from its spheres' rows, the substrate's radiation to them, and convection, each sum in a
// fixed order; returns how fast body i relaxes towards its neighbours (the sum of its
// conductances over m_i c), for the stability scan.
// kOneSphereEach: every body is one sphere, sphere i (the loop over a body's spheres compiles
// away).
template <bool kOneSphereEach>
double Simulation::Impl::sum_body_heat(std::int64_t i) {
  thermal::ThermalState& h = *heat;
  const double temperature = bodies.temperature_k[i];
  double flow_w = 0.0;
  double conductance = 0.0;
  double substrate_w = 0.0;
  const int first = kOneSphereEach ? static_cast<int>(i) : bodies.first_sphere[i];
  const int count = kOneSphereEach ? 1 : bodies.sphere_count[i];
  for (int s = first; s < first + count; ++s) {
    if (h.settings.conduction) {
      if (kOneSphereEach && sphere_chunks.in_one_chunk[s]) {
        flow_w = h.sphere_conduction_heat_w[s];  // the slots' sum from 0: the same additions
        conductance = h.sphere_conductance_w_per_k[s];
        h.sphere_conduction_heat_w[s] = 0.0;
        h.sphere_conductance_w_per_k[s] = 0.0;
      } else {
        for (std::int32_t slot = incidence.pair_first[s]; slot < incidence.pair_first[s + 1];
             ++slot) {
          flow_w += h.pair_slot_heat_w[slot];
          conductance += h.pair_slot_conductance_w_per_k[slot];
          h.pair_slot_heat_w[slot] = 0.0;
          h.pair_slot_conductance_w_per_k[slot] = 0.0;
        }
      }
      for (std::int32_t k = incidence.wall_first[s]; k < incidence.wall_first[s + 1]; ++k) {
        flow_w += h.wall_contact_heat_w[k];
      }
    }
    if (h.settings.radiation) {
      flow_w = h.active_radiation.add_sphere_heat(s, h.radiation_pair_heat_w.data(), flow_w);
      if (h.substrate_wall >= 0) substrate_w += h.sphere_substrate_radiation_w[s];
    }
  }
  flow_w += substrate_w;
  double convection_w = 0.0;
  if (h.settings.convection) {
    const Material& m = heat->tables.population_material[bodies.population[i]];
    const double r = bodies.equivalent_radius_m[i];
    const double area = h.tables.area_ratio(bodies.population[i], bodies.shape[i]) * r * r;
    convection_w = thermal::convected_w(m.convection_coefficient_w_per_m2_k, area,
                                        h.settings.ambient_temperature_k, temperature);
    conductance += m.convection_coefficient_w_per_m2_k * area;
  }
  if (h.settings.radiation) {
    const double hottest = h.hottest_k;
    conductance += h.body_radiation_bound_w_per_k4[i] * hottest * hottest * hottest;
  }
  h.body_heat_w[i] = flow_w + convection_w;
  h.body_substrate_radiation_w[i] = substrate_w;
  h.body_convection_w[i] = convection_w;
  return conductance / body_heat_capacity_j_per_k(i);
}

void Simulation::Impl::heat_update(double step_s) {
  thermal::ThermalState& h = *heat;
  const Eigen::Index n = bodies.size();
  if (h.settings.radiation) {
    const double moved_sq_m2 = h.active_selected
                                   ? largest_move_sq_m2(h.active_radiation.reference_position_m)
                                   : std::numeric_limits<double>::infinity();
    if (radiation_list_due(moved_sq_m2)) list_radiation_pairs();
    ++h.radiation.updates_since_build;
    if (active_radiation_due(moved_sq_m2)) select_active_radiation();
  }
  h.body_heat_w.resize(n);
  h.body_substrate_radiation_w.resize(n);
  h.body_convection_w.resize(n);
  if (h.settings.radiation) h.sphere_fourth_power_k4.resize(spheres.size());
  const bool one_sphere_each = spheres.size() == n;  // every body has at least one
  // The first flows also take each body one whole step ahead, into a scratch vector, with the
  // first body that reaches its melting temperature (each chunk's first, the earliest chunk's
  // winning: the same body for any thread count): when the stability scan then asks for no
  // sub-steps, that is the update, without another pass over the bodies.
  h.one_step_temperature_k.resize(n);
  h.chunk_first_melted.assign(static_cast<std::size_t>(chunk_count(team, n)), n);
  bool whole_step = true;
  auto flows = [&] {
    if (h.settings.radiation) {
      // Per sphere, so that the radiation pass reads one value per side instead of two in a
      // dependent chain (sphere -> owner -> T).
      parallel_for(team, spheres.size(), [&](std::int64_t s) POWDERDEM_LOOP_BODY {
        const double t = bodies.temperature_k[spheres.owner[s]];
        h.sphere_fourth_power_k4[s] = (t * t) * (t * t);
      });
    }
    evaluate_heat_flows();
    h.chunk_max_rate_per_s.assign(static_cast<std::size_t>(chunk_count(team, n)), 0.0);
    const int chunks =
        parallel_chunks(team, n, [&](int chunk, std::int64_t begin, std::int64_t end) {
          double largest = 0.0;
          if (one_sphere_each) {
            for (std::int64_t i = begin; i < end; ++i)
              largest = max_or_nan(largest, sum_body_heat<true>(i));
          } else {
            for (std::int64_t i = begin; i < end; ++i)
              largest = max_or_nan(largest, sum_body_heat<false>(i));
          }
          h.chunk_max_rate_per_s[chunk] = largest;
          if (whole_step)
            h.chunk_first_melted[chunk] =
                advance_bodies(step_s, begin, end, h.one_step_temperature_k);
        });
    h.max_rate_per_s = 0.0;
    for (int chunk = 0; chunk < chunks; ++chunk)
      h.max_rate_per_s = max_or_nan(h.max_rate_per_s, h.chunk_max_rate_per_s[chunk]);
  };
  h.hottest_k = n > 0 ? bodies.temperature_k.maxCoeff() : 0.0;
  for (const Wall& wall : walls) h.hottest_k = std::max(h.hottest_k, wall.temperature_k);
  flows();
  // Explicit Euler is stable while dt x (largest rate) <= 1 (Gershgorin on the conductance
  // matrix); past half of that, the update is split into equal sub-steps on the same network.
  const double needed =
      std::max(1.0, std::ceil(step_s * h.max_rate_per_s / kThermalStabilityMargin));
  if (!(needed <= kMaxThermalParts)) {
    std::ostringstream what;
    what << "the thermal update needs " << needed << " sub-steps (more than " << kMaxThermalParts
         << "): heat flows at " << h.max_rate_per_s
         << " /s are far too fast for the update's step of " << step_s
         << " s (heat.interval_steps, or a heat capacity or conductivity out of proportion)";
    fail(what.str(), -1);
  }
  const auto parts = static_cast<std::int64_t>(needed);
  const double part_s = step_s / static_cast<double>(parts);
  whole_step = false;
  if (parts == 1) {
    bodies.temperature_k.swap(h.one_step_temperature_k);
    book_heat(step_s);
  } else {
    for (std::int64_t part = 0; part < parts; ++part) {
      if (part > 0) flows();
      // The last part finds the first molten body anew.
      const bool last = part + 1 == parts;
      parallel_chunks(team, n, [&](int chunk, std::int64_t begin, std::int64_t end) {
        const std::int64_t first_melted = advance_bodies(part_s, begin, end, bodies.temperature_k);
        if (last) h.chunk_first_melted[chunk] = first_melted;
      });
      book_heat(part_s);
    }
  }
  ++h.updates;
  h.substeps += parts - 1;
  const std::int64_t melted =
      *std::min_element(h.chunk_first_melted.begin(), h.chunk_first_melted.end());
  if (melted < n) fail_melted(melted);
}

// What crossed the boundary in this update, summed serially in list and body order (the same
// bits for any thread count).
void Simulation::Impl::book_heat(double step_s) {
  thermal::ThermalState& h = *heat;
  std::fill(h.books.wall_heat_flow_w.begin(), h.books.wall_heat_flow_w.end(), 0.0);
  if (h.settings.conduction) {
    for (std::size_t k = 0; k < wall_candidates.size(); ++k) {
      h.books.wall_heat_flow_w[wall_candidates.wall[k]] += h.wall_contact_heat_w[k];
    }
  }
  if (h.substrate_wall >= 0 && h.settings.radiation) {
    // In body order over the bodies near the substrate: every other body's share is exactly 0.
    double radiated = 0.0;
    int last_owner = -1;
    for (const std::int32_t s : h.substrate_candidates) {
      const int owner = spheres.owner[s];
      if (owner != last_owner) radiated += h.body_substrate_radiation_w[owner];
      last_owner = owner;
    }
    h.books.wall_heat_flow_w[h.substrate_wall] += radiated;
  }
  for (std::size_t w = 0; w < h.books.wall_heat_flow_w.size(); ++w) {
    h.books.wall_heat_in_j[w] += step_s * h.books.wall_heat_flow_w[w];
  }
  if (h.settings.convection) {
    double convected = 0.0;
    for (Eigen::Index i = 0; i < bodies.size(); ++i) convected += h.body_convection_w[i];
    h.books.ambient_heat_in_j += step_s * convected;
  }
}

// T_i + dt Q_i / (m_i c) for bodies [begin, end), into `to` (which may be the temperatures
// themselves); returns the first of them at or past its melting temperature, or the body count.
std::int64_t Simulation::Impl::advance_bodies(double step_s, std::int64_t begin, std::int64_t end,
                                              Eigen::VectorXd& to) {
  const thermal::ThermalState& h = *heat;
  std::int64_t first_melted = bodies.size();
  for (std::int64_t i = begin; i < end; ++i) {
    to[i] = bodies.temperature_k[i] + step_s * h.body_heat_w[i] / body_heat_capacity_j_per_k(i);
    if (first_melted == bodies.size() && !(to[i] < melting_temperature_k(i))) first_melted = i;
  }
  return first_melted;
}

double Simulation::Impl::melting_temperature_k(std::int64_t i) const {
  return heat->tables.population_material[bodies.population[i]].melting_temperature_k;
}

void Simulation::Impl::fail_melted(std::int64_t i) {
  const Material& m = heat->tables.population_material[bodies.population[i]];
  std::ostringstream what;
  what << "temperature " << bodies.temperature_k[i] << " K reached the melting temperature "
       << m.melting_temperature_k << " K of material '" << m.name
       << "': the solid contact model does not hold for molten powder";
  fail(what.str(), bodies.id[i]);
}

// ------------------------------------------------------------------ frozen mechanics

bool Simulation::Impl::blade_due() const {
  return blade && !blade->stopped() && blade->started(time_s + dt_s);
}

void Simulation::Impl::check_freeze() {
  thermal::FrozenState& f = heat->frozen;
  const FrozenMechanics& rule = *heat->settings.frozen_mechanics;
  const Eigen::Index n = bodies.size();
  const bool comparable = f.check_position_m.cols() == n && f.check_order == body_order;
  bool still = comparable && n > 0 && !blade_due() && freezing_allowed();
  if (still) {
    double kinetic = 0.0;
    double scale = 0.0;
    double smallest_diameter = std::numeric_limits<double>::infinity();
    double largest_move_sq = 0.0;
    const double g = config.gravity_m_per_s2.norm();
    for (Eigen::Index i = 0; i < n; ++i) {
      // Translational only: a sphere spinning about its contact normal (nothing resists that
      // twist) keeps its rotational energy for ever without moving the contact network.
      kinetic += 0.5 * bodies.mass_kg[i] * bodies.velocity_m_per_s.col(i).squaredNorm();
      scale += bodies.mass_kg[i] * g * 2.0 * bodies.equivalent_radius_m[i];
      smallest_diameter = std::min(smallest_diameter, 2.0 * bodies.equivalent_radius_m[i]);
      largest_move_sq = std::max(
          largest_move_sq, (bodies.position_m.col(i) - f.check_position_m.col(i)).squaredNorm());
    }
    const double move_limit = rule.displacement_ratio * smallest_diameter;
    still = kinetic <= rule.kinetic_energy_ratio * scale && largest_move_sq <= move_limit * move_limit;
  }
  f.check_position_m = bodies.position_m;
  f.check_order = body_order;
  if (still) freeze();
}

void Simulation::Impl::freeze() {
  thermal::FrozenState& f = heat->frozen;
  f.active = true;
  ++f.freezes;
  f.freeze_temperature_k = bodies.temperature_k;
  f.thermal_every_steps = frozen_update_interval();
  f.steps_to_update = f.thermal_every_steps;
}

void Simulation::Impl::thaw() {
  if (!heat || !heat->frozen.active) return;
  update_heat_through(step);
  heat->frozen.active = false;
  heat->frozen.check_position_m.resize(3, 0);  // the next check only takes a reference
}

// Mechanical steps per frozen thermal update: the fraction of the stability limit 1/rate, at most
// the stated maximum.
std::int64_t Simulation::Impl::frozen_update_interval() const {
  const FrozenMechanics& rule = *heat->settings.frozen_mechanics;
  double step_s = rule.max_thermal_step_s;
  if (heat->max_rate_per_s > 0.0)
    step_s = std::min(step_s, rule.thermal_step_fraction / heat->max_rate_per_s);
  return static_cast<std::int64_t>(std::clamp(std::floor(step_s / dt_s), 1.0, 1e15));
}

bool Simulation::Impl::thermal_softening_moved() const {
  const FrozenMechanics& rule = *heat->settings.frozen_mechanics;
  if (!config.models.thermal_softening) return false;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    const Material& m = heat->tables.population_material[bodies.population[i]];
    auto factor = [&](double t) {
      return contact::softening_factor(t, m.melting_temperature_k, m.transition_width_k,
                                       config.models.modulus_floor_fraction);
    };
    const double before = factor(heat->frozen.freeze_temperature_k[i]);
    if (std::abs(factor(bodies.temperature_k[i]) - before) > rule.modulus_change * before)
      return true;
  }
  return false;
}

// One step while frozen: the clock, and every thermal_every_steps steps a thermal update over
// that span; mechanics resume when the blade is due or softening has moved.
void Simulation::Impl::advance_frozen() {
  thermal::FrozenState& f = heat->frozen;
  advance_clock();
  ++f.frozen_steps;
  if (--f.steps_to_update == 0) {
    update_heat_through(step);
    f.thermal_every_steps = frozen_update_interval();
    f.steps_to_update = f.thermal_every_steps;
    if (thermal_softening_moved()) thaw();
  }
  update_phases();
  if (blade_due()) thaw();
}

}  // namespace powderdem
