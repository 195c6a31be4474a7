#include "powderdem/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "contact/contact_law.hpp"
#include "contact/material_pairs.hpp"
#include "geometry/periodic_box.hpp"
#include "geometry/walls.hpp"
#include "insertion/insertion.hpp"
#include "neighbor/cell_list.hpp"
#include "powderdem/errors.hpp"

namespace powderdem {

std::string_view phase_name(Phase phase) {
  switch (phase) {
    case Phase::kSettle: return "settle";
    case Phase::kSpread: return "spread";
    case Phase::kRelax: return "relax";
    case Phase::kRun: return "run";
  }
  return "run";
}

namespace {

using contact::ContactGeometry;
using contact::ContactHistory;
using contact::ContactResult;

// Contacts are keyed by stable identities, so their history survives re-ordering, removal and
// list rebuilds: a sphere is (body id, index within the body), a wall is its index.
struct ContactKey {
  std::uint64_t first;
  std::uint64_t second;
  auto operator<=>(const ContactKey&) const = default;
};

// Histories of the contacts alive at the last evaluation, sorted by key for the merge.
class HistoryCarry {
 public:
  void collect(const std::vector<ContactKey>& keys, const std::vector<ContactHistory>& history) {
    entries_.clear();
    for (std::size_t k = 0; k < keys.size(); ++k) {
      if (history[k].in_contact) entries_.push_back({keys[k], history[k]});
    }
    std::sort(entries_.begin(), entries_.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  }
  ContactHistory find(const ContactKey& key) const {
    const auto it = std::lower_bound(entries_.begin(), entries_.end(), key,
                                     [](const auto& entry, const ContactKey& k) { return entry.first < k; });
    return it != entries_.end() && it->first == key ? it->second : ContactHistory{};
  }

 private:
  std::vector<std::pair<ContactKey, ContactHistory>> entries_;
};

template <class Matrix>
std::vector<double> flatten(const Matrix& m) {
  return std::vector<double>(m.data(), m.data() + m.size());
}

// A contact list's keys and histories as two flat archive arrays.
void save_contacts(StateArchive& archive, const std::string& list, const std::vector<ContactKey>& keys,
                   const std::vector<ContactHistory>& history) {
  std::vector<std::int64_t>& identity = archive.integers[list + ".key_state"];
  std::vector<double>& state = archive.reals[list + ".history"];
  for (std::size_t k = 0; k < keys.size(); ++k) {
    identity.insert(identity.end(), {static_cast<std::int64_t>(keys[k].first), static_cast<std::int64_t>(keys[k].second),
                                     history[k].in_contact ? 1 : 0});
    const Vector3& spring = history[k].spring_n;
    state.insert(state.end(), {spring.x(), spring.y(), spring.z(), history[k].contact_radius_m});
  }
}

void load_contacts(const StateArchive& archive, const std::string& list, std::vector<ContactKey>& keys,
                   std::vector<ContactHistory>& history) {
  const auto identity = archive.integers.find(list + ".key_state");
  const auto state = archive.reals.find(list + ".history");
  if (identity == archive.integers.end() || state == archive.reals.end() ||
      state->second.size() / 4 != identity->second.size() / 3) {
    throw ConfigError("checkpoint", "missing or inconsistent contact list '" + list + "'");
  }
  const std::size_t count = identity->second.size() / 3;
  keys.resize(count);
  history.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const std::int64_t* id = &identity->second[3 * k];
    const double* h = &state->second[4 * k];
    keys[k] = {static_cast<std::uint64_t>(id[0]), static_cast<std::uint64_t>(id[1])};
    history[k].in_contact = id[2] != 0;
    history[k].spring_n = Vector3(h[0], h[1], h[2]);
    history[k].contact_radius_m = h[3];
  }
}

}  // namespace

struct Simulation::Impl {
  SimulationConfig config;
  PeriodicBox box;
  contact::MaterialPairTable pair_table;
  contact::ContactSettings settings;
  TimeStepEstimate time_step;
  double skin_m = 0.0;
  double adhesion_reach_m = 0.0;  // how far past touching an adhesive contact can persist
  void (Impl::*compute_forces)() = nullptr;

