#include <gtest/gtest.h>

#include <vector>

#include "powderdem/simulation.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

TEST(Removal, CountsBodiesPastTheEndAndEscapeesButKeepsPeriodicCrossers) {
  test::SceneBuilder scene;
  scene.box(Vector3::Constant(-0.5e-3), Vector3::Constant(0.5e-3), false, true);
  scene.config().domain.removal_x_m = 0.2e-3;
  scene.sphere(Vector3(0.19e-3, 0.0, 0.0), Vector3(1.0, 0.0, 0.0));       // 0: past removal_x
  scene.sphere(Vector3(0.0, 0.0, -0.49e-3), Vector3(0.0, 0.0, -1.0));     // 1: out of the bottom
  scene.sphere(Vector3(0.0, 0.49e-3, 0.2e-3), Vector3(0.0, 1.0, 0.0));    // 2: across periodic y
  scene.sphere(Vector3(-0.2e-3, 0.0, 0.3e-3), Vector3(-1.0, 0.0, 0.0));   // 3: stays inside
  scene.sphere(Vector3(-0.49e-3, 0.2e-3, 0.0), Vector3(-0.2, 0.0, 0.0));  // 4: stays, slower
  Simulation simulation(scene.build());
  // 20 um of travel at 1 m/s: 0, 1 and 2 cross their faces half way.
  simulation.step(2000);

  const Diagnostics d = simulation.diagnostics();
  EXPECT_EQ(d.removed_past_end, 1);
  EXPECT_EQ(d.removed_outside, 1);
  EXPECT_EQ(d.body_count, 3);
  const BodyArrays& bodies = simulation.bodies();
  EXPECT_EQ(bodies.id, (std::vector<std::int64_t>{2, 3, 4}));
  // The survivors keep their own state after the arrays were compacted.
  EXPECT_EQ(bodies.velocity_m_per_s.col(0), Vector3(0.0, 1.0, 0.0));
  EXPECT_EQ(bodies.velocity_m_per_s.col(1), Vector3(-1.0, 0.0, 0.0));
  EXPECT_NEAR(bodies.position_m(0, 2), -0.49e-3 - 0.2 * simulation.time_s(), 1e-15);
  EXPECT_EQ(simulation.spheres().size(), 3);
  for (Eigen::Index s = 0; s < simulation.spheres().size(); ++s)
    EXPECT_EQ(simulation.spheres().owner[s], s);
}

// A run whose last body has left keeps stepping (a spreading run can empty its bed).
TEST(Removal, SteppingGoesOnAfterTheLastBodyLeaves) {
  test::SceneBuilder scene;
  scene.box(Vector3::Constant(-0.5e-3), Vector3::Constant(0.5e-3), false, true);
  scene.config().domain.removal_x_m = 0.2e-3;
  scene.sphere(Vector3(0.19e-3, 0.0, 0.0), Vector3(1.0, 0.0, 0.0));
  scene.sphere(Vector3(0.15e-3, 0.1e-3, 0.0), Vector3(1.0, 0.0, 0.0));
  Simulation simulation(scene.build());
  simulation.step(20000);

  const Diagnostics d = simulation.diagnostics();
  EXPECT_EQ(d.removed_past_end, 2);
  EXPECT_EQ(d.body_count, 0);
  EXPECT_EQ(d.contact_count, 0);
  EXPECT_EQ(simulation.step_index(), 20000);
}

}  // namespace
}  // namespace powderdem
