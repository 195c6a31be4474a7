#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>

#include "core/cross.hpp"
#include "integrate/velocity_verlet.hpp"
#include "pipeline/simulation_impl.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/parallel.hpp"

namespace powderdem {
namespace {

// A body leaving the domain faster than this many times the speed the scene expects fails the run
// (docs/physics.md, "Stability guards").
constexpr double kEscapeSpeedFactor = 10.0;
// Kinetic plus gravitational energy may not grow by more than this many times its scale where
// nothing feeds energy in.
constexpr double kEnergyGrowthFactor = 1.0;

}  // namespace

// The step as an ordered list of stages. A new stage (a thermal update, an analysis) is one entry
// here and one member function; a scene leaves out the stages of models it does not use.
void Simulation::Impl::build_stages() {
  stages.clear();
  if (blade) stages.push_back({"blade motion", &Impl::move_blade});
  stages.push_back({"kick, drift, gather", &Impl::kick_drift_gather});
  stages.push_back({"removal", &Impl::remove_escaped});
  stages.push_back({"lists", &Impl::update_lists});
  stages.push_back({"contact pass", &Impl::run_contact_pass});
  stages.push_back({"reductions, kick", &Impl::reduce_and_kick});
  if (heat) stages.push_back({"heat", &Impl::update_heat, heat->settings.interval_steps});
  stages.push_back({"clock", &Impl::advance_clock});
  stages.push_back({"overlap guard", &Impl::check_overlap});
  stages.push_back({"state guard", &Impl::check_state, config.guards.check_interval_steps});
  stages.push_back({"phases", &Impl::update_phases});
  if (heat && heat->settings.frozen_mechanics) {
    stages.push_back({"freeze check", &Impl::check_freeze,
                      heat->settings.frozen_mechanics->check_interval_steps});
  }
  profile.assign(stages.size(), StageTime{});
  for (std::size_t k = 0; k < stages.size(); ++k) profile[k].name = stages[k].name;
}

void Simulation::Impl::advance() {
  team = resolve_threads(threads);
  if (heat && heat->frozen.active) {
    advance_frozen();
    return;
  }
  const std::int64_t number = step + 1;
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const Stage& stage = stages[k];
    if (number % stage.every_steps != 0) continue;
    if (!profiling) {
      (this->*stage.run)();
      continue;
    }
    const auto start = std::chrono::steady_clock::now();
    (this->*stage.run)();
    profile[k].seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++profile[k].runs;
  }
}

void Simulation::Impl::move_blade() {
  blade->advance(time_s, dt_s);
  walls.back() = blade->wall(time_s);
}