  BodyArrays bodies;
  SphereArrays spheres;
  std::int64_t next_id = 0;
  InsertionReport insertion;

  neighbor::CellList cells;
  neighbor::SpherePairs pairs;
  std::vector<ContactKey> pair_keys;
  std::vector<ContactHistory> pair_history;
  std::vector<std::int32_t> wall_sphere;
  std::vector<std::int32_t> wall_index;  // < planes.size(): a plane; == planes.size(): the blade
  std::vector<ContactKey> wall_keys;
  std::vector<ContactHistory> wall_history;
  Eigen::Matrix3Xd reference_position_m;  // sphere positions at the last rebuild
  double reference_blade_x_m = 0.0;
  bool lists_stale = true;

  double time_s = 0.0;
  std::int64_t step = 0;
  double blade_x_m = 0.0;
  std::int64_t removed_past_end = 0;
  std::int64_t removed_outside = 0;
  std::int64_t rebuilds = 0;
  std::int64_t contact_count = 0;
  double max_overlap_ratio = 0.0;
  std::int64_t max_overlap_body = -1;
  std::string failure;
  std::int64_t failure_body = -1;

  explicit Impl(SimulationConfig c) : config(std::move(c)) { derive_parameters(); }

  // ---------------------------------------------------------------- set-up

  void derive_parameters() {
    box = PeriodicBox(config.domain);
    pair_table = contact::MaterialPairTable(config.materials);
    time_step = estimate_time_step(config);
    settings.dt_s = time_step.dt_s;
    settings.modulus_floor_fraction = config.models.modulus_floor_fraction;
    double largest_diameter = 0.0;
    for (const Population& p : config.populations) largest_diameter = std::max(largest_diameter, p.diameter_max_m);
    skin_m = config.skin_m > 0.0 ? config.skin_m : 0.1 * largest_diameter;
    adhesion_reach_m = 0.0;
    if (config.models.adhesion == AdhesionModel::kJkr) {
      // xi_t grows as E* falls and R* grows: bound it with the floored modulus and a wall contact.
      for (int a = 0; a < pair_table.material_count(); ++a) {
        for (int b = 0; b < pair_table.material_count(); ++b) {
          const auto& p = pair_table(a, b);
          if (p.surface_energy_j_per_m2 <= 0.0) continue;
          const double softest = p.youngs_modulus_pa * (config.models.thermal_softening ? settings.modulus_floor_fraction : 1.0);
          adhesion_reach_m = std::max(adhesion_reach_m, contact::jkr_break_separation(0.5 * largest_diameter,
                                                                                      p.surface_energy_j_per_m2, softest));
        }
      }
    }
    contact::with_contact_law(config.models, [this]<class Law>() { compute_forces = &Impl::compute_forces_with<Law>; });
    if (config.blade && step == 0) blade_x_m = config.blade->start_x_m;
  }

  void add_bodies(const std::vector<NewParticle>& particles) {
    const Eigen::Index n = static_cast<Eigen::Index>(particles.size());
    bodies.resize(n);
    spheres.owner.resize(n);
    spheres.material.resize(n);
    spheres.radius_m.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const NewParticle& p = particles[i];
      const int material = config.populations[p.population].material;
      const double r = p.radius_m;
      const double mass = config.materials[material].density_kg_per_m3 * 4.0 / 3.0 * units::pi * r * r * r;
      bodies.id[i] = next_id++;
      bodies.population[i] = p.population;
      bodies.position_m.col(i) = p.position_m;
      bodies.velocity_m_per_s.col(i) = p.velocity_m_per_s;
      bodies.angular_velocity_rad_per_s.col(i) = p.angular_velocity_rad_per_s;
      bodies.mass_kg[i] = mass;
      bodies.moment_of_inertia_kg_m2[i] = 0.4 * mass * r * r;
      bodies.temperature_k[i] = p.temperature_k;
      bodies.first_sphere[i] = static_cast<std::int32_t>(i);
      bodies.sphere_count[i] = 1;
      spheres.owner[i] = static_cast<std::int32_t>(i);
      spheres.material[i] = material;
      spheres.radius_m[i] = r;
    }
    resize_sphere_work();
  }

