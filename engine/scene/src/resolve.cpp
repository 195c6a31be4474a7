// Scene -> SimulationConfig: every value checked (nothing may start on an invalid scene), names
// turned into indices, A_n derived where a restitution target is given.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "powderdem/collision.hpp"
#include "powderdem/estimates.hpp"
#include "powderdem/scene/limits.hpp"
#include "powderdem/scene/scene.hpp"
#include "powderdem/scene/shapes.hpp"
#include "powderdem/time_step.hpp"
#include "scene_internal.hpp"

namespace powderdem::scene {
namespace {

using internal::format_number;
using internal::indexed;
using internal::join;

constexpr double paper_impact_speed_m_per_s = 0.05;  // where the paper quotes e = 0.7
constexpr std::array<const char*, 3> axis_names{"x", "y", "z"};

// Four significant digits, for the derivation lines.
std::string brief(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

[[noreturn]] void reject(const std::string& path, const std::string& reason) {
  throw ConfigError(path, reason);
}

double positive(double value, const std::string& path) {
  if (!(value > 0.0)) reject(path, "must be > 0, got " + format_number(value));
  return value;
}

double non_negative(double value, const std::string& path) {
  if (!(value >= 0.0)) reject(path, "must be >= 0, got " + format_number(value));
  return value;
}

struct Interval {
  double low;
  double high;
  bool low_closed;
  bool high_closed;
};

constexpr Interval kImpactSpeeds{limits::kMinImpactSpeedMPerS, limits::kMaxGuardSpeedMPerS, true,
                                 true};

double within(double value, const std::string& path, const Interval& range,
              const std::string& note = "") {
  const bool above = range.low_closed ? value >= range.low : value > range.low;
  const bool below = range.high_closed ? value <= range.high : value < range.high;
  if (!above || !below) {
    reject(path, "must be in " + std::string(range.low_closed ? "[" : "(") +
                     format_number(range.low) + ", " + format_number(range.high) +
                     (range.high_closed ? "]" : ")") + note + ", got " + format_number(value));
  }
  return value;
}

double at_least(double value, const std::string& path, double bound, const std::string& what) {
  if (!(value >= bound)) {
    reject(path,
           "must be >= " + what + " (" + format_number(bound) + "), got " + format_number(value));
  }
  return value;
}

std::int64_t count_in(std::int64_t value, const std::string& path, std::int64_t low,
                      std::int64_t high) {
  if (value < low || value > high) {
    reject(path, "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "], got " +
                     std::to_string(value));
  }
  return value;
}

std::int64_t at_least_one(std::int64_t value, const std::string& path) {
  if (value < 1) reject(path, "must be >= 1, got " + std::to_string(value));
  return value;
}

// The ranges of limits.hpp, whose note says why they exist.
double diameter(double value, const std::string& path) {
  return within(value, path, {limits::kMinDiameterM, limits::kMaxDiameterM, true, true},
                " m (the engine's range of particle sizes)");
}

double modulus(double value, const std::string& path) {
  return within(value, path, {limits::kMinModulusPa, limits::kMaxModulusPa, true, true},
                " Pa (the engine's range of moduli)");
}

double temperature(double value, const std::string& path) {
  return within(value, path, {0.0, limits::kMaxTemperatureK, false, true},
                " K (T^4 of radiation stays finite)");
}

void at_most_entries(int count, int limit, const std::string& path) {
  if (count > limit) {
    reject(path, "at most " + std::to_string(limit) + " entries, got " + std::to_string(count));
  }
}

// NaN and Inf are rejected wherever they occur, before any default is derived from them.
void require_finite(const google::protobuf::Message& message, const std::string& path) {
  using google::protobuf::FieldDescriptor;
  const auto& reflection = *message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection.ListFields(message, &fields);
  for (const FieldDescriptor* field : fields) {
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (field->is_repeated()) {
        for (int i = 0; i < reflection.FieldSize(message, field); ++i) {
          require_finite(reflection.GetRepeatedMessage(message, field, i),
                         join(path, indexed(field->name(), i)));
        }
      } else {
        require_finite(reflection.GetMessage(message, field), join(path, field->name()));
      }
    } else if (field->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE && !field->is_repeated()) {
      const double value = reflection.GetDouble(message, field);
      if (!std::isfinite(value))
        reject(join(path, field->name()), "must be finite, got " + format_number(value));
    }
  }
}

// Before the defaults are written in: filling them in costs materials x populations.
void check_list_lengths(const v1::Scene& scene) {
  at_most_entries(scene.materials_size(), limits::kMaxMaterials, "materials");
  at_most_entries(scene.populations_size(), limits::kMaxPopulations, "populations");
  at_most_entries(scene.walls_size(), limits::kMaxWalls, "walls");
  at_most_entries(scene.insertions_size(), limits::kMaxInsertions, "insertions");
}

Vector3 to_vector(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

// Name -> index for the entries a scene refers to by name.
class NameTable {
 public:
  NameTable(std::string kind, std::string list_path)
      : kind_(std::move(kind)), list_path_(std::move(list_path)) {}

  void add(const std::string& name, int index) {
    const auto [it, added] = index_.emplace(name, index);
    if (!added) {
      reject(join(indexed(list_path_, static_cast<std::size_t>(index)), "name"),
             "duplicate name '" + name + "' (also " +
                 indexed(list_path_, static_cast<std::size_t>(it->second)) + ")");
    }
  }

  int find(const std::string& name, const std::string& path) const {
    const auto it = index_.find(name);
    if (it != index_.end()) return it->second;
    std::string known;
    for (const auto& entry : index_) known += (known.empty() ? "" : ", ") + entry.first;
    reject(path, "no " + kind_ + " named '" + name + "' (known: " + known + ")");
  }

 private:
  std::string kind_;
  std::string list_path_;
  std::map<std::string, int> index_;
};

// Two equal spheres of this material, unsoftened: m* = m/2, R* = r/2, E*_0 of the material with
// itself, ((1 - nu^2)/E + (1 - nu^2)/E)^-1.
CollisionPartners equal_spheres(const Material& m, double diameter_m) {
  const double radius_m = 0.5 * diameter_m;
  const double mass_kg =
      m.density_kg_per_m3 * 4.0 / 3.0 * units::pi * radius_m * radius_m * radius_m;
  return {0.5 * mass_kg, 0.5 * radius_m,
          m.youngs_modulus_pa / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio))};
}

