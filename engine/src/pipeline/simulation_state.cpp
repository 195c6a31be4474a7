#include "pipeline/simulation_impl.hpp"

#include <string>
#include <string_view>
#include <type_traits>

#include "powderdem/errors.hpp"
#include "powderdem/parallel.hpp"

namespace powderdem {
namespace {

// A contact list's keys and histories as flat archive arrays: per contact the key and its state
// flags (bit 0 in contact, bit 1 b first), the tangential spring and the contact radius; with
// rolling resistance, the rolling springs (rolling x, y, z, twisting).
constexpr std::int64_t kInContact = 1;
constexpr std::int64_t kBFirst = 2;

void save_contacts(StateArchive& archive, const std::string& list,
                   const std::vector<ContactKey>& keys, const std::vector<ContactHistory>& history,
                   const std::vector<contact::RollingHistory>& rolling) {
  std::vector<std::int64_t>& identity = archive.integers[list + ".key_state"];
  std::vector<double>& state = archive.reals[list + ".history"];
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const ContactHistory& h = history[k];
    identity.insert(identity.end(), {static_cast<std::int64_t>(keys[k].first),
                                     static_cast<std::int64_t>(keys[k].second),
                                     (h.in_contact ? kInContact : 0) | (h.b_first ? kBFirst : 0)});
    state.insert(state.end(), {h.spring_n.x(), h.spring_n.y(), h.spring_n.z(), h.contact_radius_m});
  }
  if (rolling.empty()) return;
  std::vector<double>& springs = archive.reals[list + ".rolling_history"];
  for (const contact::RollingHistory& r : rolling) {
    const Vector3& roll = r.rolling_spring_n_m;
    springs.insert(springs.end(), {roll.x(), roll.y(), roll.z(), r.twisting_spring_n_m});
  }
}

// Without rolling springs in the archive (written without rolling resistance, or before it
// existed), `rolling` is left empty.
void load_contacts(const StateArchive& archive, const std::string& list,
                   std::vector<ContactKey>& keys, std::vector<ContactHistory>& history,
                   std::vector<contact::RollingHistory>& rolling) {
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
    history[k].in_contact = (id[2] & kInContact) != 0;
    history[k].b_first = (id[2] & kBFirst) != 0;
    history[k].spring_n = Vector3(h[0], h[1], h[2]);
    history[k].contact_radius_m = h[3];
  }
  rolling.clear();
  const auto springs = archive.reals.find(list + ".rolling_history");
  if (springs == archive.reals.end()) return;
  if (springs->second.size() != 4 * count) {
    throw ConfigError("checkpoint", "inconsistent rolling history of contact list '" + list + "'");
  }
  rolling.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double* r = &springs->second[4 * k];
    rolling[k].rolling_spring_n_m = Vector3(r[0], r[1], r[2]);
    rolling[k].twisting_spring_n_m = r[3];
  }
}

// The thermal state beyond the temperatures (which are body fields): the radiation list, the
// update clock, the heat books and the frozen mode.
template <class Archive, class Heat>
void archive_heat(Archive& archive, Heat& h) {
  archive.field("heat.radiation_listed", h.radiation_listed);
  archive.field("heat.radiation.a", h.radiation.pairs.a);
  archive.field("heat.radiation.b", h.radiation.pairs.b);
  archive.field("heat.radiation.shift_m", h.radiation.pairs.shift_m);
  archive.field("heat.radiation.reference_position_m", h.radiation.reference_position_m);
  archive.field("heat.radiation.updates_since_build", h.radiation.updates_since_build);
  archive.field("heat.updated_through_step", h.updated_through_step);
  archive.field("heat.updates", h.updates);
  archive.field("heat.substeps", h.substeps);
  archive.field("heat.max_rate_per_s", h.max_rate_per_s);
  archive.field("heat.wall_heat_in_j", h.books.wall_heat_in_j);
  archive.field("heat.wall_heat_flow_w", h.books.wall_heat_flow_w);
  archive.field("heat.ambient_heat_in_j", h.books.ambient_heat_in_j);
  archive.field("heat.removed_heat_j", h.books.removed_heat_j);
  archive.field("heat.initial_content_j", h.books.initial_content_j);
  archive.field("heat.frozen.active", h.frozen.active);
  archive.field("heat.frozen.thermal_every_steps", h.frozen.thermal_every_steps);
  archive.field("heat.frozen.steps_to_update", h.frozen.steps_to_update);
  archive.field("heat.frozen.frozen_steps", h.frozen.frozen_steps);
  archive.field("heat.frozen.freezes", h.frozen.freezes);
  archive.field("heat.frozen.check_position_m", h.frozen.check_position_m);
  archive.field("heat.frozen.check_order", h.frozen.check_order);
  archive.field("heat.frozen.freeze_temperature_k", h.frozen.freeze_temperature_k);
}

