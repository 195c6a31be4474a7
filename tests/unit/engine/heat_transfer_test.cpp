// Heat transfer against analytic and independent results: the conduction decay of two spheres in
// contact, an isolated bed that keeps its heat, a sphere warmed by the substrate's radiation, a
// layer that comes to the substrate's temperature, the coupling to the softened modulus and the
// melting guard, conduction between clumps, and the bits across threads and restarts.
//
// Spheres are "held" by giving them a huge density and a correspondingly tiny heat capacity:
// their heat capacity m c stays that of PA12 while contact forces cannot move them.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/chunk_balance.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/estimates.hpp"
#include "powderdem/shape.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/clump_shapes.hpp"
#include "powderdem_test/pa12.hpp"
#include "powderdem_test/scene_builder.hpp"
#include "powderdem_test/state_compare.hpp"
#include "thermal/heat_kernels.hpp"
#include "thermal/radiation_list.hpp"

namespace powderdem {
namespace {

using test::kRadius;

constexpr double kSigma = 5.670374419e-8;  // Stefan-Boltzmann, W/(m^2 K^4)
constexpr double kHeld = 1e12;             // density factor that keeps bodies still

// Radiation and conduction off: tests switch on what they exercise.
HeatTransfer no_heat_terms() {
  HeatTransfer h;
  h.conduction = false;
  h.radiation = false;
  h.reference_diameter_m = 2.0 * kRadius;
  return h;
}

// PA12 whose density is `density_factor` times and heat capacity 1/(density_factor x speed-up)
// times Table 1's, and whose conductivity needs no softening correction (E_ph = E).
Material held_material(double density_factor, double heat_speed_up, double conductivity) {
  Material m;
  m.density_kg_per_m3 *= density_factor;
  m.heat_capacity_j_per_kg_k /= density_factor * heat_speed_up;
  m.physical_youngs_modulus_pa = m.youngs_modulus_pa;
  m.thermal_conductivity_w_per_m_k = conductivity;
  return m;
}

double heat_capacity(const Simulation& sim, Eigen::Index i) {
  const Material& m = sim.config().materials[0];
  return sim.bodies().mass_kg[i] * m.heat_capacity_j_per_kg_k;
}

// Hertz: a = sqrt(R* delta).
double hertz_contact_radius(double r1, double r2, double overlap) {
  return std::sqrt(r1 * r2 / (r1 + r2) * overlap);
}

TEST(Conduction, TwoSpheresInContactRelaxAtTheAnalyticRate) {
  const double r1 = kRadius;
  const double r2 = 0.8 * kRadius;
  const double overlap = 0.01 * r2;
  const double k = 0.05;  // W/(m K)
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(kHeld, 1e4, k);
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  scene.time_step(1e-7);
  scene.sphere(Vector3::Zero(), Vector3::Zero(), 400.0, r1);
  scene.sphere(Vector3(r1 + r2 - overlap, 0, 0), Vector3::Zero(), 380.0, r2);
  Simulation sim(scene.build());
  const double c1 = heat_capacity(sim, 0);
  const double c2 = heat_capacity(sim, 1);
  const double a = hertz_contact_radius(r1, r2, overlap);
  const double rate = k * units::pi * a * a / (r1 + r2 - overlap) * (1.0 / c1 + 1.0 / c2);
  const double content = c1 * 400.0 + c2 * 380.0;
  const auto steps = static_cast<std::int64_t>(1.0 / (rate * sim.dt_s()));
  ASSERT_GT(steps, 500);
  sim.step(steps);
  const double t = sim.time_s();
  const double difference = sim.bodies().temperature_k[0] - sim.bodies().temperature_k[1];
  // Euler's factor (1 - rate dt)^n against exp(-rate t): within rate^2 dt t / 2 relative.
  EXPECT_NEAR(difference / (20.0 * std::exp(-rate * t)), 1.0, 2e-3);
  const double now = c1 * sim.bodies().temperature_k[0] + c2 * sim.bodies().temperature_k[1];
  EXPECT_NEAR(now / content, 1.0, 1e-14);
  ASSERT_TRUE(sim.diagnostics().heat);
  EXPECT_LT(std::abs(sim.diagnostics().heat->balance_error_j()), 1e-13 * content);
}

// An update that spans more than the explicit limit allows is split and stays a monotone decay:
// 3,000 steps of 1e-7 s at a body rate of about 3,500 /s is past the stability bound.
TEST(Conduction, AnUpdatePastTheStabilityLimitIsSubStepped) {
  const double r = kRadius;
  const double overlap = 0.01 * r;
  const double k = 0.05;
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(kHeld, 1e4, k);
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  scene.config().heat->interval_steps = 3000;
  scene.time_step(1e-7);
  scene.sphere(Vector3::Zero(), Vector3::Zero(), 400.0, r);
  scene.sphere(Vector3(2.0 * r - overlap, 0, 0), Vector3::Zero(), 380.0, r);
  Simulation sim(scene.build());
  const double c = heat_capacity(sim, 0);
  const double a = hertz_contact_radius(r, r, overlap);
  const double rate = k * units::pi * a * a / (2.0 * r - overlap) * 2.0 / c;
  const double update_s = 3000 * sim.dt_s();
  // Each body's own rate is rate / 2; a part of the update may be at most 0.5 / (rate / 2).
  const auto parts = static_cast<std::int64_t>(std::ceil(update_s * 0.5 * rate / 0.5));
  ASSERT_GE(parts, 2);
  ASSERT_GT(update_s * 0.5 * rate, 1.0);  // one step of this length would overshoot
  sim.step(12'000);
  const auto heat = sim.diagnostics().heat;
  EXPECT_EQ(heat->updates, 4);
  EXPECT_EQ(heat->substeps, 4 * (parts - 1));
  const double difference = sim.bodies().temperature_k[0] - sim.bodies().temperature_k[1];
  const double euler = std::pow(1.0 - rate * update_s / static_cast<double>(parts),
                                static_cast<double>(4 * parts));
  EXPECT_NEAR(difference / 20.0, euler, 1e-9);
  EXPECT_GT(difference, 0.0);  // a monotone decay: no overshoot, as one long step would give
}

// Heat flows so fast that an update would need more than 10^4 sub-steps fail the run at once
// instead of stalling it (a heat capacity 10^12 times too small).
TEST(Conduction, AnUpdateNeedingTooManySubStepsFailsTheRun) {
  const double r = kRadius;
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(kHeld, 1e12, 0.05);
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  scene.time_step(1e-7);
  scene.sphere(Vector3::Zero(), Vector3::Zero(), 400.0, r);
  scene.sphere(Vector3(2.0 * r - 0.01 * r, 0, 0), Vector3::Zero(), 380.0, r);
  Simulation sim(scene.build());
  try {
    sim.step(1);
    ADD_FAILURE() << "the update ran";
  } catch (const SimulationFailure& failure) {
    EXPECT_NE(std::string(failure.what()).find("sub-steps (more than 10000)"), std::string::npos)
        << failure.what();
  }
}

TEST(Convection, AnIsolatedSphereRelaxesToTheAmbient) {
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 1e3, 0.12);
  scene.config().heat = no_heat_terms();
  scene.config().heat->convection = true;
  scene.config().heat->ambient_temperature_k = 300.0;
  scene.time_step(1e-6);
  scene.sphere(Vector3::Zero(), Vector3::Zero(), 400.0);
  Simulation sim(scene.build());
  const Material& m = sim.config().materials[0];
  const double area = 4.0 * units::pi * kRadius * kRadius;
  const double rate = m.convection_coefficient_w_per_m2_k * area /
                      (sim.bodies().mass_kg[0] * m.heat_capacity_j_per_kg_k);
  const auto steps = static_cast<std::int64_t>(1.0 / (rate * sim.dt_s()));
  sim.step(steps);
  const double expected = 300.0 + 100.0 * std::exp(-rate * sim.time_s());
  EXPECT_NEAR((sim.bodies().temperature_k[0] - 300.0) / (expected - 300.0), 1.0, 2e-3);
  const auto heat = sim.diagnostics().heat;
  EXPECT_LT(heat->heat_from_ambient_j, 0.0);
  EXPECT_LT(std::abs(heat->balance_error_j()), 1e-12 * heat->heat_content_j);
}

// Latent heat: the same radiative heating towards T_m takes longer, and the heat content with
// L_f f(T) balances what came in, to the first-order error of Euler on c_app.
TEST(LatentHeat, SlowsTheApproachToTheMeltingPointAndKeepsTheBooks) {
  auto run = [](bool latent) {
    test::SceneBuilder scene;
    scene.config().materials[0] = held_material(1.0, 1e3, 0.12);
    scene.substrate(450.0);
    scene.config().heat = no_heat_terms();
    scene.config().heat->radiation = true;
    scene.config().heat->latent_heat = latent;
    scene.time_step(1e-6);
    scene.sphere(Vector3(0, 0, 1.5 * kRadius), Vector3::Zero(), 420.0);
    Simulation sim(scene.build());
    sim.step(3000);
    return sim.diagnostics();
  };
  const Diagnostics sensible = run(false);
  const Diagnostics latent = run(true);
  EXPECT_LT(latent.mean_temperature_k, sensible.mean_temperature_k - 1.0);
  const double gained = latent.heat->heat_content_j - latent.heat->initial_heat_content_j;
  EXPECT_GT(gained, sensible.heat->heat_content_j - sensible.heat->initial_heat_content_j);
  EXPECT_NEAR(latent.heat->heat_from_walls_j / gained, 1.0, 1e-3);
}

TEST(Conduction, AnIsolatedBedKeepsItsHeatAndApproachesTheMean) {
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 1e5, 0.12);
  Material adiabatic = scene.config().materials[0];
  adiabatic.name = "adiabatic";
  adiabatic.thermal_conductivity_w_per_m_k = 0.0;
  scene.config().materials.push_back(adiabatic);
  scene.gravity(Vector3(0, 0, -98.1));
  scene.dissipation(test::kDissipation);
  scene.time_step(5e-8);
  scene.config().planes.push_back({"floor", Vector3(0, 0, -0.5e-3), Vector3::UnitZ(), 1, 500.0});
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  scene.config().heat->radiation = true;
  // A loose column of spheres, alternately hot and cold, that settles on the floor.
  for (int k = 0; k < 24; ++k) {
    const Vector3 at(((k % 3) - 1) * 2.2 * kRadius, ((k / 3 % 2) - 0.5) * 2.2 * kRadius,
                     -0.5e-3 + kRadius * (1.05 + 2.1 * (k / 6)));
    scene.sphere(at, Vector3::Zero(), k % 2 == 0 ? 400.0 : 360.0);
  }
  Simulation sim(scene.build());
  const double spread_before = 40.0;
  const double content = sim.diagnostics().heat->heat_content_j;
  sim.step(40'000);
  const Diagnostics d = sim.diagnostics();
  EXPECT_LT(std::abs(d.heat->balance_error_j()), 1e-12 * content);
  EXPECT_NEAR(d.heat->heat_content_j / content, 1.0, 1e-12);
  EXPECT_EQ(d.heat->heat_from_walls_j, 0.0);  // the floor is adiabatic
  EXPECT_LT(d.max_temperature_k - d.min_temperature_k, 0.05 * spread_before);
  EXPECT_NEAR(d.mean_temperature_k, 380.0, 1e-9);
}

// t(T) of m c dT/dt = K (T0^4 - T^4), K = sigma eps A G: the closed form
// t = [ln((T0 + T)/(T0 - T)) + 2 atan(T/T0)] / (4 K' T0^3), K' = K/(m c).
double radiative_warming_time(double from_k, double to_k, double t0_k, double rate_coefficient) {
  auto primitive = [t0_k](double t) {
    return std::log((t0_k + t) / (t0_k - t)) + 2.0 * std::atan(t / t0_k);
  };
  return (primitive(to_k) - primitive(from_k)) / (4.0 * rate_coefficient * t0_k * t0_k * t0_k);
}

TEST(Radiation, ASphereAboveTheSubstrateWarmsAsTheStefanBoltzmannLawSays) {
  const double d50 = 2.0 * kRadius;
  const double t0 = 443.0;
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 100.0, 0.12);
  scene.substrate(t0);
  scene.config().heat = no_heat_terms();
  scene.config().heat->radiation = true;
  scene.time_step(1e-6);
  const double height = d50;  // G(D50) = 1/2
  scene.sphere(Vector3(0, 0, height), Vector3::Zero(), 393.0);
  Simulation sim(scene.build());
  const Material& m = sim.config().materials[0];
  const double area = 4.0 * units::pi * kRadius * kRadius;
  const double coefficient =
      kSigma * m.emissivity * area * 0.5 / (sim.bodies().mass_kg[0] * m.heat_capacity_j_per_kg_k);
  sim.step(5000);
  const double reached = sim.bodies().temperature_k[0];
  EXPECT_GT(reached, 400.0);
  EXPECT_NEAR(radiative_warming_time(393.0, reached, t0, coefficient) / sim.time_s(), 1.0, 2e-3);
  const Diagnostics d = sim.diagnostics();
  EXPECT_GT(d.heat->substrate_heat_flow_w, 0.0);
  EXPECT_NEAR(d.heat->heat_from_walls_j / (d.heat->heat_content_j - d.heat->initial_heat_content_j),
              1.0, 1e-12);
}

// With the cut-off at 1 D50 (where the shielding factor is still 1/2), a sphere just inside it
// exchanges heat and one just outside exchanges none.
TEST(Radiation, SpheresPastTheCutOffExchangeNothing) {
  const double d50 = 2.0 * kRadius;
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 100.0, 0.12);
  scene.config().heat = no_heat_terms();
  scene.config().heat->radiation = true;
  scene.config().heat->radiation_cutoff_diameters = 1.0;
  scene.sphere(Vector3::Zero(), Vector3::Zero(), 420.0);
  scene.sphere(Vector3(0.99 * d50, 0, 0), Vector3::Zero(), 380.0);
  scene.sphere(Vector3(-1.01 * d50, 0, 0), Vector3::Zero(), 380.0);
  Simulation sim(scene.build());
  sim.step(10);
  EXPECT_LT(sim.bodies().temperature_k[0], 420.0);
  EXPECT_GT(sim.bodies().temperature_k[1], 380.0);
  EXPECT_EQ(sim.bodies().temperature_k[2], 380.0);
}