// The first half kick and the drift of every body, its spheres gathered (their load sums
// cleared for the contact pass), and on the way the first body to leave the domain and the
// largest sphere displacement since the lists were built. One parallel region: each chunk of
// bodies runs the loops over its own bodies and their spheres (separate loops, so that each
// stays a tight one).
void Simulation::Impl::kick_drift_gather() {
  const Eigen::Index n = bodies.size();
  // The reference positions belong to the current lists; stale lists are rebuilt anyway.
  const bool track_displacement = !lists_stale;
  const double half_dt_s = 0.5 * dt_s;
  const bool all_spheres = every_body_a_sphere();
  const std::vector<std::int64_t>& first_body = split_bodies();
  motion_scans.assign(first_body.size() - 1, MotionScan{n, 0.0});
  for_each_split_chunk(first_body, [&](int chunk, IndexRange range) {
    if (range.begin == range.end) return;
    if (all_spheres) {
      // Branch-free loops over the arrays (the drift and the gather vectorise): a quarter of the
      // region in a falling bed.
      for (std::int64_t i = range.begin; i < range.end; ++i) half_kick_sphere(bodies, half_dt_s, i);
      const Eigen::Index count = range.end - range.begin;
      auto own = [&](Eigen::Matrix3Xd& m) { return m.middleCols(range.begin, count); };
      own(bodies.position_m) += dt_s * own(bodies.velocity_m_per_s);
      own(spheres.position_m) = own(bodies.position_m);
      own(spheres.velocity_m_per_s) = own(bodies.velocity_m_per_s);
      clear_sphere_loads(range.begin, range.end);
    } else {
      for (std::int64_t i = range.begin; i < range.end; ++i) {
        half_kick_body(bodies, half_dt_s, i);
        drift_body(bodies, dt_s, i);
      }
      for (std::int64_t i = range.begin; i < range.end; ++i) gather_body(i);
    }
    const std::int64_t first_sphere = bodies.first_sphere[range.begin];
    const std::int64_t end_sphere =
        bodies.first_sphere[range.end - 1] + bodies.sphere_count[range.end - 1];
    MotionScan& scan = motion_scans[chunk];
    for (std::int64_t i = range.begin; i < range.end; ++i) {
      bool past_end = false;
      if (escaped(i, past_end)) {
        scan.first_leaving = i;
        break;
      }
    }
    if (!track_displacement) return;
    double largest_sq_m2 = 0.0;
    for (std::int64_t s = first_sphere; s < end_sphere; ++s) {
      largest_sq_m2 = std::max(
          largest_sq_m2, (spheres.position_m.col(s) - reference_position_m.col(s)).squaredNorm());
    }
    scan.largest_displacement_sq_m2 = largest_sq_m2;
  });
  motion = MotionScan{n, 0.0};
  for (const MotionScan& scan : motion_scans) {
    motion.first_leaving = std::min(motion.first_leaving, scan.first_leaving);
    motion.largest_displacement_sq_m2 =
        std::max(motion.largest_displacement_sq_m2, scan.largest_displacement_sq_m2);
  }
}

void Simulation::Impl::reduce_and_kick() { reduce_contacts(true); }

bool Simulation::Impl::every_body_a_sphere() {
  SpheresOnly& known = spheres_only;
  if (known.bodies != bodies.size() || known.body_order != body_order) {
    known.bodies = bodies.size();
    known.body_order = body_order;
    known.value =
        spheres.size() == bodies.size() &&
        std::all_of(bodies.shape.begin(), bodies.shape.end(), [](int s) { return s < 0; });
  }
  return known.value;
}

void Simulation::Impl::advance_clock() {
  time_s += dt_s;
  ++step;
}

// memset's wide stores: Eigen's setZero writes 16 bytes at a time, and this runs every step.
void Simulation::Impl::clear_sphere_loads(std::int64_t first, std::int64_t end) {
  const auto count = static_cast<std::size_t>(3 * (end - first));
  std::memset(spheres.force_n.col(first).data(), 0, sizeof(double) * count);
  std::memset(spheres.torque_n_m.col(first).data(), 0, sizeof(double) * count);
}

// A sphere's world position and velocity: its body's, plus for a clump the rotated offset
// arm a = R offset and omega x a; its load sums cleared for the contact pass.
POWDERDEM_LOOP_BODY inline void Simulation::Impl::gather_body(std::int64_t i) {
  const int first = bodies.first_sphere[i];
  spheres.force_n.middleCols(first, bodies.sphere_count[i]).setZero();
  spheres.torque_n_m.middleCols(first, bodies.sphere_count[i]).setZero();
  if (bodies.shape[i] < 0) {
    spheres.position_m.col(first) = bodies.position_m.col(i);
    spheres.velocity_m_per_s.col(first) = bodies.velocity_m_per_s.col(i);
    return;
  }
  const Eigen::Matrix3d rotation = orientation_of(bodies, i).toRotationMatrix();
  for (int s = first; s < first + bodies.sphere_count[i]; ++s) {
    const Vector3 arm = rotation * spheres.offset_m.col(s);
    spheres.position_m.col(s) = bodies.position_m.col(i) + arm;
    spheres.velocity_m_per_s.col(s) =
        bodies.velocity_m_per_s.col(i) + cross(bodies.angular_velocity_rad_per_s.col(i), arm);
  }
}