// Every archived field, listed once for both directions: `Archive` is Saver (Run = const Impl) or
// Loader (Run = Impl). Body and sphere arrays come from their field registries.
template <class Archive, class Run>
void archive_state(Archive& archive, Run& run) {
  run.bodies.for_each_field([&archive](std::string_view name, FieldRole role, auto& field) {
    if (role == FieldRole::kState) archive.field("body." + std::string(name), field);
  });
  run.spheres.for_each_field([&archive](std::string_view name, FieldRole role, auto& field) {
    if (role == FieldRole::kState) archive.field("sphere." + std::string(name), field);
  });
  archive.field("reference_position_m", run.reference_position_m);
  archive.field("pair.a", run.pairs.a);
  archive.field("pair.b", run.pairs.b);
  archive.field("pair.shift_m", run.pairs.shift_m);
  archive.contacts("pair", run.pair_keys, run.pair_history, run.pair_rolling);
  archive.field("wall.sphere", run.wall_candidates.sphere);
  archive.field("wall.index", run.wall_candidates.wall);
  archive.contacts("wall", run.wall_keys, run.wall_history, run.wall_rolling);
  archive.field("time_s", run.time_s);
  archive.field("step", run.step);
  if (run.blade) archive.field("blade_x_m", run.blade->front_x_m());
  archive.field("reference_blade_x_m", run.reference_blade_x_m);
  archive.field("lists_stale", run.lists_stale);
  archive.field("next_id", run.next_id);
  archive.field("removed_past_end", run.removed_past_end);
  archive.field("removed_outside", run.removed_outside);
  archive.field("rebuilds", run.rebuilds);
  archive.field("contact_count", run.contacts.contact_count);
  archive.field("wall_force_n", run.contacts.wall_force_n);
  archive.field("max_overlap_ratio", run.contacts.max_overlap_ratio);
  archive.field("max_overlap_sphere", run.contacts.max_overlap_sphere);
  archive.field("body_order", run.body_order);
  if (run.heat) archive_heat(archive, *run.heat);
}

struct Saver {
  StateArchive& archive;

  template <class Dense>
  requires std::is_base_of_v<Eigen::DenseBase<Dense>, Dense>
  void field(const std::string& name, const Dense& values) {
    archive.reals[name].assign(values.data(), values.data() + values.size());
  }
  void field(const std::string& name, const std::vector<Vector3>& values) {
    std::vector<double>& out = archive.reals[name];
    for (const Vector3& v : values) out.insert(out.end(), v.data(), v.data() + 3);
  }
  template <class Integer>
  void field(const std::string& name, const std::vector<Integer>& values) {
    archive.integers[name].assign(values.begin(), values.end());
  }
  void field(const std::string& name, const std::vector<double>& values) {
    archive.reals[name] = values;
  }
  void field(const std::string& name, double value) { archive.reals[name] = {value}; }
  void field(const std::string& name, std::int64_t value) { archive.integers[name] = {value}; }
  void field(const std::string& name, bool value) { archive.integers[name] = {value ? 1 : 0}; }
  void contacts(const std::string& list, const std::vector<ContactKey>& keys,
                const std::vector<ContactHistory>& history,
                const std::vector<contact::RollingHistory>& rolling) {
    save_contacts(archive, list, keys, history, rolling);
  }
};