// Two layers of spheres resting on the hot substrate; with `frozen` mechanics may freeze.
SimulationConfig layer_on_substrate(bool frozen) {
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 1e3, 0.12);
  scene.box(Vector3(0, 0, 0), Vector3(8 * kRadius * 2.0, 8 * kRadius * 2.0, 0.3e-3), true, true);
  scene.substrate(443.0);
  scene.gravity(Vector3(0, 0, -9.81));
  scene.models(TangentialModel::kMindlin, AdhesionModel::kJkr, false);
  scene.dissipation(test::kDissipation);
  scene.time_step(5e-8);
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  scene.config().heat->radiation = true;
  if (frozen) {
    FrozenMechanics rule;
    rule.check_interval_steps = 500;
    rule.kinetic_energy_ratio = 1e-6;
    rule.displacement_ratio = 1e-3;
    scene.config().heat->frozen_mechanics = rule;
  }
  const double spacing = 2.0 * kRadius;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      scene.sphere(Vector3((i + 0.5) * spacing, (j + 0.5) * spacing, kRadius), Vector3::Zero(),
                   393.0);
      scene.sphere(Vector3((i + 1.0) * spacing, (j + 1.0) * spacing,
                           kRadius * (1.0 + std::sqrt(2.0))),
                   Vector3::Zero(), 393.0);
    }
  }
  return scene.build();
}

