// Wall loads: the force the bodies exert on each wall. Averaged over time they balance gravity
// exactly (momentum balance: the mean load is -M g up to M dv/T for the change dv of the centre of
// mass velocity over the time T), which checks the contact bookkeeping independently of the flow.

#include <gtest/gtest.h>

#include "powderdem/simulation.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

constexpr double kG = 9.81;

Vector3 load_on(const Diagnostics& d, const std::string& wall) {
  for (const WallLoad& load : d.wall_loads) {
    if (load.name == wall) return load.force_n;
  }
  ADD_FAILURE() << "no load reported for " << wall;
  return Vector3::Zero();
}

// A small bed, periodic in x and y so nothing but the substrate can carry it, comes to rest.
TEST(WallLoads, ASettledBedWeighsOnTheSubstrateWithItsWeight) {
  test::SceneBuilder scene;
  scene.box(Vector3(0.0, 0.0, 0.0), Vector3(0.12e-3, 0.12e-3, 0.3e-3), true, true)
      .models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .gravity(Vector3(0.0, 0.0, -kG))
      .time_step(1e-7)
      .substrate(443.0);
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) {
        scene.sphere(Vector3(20e-6 + 40e-6 * i + 2e-6 * k, 20e-6 + 40e-6 * j, 16e-6 + 31e-6 * k),
                     Vector3::Zero());
      }
    }
  }
  Simulation simulation(scene.build());
  simulation.step(100'000);  // 10 ms: the bed has fallen onto the substrate and settled

  // The spheres may keep rolling (the model has no rolling resistance): average over 5 ms.
  const double mass = simulation.bodies().mass_kg.sum();
  auto centre_of_mass_velocity = [&] {
    const BodyArrays& b = simulation.bodies();
    return Vector3((b.velocity_m_per_s * b.mass_kg).eval() / mass);
  };
  const Vector3 before = centre_of_mass_velocity();
  // Velocity Verlet changes momentum by dt (F_n + F_n+1)/2 per step: the trapezoidal mean.
  constexpr int kSteps = 50'000;
  ASSERT_EQ(simulation.diagnostics().wall_loads.size(), 1u);
  Vector3 mean_load = 0.5 * load_on(simulation.diagnostics(), "substrate") / kSteps;
  for (int k = 0; k < kSteps; ++k) {
    simulation.step(1);
    const double share = k + 1 == kSteps ? 0.5 : 1.0;
    mean_load += share * load_on(simulation.diagnostics(), "substrate") / kSteps;
  }
  const double duration = kSteps * simulation.dt_s();
  const Vector3 imbalance = mass * (centre_of_mass_velocity() - before) / duration;
  const double weight = mass * kG;
  // The exact balance, to round-off, in a bed that has (nearly) settled: the load is its weight.
  EXPECT_NEAR(mean_load.z(), -weight - imbalance.z(), 1e-6 * weight);
  EXPECT_LT(std::abs(imbalance.z()), 0.05 * weight) << "the bed has not settled";
  EXPECT_NEAR(mean_load.x(), -imbalance.x(), 1e-6 * weight);
  EXPECT_NEAR(mean_load.y(), -imbalance.y(), 1e-6 * weight);
}

// The blade pushing a sphere along the substrate feels it as a drag against its motion.
TEST(WallLoads, TheBladeFeelsTheBodiesItPushes) {
  test::SceneBuilder scene;
  scene.models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .gravity(Vector3(0.0, 0.0, -kG))
      .time_step(1e-7)
      .substrate(443.0);
  Blade blade;
  blade.gap_m = 5e-6;
  blade.thickness_m = 40e-6;
  blade.height_m = 0.2e-3;
  blade.start_x_m = -15.5e-6;
  blade.speed_m_per_s = 0.05;
  scene.config().blade = blade;
  scene.sphere(Vector3(0.0, 0.0, 15e-6), Vector3::Zero());
  Simulation simulation(scene.build());
  ASSERT_EQ(simulation.diagnostics().wall_loads.size(), 2u);
  EXPECT_EQ(simulation.diagnostics().wall_loads.back().name, "blade");
  // Impulses on the blade and on the substrate over 2 ms, by the trapezoidal rule that velocity
  // Verlet's momentum update follows.
  constexpr int kSteps = 20'000;
  const double dt = simulation.dt_s();
  auto loads = [&] {
    const Diagnostics d = simulation.diagnostics();
    return std::pair{load_on(d, "blade"), load_on(d, "substrate")};
  };
  auto [blade_impulse, substrate_impulse] = loads();
  blade_impulse *= 0.5 * dt;
  substrate_impulse *= 0.5 * dt;
  for (int k = 0; k < kSteps; ++k) {
    simulation.step(1);
    const double share = (k + 1 == kSteps ? 0.5 : 1.0) * dt;
    const auto [on_blade, on_substrate] = loads();
    blade_impulse += share * on_blade;
    substrate_impulse += share * on_substrate;
  }
  EXPECT_LT(blade_impulse.x(), 0.0) << "the sphere resists the blade's +x motion";
  // Momentum balance in x: what the sphere gained is what the blade and the substrate's friction
  // gave it (minus what the bodies exerted on them), to round-off.
  const double momentum =
      simulation.bodies().mass_kg[0] * simulation.bodies().velocity_m_per_s(0, 0);
  EXPECT_GT(momentum, 0.0);
  EXPECT_NEAR(momentum, -(blade_impulse.x() + substrate_impulse.x()),
              1e-9 * std::abs(blade_impulse.x()));
}

}  // namespace
}  // namespace powderdem