  void resize_sphere_work() {
    const Eigen::Index n = spheres.size();
    spheres.position_m.resize(3, n);
    spheres.velocity_m_per_s.resize(3, n);
    spheres.force_n.setZero(3, n);
    spheres.torque_n_m.setZero(3, n);
  }

  void start() {
    gather();
    rebuild_contacts();
    (this->*compute_forces)();
    check_overlap();
  }

  // ---------------------------------------------------------------- the step

  void advance() {
    kick();
    drift();
    remove_escaped();
    gather();
    if (needs_rebuild()) rebuild_contacts();
    (this->*compute_forces)();
    kick();
    time_s += settings.dt_s;
    ++step;
    check_overlap();
    if (step % config.guards.check_interval_steps == 0) check_state();
  }

  void kick() {
    const double half = 0.5 * settings.dt_s;
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      bodies.velocity_m_per_s.col(i) += (half / bodies.mass_kg[i]) * bodies.force_n.col(i);
      bodies.angular_velocity_rad_per_s.col(i) += (half / bodies.moment_of_inertia_kg_m2[i]) * bodies.torque_n_m.col(i);
    }
  }

  void drift() {
    bodies.position_m += settings.dt_s * bodies.velocity_m_per_s;
    if (blade_moving()) blade_x_m = std::min(blade_x_m + config.blade->speed_m_per_s * settings.dt_s, config.blade->stop_x_m);
  }

  bool blade_moving() const {
    return config.blade && time_s >= config.blade->start_time_s && blade_x_m < config.blade->stop_x_m;
  }

  Vector3 blade_velocity() const {
    return blade_moving() ? Vector3(config.blade->speed_m_per_s, 0.0, 0.0) : Vector3::Zero();
  }

  BladeShape blade_shape() const {
    const Blade& b = *config.blade;
    const double substrate_z = config.planes.empty() ? config.domain.lower_m.z() : config.planes.front().point_m.z();
    return {blade_x_m, b.thickness_m, substrate_z + b.gap_m, b.height_m};
  }

  void gather() {
    for (Eigen::Index s = 0; s < spheres.size(); ++s) {
      const int owner = spheres.owner[s];
      spheres.position_m.col(s) = bodies.position_m.col(owner);
      spheres.velocity_m_per_s.col(s) = bodies.velocity_m_per_s.col(owner);
    }
  }

  bool escaped(Eigen::Index body, bool& past_end) const {
    const Vector3 x = bodies.position_m.col(body);
    past_end = x.x() > config.domain.removal_x_m;
    if (past_end) return true;
    for (int axis = 0; axis < 3; ++axis) {
      if (!box.periodic(axis) && (x[axis] < config.domain.lower_m[axis] || x[axis] > config.domain.upper_m[axis])) {
        return true;
      }
    }
    return false;
  }

  void remove_escaped() {
    std::vector<char> leaving;  // allocated only on the rare step that loses a body
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      bool past_end = false;
      if (!escaped(i, past_end)) continue;
      if (leaving.empty()) leaving.assign(bodies.size(), 0);
      leaving[i] = 1;
      ++(past_end ? removed_past_end : removed_outside);
    }
    if (!leaving.empty()) remove_bodies(leaving);
  }

  void remove_bodies(const std::vector<char>& leaving) {
    Eigen::Index kept = 0;
    std::vector<std::int32_t> sphere_owner;
    std::vector<std::int32_t> sphere_material;
    std::vector<double> sphere_radius;
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      if (leaving[i]) continue;
      bodies.id[kept] = bodies.id[i];
      bodies.population[kept] = bodies.population[i];
      bodies.position_m.col(kept) = bodies.position_m.col(i);
      bodies.velocity_m_per_s.col(kept) = bodies.velocity_m_per_s.col(i);
      bodies.angular_velocity_rad_per_s.col(kept) = bodies.angular_velocity_rad_per_s.col(i);
      bodies.force_n.col(kept) = bodies.force_n.col(i);
      bodies.torque_n_m.col(kept) = bodies.torque_n_m.col(i);
      bodies.mass_kg[kept] = bodies.mass_kg[i];
      bodies.moment_of_inertia_kg_m2[kept] = bodies.moment_of_inertia_kg_m2[i];
      bodies.temperature_k[kept] = bodies.temperature_k[i];
      const int first = bodies.first_sphere[i];
      bodies.first_sphere[kept] = static_cast<std::int32_t>(sphere_owner.size());
      bodies.sphere_count[kept] = bodies.sphere_count[i];
      for (int s = first; s < first + bodies.sphere_count[i]; ++s) {
        sphere_owner.push_back(static_cast<std::int32_t>(kept));
        sphere_material.push_back(spheres.material[s]);
        sphere_radius.push_back(spheres.radius_m[s]);
      }
      ++kept;
    }
    bodies.resize(kept);
    spheres.owner = std::move(sphere_owner);
    spheres.material = std::move(sphere_material);
    spheres.radius_m = Eigen::Map<Eigen::VectorXd>(sphere_radius.data(), static_cast<Eigen::Index>(sphere_radius.size()));
    resize_sphere_work();
    // Sphere indices changed: the lists must be rebuilt before the next force evaluation.
    lists_stale = true;
  }

  // ---------------------------------------------------------------- contact lists

  bool needs_rebuild() const {
    if (lists_stale) return true;
    double moved_squared = 0.0;
    for (Eigen::Index s = 0; s < spheres.size(); ++s) {
      moved_squared = std::max(moved_squared, (spheres.position_m.col(s) - reference_position_m.col(s)).squaredNorm());
    }
    const double moved = std::sqrt(moved_squared);
    const double blade_moved = std::abs(blade_x_m - reference_blade_x_m);
    return 2.0 * moved >= skin_m || moved + blade_moved >= skin_m;
  }

  ContactKey sphere_pair_key(int a, int b) const {
    const std::uint64_t ka = sphere_key(a);
    const std::uint64_t kb = sphere_key(b);
    return ka < kb ? ContactKey{ka, kb} : ContactKey{kb, ka};
  }
  std::uint64_t sphere_key(int s) const {
    const int owner = spheres.owner[s];
    return (static_cast<std::uint64_t>(bodies.id[owner]) << 16) | static_cast<std::uint64_t>(s - bodies.first_sphere[owner]);
  }

  void rebuild_contacts() {
    HistoryCarry carry;
    carry.collect(pair_keys, pair_history);
    for (Eigen::Index i = 0; i < bodies.size(); ++i) box.wrap(bodies.position_m.col(i));
    gather();
    cells.find_pairs({spheres.position_m, spheres.radius_m, spheres.owner, box, skin_m + adhesion_reach_m}, pairs);
    pair_keys.resize(pairs.size());
    pair_history.resize(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      pair_keys[k] = sphere_pair_key(pairs.a[k], pairs.b[k]);
      pair_history[k] = carry.find(pair_keys[k]);
    }

    carry.collect(wall_keys, wall_history);
    wall_sphere.clear();
    wall_index.clear();
    wall_keys.clear();
    wall_history.clear();
    const int planes = static_cast<int>(config.planes.size());
    const int walls = planes + (config.blade ? 1 : 0);
    for (Eigen::Index s = 0; s < spheres.size(); ++s) {
      const Vector3 x = spheres.position_m.col(s);
      const double reach = spheres.radius_m[s] + skin_m + adhesion_reach_m;
      for (int w = 0; w < walls; ++w) {
        const double distance = w < planes ? plane_proximity(config.planes[w], x).distance
                                           : blade_proximity(blade_shape(), x).distance;
        if (distance >= reach) continue;
        const ContactKey key{sphere_key(static_cast<int>(s)), static_cast<std::uint64_t>(w)};
        wall_sphere.push_back(static_cast<std::int32_t>(s));
        wall_index.push_back(w);
        wall_keys.push_back(key);
        wall_history.push_back(carry.find(key));
      }
    }
    reference_position_m = spheres.position_m;
    reference_blade_x_m = blade_x_m;
    lists_stale = false;
    ++rebuilds;
  }

  // ---------------------------------------------------------------- forces

  void note_contact(double overlap_m, double smaller_radius_m, int sphere) {
    ++contact_count;
    const double ratio = overlap_m / smaller_radius_m;
    if (ratio > max_overlap_ratio) {
      max_overlap_ratio = ratio;
      max_overlap_body = bodies.id[spheres.owner[sphere]];
    }
  }

  template <class Law>
  void compute_forces_with() {
    spheres.force_n.setZero();
    spheres.torque_n_m.setZero();
    contact_count = 0;
    max_overlap_ratio = 0.0;
    max_overlap_body = -1;
    const double extra_reach = Law::adhesion ? adhesion_reach_m : 0.0;
    ContactResult result;

    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const int a = pairs.a[k];
      const int b = pairs.b[k];
      const Vector3 separation = spheres.position_m.col(b) + pairs.shift_m[k] - spheres.position_m.col(a);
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
      const Vector3 velocity_a = spheres.velocity_m_per_s.col(a) + bodies.angular_velocity_rad_per_s.col(oa).cross(arm_a);
      const Vector3 velocity_b = spheres.velocity_m_per_s.col(b) + bodies.angular_velocity_rad_per_s.col(ob).cross(arm_b);
      const ContactGeometry geometry{normal, overlap, velocity_b - velocity_a, ra * rb / (ra + rb),
                                     0.5 * (bodies.temperature_k[oa] + bodies.temperature_k[ob])};
      if (!Law::evaluate(geometry, pair_table(spheres.material[a], spheres.material[b]), settings, history, result)) {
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
      const WallProximity near = w < planes ? plane_proximity(config.planes[w], x) : blade_proximity(blade, x);
      ContactHistory& history = wall_history[k];
      if (near.distance >= r + extra_reach) {
        if (history.in_contact) history = ContactHistory{};
        continue;
      }
      const double overlap = r - near.distance;
      const int owner = spheres.owner[s];
      const Vector3 arm = -(r - 0.5 * overlap) * near.normal;
      const Vector3 velocity = spheres.velocity_m_per_s.col(s) + bodies.angular_velocity_rad_per_s.col(owner).cross(arm);
      const bool is_plane = w < planes;
      const Vector3 wall_velocity = is_plane ? Vector3::Zero() : blade_speed;
      const double wall_temperature = is_plane ? config.planes[w].temperature_k : config.blade->temperature_k;
      const int wall_material = is_plane ? config.planes[w].material : config.blade->material;
      const ContactGeometry geometry{near.normal, overlap, velocity - wall_velocity, r,
                                     0.5 * (bodies.temperature_k[owner] + wall_temperature)};
      if (!Law::evaluate(geometry, pair_table(wall_material, spheres.material[s]), settings, history, result)) continue;
      spheres.force_n.col(s) += result.force_on_b_n;
      spheres.torque_n_m.col(s) += arm.cross(result.force_on_b_n);
      note_contact(overlap, r, s);
    }
    reduce_onto_bodies();
  }

  void reduce_onto_bodies() {
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      Vector3 force = bodies.mass_kg[i] * config.gravity_m_per_s2;
      Vector3 torque = Vector3::Zero();
      const int first = bodies.first_sphere[i];
      for (int s = first; s < first + bodies.sphere_count[i]; ++s) {
        force += spheres.force_n.col(s);
        torque += spheres.torque_n_m.col(s) +
                  (spheres.position_m.col(s) - bodies.position_m.col(i)).cross(spheres.force_n.col(s));
      }
      bodies.force_n.col(i) = force;
      bodies.torque_n_m.col(i) = torque;
    }
  }

  // ---------------------------------------------------------------- guards

  [[noreturn]] void fail(const std::string& what, std::int64_t body) {
    std::ostringstream message;
    message << what << " (body " << body << ", t = " << time_s << " s, step " << step << ")";
    failure = message.str();
    failure_body = body;
    throw SimulationFailure(failure, body, time_s);
  }

  void check_overlap() {
    if (max_overlap_ratio > config.guards.max_overlap_ratio) {
      std::ostringstream what;
      what << "overlap of " << max_overlap_ratio * 100.0 << "% of the radius exceeds the bound of "
           << config.guards.max_overlap_ratio * 100.0
           << "%: contacts too soft (temperature near T_m?) or time step too large";
      fail(what.str(), max_overlap_body);
    }
  }

  void check_state() {
    const double limit = config.guards.max_speed_m_per_s;
    for (Eigen::Index i = 0; i < bodies.size(); ++i) {
      if (!bodies.position_m.col(i).allFinite() || !bodies.velocity_m_per_s.col(i).allFinite() ||
          !bodies.angular_velocity_rad_per_s.col(i).allFinite()) {
        fail("non-finite position or velocity", bodies.id[i]);
      }
      const double speed = bodies.velocity_m_per_s.col(i).norm();
      if (speed > limit) {
        std::ostringstream what;
        what << "speed " << speed << " m/s exceeds the bound of " << limit << " m/s: energy is blowing up";
        fail(what.str(), bodies.id[i]);
      }
    }
  }

  Phase phase() const {
    if (!config.blade) return Phase::kRun;
    if (time_s < config.blade->start_time_s) return Phase::kSettle;
    return blade_x_m < config.blade->stop_x_m ? Phase::kSpread : Phase::kRelax;
  }

  // ---------------------------------------------------------------- checkpoints

  StateArchive save() const {
    StateArchive a;
    a.reals["body.position_m"] = flatten(bodies.position_m);
    a.reals["body.velocity_m_per_s"] = flatten(bodies.velocity_m_per_s);
    a.reals["body.angular_velocity_rad_per_s"] = flatten(bodies.angular_velocity_rad_per_s);
    a.reals["body.force_n"] = flatten(bodies.force_n);
    a.reals["body.torque_n_m"] = flatten(bodies.torque_n_m);
    a.reals["body.mass_kg"] = flatten(bodies.mass_kg);
    a.reals["body.moment_of_inertia_kg_m2"] = flatten(bodies.moment_of_inertia_kg_m2);
    a.reals["body.temperature_k"] = flatten(bodies.temperature_k);
    a.reals["sphere.radius_m"] = flatten(spheres.radius_m);
    a.reals["reference_position_m"] = flatten(reference_position_m);
    std::vector<double> shifts;
    for (const Vector3& v : pairs.shift_m) shifts.insert(shifts.end(), v.data(), v.data() + 3);
    a.reals["pair.shift_m"] = shifts;
    save_contacts(a, "pair", pair_keys, pair_history);
    save_contacts(a, "wall", wall_keys, wall_history);
    a.reals["scalars"] = {time_s, blade_x_m, reference_blade_x_m, max_overlap_ratio};

    a.integers["body.id"] = {bodies.id.begin(), bodies.id.end()};
    a.integers["body.population"] = {bodies.population.begin(), bodies.population.end()};
    a.integers["body.first_sphere"] = {bodies.first_sphere.begin(), bodies.first_sphere.end()};
    a.integers["body.sphere_count"] = {bodies.sphere_count.begin(), bodies.sphere_count.end()};
    a.integers["sphere.owner"] = {spheres.owner.begin(), spheres.owner.end()};
    a.integers["sphere.material"] = {spheres.material.begin(), spheres.material.end()};
    a.integers["pair.a"] = {pairs.a.begin(), pairs.a.end()};
    a.integers["pair.b"] = {pairs.b.begin(), pairs.b.end()};
    a.integers["wall.sphere"] = {wall_sphere.begin(), wall_sphere.end()};
    a.integers["wall.index"] = {wall_index.begin(), wall_index.end()};
    a.integers["scalars"] = {step,          next_id,          removed_past_end,        removed_outside,
                             rebuilds,      contact_count,    max_overlap_body,        lists_stale ? 1 : 0};
    return a;
  }

  void restore(const StateArchive& a) {
    auto reals = [&](const std::string& name) -> const std::vector<double>& {
      const auto it = a.reals.find(name);
      if (it == a.reals.end()) throw ConfigError("checkpoint", "missing array " + name);
      return it->second;
    };
    auto integers = [&](const std::string& name) -> const std::vector<std::int64_t>& {
      const auto it = a.integers.find(name);
      if (it == a.integers.end()) throw ConfigError("checkpoint", "missing array " + name);
      return it->second;
    };
    auto matrix = [&](const std::string& name) {
      const auto& v = reals(name);
      return Eigen::Matrix3Xd(Eigen::Map<const Eigen::Matrix3Xd>(v.data(), 3, static_cast<Eigen::Index>(v.size() / 3)));
    };
    auto vector = [&](const std::string& name) {
      const auto& v = reals(name);
      return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
    };
    auto ints = [&](const std::string& name) {
      const auto& v = integers(name);
      return std::vector<std::int32_t>(v.begin(), v.end());
    };
    bodies.position_m = matrix("body.position_m");
    bodies.velocity_m_per_s = matrix("body.velocity_m_per_s");
    bodies.angular_velocity_rad_per_s = matrix("body.angular_velocity_rad_per_s");
    bodies.force_n = matrix("body.force_n");
    bodies.torque_n_m = matrix("body.torque_n_m");
    bodies.mass_kg = vector("body.mass_kg");
    bodies.moment_of_inertia_kg_m2 = vector("body.moment_of_inertia_kg_m2");
    bodies.temperature_k = vector("body.temperature_k");
    const auto& ids = integers("body.id");
    bodies.id.assign(ids.begin(), ids.end());
    bodies.population = ints("body.population");
    bodies.first_sphere = ints("body.first_sphere");
    bodies.sphere_count = ints("body.sphere_count");
    spheres.owner = ints("sphere.owner");
    spheres.material = ints("sphere.material");
    spheres.radius_m = vector("sphere.radius_m");
    resize_sphere_work();
    reference_position_m = matrix("reference_position_m");

    pairs.a = ints("pair.a");
    pairs.b = ints("pair.b");
    pairs.shift_m.clear();
    const auto& shifts = reals("pair.shift_m");
    for (std::size_t k = 0; k + 2 < shifts.size(); k += 3) pairs.shift_m.emplace_back(shifts[k], shifts[k + 1], shifts[k + 2]);
    load_contacts(a, "pair", pair_keys, pair_history);
    load_contacts(a, "wall", wall_keys, wall_history);
    wall_sphere = ints("wall.sphere");
    wall_index = ints("wall.index");

    const auto& r = reals("scalars");
    time_s = r.at(0);
    blade_x_m = r.at(1);
    reference_blade_x_m = r.at(2);
    max_overlap_ratio = r.at(3);
    const auto& s = integers("scalars");
    step = s.at(0);
    next_id = s.at(1);
    removed_past_end = s.at(2);
    removed_outside = s.at(3);
    rebuilds = s.at(4);
    contact_count = s.at(5);
    max_overlap_body = s.at(6);
    lists_stale = s.at(7) != 0;
    gather();
  }
};