// Frozen, as a user would run it (the frozen mode follows the coupled run: the next test).
TEST(LayerOnSubstrate, ComesToTheSubstrateTemperature) {
  Simulation sim(layer_on_substrate(true));
  sim.step(100'000);  // 5 ms
  const Diagnostics d = sim.diagnostics();
  EXPECT_GT(d.min_temperature_k, 443.0 - 0.5);
  EXPECT_LE(d.max_temperature_k, 443.0 + 1e-9);
  EXPECT_LT(std::abs(d.heat->balance_error_j()), 1e-10 * d.heat->heat_content_j);
}

TEST(FrozenMechanics, FreezesAtRestAndFollowsTheFullyCoupledRun) {
  Simulation full(layer_on_substrate(false));
  Simulation frozen(layer_on_substrate(true));
  const std::int64_t steps = 40'000;  // 2 ms, the layer still warming
  full.step(steps);
  frozen.step(steps);
  const Diagnostics f = frozen.diagnostics();
  EXPECT_GE(f.heat->freezes, 1);
  EXPECT_GT(f.heat->frozen_steps, steps / 2);
  const double rise = full.diagnostics().mean_temperature_k - 393.0;
  ASSERT_GT(rise, 10.0);
  EXPECT_NEAR(f.mean_temperature_k - 393.0, rise, 0.02 * rise);
  EXPECT_LT(std::abs(f.heat->balance_error_j()), 1e-10 * f.heat->heat_content_j);
}

// With thermal softening on, the heating layer's modulus moves past 1 % more than once: each time
// mechanics resume, and freeze again once the bed has settled to its softer contacts.
TEST(FrozenMechanics, SofteningResumesMechanics) {
  SimulationConfig config = layer_on_substrate(true);
  config.models.thermal_softening = true;
  Simulation sim(config);
  sim.step(40'000);
  const auto heat = sim.diagnostics().heat;
  EXPECT_GE(heat->freezes, 2);
  EXPECT_GT(heat->frozen_steps, 10'000);
}

TEST(FrozenMechanics, AParameterChangeResumesMechanics) {
  Simulation sim(layer_on_substrate(true));
  sim.step(20'000);
  ASSERT_TRUE(sim.diagnostics().heat->mechanics_frozen);
  SimulationConfig updated = sim.config();
  updated.gravity_m_per_s2 = Vector3(0, 0, -20.0);
  sim.update_parameters(updated);
  EXPECT_FALSE(sim.diagnostics().heat->mechanics_frozen);
  const double z = sim.bodies().position_m(2, 0);
  sim.step(200);
  EXPECT_NE(sim.bodies().position_m(2, 0), z);  // mechanics move again
}

// Force at a fixed overlap against E*_T(T) of the paper while radiation heats the pair.
TEST(Coupling, AContactHeatedTowardsTheMeltingPointSoftens) {
  const double overlap = 0.01 * kRadius;
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(kHeld, 100.0, 0.12);
  scene.models(TangentialModel::kNone, AdhesionModel::kNone, true);
  scene.substrate(450.0);
  scene.config().heat = no_heat_terms();
  scene.config().heat->radiation = true;
  scene.time_step(1e-6);
  scene.sphere(Vector3(0, 0, 1.2 * kRadius), Vector3::Zero(), 393.0);
  scene.sphere(Vector3(2.0 * kRadius - overlap, 0, 1.2 * kRadius), Vector3::Zero(), 393.0);
  Simulation sim(scene.build());
  const double e0 = test::pa12_effective_modulus();
  double previous = std::numeric_limits<double>::infinity();
  for (int block = 0; block < 6; ++block) {
    sim.step(2000);
    const BodyArrays& b = sim.bodies();
    // The force of the last evaluation used the temperatures before the last thermal update,
    // some 1e-2 K lower: 1e-4 of the modulus, well inside the tolerance.
    const double distance = (b.position_m.col(1) - b.position_m.col(0)).norm();
    const double delta = 2.0 * kRadius - distance;
    const double force = b.force_n.col(1).norm();
    ASSERT_LT(force, previous);
    previous = force;
    const double t_eval = sim.diagnostics().mean_temperature_k;
    const double expected =
        4.0 / 3.0 * e0 * test::softening(t_eval) * std::sqrt(0.5 * kRadius) * std::pow(delta, 1.5);
    EXPECT_NEAR(force / expected, 1.0, 2e-3) << "at " << t_eval << " K";
  }
  EXPECT_GT(sim.diagnostics().mean_temperature_k, 430.0);
}

TEST(Coupling, ABedPastTheMeltingPointStopsWithADiagnostic) {
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 1e4, 0.12);
  scene.substrate(480.0);
  scene.config().heat = no_heat_terms();
  scene.config().heat->radiation = true;
  scene.time_step(1e-6);
  scene.sphere(Vector3(0, 0, 1.5 * kRadius), Vector3::Zero(), 440.0);
  Simulation sim(scene.build());
  try {
    sim.step(100'000);
    FAIL() << "the run went on at " << sim.diagnostics().max_temperature_k << " K";
  } catch (const SimulationFailure& failure) {
    EXPECT_NE(std::string(failure.what()).find("melting temperature"), std::string::npos)
        << failure.what();
  }
  EXPECT_THROW(sim.step(1), SimulationFailure);
}

// Two rods side by side touch along four sphere pairs: the heat flow is the sum over exactly
// those four contacts (Hertz radii, computed here), with Delta the distance of the centroids.
TEST(ClumpConduction, EveryTouchingPairOfSpheresCountsOnce) {
  const double k = 0.05;
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(kHeld, 1.0, k);
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  const int rods = scene.add_clump_population({test::rod_shape()});
  Simulation probe = [&] {
    test::SceneBuilder one = scene;
    one.clump(rods, 0, Vector3::Zero(), Eigen::Quaterniond::Identity(), Vector3::Zero(),
              Vector3::Zero());
    return Simulation(one.build());
  }();
  const double r = probe.spheres().radius_m[0];
  for (int s = 0; s < 4; ++s) {  // the rod lies along x
    ASSERT_LT(probe.spheres().offset_m.col(s).tail<2>().norm(), 1e-3 * r);
  }
  const double overlap = 0.01 * r;
  scene.clump(rods, 0, Vector3::Zero(), Eigen::Quaterniond::Identity(), Vector3::Zero(),
              Vector3::Zero());
  scene.clump(rods, 0, Vector3(0, 2.0 * r - overlap, 0), Eigen::Quaterniond::Identity(),
              Vector3::Zero(), Vector3::Zero());
  SimulationConfig config = scene.build();
  std::get<ExplicitInsertion>(config.insertions.back()).particles[0].temperature_k = 400.0;
  Simulation sim(config);
  ASSERT_EQ(sim.spheres().size(), 8);
  const double a = hertz_contact_radius(r, r, overlap);
  const double conductance = 4.0 * k * units::pi * a * a / (2.0 * r - overlap);
  const double c = heat_capacity(sim, 0);
  sim.step(1);
  EXPECT_EQ(sim.diagnostics().contact_count, 4);
  const double expected_change = sim.dt_s() * conductance * (393.0 - 400.0) / c;
  EXPECT_NEAR((sim.bodies().temperature_k[0] - 400.0) / expected_change, 1.0, 1e-6);
}

// A bed of 2,400 spheres, hot and cold, settling on the hot substrate with conduction and
// radiation (over 2,048 bodies, so the thermal loops split across threads): a lattice `spacing`
// radii apart, whose spheres touch, and so conduct, below 2.
SimulationConfig warm_bed(double spacing = 2.2) {
  test::SceneBuilder scene;
  scene.config().materials[0] = held_material(1.0, 1e3, 0.12);
  const double side = 20 * spacing * kRadius;
  scene.box(Vector3(0, 0, 0), Vector3(side, side, 0.6e-3), true, true);
  scene.substrate(443.0);
  scene.gravity(Vector3(0, 0, -98.1));
  scene.dissipation(test::kDissipation);
  scene.time_step(5e-8);
  scene.config().heat = no_heat_terms();
  scene.config().heat->conduction = true;
  scene.config().heat->radiation = true;
  scene.config().heat->frozen_mechanics = FrozenMechanics{};
  for (int layer = 0; layer < 6; ++layer) {
    for (int i = 0; i < 20; ++i) {
      for (int j = 0; j < 20; ++j) {
        const Vector3 at((i + 0.5) * spacing * kRadius, (j + 0.5) * spacing * kRadius,
                         (spacing - 1.0 + (spacing + 0.1) * layer) * kRadius);
        scene.sphere(at, Vector3(0, 0, -0.01 * ((i * 7 + j * 3 + layer) % 5)),
                     (i + j + layer) % 2 == 0 ? 393.0 : 420.0);
      }
    }
  }
  return scene.build();
}

// Also with three chunks, and with the count changed between list rebuilds (the conduction pass
// adds the heat of a sphere whose contacts all fall in one chunk straight onto its sums).
TEST(HeatBits, IndependentOfTheThreadCount) {
  const double touching = 1.99;
  Simulation one(warm_bed(touching));
  Simulation two(warm_bed(touching));
  Simulation three(warm_bed(touching));
  Simulation changing(warm_bed(touching));
  one.set_threads(1);
  two.set_threads(2);
  three.set_threads(3);
  one.step(1500);
  two.step(1500);
  three.step(1500);
  for (const int threads : {2, 3, 1, 3, 2}) {
    changing.set_threads(threads);
    changing.step(300);
  }
  // Splits far from the measured ones (core/chunk_balance.hpp), the pass's and with it the
  // conduction pass's moved at each list rebuild.
  Simulation skewed(warm_bed(touching));
  {
    struct Unforce {
      ~Unforce() { ChunkBalance::force_shares({}); }
    } unforce;
    const std::vector<std::vector<double>> shares{{0.2, 0.8}, {0.7, 0.1, 0.2}, {0.85, 0.15}};
    for (int part = 0; part < 5; ++part) {
      ChunkBalance::force_shares(shares[part % shares.size()]);
      skewed.set_threads(static_cast<int>(shares[part % shares.size()].size()));
      skewed.step(300);
    }
  }
  ASSERT_GT(one.diagnostics().contact_count, 2048);  // enough to split, and they conduct
  EXPECT_TRUE(test::identical_bodies(one.bodies(), two.bodies()));
  EXPECT_TRUE(test::identical_bodies(one.bodies(), three.bodies()));
  EXPECT_TRUE(test::identical_bodies(one.bodies(), changing.bodies()));
  EXPECT_TRUE(test::identical_bodies(one.bodies(), skewed.bodies()));
  EXPECT_EQ(one.diagnostics().heat->heat_from_walls_j, two.diagnostics().heat->heat_from_walls_j);
  EXPECT_EQ(one.diagnostics().heat->heat_from_walls_j,
            three.diagnostics().heat->heat_from_walls_j);
}

TEST(HeatBits, ARestartContinuesBitForBit) {
  Simulation straight(warm_bed());
  straight.step(1500);
  Simulation first(warm_bed());
  first.step(700);
  Simulation resumed(warm_bed(), first.save_state());
  resumed.step(800);
  EXPECT_TRUE(test::identical_bodies(straight.bodies(), resumed.bodies()));
  EXPECT_EQ(straight.diagnostics().heat->heat_from_walls_j,
            resumed.diagnostics().heat->heat_from_walls_j);
}

TEST(Shielding, TheTableFollowsThePapersErrorFunction) {
  const thermal::ShieldingTable table;
  const double d50 = 29.6e-6;
  double worst = 0.0;
  double worst_of_square = 0.0;
  for (int k = 0; k <= 200'000; ++k) {
    const double d = d50 * (0.5 + 1.0 * k / 200'000);
    const double exact = 0.5 * (1.0 - std::erf(16.0 * (d - d50) / d50));
    worst = std::max(worst, std::abs(table(d, d50) - exact));
    worst_of_square = std::max(
        worst_of_square, std::abs(table.of_squared_distance(d * d, 1.0 / (d50 * d50)) - exact));
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_LT(worst_of_square, 1e-10);
  const double reach = d50 * thermal::kShieldingReachDiameters;
  // Rounding in d^2/D50^2 may leave the reach a hair inside the table's end.
  EXPECT_LT(table.of_squared_distance(reach * reach, 1.0 / (d50 * d50)), 1e-20);
  EXPECT_EQ(table.of_squared_distance(1.001 * reach * reach, 1.0 / (d50 * d50)), 0.0);
  EXPECT_EQ(table.of_squared_distance(0.25 * d50 * d50, 1.0 / (d50 * d50)), 1.0);
  EXPECT_EQ(table(d50 * thermal::kShieldingReachDiameters, d50), 0.0);
  EXPECT_EQ(0.5 * (1.0 - std::erf(6.0)), 0.0);  // the reach is where the formula itself is 0
  EXPECT_EQ(table(0.5 * d50, d50), 1.0);
}

// A cell search may list a pair from either sphere's side and in any order; the indexed list is
// the same, so a pair's flow and every sphere's sum are too.
TEST(RadiationList, ItsOrderDoesNotDependOnHowTheSearchFoundThePairs) {
  const Vector3 image(0.0, 1e-4, 0.0);
  thermal::RadiationList found;
  found.pairs.add(3, 1, Vector3::Zero());
  found.pairs.add(0, 2, image);
  found.pairs.add(2, 1, Vector3::Zero());
  found.pairs.add(0, 2, Vector3::Zero());
  found.pairs.add(3, 0, -image);
  thermal::RadiationList other;
  other.pairs.add(0, 3, image);
  other.pairs.add(1, 2, Vector3::Zero());
  other.pairs.add(2, 0, -image);
  other.pairs.add(1, 3, Vector3::Zero());
  other.pairs.add(2, 0, Vector3::Zero());
  for (thermal::RadiationList* list : {&found, &other}) {
    list->order();
    list->index(4);
  }
  EXPECT_EQ(found.pairs.a, (std::vector<std::int32_t>{0, 0, 0, 1, 1}));
  EXPECT_EQ(found.pairs.b, (std::vector<std::int32_t>{2, 2, 3, 2, 3}));
  EXPECT_EQ(found.pairs.a, other.pairs.a);
  EXPECT_EQ(found.pairs.b, other.pairs.b);
  EXPECT_EQ(found.pairs.shift_m, other.pairs.shift_m);
  EXPECT_EQ(found.pairs.shift_m[1], image);  // (0, 2) without the image first
  EXPECT_EQ(found.its_pairs, other.its_pairs);
  // Heat into each pair's lower index; a sphere takes +q as the lower index, -q as the higher.
  const std::vector<double> into_lower{1.0, 2.0, 4.0, 8.0, 16.0};
  const std::vector<double> expected{1.0 + 2.0 + 4.0, 8.0 + 16.0, -1.0 - 2.0 - 8.0, -4.0 - 16.0};
  for (std::int32_t s = 0; s < 4; ++s)
    EXPECT_EQ(found.add_sphere_heat(s, into_lower.data(), 0.0), expected[s]) << "sphere " << s;
}

// A re-sort renumbers the spheres and a removal drops some: the list follows, each pair turned
// and re-sorted as if found afresh, the reference positions with their spheres.
TEST(RadiationList, FollowsTheSpheresWhenTheyAreRenumberedOrRemoved) {
  const Vector3 image(0.0, 1e-4, 0.0);
  thermal::RadiationList list;
  list.pairs.add(0, 1, Vector3::Zero());
  list.pairs.add(0, 3, image);
  list.pairs.add(1, 2, Vector3::Zero());
  list.pairs.add(2, 3, Vector3::Zero());
  list.reference_position_m = Eigen::Matrix3Xd::Zero(3, 4);
  for (int s = 0; s < 4; ++s) list.reference_position_m(0, s) = s;
  list.order();
  // New sphere j was sphere old[j]; old sphere 1 is gone.
  list.renumber({3, 0, 2});
  thermal::RadiationList expected;
  expected.pairs.add(1, 0, image);            // was (0, 3)
  expected.pairs.add(2, 0, Vector3::Zero());  // was (2, 3)
  expected.order();
  EXPECT_EQ(list.pairs.a, expected.pairs.a);
  EXPECT_EQ(list.pairs.b, expected.pairs.b);
  EXPECT_EQ(list.pairs.shift_m, expected.pairs.shift_m);
  EXPECT_EQ(list.pairs.shift_m[0], -image);  // (0, 1): the old (0, 3) seen from the other side
  ASSERT_EQ(list.reference_position_m.cols(), 3);
  EXPECT_EQ(list.reference_position_m(0, 0), 3.0);
  EXPECT_EQ(list.reference_position_m(0, 1), 0.0);
  EXPECT_EQ(list.reference_position_m(0, 2), 2.0);
}

// Wrapping a sphere into the box moves it by a period: the list's shifts and reference follow,
// giving its pairs the shifts a search would find and the separations they had before.
TEST(RadiationList, FollowsASphereWrappedIntoTheBox) {
  Domain domain;
  domain.upper_m = Vector3(1e-3, 4e-4, 1e-3);
  const PeriodicBox box(domain);
  const double period = 4e-4;
  Eigen::Matrix3Xd position(3, 3);
  position.col(0) = Vector3(5e-4, 3.9e-4, 1e-4);  // near the upper y face
  position.col(1) = Vector3(5e-4, 0.1e-4, 1e-4);  // its neighbour through the face
  position.col(2) = Vector3(6e-4, 3.0e-4, 1e-4);
  thermal::RadiationList list;
  list.reference_position_m = position;
  list.pairs.add(0, 1, box.image_shift(position.col(1) - position.col(0)));
  list.pairs.add(0, 2, box.image_shift(position.col(2) - position.col(0)));
  list.order();
  auto separation = [&](std::size_t k) {
    return Vector3(position.col(list.pairs.b[k]) + list.pairs.shift_m[k] -
                   position.col(list.pairs.a[k]));
  };
  const Vector3 before01 = separation(0);
  const Vector3 before02 = separation(1);
  EXPECT_FALSE(list.follow_wraps(position, box));
  position.col(0).y() += 0.2e-4;  // crosses the face: wrapped to the bottom
  box.wrap(position.col(0));
  ASSERT_LT(position(1, 0), 1e-4);
  EXPECT_TRUE(list.follow_wraps(position, box));
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(list.pairs.shift_m[k],
              box.image_shift(position.col(list.pairs.b[k]) - position.col(list.pairs.a[k])))
        << "pair " << k;
  }
  EXPECT_NEAR((separation(0) - before01 - Vector3(0.0, -0.2e-4, 0.0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((separation(1) - before02 - Vector3(0.0, -0.2e-4, 0.0)).norm(), 0.0, 1e-15);
  // The reference moved with the sphere: its displacement is the 0.2e-4 it really moved.
  EXPECT_NEAR((position.col(0) - list.reference_position_m.col(0)).y(), 0.2e-4, 1e-15);
  EXPECT_NEAR(list.reference_position_m(1, 0), 3.9e-4 - period, 1e-15);
}

// The pass takes pairs four at a time (with AVX2) or two at a time where it can, and one at a
// time at the end of a range: a pair's flow has the same bits either way, and follows
// sigma eps A G(d) (T_b^4 - T_a^4).
TEST(RadiationPass, APairsFlowIsTheSameTakenAloneTwoOrFourAtATime) {
  const double d50 = 2.0 * kRadius;
  const int spheres = 40;
  Eigen::Matrix3Xd position(3, spheres);
  Eigen::VectorXd fourth(spheres);
  std::uint64_t state = 12345;
  auto uniform = [&state] {  // a fixed LCG: the same points on every platform
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int s = 0; s < spheres; ++s) {
    position.col(s) = Vector3(uniform(), uniform(), uniform()) * 2.0 * d50;
    const double t = 380.0 + 40.0 * uniform();
    fourth[s] = (t * t) * (t * t);
  }
  thermal::RadiationList list;
  for (int a = 0; a < spheres; ++a) {
    for (int b = a + 1; b < spheres; ++b) list.pairs.add(a, b, Vector3(0.0, 1e-7 * (a % 3), 0.0));
  }
  list.order();
  const auto pairs = static_cast<Eigen::Index>(list.size());
  Eigen::VectorXd coefficient(pairs);
  for (Eigen::Index k = 0; k < pairs; ++k) coefficient[k] = kSigma * 0.9 * (1.0 + uniform()) * 1e-9;
  const thermal::ShieldingTable shielding;
  const double cutoff = 1.3 * d50;
  const thermal::RadiationInputs in{position, fourth, coefficient, shielding, d50, cutoff};
  if (!thermal::avx2_available()) std::cout << "no AVX2 here: four at a time is not tested\n";
  std::vector<double> together(list.size()), in_twos(list.size()), alone(list.size());
  thermal::radiation_pair_heat(list, in, 0, pairs, together.data());
  for (Eigen::Index k = 0; k < pairs; k += 2)
    thermal::radiation_pair_heat(list, in, k, std::min(k + 2, pairs), in_twos.data());
  for (Eigen::Index k = 0; k < pairs; ++k)
    thermal::radiation_pair_heat(list, in, k, k + 1, alone.data());
  int inside = 0;
  for (Eigen::Index k = 0; k < pairs; ++k) {
    ASSERT_EQ(std::bit_cast<std::uint64_t>(together[k]), std::bit_cast<std::uint64_t>(alone[k]))
        << "pair " << k;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(in_twos[k]), std::bit_cast<std::uint64_t>(alone[k]))
        << "pair " << k;
    const int a = list.pairs.a[k];
    const int b = list.pairs.b[k];
    const double d = (position.col(b) + list.pairs.shift_m[k] - position.col(a)).norm();
    const double g = 0.5 * (1.0 - std::erf(16.0 * (d - d50) / d50));
    const double expected = d < cutoff ? coefficient[k] * g * (fourth[b] - fourth[a]) : 0.0;
    EXPECT_NEAR(together[k], expected, 1e-9 * std::abs(coefficient[k] * (fourth[b] - fourth[a])))
        << "pair " << k << " at " << d / d50 << " D50";
    if (d < cutoff && g > 1e-3) ++inside;
  }
  EXPECT_GT(inside, 20);  // the points do cover the shielding's range
}

TEST(HeatBits, HeatCannotBeSwitchedAtARestart) {
  SimulationConfig without = warm_bed();
  without.heat.reset();
  Simulation plain(without);
  EXPECT_THROW(Simulation(warm_bed(), plain.save_state()), ConfigError);
  Simulation heated(warm_bed());
  EXPECT_THROW(Simulation(without, heated.save_state()), ConfigError);
}

TEST(HeatOff, TheMemoryEstimateCountsHeatOnlyWhenOn) {
  SimulationConfig with = warm_bed();
  SimulationConfig without = with;
  without.heat.reset();
  const SceneSize on = estimated_size(with);
  const SceneSize off = estimated_size(without);
  EXPECT_TRUE(on.heat);
  EXPECT_FALSE(off.heat);
  EXPECT_EQ(on.spheres, 2400.0);
  // The radiation list alone: about 16 pairs of 80 bytes per sphere.
  EXPECT_GT(estimated_memory_bytes(on) - estimated_memory_bytes(off), 2400.0 * 16 * 64);
}

TEST(HeatOff, AllocatesAndRunsNothingThermal) {
  test::SceneBuilder scene;
  scene.sphere(Vector3::Zero(), Vector3::Zero(), 400.0);
  Simulation sim(scene.build());
  sim.set_profiling(true);
  sim.step(3);
  for (const StageTime& stage : sim.stage_profile()) EXPECT_NE(stage.name, "heat");
  EXPECT_FALSE(sim.diagnostics().heat);
  EXPECT_EQ(sim.bodies().temperature_k[0], 400.0);
}

}  // namespace
}  // namespace powderdem
