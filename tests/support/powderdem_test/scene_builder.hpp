#pragma once
// Builds small SimulationConfigs in code, the way the scene layer would, without protobuf.
//
// The default scene is empty and inert: one PA12 material and population (r = 15 um, T = 393 K),
// no gravity, no walls, every optional contact model off, a fixed time step and a non-periodic
// 1 mm box centred on the origin. Tests switch on what they exercise.

#include <algorithm>
#include <utility>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem_test/pa12.hpp"

namespace powderdem::test {

class SceneBuilder {
 public:
  SceneBuilder() {
    config_.domain.lower_m = Vector3::Constant(-0.5e-3);
    config_.domain.upper_m = Vector3::Constant(0.5e-3);
    config_.domain.periodic_x = false;
    config_.domain.periodic_y = false;
    config_.materials = {Material{}};
    config_.populations = {Population{"pa12", 0, 2.0 * kRadius, 2.0 * kRadius, 393.0, {}}};
    config_.models.tangential = TangentialModel::kNone;
    config_.models.adhesion = AdhesionModel::kNone;
    config_.models.thermal_softening = false;
    config_.gravity_m_per_s2 = Vector3::Zero();
    config_.time_step.fixed_dt_s = 1e-8;
    config_.end_time_s = 1.0;
  }

  SceneBuilder& models(TangentialModel tangential, AdhesionModel adhesion, bool softening) {
    config_.models.tangential = tangential;
    config_.models.adhesion = adhesion;
    config_.models.thermal_softening = softening;
    return *this;
  }
  SceneBuilder& dissipation(double normal_dissipation_s) {
    for (Material& m : config_.materials) m.normal_dissipation_s = normal_dissipation_s;
    return *this;
  }
  SceneBuilder& time_step(double dt_s) {
    config_.time_step.fixed_dt_s = dt_s;
    return *this;
  }
  SceneBuilder& gravity(const Vector3& g) {
    config_.gravity_m_per_s2 = g;
    return *this;
  }
  SceneBuilder& box(const Vector3& lower, const Vector3& upper, bool periodic_x, bool periodic_y) {
    config_.domain.lower_m = lower;
    config_.domain.upper_m = upper;
    config_.domain.periodic_x = periodic_x;
    config_.domain.periodic_y = periodic_y;
    return *this;
  }
  // The plane z = height, facing +z, of material 0.
  SceneBuilder& substrate(double temperature_k, double height_m = 0.0) {
    config_.planes.push_back(
        {"substrate", Vector3(0.0, 0.0, height_m), Vector3::UnitZ(), 0, temperature_k});
    return *this;
  }
  // A further material with its own population (diameters widened by sphere()); returns the
  // population's index.
  int add_population(const Material& material) {
    config_.materials.push_back(material);
    const int m = static_cast<int>(config_.materials.size()) - 1;
    config_.populations.push_back({material.name, m, 2.0 * kRadius, 2.0 * kRadius, 393.0, {}});
    return static_cast<int>(config_.populations.size()) - 1;
  }

  SceneBuilder& sphere(const Vector3& position, const Vector3& velocity,
                       double temperature_k = 393.0, double radius_m = kRadius, int population = 0,
                       const Vector3& angular_velocity = Vector3::Zero()) {
    // The skin, the adhesive reach and the time step derive from the populations' diameters, so
    // they must cover every sphere, as the scene validator demands.
    Population& p = config_.populations[static_cast<std::size_t>(population)];
    p.diameter_min_m = std::min(p.diameter_min_m, 2.0 * radius_m);
    p.diameter_max_m = std::max(p.diameter_max_m, 2.0 * radius_m);
    ExplicitParticle particle;
    particle.population = population;
    particle.position_m = position;
    particle.velocity_m_per_s = velocity;
    particle.angular_velocity_rad_per_s = angular_velocity;
    particle.radius_m = radius_m;
    particle.temperature_k = temperature_k;
    particles_.push_back(particle);
    return *this;
  }

  // A population of clumps of material 0 (equivalent diameter 2 kRadius); returns its index.
  int add_clump_population(std::vector<ClumpShape> shapes) {
    Population p = config_.populations.front();
    p.name = "clumps";
    p.shapes = std::move(shapes);
    config_.populations.push_back(std::move(p));
    return static_cast<int>(config_.populations.size()) - 1;
  }
  // A clump of `population`'s shape `shape` with equivalent radius kRadius.
  SceneBuilder& clump(int population, int shape, const Vector3& position,
                      const Eigen::Quaterniond& orientation, const Vector3& velocity,
                      const Vector3& angular_velocity) {
    ExplicitParticle particle;
    particle.population = population;
    particle.shape = shape;
    particle.position_m = position;
    particle.orientation = orientation;
    particle.velocity_m_per_s = velocity;
    particle.angular_velocity_rad_per_s = angular_velocity;
    particle.radius_m = kRadius;
    particles_.push_back(particle);
    return *this;
  }

  // For what has no setter (guards, insertions, material properties); explicit spheres come last.
  SimulationConfig& config() { return config_; }

  SimulationConfig build() const {
    SimulationConfig c = config_;
    if (!particles_.empty()) c.insertions.push_back(ExplicitInsertion{particles_});
    return c;
  }

 private:
  SimulationConfig config_;
  std::vector<ExplicitParticle> particles_;
};

}  // namespace powderdem::test
