#include "pipeline/simulation_impl.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "powderdem/errors.hpp"

namespace powderdem {

void Simulation::Impl::advance() {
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

void Simulation::Impl::kick() {
  const double half = 0.5 * settings.dt_s;
  for (Eigen::Index i = 0; i < bodies.size(); ++i) {
    bodies.velocity_m_per_s.col(i) += (half / bodies.mass_kg[i]) * bodies.force_n.col(i);
    bodies.angular_velocity_rad_per_s.col(i) +=
        (half / bodies.moment_of_inertia_kg_m2[i]) * bodies.torque_n_m.col(i);
  }
}

void Simulation::Impl::drift() {
  bodies.position_m += settings.dt_s * bodies.velocity_m_per_s;
  if (blade_moving())
    blade_x_m =
        std::min(blade_x_m + config.blade->speed_m_per_s * settings.dt_s, config.blade->stop_x_m);
}

bool Simulation::Impl::blade_moving() const {
  return config.blade && time_s >= config.blade->start_time_s && blade_x_m < config.blade->stop_x_m;
}

Vector3 Simulation::Impl::blade_velocity() const {
  return blade_moving() ? Vector3(config.blade->speed_m_per_s, 0.0, 0.0) : Vector3::Zero();
}

BladeShape Simulation::Impl::blade_shape() const {
  const Blade& b = *config.blade;
  const double substrate_z =
      config.planes.empty() ? config.domain.lower_m.z() : config.planes.front().point_m.z();
  return {blade_x_m, b.thickness_m, substrate_z + b.gap_m, b.height_m};
}

void Simulation::Impl::gather() {
  for (Eigen::Index s = 0; s < spheres.size(); ++s) {
    const int owner = spheres.owner[s];
    spheres.position_m.col(s) = bodies.position_m.col(owner);
    spheres.velocity_m_per_s.col(s) = bodies.velocity_m_per_s.col(owner);
  }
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
  // Most steps lose nothing: look first, and list the bodies that stay only when one leaves.
  Eigen::Index first_leaving = 0;
  bool past_end = false;
  while (first_leaving < bodies.size() && !escaped(first_leaving, past_end)) ++first_leaving;
  if (first_leaving == bodies.size()) return;
  std::vector<std::int32_t> kept(first_leaving);
  std::iota(kept.begin(), kept.end(), 0);
  for (Eigen::Index i = first_leaving; i < bodies.size(); ++i) {
    if (escaped(i, past_end)) {
      ++(past_end ? removed_past_end : removed_outside);
    } else {
      kept.push_back(static_cast<std::int32_t>(i));
    }
  }
  reorder_bodies(kept);
}

void Simulation::Impl::reorder_bodies(const std::vector<std::int32_t>& order) {
  BodyArrays next = bodies.select(order);
  std::vector<std::int32_t> sphere_order;  // old index of each sphere, in the new order
  std::vector<std::int32_t> owner;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::int32_t first = next.first_sphere[k];
    next.first_sphere[k] = static_cast<std::int32_t>(sphere_order.size());
    for (std::int32_t s = first; s < first + next.sphere_count[k]; ++s) {
      sphere_order.push_back(s);
      owner.push_back(static_cast<std::int32_t>(k));
    }
  }
  std::vector<std::int32_t> material(sphere_order.size());
  for (std::size_t s = 0; s < sphere_order.size(); ++s)
    material[s] = spheres.material[sphere_order[s]];
  spheres.radius_m = Eigen::VectorXd(spheres.radius_m(sphere_order));
  spheres.owner = std::move(owner);
  spheres.material = std::move(material);
  bodies = std::move(next);
  resize_sphere_work();
  // Sphere indices changed: the lists must be rebuilt before the next force evaluation.
  lists_stale = true;
}

void Simulation::Impl::fail(const std::string& what, std::int64_t body) {
  std::ostringstream message;
  message << what << " (body " << body << ", t = " << time_s << " s, step " << step << ")";
  failure = message.str();
  failure_body = body;
  throw SimulationFailure(failure, body, time_s);
}

void Simulation::Impl::check_overlap() {
  if (max_overlap_ratio > config.guards.max_overlap_ratio) {
    std::ostringstream what;
    what << "overlap of " << max_overlap_ratio * 100.0 << "% of the radius exceeds the bound of "
         << config.guards.max_overlap_ratio * 100.0
         << "%: contacts too soft (temperature near T_m?) or time step too large";
    fail(what.str(), max_overlap_body);
  }
}

void Simulation::Impl::check_state() {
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

Phase Simulation::Impl::phase() const {
  if (!config.blade) return Phase::kRun;
  if (time_s < config.blade->start_time_s) return Phase::kSettle;
  return blade_x_m < config.blade->stop_x_m ? Phase::kSpread : Phase::kRelax;
}

}  // namespace powderdem