// ------------------------------------------------------------------ Simulation

Simulation::Simulation(SimulationConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->add_bodies(insert_particles(impl_->config, impl_->insertion));
  impl_->start();
}

Simulation::Simulation(SimulationConfig config, const StateArchive& state)
    : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->restore(state);
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step(std::int64_t steps) {
  if (!impl_->failure.empty()) throw SimulationFailure(impl_->failure, impl_->failure_body, impl_->time_s);
  for (std::int64_t k = 0; k < steps; ++k) impl_->advance();
}

const SimulationConfig& Simulation::config() const { return impl_->config; }
double Simulation::time_s() const { return impl_->time_s; }
std::int64_t Simulation::step_index() const { return impl_->step; }
double Simulation::dt_s() const { return impl_->settings.dt_s; }
Phase Simulation::phase() const { return impl_->phase(); }
bool Simulation::finished() const { return impl_->time_s >= impl_->config.end_time_s - 0.5 * impl_->settings.dt_s; }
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
  d.body_count = s.bodies.size();
  for (Eigen::Index i = 0; i < s.bodies.size(); ++i) {
    d.kinetic_energy_j += 0.5 * s.bodies.mass_kg[i] * s.bodies.velocity_m_per_s.col(i).squaredNorm() +
                          0.5 * s.bodies.moment_of_inertia_kg_m2[i] * s.bodies.angular_velocity_rad_per_s.col(i).squaredNorm();
    d.max_speed_m_per_s = std::max(d.max_speed_m_per_s, s.bodies.velocity_m_per_s.col(i).norm());
  }
  d.mean_temperature_k = s.bodies.size() > 0 ? s.bodies.temperature_k.mean() : 0.0;
  d.contact_count = s.contact_count;
  d.max_overlap_ratio = s.max_overlap_ratio;
  d.blade_front_x_m = s.blade_x_m;
  d.removed_past_end = s.removed_past_end;
  d.removed_outside = s.removed_outside;
  d.neighbor_rebuilds = s.rebuilds;
  return d;
}

