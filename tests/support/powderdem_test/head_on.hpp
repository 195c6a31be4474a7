#pragma once
// Head-on collisions run through the engine and measured from the outside: contact duration from
// the surface gap crossing zero (interpolated between steps), restitution from the normal closing
// speed before and after.

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include "powderdem/simulation.hpp"
#include "powderdem_test/pa12.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem::test {

// kSphere: two equal spheres on the x axis, each moving at half the closing speed.
// kSubstrate: one sphere falling onto the substrate z = 0.
enum class Target { kSphere, kSubstrate };

struct HeadOn {
  Target target = Target::kSphere;
  double speed_m_per_s = 0.05;   // closing speed
  double temperature_k = 393.0;  // of the spheres
  double wall_temperature_k = 393.0;
  int lead_steps = 20;  // steps of free flight before touch
};

inline SimulationConfig head_on_scene(SceneBuilder scene, const HeadOn& h) {
  const double dt = scene.config().time_step.fixed_dt_s;
  const double gap = h.speed_m_per_s * dt * (h.lead_steps + 0.5);
  const double v = h.speed_m_per_s;
  if (h.target == Target::kSphere) {
    scene.sphere(Vector3(-kRadius - 0.5 * gap, 0.0, 0.0), Vector3(0.5 * v, 0.0, 0.0),
                 h.temperature_k);
    scene.sphere(Vector3(kRadius + 0.5 * gap, 0.0, 0.0), Vector3(-0.5 * v, 0.0, 0.0),
                 h.temperature_k);
  } else {
    scene.substrate(h.wall_temperature_k);
    scene.sphere(Vector3(0.0, 0.0, kRadius + gap), Vector3(0.0, 0.0, -v), h.temperature_k);
  }
  return scene.build();
}

struct CollisionMeasurement {
  double contact_duration_s = 0.0;
  double restitution = 0.0;
  double max_overlap_m = 0.0;
  double max_overlap_ratio = 0.0;  // as the engine's diagnostics report it
  double kinetic_energy_before_j = 0.0;
  double kinetic_energy_after_j = 0.0;
};

inline CollisionMeasurement measure_head_on(const SimulationConfig& config, Target target,
                                            std::int64_t max_steps = 10'000'000) {
  Simulation simulation(config);
  const auto& bodies = simulation.bodies();
  const auto& radius = simulation.spheres().radius_m;
  auto gap = [&] {
    if (target == Target::kSubstrate) return bodies.position_m(2, 0) - radius[0];
    return (bodies.position_m.col(1) - bodies.position_m.col(0)).norm() - radius[0] - radius[1];
  };
  auto closing_speed = [&] {
    if (target == Target::kSubstrate) return -bodies.velocity_m_per_s(2, 0);
    const Vector3 normal = (bodies.position_m.col(1) - bodies.position_m.col(0)).normalized();
    return -(bodies.velocity_m_per_s.col(1) - bodies.velocity_m_per_s.col(0)).dot(normal);
  };

  CollisionMeasurement m;
  m.kinetic_energy_before_j = simulation.diagnostics().kinetic_energy_j;
  const double speed_before = closing_speed();
  const double dt = simulation.dt_s();
  double previous_gap = gap();
  double start_s = -1.0;
  for (std::int64_t step = 0; step < max_steps; ++step) {
    const double previous_time = simulation.time_s();
    simulation.step(1);
    const double now = gap();
    m.max_overlap_m = std::max(m.max_overlap_m, -now);
    m.max_overlap_ratio = std::max(m.max_overlap_ratio, simulation.diagnostics().max_overlap_ratio);
    const double crossing = previous_time + dt * previous_gap / (previous_gap - now);
    if (start_s < 0.0 && previous_gap > 0.0 && now <= 0.0) start_s = crossing;
    if (start_s >= 0.0 && previous_gap < 0.0 && now >= 0.0) {
      m.contact_duration_s = crossing - start_s;
      m.restitution = -closing_speed() / speed_before;
      m.kinetic_energy_after_j = simulation.diagnostics().kinetic_energy_j;
      return m;
    }
    previous_gap = now;
  }
  throw std::runtime_error("head-on collision did not end within the step budget");
}

}  // namespace powderdem::test
