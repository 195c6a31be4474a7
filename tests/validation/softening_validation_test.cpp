// Collisions near and far above the melting temperature: the contact time follows E*_T of the
// paper's tanh law, and beyond it the modulus floor, whose soft contacts the overlap guard polices.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "powderdem/collision.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/assertions.hpp"
#include "powderdem_test/head_on.hpp"

namespace powderdem {
namespace {

using test::relatively_near;
using test::Target;

constexpr double kFarAboveMelting = 600.0;  // tanh gives 3e-7 E*_0; the floor gives 1e-2

test::SceneBuilder undamped_softening_scene(const CollisionPartners& partners, double speed) {
  test::SceneBuilder scene;
  scene.models(TangentialModel::kNone, AdhesionModel::kNone, true)
      .dissipation(0.0)
      .time_step(hertz_contact_time_s(partners, speed) / 2000);
  return scene;
}

// The largest overlap of an elastic Hertz collision: (5 m* v^2 / (4 rho))^{2/5}.
double hertz_max_overlap(const CollisionPartners& p, double speed) {
  const double rho = 4.0 / 3.0 * p.effective_modulus_pa * std::sqrt(p.effective_radius_m);
  return std::pow(5.0 * p.effective_mass_kg * speed * speed / (4.0 * rho), 0.4);
}

TEST(ThermalSoftening, ContactTimeFollowsTheSoftenedModulus) {
  const double tm = test::kMeltingTemperature, width = test::kTransitionWidth;
  for (double temperature : {tm - width, tm, tm + 30.0}) {
    SCOPED_TRACE("T = " + std::to_string(temperature));
    const double factor = test::softening(temperature);
    ASSERT_GT(factor, test::kModulusFloor);  // the tanh law itself, not the floor
    const CollisionPartners partners = test::sphere_pair(factor);
    const test::CollisionMeasurement m =
        test::measure_head_on(test::head_on_scene(undamped_softening_scene(partners, 0.05),
                                                  {Target::kSphere, 0.05, temperature}),
                              Target::kSphere);
    const double expected = hertz_contact_time_s(partners, 0.05);
    test::record("contact_time_rel_error_at_" + std::to_string(static_cast<int>(temperature)) + "K",
                 test::relative_error(m.contact_duration_s, expected));
    EXPECT_TRUE(relatively_near(m.contact_duration_s, expected, 1e-3));
  }
}

TEST(ThermalSoftening, FarAboveMeltingTheFloorHoldsASlowContact) {
  const CollisionPartners floored = test::sphere_pair(test::kModulusFloor);
  const test::CollisionMeasurement m =
      test::measure_head_on(test::head_on_scene(undamped_softening_scene(floored, 0.05),
                                                {Target::kSphere, 0.05, kFarAboveMelting}),
                            Target::kSphere);
  EXPECT_TRUE(relatively_near(m.contact_duration_s, hertz_contact_time_s(floored, 0.05), 1e-3));
  // 4.8% of the radius: the guard's 20% holds, and the engine reports the overlap it had.
  const double expected_ratio = hertz_max_overlap(floored, 0.05) / test::kRadius;
  test::record("floored_overlap_ratio_50mm_s", m.max_overlap_ratio);
  EXPECT_TRUE(relatively_near(m.max_overlap_ratio, expected_ratio, 1e-3));
  EXPECT_LT(m.max_overlap_ratio, 0.2);
}

TEST(ThermalSoftening, FarAboveMeltingAFastImpactTripsTheOverlapGuard) {
  const CollisionPartners floored = test::sphere_pair(test::kModulusFloor);
  ASSERT_GT(hertz_max_overlap(floored, 1.0) / test::kRadius, 0.4);  // Hertz would go to 53%
  Simulation simulation(test::head_on_scene(undamped_softening_scene(floored, 1.0),
                                            {Target::kSphere, 1.0, kFarAboveMelting}));
  try {
    simulation.step(5000);
    FAIL() << "the overlap guard did not trip";
  } catch (const SimulationFailure& failure) {
    EXPECT_TRUE(failure.particle_id() == 0 || failure.particle_id() == 1) << failure.particle_id();
    EXPECT_EQ(failure.time_s(), simulation.time_s());
    EXPECT_TRUE(test::contains(failure.what(), "overlap"));
    EXPECT_TRUE(test::contains(failure.what(), "temperature near T_m"));
    EXPECT_TRUE(test::contains(failure.what(), "body " + std::to_string(failure.particle_id())));
    // It trips on the first step past the bound, not later: at most one step's approach (the
    // closing speed of 1 m/s, or less, times dt) beyond it.
    const double ratio = simulation.diagnostics().max_overlap_ratio;
    test::record("tripped_at_overlap_ratio", ratio);
    EXPECT_GT(ratio, 0.2);
    EXPECT_LT(ratio, 0.2 + 1.0 * simulation.dt_s() / test::kRadius);
  }
}

}  // namespace
}  // namespace powderdem