Material convert_material(const v1::Material& in, const std::string& path) {
  Material m;
  m.name = in.name();
  m.density_kg_per_m3 =
      within(in.density_kg_per_m3(), join(path, "density_kg_per_m3"),
             {limits::kMinDensityKgPerM3, limits::kMaxDensityKgPerM3, true, true}, " kg/m^3");
  m.youngs_modulus_pa = modulus(in.youngs_modulus_pa(), join(path, "youngs_modulus_pa"));
  m.physical_youngs_modulus_pa =
      modulus(in.physical_youngs_modulus_pa(), join(path, "physical_youngs_modulus_pa"));
  m.poisson_ratio =
      within(in.poisson_ratio(), join(path, "poisson_ratio"), {0.0, 0.5, true, false});
  m.friction_coefficient =
      non_negative(in.friction_coefficient(), join(path, "friction_coefficient"));
  m.surface_energy_j_per_m2 =
      within(in.surface_energy_j_per_m2(), join(path, "surface_energy_j_per_m2"),
             {0.0, limits::kMaxSurfaceEnergyJPerM2, true, true},
             " J/m^2 (the JKR reach, and so the listed pairs, grow with it)");
  m.melting_temperature_k =
      temperature(in.melting_temperature_k(), join(path, "melting_temperature_k"));
  m.transition_width_k = positive(in.transition_width_k(), join(path, "transition_width_k"));
  m.heat_capacity_j_per_kg_k =
      positive(in.heat_capacity_j_per_kg_k(), join(path, "heat_capacity_j_per_kg_k"));
  m.thermal_conductivity_w_per_m_k = non_negative(in.thermal_conductivity_w_per_m_k(),
                                                  join(path, "thermal_conductivity_w_per_m_k"));
  m.emissivity = within(in.emissivity(), join(path, "emissivity"), {0.0, 1.0, true, true});
  m.latent_heat_j_per_kg =
      non_negative(in.latent_heat_j_per_kg(), join(path, "latent_heat_j_per_kg"));
  m.convection_coefficient_w_per_m2_k = non_negative(
      in.convection_coefficient_w_per_m2_k(), join(path, "convection_coefficient_w_per_m2_k"));
  if (!in.has_restitution()) {
    m.normal_dissipation_s =
        non_negative(in.normal_dissipation_s(), join(path, "normal_dissipation_s"));
  }
  return m;
}

// A_n for a restitution target, once the populations its reference diameter may come from have
// passed their own checks (so that a bad population diameter is reported on the population).
void solve_dissipation(const v1::RestitutionTarget& target, const std::string& path, Material& m) {
  const double e = within(
      target.coefficient(), join(path, "coefficient"), {minimum_restitution(), 1.0, true, false},
      " (below, the dissipative Hertz law needs a scaled dissipation beyond " +
          format_number(kMaxScaledDissipation) + ": give normal_dissipation_s instead)");
  const double speed =
      within(target.impact_speed_m_per_s(), join(path, "impact_speed_m_per_s"), kImpactSpeeds);
  const double d = diameter(target.reference_diameter_m(), join(path, "reference_diameter_m"));
  m.normal_dissipation_s = dissipation_for_restitution(e, equal_spheres(m, d), speed);
}

// `filled` is the material with its defaults, `given` as the scene wrote it.
std::string dissipation_derivation(const v1::Material& filled, const v1::Material& given,
                                   const Material& m, const std::string& path,
                                   double reference_diameter_m) {
  const std::string head =
      path + " '" + m.name + "': A_n = " + brief(m.normal_dissipation_s) + " s";
  if (filled.has_restitution()) {
    const v1::RestitutionTarget& target = filled.restitution();
    const CollisionPartners pair = equal_spheres(m, target.reference_diameter_m());
    char check[32];
    std::snprintf(
        check, sizeof check, "%.6f",
        restitution_coefficient(m.normal_dissipation_s, pair, target.impact_speed_m_per_s()));
    return head + ", solved for restitution " + format_number(target.coefficient()) + " at " +
           format_number(target.impact_speed_m_per_s()) +
           " m/s between two spheres of d = " + brief(target.reference_diameter_m() * 1e6) +
           " um (E*_0 = " + brief(pair.effective_modulus_pa) +
           " Pa, m* = " + brief(pair.effective_mass_kg) +
           " kg); restitution_coefficient(A_n) = " + check;
  }
  const bool defaulted = given.dissipation_case() == v1::Material::DISSIPATION_NOT_SET;
  const CollisionPartners pair = equal_spheres(m, reference_diameter_m);
  const std::string e = scaled_dissipation(m.normal_dissipation_s, pair,
                                           paper_impact_speed_m_per_s) > kMaxScaledDissipation
                            ? "below " + brief(minimum_restitution())
                            : brief(restitution_coefficient(m.normal_dissipation_s, pair,
                                                            paper_impact_speed_m_per_s));
  return head + (defaulted ? " (Table 1 default)" : " (given)") + "; it gives restitution " + e +
         " at " + format_number(paper_impact_speed_m_per_s) +
         " m/s between two spheres of d = " + brief(reference_diameter_m * 1e6) + " um";
}

Domain convert_domain(const v1::Domain& in) {
  Domain d;
  d.lower_m = to_vector(in.box().lower_m());
  d.upper_m = to_vector(in.box().upper_m());
  for (int a = 0; a < 3; ++a) {
    const std::string note = " m (the engine's range of positions)";
    const Interval range{-limits::kMaxDomainExtentM, limits::kMaxDomainExtentM, true, true};
    within(d.lower_m[a], std::string("domain.box.lower_m.") + axis_names[a], range, note);
    within(d.upper_m[a], std::string("domain.box.upper_m.") + axis_names[a], range, note);
    if (!(d.upper_m[a] > d.lower_m[a])) {
      reject(std::string("domain.box.upper_m.") + axis_names[a],
             "must be > domain.box.lower_m." + std::string(axis_names[a]) + " (" +
                 format_number(d.lower_m[a]) + "), got " + format_number(d.upper_m[a]));
    }
  }
  d.periodic_x = in.periodic_x();
  d.periodic_y = in.periodic_y();
  if (in.has_removal_x_m()) {
    d.removal_x_m = within(in.removal_x_m(), "domain.removal_x_m",
                           {d.lower_m.x(), d.upper_m.x(), false, true}, " (inside the domain)");
  }
  return d;
}

void require_inside(const Vector3& point, const Domain& domain, const std::string& path) {
  for (int a = 0; a < 3; ++a) {
    within(point[a], join(path, axis_names[a]), {domain.lower_m[a], domain.upper_m[a], true, true},
           " (inside the domain)");
  }
}