void Simulation::Impl::gather() {
  parallel_for(team, bodies.size(), [this](std::int64_t i) POWDERDEM_LOOP_BODY { gather_body(i); });
}

void Simulation::Impl::update_lists() {
  if (needs_rebuild()) rebuild_contacts();
}

bool Simulation::Impl::escaped(Eigen::Index body, bool& past_end) const {
  const Vector3 x = bodies.position_m.col(body);
  past_end = x.x() > config.domain.removal_x_m;
  if (past_end) return true;
  for (int axis = 0; axis < 3; ++axis) {
    if (!box.periodic(axis) &&
        (x[axis] < config.domain.lower_m[axis] || x[axis] > config.domain.upper_m[axis])) {
      return true;
    }
  }
  return false;
}

void Simulation::Impl::remove_escaped() {
  // Most steps lose nothing (the motion pass looked): the bodies that stay are listed only when
  // one leaves.
  const Eigen::Index n = bodies.size();
  const Eigen::Index first_leaving = motion.first_leaving;
  if (first_leaving >= n) return;
  std::vector<std::int32_t> kept(first_leaving);
  std::iota(kept.begin(), kept.end(), 0);
  // Powder leaves at about the speeds the scene expects; a body flung out far faster was thrown
  // by an instability, and removing it would hide the blow-up.
  const double expected = std::max(config.time_step.max_expected_speed_m_per_s,
                                   config.blade ? config.blade->speed_m_per_s : 0.0);
  bool past_end = false;
  for (Eigen::Index i = first_leaving; i < n; ++i) {
    if (escaped(i, past_end)) {
      const double speed = bodies.velocity_m_per_s.col(i).norm();
      if (speed > kEscapeSpeedFactor * expected) {
        std::ostringstream what;
        what << "left the domain at " << speed << " m/s, more than " << kEscapeSpeedFactor
             << " x the expected speed of " << expected
             << " m/s (time_step.max_expected_speed_m_per_s, the blade's speed): an instability "
                "threw it out";
        fail(what.str(), bodies.id[i]);
      }
      ++(past_end ? removed_past_end : removed_outside);
      if (heat) heat->books.removed_heat_j += body_heat_content_j(i);
    } else {
      kept.push_back(static_cast<std::int32_t>(i));
    }
  }
  reorder_bodies(kept);
}

void Simulation::Impl::reorder_bodies(const std::vector<std::int32_t>& order) {
  std::vector<std::int32_t> sphere_order;  // old index of each sphere, in the new order
  for (const std::int32_t body : order) {
    const std::int32_t first = bodies.first_sphere[body];
    for (std::int32_t s = first; s < first + bodies.sphere_count[body]; ++s)
      sphere_order.push_back(s);
  }
  select_fields(bodies, order);
  select_fields(spheres, sphere_order);
  std::int32_t next_sphere = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    bodies.first_sphere[k] = next_sphere;
    for (std::int32_t s = next_sphere; s < next_sphere + bodies.sphere_count[k]; ++s) {
      spheres.owner[s] = static_cast<std::int32_t>(k);
    }
    next_sphere += bodies.sphere_count[k];
  }
  // Sphere indices changed: the lists must be rebuilt before the next force evaluation.
  lists_stale = true;
  ++body_order;
  if (heat && heat->radiation_listed) renumber_radiation(sphere_order);
}

void Simulation::Impl::fail(const std::string& what, std::int64_t body) {
  std::ostringstream message;
  message << what << " (body " << body << ", t = " << time_s << " s, step " << step << ")";
  failure = message.str();
  failure_body = body;
  throw SimulationFailure(failure, body, time_s);
}

void Simulation::Impl::check_overlap() {
  if (contacts.max_overlap_ratio > config.guards.max_overlap_ratio) {
    std::ostringstream what;
    what << "overlap of " << contacts.max_overlap_ratio * 100.0
         << "% of the radius exceeds the bound of " << config.guards.max_overlap_ratio * 100.0
         << "%: contacts too soft (temperature near T_m?) or time step too large";
    fail(what.str(), bodies.id[spheres.owner[contacts.max_overlap_sphere]]);
  }
}

