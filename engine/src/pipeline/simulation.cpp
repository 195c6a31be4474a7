#include "powderdem/simulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "integrate/velocity_verlet.hpp"
#include "pipeline/simulation_impl.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/parallel.hpp"

namespace powderdem {
namespace {

double largest_diameter_m(const SimulationConfig& config) {
  double largest = 0.0;
  for (const Population& p : config.populations) largest = std::max(largest, p.diameter_max_m);
  return largest;
}

}  // namespace

// ------------------------------------------------------------------ set-up

void Simulation::Impl::derive_parameters() {
  box = PeriodicBox(config.domain);
  pair_table = contact::MaterialPairTable(config.materials);
  time_step = estimate_time_step(config);
  dt_s = time_step.dt_s;
  settings.modulus_floor_fraction = config.models.modulus_floor_fraction;
  settings.rolling = config.models.rolling_resistance.value_or(RollingResistance{});
  const double largest_diameter = largest_diameter_m(config);
  skin_m = config.skin_m > 0.0 ? config.skin_m : 0.1 * largest_diameter;
  adhesion_reach_m = contact::adhesion_reach_m(config, largest_diameter);
  select_contact_law();

  const double substrate_z = substrate_z_m(config);
  if (!config.blade) {
    blade.reset();
  } else if (blade) {
    blade->respecify(*config.blade, substrate_z);
  } else {
    blade.emplace(*config.blade, substrate_z);
  }
  if (blade) blade->set_released(!config.phases || phase_state.blade_released);
  walls.clear();
  wall_names.clear();
  for (const PlaneWall& plane : config.planes) {
    walls.push_back(plane_wall(plane));
    wall_names.push_back(plane.name);
  }
  if (blade) {
    walls.push_back(blade->wall(time_s));
    wall_names.push_back("blade");
  }
  configure_heat();
  derive_phase_sequence();
  build_stages();
}

void Simulation::Impl::add_bodies(const std::vector<NewParticle>& particles) {
  const Eigen::Index n = static_cast<Eigen::Index>(particles.size());
  Eigen::Index sphere_total = 0;
  for (const NewParticle& p : particles) {
    sphere_total += p.shape < 0
                        ? 1
                        : static_cast<Eigen::Index>(
                              config.populations[p.population].shapes[p.shape].sphere_count());
  }
  resize_fields(bodies, n);
  resize_fields(spheres, sphere_total);
  std::int32_t next_sphere = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const NewParticle& p = particles[i];
    const Population& population = config.populations[p.population];
    const int material = population.material;
    const double density = config.materials[material].density_kg_per_m3;
    const double r = p.radius_m;
    const double mass = density * 4.0 / 3.0 * units::pi * r * r * r;
    bodies.id[i] = next_id++;
    bodies.population[i] = p.population;
    bodies.position_m.col(i) = p.position_m;
    bodies.velocity_m_per_s.col(i) = p.velocity_m_per_s;
    bodies.angular_velocity_rad_per_s.col(i) = p.angular_velocity_rad_per_s;
    bodies.force_n.col(i).setZero();
    bodies.torque_n_m.col(i).setZero();
    bodies.mass_kg[i] = mass;
    bodies.shape[i] = p.shape;
    bodies.equivalent_radius_m[i] = r;
    bodies.orientation.col(i) << p.orientation.w(), p.orientation.x(), p.orientation.y(),
        p.orientation.z();
    bodies.temperature_k[i] = p.temperature_k;
    bodies.first_sphere[i] = next_sphere;
    if (p.shape < 0) {
      bodies.principal_inertia_kg_m2.col(i).setConstant(0.4 * mass * r * r);
      bodies.sphere_count[i] = 1;
      spheres.owner[next_sphere] = static_cast<std::int32_t>(i);
      spheres.material[next_sphere] = material;
      spheres.radius_m[next_sphere] = r;
      spheres.offset_m.col(next_sphere).setZero();
      ++next_sphere;
      continue;
    }
    // The shape is given at an equivalent diameter of 1 m: lengths scale with d, the inertia
    // with rho d^5. The mass is the clump's own (its volume is that of the equivalent sphere).
    const ClumpShape& shape = population.shapes[p.shape];
    const double d = 2.0 * r;
    bodies.principal_inertia_kg_m2.col(i) =
        density * std::pow(d, 5) * shape.principal_inertia_per_density;
    bodies.sphere_count[i] = static_cast<std::int32_t>(shape.sphere_count());
    for (std::size_t u = 0; u < shape.sphere_count(); ++u) {
      spheres.owner[next_sphere] = static_cast<std::int32_t>(i);
      spheres.material[next_sphere] = material;
      spheres.radius_m[next_sphere] = d * shape.sphere_radius[u];
      spheres.offset_m.col(next_sphere) = d * shape.sphere_offset[u];
      ++next_sphere;
    }
  }
}