struct Loader {
  const StateArchive& archive;

  const std::vector<double>& reals(const std::string& name) const {
    const auto it = archive.reals.find(name);
    if (it == archive.reals.end()) throw ConfigError("checkpoint", "missing array " + name);
    return it->second;
  }
  const std::vector<std::int64_t>& integers(const std::string& name) const {
    const auto it = archive.integers.find(name);
    if (it == archive.integers.end()) throw ConfigError("checkpoint", "missing array " + name);
    return it->second;
  }
  template <int Rows>
  void field(const std::string& name, Eigen::Matrix<double, Rows, Eigen::Dynamic>& values) const {
    const auto& v = reals(name);
    values = Eigen::Map<const Eigen::Matrix<double, Rows, Eigen::Dynamic>>(
        v.data(), Rows, static_cast<Eigen::Index>(v.size() / Rows));
  }
  void field(const std::string& name, Eigen::VectorXd& values) const {
    const auto& v = reals(name);
    values = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  void field(const std::string& name, std::vector<Vector3>& values) const {
    const auto& v = reals(name);
    values.clear();
    for (std::size_t k = 0; k + 2 < v.size(); k += 3) values.emplace_back(v[k], v[k + 1], v[k + 2]);
  }
  template <class Integer>
  void field(const std::string& name, std::vector<Integer>& values) const {
    const auto& v = integers(name);
    values.assign(v.begin(), v.end());
  }
  void field(const std::string& name, std::vector<double>& values) const { values = reals(name); }
  void field(const std::string& name, double& value) const { value = reals(name).at(0); }
  void field(const std::string& name, std::int64_t& value) const { value = integers(name).at(0); }
  void field(const std::string& name, bool& value) const { value = integers(name).at(0) != 0; }
  void contacts(const std::string& list, std::vector<ContactKey>& keys,
                std::vector<ContactHistory>& history,
                std::vector<contact::RollingHistory>& rolling) const {
    load_contacts(archive, list, keys, history, rolling);
  }
};

// The phase machine's state and its log, one array per column of the log.
template <class PhaseState>
void save_phases(StateArchive& archive, const PhaseState& p, bool rules) {
  auto& reals = archive.reals;
  auto& integers = archive.integers;
  integers["phase.rules"] = {rules ? 1 : 0};
  integers["phase.current"] = {static_cast<std::int64_t>(p.current)};
  reals["phase.started_s"] = {p.started_s};
  integers["phase.started_step"] = {p.started_step};
  integers["phase.checked_step"] = {p.checked_step};
  integers["phase.blade_released"] = {p.blade_released ? 1 : 0};
  reals["phase.kinetic_energy_ratio"] = {p.kinetic_energy_ratio};
  integers["phase.calm"] = {p.calm ? 1 : 0};
  integers["phase.window_start_step"] = {p.window_start_step};
  reals["phase.window_start_temperature_k"] = {p.window_start_temperature_k};
  reals["phase.temperature_rate_k_per_s"] = {p.temperature_rate_k_per_s};
  for (const PhaseTransition& t : p.log) {
    reals["phase.log.time_s"].push_back(t.time_s);
    integers["phase.log.step"].push_back(t.step);
    integers["phase.log.from"].push_back(static_cast<std::int64_t>(t.from));
    integers["phase.log.phase"].push_back(static_cast<std::int64_t>(t.phase));
    integers["phase.log.cause"].push_back(static_cast<std::int64_t>(t.cause));
    reals["phase.log.value"].push_back(t.value);
    reals["phase.log.limit"].push_back(t.limit);
  }
}

template <class PhaseState>
void load_phases(const Loader& loader, PhaseState& p) {
  auto phase = [](std::int64_t value) {
    if (value < 0 || value > static_cast<std::int64_t>(Phase::kDone))
      throw ConfigError("checkpoint", "unknown phase " + std::to_string(value));
    return static_cast<Phase>(value);
  };
  p.current = phase(loader.integers("phase.current").at(0));
  p.started_s = loader.reals("phase.started_s").at(0);
  p.started_step = loader.integers("phase.started_step").at(0);
  p.checked_step = loader.integers("phase.checked_step").at(0);
  p.blade_released = loader.integers("phase.blade_released").at(0) != 0;
  p.kinetic_energy_ratio = loader.reals("phase.kinetic_energy_ratio").at(0);
  p.calm = loader.integers("phase.calm").at(0) != 0;
  p.window_start_step = loader.integers("phase.window_start_step").at(0);
  p.window_start_temperature_k = loader.reals("phase.window_start_temperature_k").at(0);
  p.temperature_rate_k_per_s = loader.reals("phase.temperature_rate_k_per_s").at(0);
  const auto& time_s = loader.reals("phase.log.time_s");
  const auto& step = loader.integers("phase.log.step");
  const auto& from = loader.integers("phase.log.from");
  const auto& to = loader.integers("phase.log.phase");
  const auto& cause = loader.integers("phase.log.cause");
  const auto& value = loader.reals("phase.log.value");
  const auto& limit = loader.reals("phase.log.limit");
  const std::size_t n = time_s.size();
  if (n == 0 || step.size() != n || from.size() != n || to.size() != n || cause.size() != n ||
      value.size() != n || limit.size() != n) {
    throw ConfigError("checkpoint", "missing or inconsistent phase log");
  }
  p.log.clear();
  for (std::size_t k = 0; k < n; ++k) {
    if (cause[k] < 0 || cause[k] > static_cast<std::int64_t>(PhaseCause::kParameters))
      throw ConfigError("checkpoint", "unknown phase cause " + std::to_string(cause[k]));
    p.log.push_back({time_s[k], step[k], phase(from[k]), phase(to[k]),
                     static_cast<PhaseCause>(cause[k]), value[k], limit[k]});
  }
}

}  // namespace