// A region inside the domain, at least `min_extent_m` long on every axis.
Box convert_region(const v1::Box& in, const std::string& path, const Domain& domain,
                   double min_extent_m, const std::string& extent_reason) {
  Box box{to_vector(in.lower_m()), to_vector(in.upper_m())};
  require_inside(box.lower_m, domain, join(path, "lower_m"));
  require_inside(box.upper_m, domain, join(path, "upper_m"));
  for (int a = 0; a < 3; ++a) {
    const double extent = box.upper_m[a] - box.lower_m[a];
    if (!(extent >= min_extent_m)) {
      reject(join(path, "upper_m." + std::string(axis_names[a])),
             "must exceed lower_m." + std::string(axis_names[a]) + " by at least " + extent_reason +
                 " (" + format_number(min_extent_m) + " m), got an extent of " +
                 format_number(extent) + " m");
    }
  }
  return box;
}

class Resolver {
 public:
  Resolver(const v1::Scene& given, const ResolveOptions& options)
      : given_(given),
        options_(options),
        scene_(internal::with_defaults(given)),
        materials_("material", "materials"),
        populations_("population", "populations") {}

  ResolvedScene run() {
    ResolvedScene out;
    SimulationConfig& c = out.config;
    c.domain = convert_domain(scene_.domain());
    convert_materials(c);
    convert_populations(c);
    solve_dissipations(c);
    describe_materials(c, out.derivations);
    convert_models(c, out.derivations);
    check_periodic_lengths(c);
    convert_planes(c);
    convert_blade(c);
    convert_guards(c);
    convert_insertions(c);
    check_scene_size(c);
    c.gravity_m_per_s2 = to_vector(scene_.gravity_m_per_s2());
    convert_time(c);
    check_explicit_overlaps(c);
    convert_heat(c);
    if (c.heat) describe_heat(c, out.derivations);
    convert_phases(c, out.derivations);
    const double dt_s = check_time_step(c, out.warnings);
    out.output.snapshot_interval_s =
        output_interval(scene_.output().snapshot_interval_s(), "output.snapshot_interval_s", c,
                        dt_s, limits::kMaxSnapshots);
    out.output.series_interval_s =
        output_interval(scene_.output().series_interval_s(), "output.series_interval_s", c, dt_s,
                        limits::kMaxSeriesRows);
    describe_time_step(c, out.derivations);
    return out;
  }