void Simulation::Impl::start() {
  team = resolve_threads(threads);
  rebuild_contacts();  // gathers the sphere state itself
  run_contact_pass();
  reduce_contacts(false);
  check_overlap();
  if (heat) heat->books.initial_content_j = heat_content_j();
  arm_energy_guard();
}

// ------------------------------------------------------------------ Simulation

Simulation::Simulation(SimulationConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->add_bodies(insert_particles(impl_->config, impl_->insertion));
  impl_->start();
  impl_->begin_phases();
}

Simulation::Simulation(SimulationConfig config, const StateArchive& state)
    : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->restore(state);
  impl_->arm_energy_guard();
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step(std::int64_t steps) {
  if (!impl_->failure.empty())
    throw SimulationFailure(impl_->failure, impl_->failure_body, impl_->time_s);
  for (std::int64_t k = 0; k < steps && !impl_->done(); ++k) impl_->advance();
}

const SimulationConfig& Simulation::config() const { return impl_->config; }
double Simulation::time_s() const { return impl_->time_s; }
std::int64_t Simulation::step_index() const { return impl_->step; }
double Simulation::dt_s() const { return impl_->dt_s; }
Phase Simulation::phase() const { return impl_->phase(); }
const std::vector<Phase>& Simulation::phases() const { return impl_->phase_sequence; }
const std::vector<PhaseTransition>& Simulation::phase_transitions() const {
  return impl_->phase_state.log;
}
std::int64_t Simulation::steps_until_phase_may_change() const {
  return impl_->steps_until_phase_may_change();
}
double Simulation::blade_front_x_m() const { return impl_->blade_x_m(); }
bool Simulation::finished() const { return impl_->finished_by_time() || impl_->done(); }
const TimeStepEstimate& Simulation::time_step() const { return impl_->time_step; }
const BodyArrays& Simulation::bodies() const { return impl_->bodies; }
const SphereArrays& Simulation::spheres() const { return impl_->spheres; }
const InsertionReport& Simulation::insertion_report() const { return impl_->insertion; }

Diagnostics Simulation::diagnostics() const {
  const Impl& s = *impl_;
  Diagnostics d;
  d.time_s = s.time_s;
  d.step = s.step;
  d.phase = s.phase();
  d.phase_start_time_s = s.phase_state.log.back().time_s;
  d.kinetic_energy_ratio = s.phase_state.kinetic_energy_ratio;
  d.temperature_rate_k_per_s = s.phase_state.temperature_rate_k_per_s;
  d.body_count = s.bodies.size();
  for (Eigen::Index i = 0; i < s.bodies.size(); ++i) {
    d.kinetic_energy_j += kinetic_energy_j(s.bodies, i);
    d.max_speed_m_per_s = std::max(d.max_speed_m_per_s, s.bodies.velocity_m_per_s.col(i).norm());
  }
  if (s.bodies.size() > 0) {
    d.mean_temperature_k = s.bodies.temperature_k.mean();
    d.min_temperature_k = s.bodies.temperature_k.minCoeff();
    d.max_temperature_k = s.bodies.temperature_k.maxCoeff();
  }
  d.contact_count = s.contacts.contact_count;
  d.max_overlap_ratio = s.contacts.max_overlap_ratio;
  d.blade_front_x_m = s.blade_x_m();
  d.removed_past_end = s.removed_past_end;
  d.removed_outside = s.removed_outside;
  d.neighbor_rebuilds = s.rebuilds;
  for (std::size_t w = 0; w < s.contacts.wall_force_n.size(); ++w) {
    d.wall_loads.push_back({s.wall_names[w], s.contacts.wall_force_n[w]});
  }
  if (s.heat) {
    const thermal::ThermalState& h = *s.heat;
    HeatDiagnostics& out = d.heat.emplace();
    for (std::size_t w = 0; w < d.wall_loads.size(); ++w) {
      d.wall_loads[w].heat_flow_w = h.books.wall_heat_flow_w[w];
      d.wall_loads[w].heat_in_j = h.books.wall_heat_in_j[w];
      out.heat_from_walls_j += h.books.wall_heat_in_j[w];
    }
    if (h.substrate_wall >= 0) out.substrate_heat_flow_w = h.books.wall_heat_flow_w[h.substrate_wall];
    out.heat_content_j = s.heat_content_j();
    out.initial_heat_content_j = h.books.initial_content_j;
    out.heat_from_ambient_j = h.books.ambient_heat_in_j;
    out.heat_removed_j = h.books.removed_heat_j;
    out.max_rate_per_s = h.max_rate_per_s;
    out.updates = h.updates;
    out.substeps = h.substeps;
    out.mechanics_frozen = h.frozen.active;
    out.frozen_steps = h.frozen.frozen_steps;
    out.freezes = h.frozen.freezes;
  }
  return d;
}