void Simulation::update_parameters(const SimulationConfig& updated) {
  const SimulationConfig& current = impl_->config;
  auto same_box = [](const Domain& x, const Domain& y) {
    return x.lower_m == y.lower_m && x.upper_m == y.upper_m && x.periodic_x == y.periodic_x &&
           x.periodic_y == y.periodic_y && x.removal_x_m == y.removal_x_m;
  };
  if (!same_box(current.domain, updated.domain)) throw ConfigError("domain", "cannot change during a run");
  if (updated.materials.size() != current.materials.size()) {
    throw ConfigError("materials", "materials cannot be added or removed during a run");
  }
  if (updated.planes.size() != current.planes.size()) throw ConfigError("walls", "walls cannot be added or removed during a run");
  for (std::size_t w = 0; w < updated.planes.size(); ++w) {
    if (updated.planes[w].point_m != current.planes[w].point_m || updated.planes[w].normal != current.planes[w].normal) {
      throw ConfigError("walls[" + std::to_string(w) + "]", "a wall's position cannot change during a run");
    }
  }
  if (updated.blade.has_value() != current.blade.has_value()) throw ConfigError("blade", "the blade cannot be added or removed during a run");
  if (updated.blade && updated.blade->start_x_m != current.blade->start_x_m) {
    throw ConfigError("blade.start_x_m", "the blade's start position cannot change during a run");
  }
  if (updated.populations.size() != current.populations.size()) {
    throw ConfigError("populations", "populations cannot change during a run");
  }
  for (std::size_t p = 0; p < updated.populations.size(); ++p) {
    const Population& a = updated.populations[p];
    const Population& b = current.populations[p];
    if (a.material != b.material || a.diameter_min_m != b.diameter_min_m || a.diameter_max_m != b.diameter_max_m) {
      throw ConfigError("populations[" + std::to_string(p) + "]", "a population's size and material cannot change during a run");
    }
  }
  SimulationConfig next = updated;
  next.insertions = current.insertions;  // already carried out
  impl_->config = std::move(next);
  impl_->derive_parameters();
  impl_->lists_stale = true;  // walls or reach may have moved: rebuild next step
}

StateArchive Simulation::save_state() const { return impl_->save(); }

}  // namespace powderdem