bool Simulation::Impl::energy_enters() const {
  if (blade && blade->started(time_s) && !blade->stopped()) return true;
  if (heat && config.models.thermal_softening) return true;
  for (int axis = 0; axis < 3; ++axis) {
    if (box.periodic(axis) && config.gravity_m_per_s2[axis] != 0.0) return true;
  }
  return false;
}

double Simulation::Impl::mechanical_energy_j() const {
  double energy_j = 0.0;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    energy_j += kinetic_energy_j(bodies, i) -
                bodies.mass_kg[i] * config.gravity_m_per_s2.dot(bodies.position_m.col(i));
  }
  return energy_j;
}

void Simulation::Impl::arm_energy_guard() {
  energy_reference = EnergyReference{};
  if (energy_enters()) return;
  // What the scene may legitimately turn into kinetic energy: what it has, a fall of one diameter
  // for every body, and every body at the speed the scene expects (elastic energy stored in
  // initial overlaps, adhesion's snap-in). Growth beyond all of them is the integrator's doing.
  const double g = config.gravity_m_per_s2.norm();
  const double expected_speed = config.time_step.max_expected_speed_m_per_s;
  double kinetic_j = 0.0;
  double lift_j = 0.0;
  double expected_j = 0.0;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    kinetic_j += kinetic_energy_j(bodies, i);
    lift_j += bodies.mass_kg[i] * g * 2.0 * bodies.equivalent_radius_m[i];
    expected_j += 0.5 * bodies.mass_kg[i] * expected_speed * expected_speed;
  }
  energy_reference.scale_j = std::max({kinetic_j, lift_j, expected_j});
  energy_reference.armed = energy_reference.scale_j > 0.0;
  energy_reference.mechanical_energy_j = mechanical_energy_j();
}

// Where nothing feeds energy in, contacts and walls only dissipate: kinetic plus gravitational
// energy can only fall. Growth by more than kEnergyGrowthFactor x its scale is an instability.
void Simulation::Impl::check_energy() {
  if (energy_enters()) {
    energy_reference.armed = false;
    return;
  }
  if (!energy_reference.armed) {
    arm_energy_guard();
    return;
  }
  const double growth_j = mechanical_energy_j() - energy_reference.mechanical_energy_j;
  if (growth_j > kEnergyGrowthFactor * energy_reference.scale_j) {
    std::ostringstream what;
    what << "kinetic + gravitational energy grew by " << growth_j << " J, more than "
         << kEnergyGrowthFactor << " x its scale of " << energy_reference.scale_j
         << " J (the largest of the kinetic energy when the guard armed, sum m |g| d and sum m v^2 "
            "/ "
            "2 at time_step.max_expected_speed_m_per_s), with nothing feeding energy in: the time "
            "step is too large for the contacts (time_step.fixed_dt_s)";
    std::int64_t fastest = 0;
    for (Eigen::Index i = 1; i < bodies.size(); ++i) {
      if (bodies.velocity_m_per_s.col(i).squaredNorm() >
          bodies.velocity_m_per_s.col(fastest).squaredNorm())
        fastest = i;
    }
    fail(what.str(), bodies.size() > 0 ? bodies.id[fastest] : -1);
  }
}

void Simulation::Impl::check_state() {
  check_energy();
  const double limit = config.guards.max_speed_m_per_s;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    if (!bodies.position_m.col(i).allFinite() || !bodies.velocity_m_per_s.col(i).allFinite() ||
        !bodies.angular_velocity_rad_per_s.col(i).allFinite()) {
      fail("non-finite position or velocity", bodies.id[i]);
    }
    const double speed = bodies.velocity_m_per_s.col(i).norm();
    if (speed > limit) {
      std::ostringstream what;
      what << "speed " << speed << " m/s exceeds the bound of " << limit
           << " m/s: energy is blowing up";
      fail(what.str(), bodies.id[i]);
    }
  }
}

}  // namespace powderdem