void Simulation::update_parameters(const SimulationConfig& updated) {
  const SimulationConfig& current = impl_->config;
  auto same_box = [](const Domain& x, const Domain& y) {
    return x.lower_m == y.lower_m && x.upper_m == y.upper_m && x.periodic_x == y.periodic_x &&
           x.periodic_y == y.periodic_y && x.removal_x_m == y.removal_x_m;
  };
  if (!same_box(current.domain, updated.domain))
    throw ConfigError("domain", "cannot change during a run");
  if (updated.materials.size() != current.materials.size()) {
    throw ConfigError("materials", "materials cannot be added or removed during a run");
  }
  if (updated.planes.size() != current.planes.size())
    throw ConfigError("walls", "walls cannot be added or removed during a run");
  for (std::size_t w = 0; w < updated.planes.size(); ++w) {
    if (updated.planes[w].point_m != current.planes[w].point_m ||
        updated.planes[w].normal != current.planes[w].normal) {
      throw ConfigError("walls[" + std::to_string(w) + "]",
                        "a wall's position cannot change during a run");
    }
  }
  if (updated.blade.has_value() != current.blade.has_value())
    throw ConfigError("blade", "the blade cannot be added or removed during a run");
  if (updated.blade && updated.blade->start_x_m != current.blade->start_x_m) {
    throw ConfigError("blade.start_x_m", "the blade's start position cannot change during a run");
  }
  if (updated.populations.size() != current.populations.size()) {
    throw ConfigError("populations", "populations cannot change during a run");
  }
  if (updated.heat.has_value() != current.heat.has_value()) {
    throw ConfigError("heat", "heat transfer cannot be switched on or off during a run");
  }
  if (updated.phases.has_value() != current.phases.has_value()) {
    throw ConfigError("phases", "the phases block cannot be added or removed during a run");
  }
  for (std::size_t p = 0; p < updated.populations.size(); ++p) {
    const Population& a = updated.populations[p];
    const Population& b = current.populations[p];
    if (a.material != b.material || a.diameter_min_m != b.diameter_min_m ||
        a.diameter_max_m != b.diameter_max_m) {
      throw ConfigError("populations[" + std::to_string(p) + "]",
                        "a population's size and material cannot change during a run");
    }
  }
  // The lists depend on the skin, the adhesive reach and the blade's shape; a change to anything
  // else (end time, cadence, friction, ...) leaves them, and the run's summation order, alone.
  const double skin_before = impl_->skin_m;
  const double reach_before = impl_->adhesion_reach_m;
  auto blade_shape = [](const std::optional<Blade>& b) {
    return b ? std::array<double, 3>{b->gap_m, b->thickness_m, b->height_m}
             : std::array<double, 3>{};
  };
  const bool blade_reshaped = blade_shape(updated.blade) != blade_shape(current.blade);
  // Refused before anything changes, so that a refused change leaves the run as it was.
  contact::adhesion_reach_m(updated, largest_diameter_m(updated));
  // A change may end the conditions mechanics froze under: they resume, and may freeze again.
  impl_->thaw();
  // Rolling springs are kept only while rolling resistance is on: switched on, it starts afresh.
  const bool rolling_changed = contact::rolling_resistance_on(current.models) !=
                               contact::rolling_resistance_on(updated.models);
  SimulationConfig next = updated;
  next.insertions = current.insertions;  // already carried out
  impl_->config = std::move(next);
  impl_->derive_parameters();
  if (rolling_changed) impl_->reset_rolling_springs();
  if (blade_reshaped || impl_->skin_m != skin_before || impl_->adhesion_reach_m != reach_before) {
    impl_->lists_stale = true;
  }
  impl_->arm_energy_guard();  // gravity, moduli or damping may have changed the energy's books
  impl_->update_phases();     // an end time, a start time or a criterion may have moved
}

StateArchive Simulation::save_state() const { return impl_->save(); }

void Simulation::set_profiling(bool on) {
  impl_->profiling = on;
  if (on) impl_->build_stages();  // starts the profile afresh
}

std::vector<StageTime> Simulation::stage_profile() const { return impl_->profile; }

LoadBalance Simulation::load_balance() const {
  if (impl_->pair_loads_in_spheres) return {};  // the last pass ran on one thread
  return {impl_->pass_balance.shares(), impl_->pass_balance.moves()};
}

void Simulation::set_threads(int threads) {
  if (threads < 0 || threads > kMaxThreads) {
    throw ConfigError("threads", "must be in [0, " + std::to_string(kMaxThreads) +
                                     "] (0: all cores), got " + std::to_string(threads));
  }
  impl_->threads = threads;
}
int Simulation::threads() const { return resolve_threads(impl_->threads); }

}  // namespace powderdem
