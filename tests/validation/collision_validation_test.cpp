// Head-on collisions of PA12 spheres run through the engine (velocity Verlet) against the Hertz
// contact time and against the collision ODE of collision.cpp (RK4), two independent integrations.

#include <gtest/gtest.h>

#include <string>

#include "powderdem/collision.hpp"
#include "powderdem_test/assertions.hpp"
#include "powderdem_test/head_on.hpp"

namespace powderdem {
namespace {

using test::HeadOn;
using test::relatively_near;
using test::Target;

constexpr double kSphereTemperature = 393.0;  // T_in of the paper
constexpr double kWallTemperature = 443.0;    // T_0 of the paper

struct Case {
  Target target;
  bool softening;

  std::string name() const {
    return std::string(target == Target::kSphere ? "sphere" : "substrate") +
           (softening ? "_softened" : "_stiff");
  }
  // E*_T at the contact's mean temperature; E*_0 with softening off.
  double modulus_factor() const {
    const double wall = target == Target::kSphere ? kSphereTemperature : kWallTemperature;
    return softening ? test::softening(0.5 * (kSphereTemperature + wall)) : 1.0;
  }
  CollisionPartners partners() const {
    return target == Target::kSphere ? test::sphere_pair(modulus_factor())
                                     : test::sphere_wall(modulus_factor());
  }
  // The engine's run, with dt a fraction of the Hertz contact time.
  test::CollisionMeasurement run(double speed, double dissipation_s, int steps_per_contact) const {
    test::SceneBuilder scene;
    scene.models(TangentialModel::kNone, AdhesionModel::kNone, softening)
        .dissipation(dissipation_s)
        .time_step(hertz_contact_time_s(partners(), speed) / steps_per_contact);
    return test::measure_head_on(
        test::head_on_scene(scene, HeadOn{target, speed, kSphereTemperature, kWallTemperature}),
        target);
  }
};

const Case kCases[] = {{Target::kSphere, false},
                       {Target::kSphere, true},
                       {Target::kSubstrate, false},
                       {Target::kSubstrate, true}};

// With softening at 393 K (spheres) and 418 K (substrate) E*_T is 0.3% and 3.5% below E*_0, which
// moves the contact time by 0.12% and 1.4% and the restitution by 0.02% and 0.2%. The tolerances
// sit well above the integration error (1e-7 and 2e-5 at these time steps) and below those
// shifts, and each softened case checks that E*_0 would have failed it.
constexpr double kContactTimeTolerance = 1e-4;
constexpr double kRestitutionTolerance = 5e-5;

TEST(HeadOnCollision, UndampedContactLastsTheHertzTime) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name());
    const test::CollisionMeasurement m = c.run(0.05, 0.0, 2000);
    const double expected = hertz_contact_time_s(c.partners(), 0.05);
    test::record(c.name() + "_contact_time_s", m.contact_duration_s);
    test::record(c.name() + "_contact_time_rel_error",
                 test::relative_error(m.contact_duration_s, expected));
    EXPECT_TRUE(relatively_near(m.contact_duration_s, expected, kContactTimeTolerance));
    if (c.softening) {
      const Case stiff{c.target, false};
      EXPECT_FALSE(relatively_near(m.contact_duration_s,
                                   hertz_contact_time_s(stiff.partners(), 0.05),
                                   kContactTimeTolerance));
    }
  }
}

TEST(HeadOnCollision, UndampedCollisionConservesKineticEnergy) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name());
    const test::CollisionMeasurement m = c.run(0.05, 0.0, 500);
    test::record(c.name() + "_energy_rel_change",
                 test::relative_error(m.kinetic_energy_after_j, m.kinetic_energy_before_j));
    EXPECT_TRUE(relatively_near(m.kinetic_energy_after_j, m.kinetic_energy_before_j, 1e-3));
    EXPECT_TRUE(relatively_near(m.restitution, 1.0, 5e-4));
  }
}

TEST(HeadOnCollision, RestitutionMatchesTheCollisionOde) {
  for (const Case& c : kCases) {
    for (double speed : {0.005, 0.05, 0.5}) {
      const std::string name =
          c.name() + "_" + std::to_string(static_cast<int>(speed * 1000.0 + 0.5)) + "mm_s";
      SCOPED_TRACE(name);
      const double ode = restitution_coefficient(test::kDissipation, c.partners(), speed);
      const double engine = c.run(speed, test::kDissipation, 1000).restitution;
      test::record(name + "_restitution_engine", engine);
      test::record(name + "_restitution_ode", ode);
      EXPECT_TRUE(relatively_near(engine, ode, kRestitutionTolerance));
      if (c.softening) {
        const Case stiff{c.target, false};
        EXPECT_FALSE(relatively_near(
            engine, restitution_coefficient(test::kDissipation, stiff.partners(), speed),
            kRestitutionTolerance));
      }
    }
  }
}

}  // namespace
}  // namespace powderdem