StateArchive Simulation::Impl::save() const {
  StateArchive archive;
  Saver saver{archive};
  archive_state(saver, *this);
  save_phases(archive, phase_state, config.phases.has_value());
  return archive;
}

void Simulation::Impl::restore(const StateArchive& archive) {
  const bool archived_heat = archive.integers.count("heat.updates") > 0;
  if (archived_heat != heat.has_value()) {
    throw ConfigError("heat", archived_heat
                                  ? "the checkpoint has heat transfer; the scene must keep it"
                                  : "the checkpoint was written without heat transfer; it cannot "
                                    "be switched on at a restart");
  }
  const Loader loader{archive};
  archive_state(loader, *this);
  // Rolling springs as the scene has it: those archived with rolling resistance on, zeros where
  // the checkpoint has none, none without it.
  const bool rolls = contact::rolling_resistance_on(config.models);
  if (pair_rolling.size() != (rolls ? pair_history.size() : 0) ||
      wall_rolling.size() != (rolls ? wall_history.size() : 0)) {
    reset_rolling_springs();
  }
  resize_fields(spheres, static_cast<Eigen::Index>(spheres.owner.size()));
  // Checkpoints written before the phase machine existed follow the blade's timing: the machine
  // starts afresh and moves at once to the phase their state is in.
  const bool archived_phases = archive.integers.count("phase.current") > 0;
  const bool archived_rules = archived_phases && loader.integers("phase.rules").at(0) != 0;
  if (archived_rules != config.phases.has_value()) {
    throw ConfigError("phases", archived_rules
                                    ? "the checkpoint has a phases block; the scene must keep it"
                                    : "the checkpoint was written without a phases block; it "
                                      "cannot be added at a restart");
  }
  if (archived_phases) load_phases(loader, phase_state);
  if (blade) blade->set_released(!config.phases || phase_state.blade_released);
  if (blade) walls.back() = blade->wall(time_s);
  team = resolve_threads(threads);
  spheres_only = SpheresOnly{};  // the checkpoint's bodies, whatever their count and order
  gather();
  lists_rebuilt();
  if (heat && heat->radiation_listed) {
    heat->radiation.order();
    derive_radiation_coefficients();
    heat->active_selected = false;
  }
  if (!archived_phases) begin_phases();
}

}  // namespace powderdem
