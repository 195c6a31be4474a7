#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "powderdem/errors.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/assertions.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

using test::contains;

// Steps until a guard trips; returns the failure, or fails the test if none comes.
SimulationFailure run_until_failure(Simulation& simulation, std::int64_t max_steps) {
  for (std::int64_t k = 0; k < max_steps; ++k) {
    try {
      simulation.step(1);
    } catch (const SimulationFailure& failure) {
      return failure;
    }
  }
  ADD_FAILURE() << "no guard tripped within " << max_steps << " steps";
  return SimulationFailure("none", -1, 0.0);
}

// A failed simulation refuses to go on, repeating the original failure.
void expect_stays_failed(Simulation& simulation, const SimulationFailure& failure) {
  const double time = simulation.time_s();
  const std::int64_t step = simulation.step_index();
  try {
    simulation.step(1);
    ADD_FAILURE() << "a failed simulation stepped again";
  } catch (const SimulationFailure& again) {
    EXPECT_STREQ(again.what(), failure.what());
    EXPECT_EQ(again.particle_id(), failure.particle_id());
    EXPECT_EQ(again.time_s(), failure.time_s());
  }
  EXPECT_EQ(simulation.time_s(), time);
  EXPECT_EQ(simulation.step_index(), step);
}

void expect_names_body_and_time(const SimulationFailure& failure, std::int64_t body,
                                const Simulation& simulation) {
  EXPECT_EQ(failure.particle_id(), body);
  EXPECT_EQ(failure.time_s(), simulation.time_s());
  EXPECT_TRUE(contains(failure.what(), "body " + std::to_string(body)));
  EXPECT_TRUE(contains(failure.what(), "t = "));
}

test::SceneBuilder three_spheres_apart() {
  test::SceneBuilder scene;
  scene.config().guards.check_interval_steps = 10;
  scene.sphere(Vector3(-0.3e-3, 0.0, 0.0), Vector3::Zero());
  scene.sphere(Vector3(0.0, 0.0, 0.0), Vector3::Zero());
  scene.sphere(Vector3(0.3e-3, 0.0, 0.0), Vector3::Zero());
  return scene;
}

TEST(Guards, NonFiniteVelocityFailsNamingTheBody) {
  test::SceneBuilder scene = three_spheres_apart();
  scene.sphere(Vector3(0.0, 0.2e-3, 0.0),
               Vector3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0));
  Simulation simulation(scene.build());
  const SimulationFailure failure = run_until_failure(simulation, 100);
  EXPECT_EQ(simulation.step_index(), 10);  // the first check
  expect_names_body_and_time(failure, 3, simulation);
  EXPECT_TRUE(contains(failure.what(), "non-finite"));
  expect_stays_failed(simulation, failure);
}

// A list rebuild bins positions into cells, so it checks them itself rather than binning a NaN
// before the periodic check comes round.
TEST(Guards, NonFinitePositionFailsAtTheNextListRebuild) {
  test::SceneBuilder scene = three_spheres_apart();
  scene.config().guards.check_interval_steps = 1000;
  scene.sphere(Vector3(0.0, 0.2e-3, 0.0),
               Vector3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0));
  scene.sphere(Vector3(0.0, -0.2e-3, 0.0), Vector3(1.0, 0.0, 0.0));  // uses up the skin fast
  Simulation simulation(scene.build());
  const SimulationFailure failure = run_until_failure(simulation, 1000);
  EXPECT_LT(simulation.step_index(), 1000);  // before the periodic check
  expect_names_body_and_time(failure, 3, simulation);
  EXPECT_TRUE(contains(failure.what(), "non-finite position"));
  EXPECT_FALSE(contains(failure.what(), "or velocity")) << "the periodic check's message";
  expect_stays_failed(simulation, failure);
}

TEST(Guards, RunawaySpeedFailsNamingTheBody) {
  test::SceneBuilder scene = three_spheres_apart();
  scene.sphere(Vector3(0.0, 0.2e-3, 0.0), Vector3(0.0, 0.0, 12.0));  // the bound is 10 m/s
  Simulation simulation(scene.build());
  const SimulationFailure failure = run_until_failure(simulation, 100);
  EXPECT_EQ(simulation.step_index(), 10);
  expect_names_body_and_time(failure, 3, simulation);
  EXPECT_TRUE(contains(failure.what(), "speed 12"));
  expect_stays_failed(simulation, failure);
}

TEST(Guards, ExcessiveOverlapFailsNamingABodyOfTheContact) {
  test::SceneBuilder scene;
  scene.config().guards.max_overlap_ratio = 0.01;
  scene.sphere(Vector3(-0.3e-3, 0.0, 0.0), Vector3::Zero());
  // Bodies 1 and 2 collide at 0.5 m/s: the Hertz overlap peaks at 3% of the radius.
  scene.sphere(Vector3(-15.1e-6, 0.0, 0.0), Vector3(0.25, 0.0, 0.0));
  scene.sphere(Vector3(15.1e-6, 0.0, 0.0), Vector3(-0.25, 0.0, 0.0));
  Simulation simulation(scene.build());
  const SimulationFailure failure = run_until_failure(simulation, 10000);
  // On the first step past the bound: at most one step's approach (0.5 m/s x dt) beyond it.
  const double ratio = simulation.diagnostics().max_overlap_ratio;
  EXPECT_GT(ratio, 0.01);
  EXPECT_LT(ratio, 0.01 + 0.5 * simulation.dt_s() / 15e-6);
  EXPECT_TRUE(failure.particle_id() == 1 || failure.particle_id() == 2) << failure.particle_id();
  expect_names_body_and_time(failure, failure.particle_id(), simulation);
  EXPECT_TRUE(contains(failure.what(), "overlap"));
  expect_stays_failed(simulation, failure);
}

TEST(Guards, OverlapBeyondTheBoundAtTheStartFailsAtConstruction) {
  test::SceneBuilder scene;
  scene.sphere(Vector3(-12e-6, 0.0, 0.0), Vector3::Zero());
  scene.sphere(Vector3(12e-6, 0.0, 0.0), Vector3::Zero());  // overlap 6 um = 40% of r
  EXPECT_THROW(Simulation{scene.build()}, SimulationFailure);
}

}  // namespace
}  // namespace powderdem
