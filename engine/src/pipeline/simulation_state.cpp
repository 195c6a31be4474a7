#include "pipeline/simulation_impl.hpp"

#include "powderdem/errors.hpp"

namespace powderdem {
namespace {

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

StateArchive Simulation::Impl::save() const {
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

void Simulation::Impl::restore(const StateArchive& a) {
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

}  // namespace powderdem