 private:
  // Explicit particles whose spheres overlap beyond the overlap guard would fail the run at its
  // first step: refused here, naming both. A clump counts by its spheres, placed as the engine
  // places them (its bounding spheres may overlap while its spheres do not); spheres of one
  // clump are not compared. Pairs are found on a hash grid of cells one largest sphere diameter
  // wide, across periodic faces by the minimum image.
  void check_explicit_overlaps(const SimulationConfig& c) const {
    struct Listed {
      Vector3 position_m;
      double radius_m;
      std::size_t body;
      int member;  // the sphere's index in its clump; -1 for a sphere
      std::string path;
    };
    std::vector<Listed> spheres;
    double largest_m = 0.0;
    for (std::size_t i = 0; i < c.insertions.size(); ++i) {
      const auto* list = std::get_if<ExplicitInsertion>(&c.insertions[i]);
      if (list == nullptr) continue;
      for (std::size_t k = 0; k < list->particles.size(); ++k) {
        const ExplicitParticle& p = list->particles[k];
        const std::string path =
            join(join(indexed("insertions", i), "explicit_list"), indexed("particles", k));
        const Population& population = c.populations[static_cast<std::size_t>(p.population)];
        const std::size_t body = spheres.empty() ? 0 : spheres.back().body + 1;
        if (!population.clumps()) {
          spheres.push_back({p.position_m, p.radius_m, body, -1, path});
          largest_m = std::max(largest_m, 2.0 * p.radius_m);
          continue;
        }
        const ClumpShape& shape = population.shapes[static_cast<std::size_t>(p.shape)];
        const Eigen::Matrix3d rotation = p.orientation.toRotationMatrix();
        const double d = 2.0 * p.radius_m;
        for (std::size_t u = 0; u < shape.sphere_count(); ++u) {
          spheres.push_back({p.position_m + rotation * (d * shape.sphere_offset[u]),
                             d * shape.sphere_radius[u], body, static_cast<int>(u), path});
          largest_m = std::max(largest_m, 2.0 * d * shape.sphere_radius[u]);
        }
      }
    }
    if (spheres.size() < 2) return;
    const Vector3 length = c.domain.upper_m - c.domain.lower_m;
    const bool periodic[3] = {c.domain.periodic_x, c.domain.periodic_y, false};
    std::array<std::int64_t, 3> dims{};
    for (int a = 0; a < 3; ++a)
      dims[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(length[a] / largest_m));
    auto cell_of = [&](const Vector3& x) {
      std::array<std::int64_t, 3> cell{};
      for (int a = 0; a < 3; ++a) {
        cell[a] = std::clamp<std::int64_t>(
            static_cast<std::int64_t>((x[a] - c.domain.lower_m[a]) / length[a] * dims[a]), 0,
            dims[a] - 1);
      }
      return cell;
    };
    std::map<std::array<std::int64_t, 3>, std::vector<std::size_t>> grid;
    for (std::size_t i = 0; i < spheres.size(); ++i)
      grid[cell_of(spheres[i].position_m)].push_back(i);
    const double bound = c.guards.max_overlap_ratio;
    for (std::size_t i = 0; i < spheres.size(); ++i) {
      const std::array<std::int64_t, 3> here = cell_of(spheres[i].position_m);
      std::vector<std::array<std::int64_t, 3>> visited;
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            std::array<std::int64_t, 3> other{here[0] + dx, here[1] + dy, here[2] + dz};
            bool inside = true;
            for (int a = 0; a < 3; ++a) {
              if (periodic[a]) other[a] = ((other[a] % dims[a]) + dims[a]) % dims[a];
              inside = inside && other[a] >= 0 && other[a] < dims[a];
            }
            if (!inside || std::find(visited.begin(), visited.end(), other) != visited.end())
              continue;
            visited.push_back(other);
            const auto found = grid.find(other);
            if (found == grid.end()) continue;
            for (const std::size_t j : found->second) {
              if (j >= i || spheres[j].body == spheres[i].body) continue;
              Vector3 separation = spheres[i].position_m - spheres[j].position_m;
              for (int a = 0; a < 3; ++a) {
                if (periodic[a]) separation[a] -= length[a] * std::round(separation[a] / length[a]);
              }
              const double overlap_m =
                  spheres[i].radius_m + spheres[j].radius_m - separation.norm();
              const double ratio = overlap_m / std::min(spheres[i].radius_m, spheres[j].radius_m);
              if (ratio > bound) {
                reject(spheres[i].path,
                       "overlaps " + spheres[j].path +
                           clump_spheres(spheres[i].member, spheres[j].member) + " by " +
                           brief(100.0 * ratio) +
                           "% of the smaller radius, more than guards.max_overlap_ratio (" +
                           brief(100.0 * bound) + "%)");
              }
            }
          }
        }
      }
    }
  }

  // " (its sphere 3 and the other's sphere 0)" where clumps overlap; "" for two spheres.
  static std::string clump_spheres(int mine, int theirs) {
    auto name = [](int member) { return "sphere " + std::to_string(member); };
    if (mine < 0 && theirs < 0) return "";
    if (theirs < 0) return " (its " + name(mine) + ")";
    if (mine < 0) return " (with its " + name(theirs) + ")";
    return " (its " + name(mine) + " and the other's " + name(theirs) + ")";
  }

  void solve_dissipations(SimulationConfig& c) const {
    for (int i = 0; i < scene_.materials_size(); ++i) {
      const v1::Material& in = scene_.materials(i);
      if (!in.has_restitution()) continue;
      solve_dissipation(in.restitution(), join(indexed("materials", i), "restitution"),
                        c.materials[static_cast<std::size_t>(i)]);
    }
  }

  // Bodies and spheres the insertions will place, before anything is allocated for them.
  static void check_scene_size(const SimulationConfig& c) {
    const SceneSize size = estimated_size(c);
    if (size.bodies > limits::kMaxBodies || size.spheres > limits::kMaxBodies) {
      reject("insertions", "the insertions would place about " + brief(size.bodies) +
                               " bodies of " + brief(size.spheres) + " spheres, more than " +
                               brief(limits::kMaxBodies));
    }
  }

  // The step must resolve the shortest contact (the integrator's stable limit, docs/physics.md),
  // unless the options force it, and the run's step count must fit the step counters; returns dt.
  double check_time_step(const SimulationConfig& c, std::vector<std::string>& warnings) const {
    const TimeStepEstimate estimate = estimate_time_step(c);
    const double dt_s = estimate.dt_s;
    const double steps_per_contact = estimate.hertz_contact_time_s / dt_s;
    if (!(steps_per_contact >= kMinStepsPerContact)) {
      const bool fixed = c.time_step.fixed_dt_s > 0.0;
      const std::string path = fixed ? "time_step.fixed_dt_s" : "time_step.fraction";
      const std::string what =
          "dt = " + brief(dt_s) + " s resolves the Hertz contact time " +
          brief(estimate.hertz_contact_time_s) + " s (" + estimate.limiting_contact + " at " +
          brief(c.time_step.max_expected_speed_m_per_s) + " m/s) in " + brief(steps_per_contact) +
          " steps, fewer than the integrator's stable limit of " +
          format_number(kMinStepsPerContact) +
          " (dt <= " + brief(estimate.hertz_contact_time_s / kMinStepsPerContact) + " s)";
      if (!options_.force_time_step) reject(path, what);
      warnings.push_back(path + ": " + what + "; forced: collisions may gain energy");
    }
    const double steps = c.end_time_s / dt_s;
    if (!(steps <= limits::kMaxSteps)) {
      reject("end_time_s",
             format_number(c.end_time_s) + " s is " + brief(steps) +
                 " steps of dt = " + brief(dt_s) + " s (" +
                 (c.time_step.fixed_dt_s > 0.0 ? "time_step.fixed_dt_s" : "the estimate") +
                 "), more than the " + brief(limits::kMaxSteps) + " (2^53) a run may take");
    }
    return dt_s;
  }

  // At least one time step (output is due at most once per step), and at most `max_outputs` over
  // the run.
  static double output_interval(double interval_s, const std::string& path,
                                const SimulationConfig& c, double dt_s, double max_outputs) {
    at_least(interval_s, path, dt_s, "the time step");
    const double outputs = c.end_time_s / interval_s;
    if (outputs > max_outputs) {
      reject(path, "gives " + brief(outputs) + " outputs over end_time_s = " +
                       format_number(c.end_time_s) + " s, more than " + brief(max_outputs) +
                       "; must be >= " + format_number(c.end_time_s / max_outputs) + " s");
    }
    return interval_s;
  }

  void convert_materials(SimulationConfig& c) {
    c.materials.clear();
    for (int i = 0; i < scene_.materials_size(); ++i) {
      const std::string path = indexed("materials", i);
      materials_.add(scene_.materials(i).name(), i);
      c.materials.push_back(convert_material(scene_.materials(i), path));
    }
  }

  void convert_populations(SimulationConfig& c) {
    if (scene_.populations().empty()) reject("populations", "at least one population is required");
    for (int i = 0; i < scene_.populations_size(); ++i) {
      const v1::Population& in = scene_.populations(i);
      const std::string path = indexed("populations", i);
      populations_.add(in.name(), i);
      Population p;
      p.name = in.name();
      p.material = materials_.find(in.material(), join(path, "material"));
      p.diameter_min_m = diameter(in.diameter_min_m(), join(path, "diameter_min_m"));
      p.diameter_max_m = diameter(at_least(in.diameter_max_m(), join(path, "diameter_max_m"),
                                           p.diameter_min_m, "diameter_min_m"),
                                  join(path, "diameter_max_m"));
      p.temperature_k = temperature(in.temperature_k(), join(path, "temperature_k"));
      convert_shapes(in, path, p);
      largest_diameter_m_ = std::max(largest_diameter_m_, p.diameter_max_m);
      c.populations.push_back(p);
    }
  }

  static void convert_shapes(const v1::Population& in, const std::string& path, Population& p) {
    switch (in.shapes_case()) {
      case v1::Population::kShapeLibrary: {
        const std::string library_path = join(path, "shape_library");
        const auto& shapes = in.shape_library().shapes();
        if (shapes.empty() || shapes.size() > kMaxShapesPerLibrary) {
          reject(join(library_path, "shapes"),
                 "a library needs 1 to " + std::to_string(kMaxShapesPerLibrary) + " shapes");
        }
        for (int s = 0; s < shapes.size(); ++s)
          p.shapes.push_back(from_proto(shapes[s], join(library_path, indexed("shapes", s))));
        break;
      }
      case v1::Population::kBundledShapes:
        p.shapes = load_bundled_shapes(in.bundled_shapes(), join(path, "bundled_shapes"));
        break;
      case v1::Population::SHAPES_NOT_SET: break;
    }
  }

  void describe_materials(const SimulationConfig& c, std::vector<std::string>& derivations) const {
    for (std::size_t i = 0; i < c.materials.size(); ++i) {
      const v1::Material& given = i < static_cast<std::size_t>(given_.materials_size())
                                      ? given_.materials(static_cast<int>(i))
                                      : v1::Material::default_instance();
      derivations.push_back(dissipation_derivation(
          scene_.materials(static_cast<int>(i)), given, c.materials[i], indexed("materials", i),
          internal::reference_diameter_m(scene_, c.materials[i].name)));
    }
  }

  void convert_models(SimulationConfig& c, std::vector<std::string>& derivations) const {
    const v1::Models& in = scene_.models();
    switch (in.tangential()) {
      case v1::TANGENTIAL_MODEL_NONE: c.models.tangential = TangentialModel::kNone; break;
      case v1::TANGENTIAL_MODEL_MINDLIN: c.models.tangential = TangentialModel::kMindlin; break;
      default: reject("models.tangential", "unknown value " + std::to_string(in.tangential()));
    }
    switch (in.adhesion()) {
      case v1::ADHESION_MODEL_NONE: c.models.adhesion = AdhesionModel::kNone; break;
      case v1::ADHESION_MODEL_JKR: c.models.adhesion = AdhesionModel::kJkr; break;
      default: reject("models.adhesion", "unknown value " + std::to_string(in.adhesion()));
    }
    c.models.thermal_softening = in.thermal_softening();
    c.models.modulus_floor_fraction = within(
        in.modulus_floor_fraction(), "models.modulus_floor_fraction", {0.0, 1.0, false, true});
    switch (in.friction_limit()) {
      case v1::FRICTION_LIMIT_NET_LOAD: c.models.friction_limit = FrictionLimit::kNetLoad; break;
      case v1::FRICTION_LIMIT_ADHESION_CORRECTED:
        c.models.friction_limit = FrictionLimit::kAdhesionCorrected;
        break;
      default:
        reject("models.friction_limit", "unknown value " + std::to_string(in.friction_limit()));
    }
    if (in.has_rolling_resistance()) {
      const v1::RollingResistance& r = in.rolling_resistance();
      const std::string path = "models.rolling_resistance";
      RollingResistance& out = c.models.rolling_resistance.emplace();
      out.friction_coefficient =
          within(r.friction_coefficient(), path + ".friction_coefficient", {0.0, 1.0, true, true});
      out.damping_ratio = within(r.damping_ratio(), path + ".damping_ratio", {0.0, 1.0, true, true},
                                 " (a fraction of critical damping)");
      out.twisting_friction_coefficient =
          within(r.twisting_friction_coefficient(), path + ".twisting_friction_coefficient",
                 {0.0, 1.0, true, true});
    }
    if (given_.models().adhesion() == v1::ADHESION_MODEL_UNSPECIFIED) {
      derivations.push_back(
          c.models.adhesion == AdhesionModel::kJkr
              ? "models.adhesion: JKR, since a material has a positive surface energy"
              : "models.adhesion: none, since every surface energy is 0");
    }
  }

  // The minimum image convention holds only while no contact reaches half the box.
  void check_periodic_lengths(SimulationConfig& c) {
    c.skin_m = positive(scene_.skin_m(), "skin_m");
    const double needed_m = 2.0 * (largest_diameter_m_ + c.skin_m);
    const bool periodic[2] = {c.domain.periodic_x, c.domain.periodic_y};
    for (int a = 0; a < 2; ++a) {
      const double length_m = c.domain.upper_m[a] - c.domain.lower_m[a];
      if (periodic[a] && length_m < needed_m) {
        reject(std::string("domain.periodic_") + axis_names[a],
               "the box is " + format_number(length_m) + " m long in " + axis_names[a] +
                   ", less than 2 x (largest diameter + skin_m) = " + format_number(needed_m) +
                   " m, which periodic contacts need");
      }
    }
    // Listed pairs per sphere grow with the cube of (diameter + skin).
    c.skin_m = within(
        c.skin_m, "skin_m", {0.0, limits::kMaxSkinDiameters * largest_diameter_m_, false, true},
        " (up to " + format_number(limits::kMaxSkinDiameters) + " x the largest diameter)");
  }

  void convert_planes(SimulationConfig& c) {
    NameTable names("wall", "walls");
    if (scene_.has_substrate()) {
      const v1::Substrate& in = scene_.substrate();
      PlaneWall substrate;
      substrate.name = "substrate";
      substrate.point_m = Vector3(c.domain.lower_m.x(), c.domain.lower_m.y(),
                                  within(in.z_m(), "substrate.z_m",
                                         {c.domain.lower_m.z(), c.domain.upper_m.z(), true, false},
                                         " (inside the domain)"));
      substrate.normal = Vector3::UnitZ();
      substrate.material = materials_.find(in.material(), "substrate.material");
      substrate.temperature_k = temperature(in.temperature_k(), "substrate.temperature_k");
      c.planes.push_back(substrate);
    }
    for (int i = 0; i < scene_.walls_size(); ++i) {
      const v1::Wall& in = scene_.walls(i);
      const std::string path = indexed("walls", i);
      // Wall names label the wall loads (the run file's "<name>_force_x" series): they must not
      // collide with the substrate's or the blade's, nor be HDF5 paths.
      if (in.name() == "substrate" && scene_.has_substrate()) {
        reject(join(path, "name"), "'substrate' is the name of the substrate plane");
      }
      if (in.name() == "blade" && scene_.has_blade())
        reject(join(path, "name"), "'blade' is the name of the blade");
      if (in.name().find('/') != std::string::npos)
        reject(join(path, "name"), "must not contain '/'");
      if (std::any_of(in.name().begin(), in.name().end(),
                      [](unsigned char ch) { return ch < 0x20 || ch == 0x7f; })) {
        reject(join(path, "name"), "must not contain control characters");
      }
      names.add(in.name(), i);
      PlaneWall wall;
      wall.name = in.name();
      wall.point_m = to_vector(in.point_m());
      require_inside(wall.point_m, c.domain, join(path, "point_m"));
      Vector3 normal = to_vector(in.normal());
      const double largest = normal.cwiseAbs().maxCoeff();
      if (!(largest > 0.0)) reject(join(path, "normal"), "must not be zero");
      // Only a direction: components whose squares overflow are scaled down first.
      if (!std::isfinite(normal.squaredNorm())) normal /= largest;
      wall.normal = normal.normalized();
      wall.material = materials_.find(in.material(), join(path, "material"));
      wall.temperature_k = temperature(in.temperature_k(), join(path, "temperature_k"));
      c.planes.push_back(wall);
    }
  }

  void convert_blade(SimulationConfig& c) const {
    if (!scene_.has_blade()) return;
    const v1::Blade& in = scene_.blade();
    Blade b;
    b.material = materials_.find(in.material(), "blade.material");
    b.temperature_k = temperature(in.temperature_k(), "blade.temperature_k");
    b.gap_m = positive(in.gap_m(), "blade.gap_m");
    b.thickness_m = positive(in.thickness_m(), "blade.thickness_m");
    // Defaults derived from a field the user set are reported on that field.
    const bool height_given = given_.blade().has_height_m();
    if (!height_given && !(in.height_m() > 0.0)) {
      reject("blade.gap_m", "puts the blade's lower edge at or above the domain's top (" +
                                format_number(c.domain.upper_m.z()) +
                                " m), where the default height_m would be " +
                                format_number(in.height_m()) + " m");
    }
    b.height_m = positive(in.height_m(), "blade.height_m");
    // Inside the domain's x range: the spreading analyses lay columns of a fraction of a
    // diameter from the blade's front to the bed's end.
    const Interval domain_x{c.domain.lower_m.x(), c.domain.upper_m.x(), true, true};
    b.start_x_m = within(in.start_x_m(), "blade.start_x_m", domain_x, " (inside the domain)");
    b.speed_m_per_s = non_negative(in.speed_m_per_s(), "blade.speed_m_per_s");
    b.start_time_s = non_negative(in.start_time_s(), "blade.start_time_s");
    b.stop_x_m = within(at_least(in.stop_x_m(), "blade.stop_x_m", b.start_x_m, "blade.start_x_m"),
                        "blade.stop_x_m", domain_x, " (inside the domain)");
    c.blade = b;
  }

  void convert_insertions(SimulationConfig& c) const {
    if (scene_.insertions().empty()) reject("insertions", "at least one insertion is required");
    for (int i = 0; i < scene_.insertions_size(); ++i) {
      const v1::Insertion& in = scene_.insertions(i);
      const std::string path = indexed("insertions", i);
      switch (in.kind_case()) {
        case v1::Insertion::kRandomBox:
          c.insertions.emplace_back(
              convert_random_box(c, in.random_box(), join(path, "random_box")));
          break;
        case v1::Insertion::kLattice:
          c.insertions.emplace_back(convert_lattice(c, in.lattice(), join(path, "lattice")));
          break;
        case v1::Insertion::kExplicitList:
          c.insertions.emplace_back(
              convert_explicit(c, in.explicit_list(), join(path, "explicit_list")));
          break;
        case v1::Insertion::KIND_NOT_SET:
          reject(path, "set one of random_box, lattice, explicit_list");
      }
    }
  }

  RandomBoxInsertion convert_random_box(const SimulationConfig& c, const v1::RandomBoxInsertion& in,
                                        const std::string& path) const {
    RandomBoxInsertion r;
    r.target_volume_m3 = positive(in.target_volume_m3(), join(path, "target_volume_m3"));
    double total = 0.0;
    double largest_m = 0.0;
    // Each body placed picks its share among all of them.
    at_most_entries(in.shares_size(), limits::kMaxPopulations, join(path, "shares"));
    for (int s = 0; s < in.shares_size(); ++s) {
      const std::string share_path = join(path, indexed("shares", s));
      const int population =
          populations_.find(in.shares(s).population(), join(share_path, "population"));
      // Weights, normalised below: bounded so that their sum stays finite.
      const double fraction = within(in.shares(s).volume_fraction(),
                                     join(share_path, "volume_fraction"), {0.0, 1e6, false, true});
      r.shares.push_back({population, fraction});
      total += fraction;
      largest_m = std::max(largest_m, c.populations[population].bounding_diameter_max_m());
    }
    for (auto& share : r.shares) share.volume_fraction /= total;
    // Centres keep a radius from every face of the region.
    r.region = convert_region(in.region(), join(path, "region"), c.domain, largest_m,
                              "the largest (bounding) diameter inserted");
    r.seed = in.seed();
    r.max_attempts =
        count_in(in.max_attempts(), join(path, "max_attempts"), 1, limits::kMaxInsertionAttempts);
    return r;
  }

  LatticeInsertion convert_lattice(const SimulationConfig& c, const v1::LatticeInsertion& in,
                                   const std::string& path) const {
    LatticeInsertion l;
    l.population = populations_.find(in.population(), join(path, "population"));
    l.jitter_m = non_negative(in.jitter_m(), join(path, "jitter_m"));
    // Neighbouring sites, each jittered towards the other, must not overlap.
    l.spacing_m = at_least(in.spacing_m(), join(path, "spacing_m"),
                           c.populations[l.population].bounding_diameter_max_m() + 2.0 * l.jitter_m,
                           "the population's largest (bounding) diameter + 2 x jitter_m");
    l.velocity_amplitude_m_per_s =
        non_negative(in.velocity_amplitude_m_per_s(), join(path, "velocity_amplitude_m_per_s"));
    l.max_count = at_least_one(in.max_count(), join(path, "max_count"));
    l.seed = in.seed();
    l.region = convert_region(in.region(), join(path, "region"), c.domain, l.spacing_m,
                              "spacing_m (one site)");
    // The sites are counted per axis in int: each axis is bounded on its own, whatever max_count.
    for (int a = 0; a < 3; ++a) {
      const double sites = (l.region.upper_m[a] - l.region.lower_m[a]) / l.spacing_m;
      if (sites > limits::kMaxBodies) {
        reject(join(path, "spacing_m"), "gives " + brief(sites) + " sites along " + axis_names[a] +
                                            ", more than " + brief(limits::kMaxBodies));
      }
    }
    return l;
  }

  // A particle listed faster than the speed guard (or spinning with a surface speed |w| r above
  // it) would fail the run at its first check.
  static void require_under_speed_guard(const SimulationConfig& c, const ExplicitParticle& p,
                                        const std::string& path) {
    const double limit = c.guards.max_speed_m_per_s;
    const std::string bound = " (guards.max_speed_m_per_s, " + format_number(limit) + " m/s)";
    const double speed = p.velocity_m_per_s.stableNorm();  // its square may overflow
    if (!(speed <= limit)) {
      reject(join(path, "velocity_m_per_s"),
             "its magnitude must be <= the speed guard" + bound + ", got " + format_number(speed));
    }
    const double surface_speed = p.angular_velocity_rad_per_s.stableNorm() * p.radius_m;
    if (!(surface_speed <= limit)) {
      reject(join(path, "angular_velocity_rad_per_s"),
             "its magnitude times radius_m must be <= the speed guard" + bound + ", got " +
                 format_number(surface_speed) + " m/s");
    }
  }

  ExplicitInsertion convert_explicit(const SimulationConfig& c, const v1::ExplicitInsertion& in,
                                     const std::string& path) const {
    if (in.particles().empty()) reject(join(path, "particles"), "must list at least one particle");
    ExplicitInsertion e;
    for (int i = 0; i < in.particles_size(); ++i) {
      const v1::ExplicitParticle& p = in.particles(i);
      const std::string particle_path = join(path, indexed("particles", i));
      ExplicitParticle out;
      out.population = populations_.find(p.population(), join(particle_path, "population"));
      const Population& population = c.populations[out.population];
      out.radius_m =
          within(p.radius_m(), join(particle_path, "radius_m"),
                 {0.5 * population.diameter_min_m, 0.5 * population.diameter_max_m, true, true},
                 " (the radii of population '" + population.name + "')");
      out.position_m = to_vector(p.position_m());
      require_inside(out.position_m, c.domain, join(particle_path, "position_m"));
      out.velocity_m_per_s = to_vector(p.velocity_m_per_s());
      out.angular_velocity_rad_per_s = to_vector(p.angular_velocity_rad_per_s());
      require_under_speed_guard(c, out, particle_path);
      out.temperature_k = temperature(p.temperature_k(), join(particle_path, "temperature_k"));
      if (population.clumps()) {
        out.shape = p.shape();
        if (out.shape < 0 || out.shape >= static_cast<int>(population.shapes.size())) {
          reject(join(particle_path, "shape"), "must index one of the population's " +
                                                   std::to_string(population.shapes.size()) +
                                                   " shapes");
        }
        if (p.has_orientation()) {
          const auto& q = p.orientation();
          out.orientation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
          const double norm = out.orientation.norm();
          if (!(std::abs(norm - 1.0) < 1e-3))
            reject(join(particle_path, "orientation"),
                   "must be a unit quaternion (w, x, y, z), to within 1e-3");
          out.orientation.normalize();
        }
      } else if (p.shape() != 0 || p.has_orientation()) {
        reject(join(particle_path, p.shape() != 0 ? "shape" : "orientation"),
               "only for particles of a clump population");
      }
      e.particles.push_back(out);
    }
    return e;
  }

  void convert_time(SimulationConfig& c) const {
    const v1::TimeStep& t = scene_.time_step();
    c.time_step.fixed_dt_s = non_negative(t.fixed_dt_s(), "time_step.fixed_dt_s");
    c.time_step.fraction = within(t.fraction(), "time_step.fraction", {0.0, 1.0, false, true});
    c.time_step.max_expected_speed_m_per_s = within(
        t.max_expected_speed_m_per_s(), "time_step.max_expected_speed_m_per_s", kImpactSpeeds);
    c.end_time_s = positive(scene_.end_time_s(), "end_time_s");
  }

  // Before the insertions: a listed particle starts under the speed guard.
  void convert_guards(SimulationConfig& c) const {
    const v1::Guards& g = scene_.guards();
    c.guards.max_overlap_ratio =
        within(g.max_overlap_ratio(), "guards.max_overlap_ratio", {0.0, 1.0, false, true});
    c.guards.max_speed_m_per_s = within(g.max_speed_m_per_s(), "guards.max_speed_m_per_s",
                                        {0.0, limits::kMaxGuardSpeedMPerS, false, true});
    c.guards.check_interval_steps = count_in(
        g.check_interval_steps(), "guards.check_interval_steps", 1, limits::kMaxIntervalSteps);
    // A blade faster than the blow-up speed would trip the speed guard on every body it pushes.
    if (c.blade && c.blade->speed_m_per_s > c.guards.max_speed_m_per_s) {
      reject("blade.speed_m_per_s", "must be <= guards.max_speed_m_per_s (" +
                                        format_number(c.guards.max_speed_m_per_s) + "), got " +
                                        format_number(c.blade->speed_m_per_s));
    }
  }

  void convert_heat(SimulationConfig& c) const {
    if (!scene_.has_heat()) return;
    const v1::HeatTransfer& in = scene_.heat();
    HeatTransfer& h = c.heat.emplace();
    h.conduction = in.conduction();
    h.radiation = in.radiation();
    h.convection = in.convection();
    h.latent_heat = in.latent_heat();
    h.ambient_temperature_k = temperature(in.ambient_temperature_k(), "heat.ambient_temperature_k");
    h.reference_diameter_m = within(in.reference_diameter_m(), "heat.reference_diameter_m",
                                    {0.0, 2.0 * largest_diameter_m_, false, true},
                                    " (up to twice the largest diameter)");
    h.radiation_cutoff_diameters = within(in.radiation_cutoff_diameters(),
                                          "heat.radiation_cutoff_diameters", {0.0, 5.0, false, true});
    h.radiation_skin_diameters = within(in.radiation_skin_diameters(),
                                        "heat.radiation_skin_diameters", {0.0, 2.0, false, true});
    // The list and the update cadence count steps: bounded so that no counter can overflow and a
    // stale list cannot outlive a run.
    h.radiation_list_interval = count_in(
        in.radiation_list_interval(), "heat.radiation_list_interval", 0, limits::kMaxIntervalSteps);
    h.interval_steps =
        count_in(in.interval_steps(), "heat.interval_steps", 1, limits::kMaxIntervalSteps);
    if (h.radiation) {
      const double reach_m =
          (h.radiation_cutoff_diameters + h.radiation_skin_diameters) * h.reference_diameter_m;
      const bool periodic[2] = {c.domain.periodic_x, c.domain.periodic_y};
      for (int a = 0; a < 2; ++a) {
        const double length_m = c.domain.upper_m[a] - c.domain.lower_m[a];
        if (periodic[a] && length_m < 2.0 * reach_m) {
          reject("heat.radiation_cutoff_diameters",
                 "the radiation reach (cut-off + skin) x D50 = " + format_number(reach_m) +
                     " m is more than half the periodic length in " + axis_names[a] + " (" +
                     format_number(length_m) + " m)");
        }
      }
    }
    if (!in.has_frozen_mechanics()) return;
    const v1::FrozenMechanics& f = in.frozen_mechanics();
    FrozenMechanics& rule = h.frozen_mechanics.emplace();
    rule.kinetic_energy_ratio = within(f.kinetic_energy_ratio(),
                                       "heat.frozen_mechanics.kinetic_energy_ratio",
                                       {0.0, 1.0, false, true});
    rule.displacement_ratio = within(f.displacement_ratio(),
                                     "heat.frozen_mechanics.displacement_ratio",
                                     {0.0, 1.0, false, true});
    rule.check_interval_steps =
        count_in(f.check_interval_steps(), "heat.frozen_mechanics.check_interval_steps", 1,
                 limits::kMaxIntervalSteps);
    rule.modulus_change = within(f.modulus_change(), "heat.frozen_mechanics.modulus_change",
                                 {0.0, 1.0, false, true});
    rule.thermal_step_fraction =
        within(f.thermal_step_fraction(), "heat.frozen_mechanics.thermal_step_fraction",
               {0.0, 1.0, false, true});
    rule.max_thermal_step_s = within(f.max_thermal_step_s(),
                                     "heat.frozen_mechanics.max_thermal_step_s",
                                     {0.0, 1.0, false, true});
  }

  void convert_phases(SimulationConfig& c, std::vector<std::string>& derivations) const {
    if (!scene_.has_phases()) return;
    const v1::Phases& in = scene_.phases();
    if (in.has_heating() && !c.heat) {
      reject("phases.heating", "only with heat transfer: the scene has no heat block");
    }
    PhaseRules& rules = c.phases.emplace();
    rules.check_interval_steps = count_in(in.check_interval_steps(), "phases.check_interval_steps",
                                          1, limits::kMaxIntervalSteps);
    rules.settling.min_time_s = within(in.settling().min_time_s(), "phases.settling.min_time_s",
                                       {0.0, c.end_time_s, true, true}, " s (up to end_time_s)");
    const v1::RelaxationPhase& relaxation = in.relaxation();
    rules.relaxation.kinetic_energy_ratio =
        within(relaxation.kinetic_energy_ratio(), "phases.relaxation.kinetic_energy_ratio",
               {0.0, 1.0, false, true});
    if (!(c.gravity_m_per_s2.norm() > 0.0)) {
      reject("phases.relaxation.kinetic_energy_ratio",
             "is relative to sum m |g| d, which is 0 without gravity");
    }
    if (relaxation.has_max_time_s()) {
      rules.relaxation.max_time_s =
          positive(relaxation.max_time_s(), "phases.relaxation.max_time_s");
    }
    std::string heating = "no heating phase (no heat transfer)";
    if (c.heat) {
      const v1::HeatingPhase& h = in.heating();
      rules.heating.max_rate_k_per_s =
          positive(h.max_rate_k_per_s(), "phases.heating.max_rate_k_per_s");
      rules.heating.window_s = positive(h.window_s(), "phases.heating.window_s");
      if (h.has_max_time_s()) {
        rules.heating.max_time_s = positive(h.max_time_s(), "phases.heating.max_time_s");
      }
      heating = "heating until |dT_mean/dt| <= " + brief(rules.heating.max_rate_k_per_s) +
                " K/s over " + brief(rules.heating.window_s) + " s" +
                (h.has_max_time_s() ? " or for " + brief(rules.heating.max_time_s) + " s" : "");
    }
    derivations.push_back(
        "phases: settling for " + brief(rules.settling.min_time_s) +
        " s, relaxation until KE / (sum m |g| d) <= " +
        brief(rules.relaxation.kinetic_energy_ratio) +
        (relaxation.has_max_time_s() ? " or for " + brief(rules.relaxation.max_time_s) + " s"
                                     : "") +
        (c.blade ? ", not before blade.start_time_s = " + brief(c.blade->start_time_s) +
                       " s; spreading while the blade travels"
                 : "") +
        "; " + heating + "; checks every " + std::to_string(rules.check_interval_steps) +
        " steps; done ends the run");
  }

  static void describe_heat(const SimulationConfig& c, std::vector<std::string>& derivations) {
    const HeatTransfer& h = *c.heat;
    for (const Material& m : c.materials) {
      // The engine's correction, written out here for the user: k_ph (E/E_ph)^(2/3).
      const double ratio = m.youngs_modulus_pa / m.physical_youngs_modulus_pa;
      derivations.push_back("heat: '" + m.name + "' conducts with k = k_ph (E/E_ph)^(2/3) = " +
                            brief(m.thermal_conductivity_w_per_m_k) + " x " +
                            brief(std::cbrt(ratio * ratio)) + " = " +
                            brief(m.thermal_conductivity_w_per_m_k * std::cbrt(ratio * ratio)) +
                            " W/(m K)");
    }
    std::string terms = h.conduction ? "conduction" : "";
    if (h.radiation) {
      terms += std::string(terms.empty() ? "" : ", ") + "radiation within " +
               brief(h.radiation_cutoff_diameters) + " x D50 = " +
               brief(h.radiation_cutoff_diameters * h.reference_diameter_m) + " m";
    }
    if (h.convection) terms += std::string(terms.empty() ? "" : ", ") + "convection";
    if (h.latent_heat) terms += std::string(terms.empty() ? "" : ", ") + "latent heat";
    derivations.push_back("heat: " + (terms.empty() ? std::string("no heat flows") : terms) +
                          "; an update every " + std::to_string(h.interval_steps) + " step(s)" +
                          (h.frozen_mechanics ? "; mechanics freeze at rest" : ""));
  }

  static void describe_time_step(const SimulationConfig& c, std::vector<std::string>& derivations) {
    const TimeStepEstimate estimate = estimate_time_step(c);
    const double estimated_s =
        c.time_step.fraction * std::min(estimate.rayleigh_time_s, estimate.hertz_contact_time_s);
    const std::string basis = brief(c.time_step.fraction) + " x min(Rayleigh time " +
                              brief(estimate.rayleigh_time_s) + " s, Hertz contact time " +
                              brief(estimate.hertz_contact_time_s) + " s of " +
                              estimate.limiting_contact + " at " +
                              brief(c.time_step.max_expected_speed_m_per_s) + " m/s)";
    if (c.time_step.fixed_dt_s > 0.0) {
      derivations.push_back("time step: fixed dt = " + brief(c.time_step.fixed_dt_s) +
                            " s; the estimate would be " + basis + " = " + brief(estimated_s) +
                            " s");
    } else {
      derivations.push_back("time step: dt = " + basis + " = " + brief(estimate.dt_s) + " s");
    }
  }

  const v1::Scene& given_;
  const ResolveOptions options_;
  const v1::Scene scene_;
  NameTable materials_;
  NameTable populations_;
  double largest_diameter_m_ = 0.0;
};

}  // namespace

ResolvedScene resolve_scene(const v1::Scene& scene, const ResolveOptions& options) {
  require_finite(scene, "");
  check_list_lengths(scene);
  return Resolver(scene, options).run();
}

}  // namespace powderdem::scene
