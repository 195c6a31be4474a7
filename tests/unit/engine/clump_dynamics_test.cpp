// Rigid clumps in motion: the free asymmetric top against the conservation laws and its
// intermediate-axis instability, two clumps colliding without damping, clumps settling on the
// substrate, and clump runs that give the same bits on any thread count and across a restart.

#include <cmath>

#include <gtest/gtest.h>

#include "powderdem/shape.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/clump_shapes.hpp"
#include "powderdem_test/scene_builder.hpp"
#include "powderdem_test/state_compare.hpp"

namespace powderdem {
namespace {

using test::asymmetric_shape;
using test::kRadius;
using test::rod_shape;
using test::tetrahedron_shape;

Eigen::Matrix3d rotation_of(const BodyArrays& b, Eigen::Index i) {
  const auto q = b.orientation.col(i);
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
}

// World-frame angular momentum about the body's own centre.
Vector3 spin_momentum(const BodyArrays& b, Eigen::Index i) {
  const Eigen::Matrix3d r = rotation_of(b, i);
  return r * b.principal_inertia_kg_m2.col(i).cwiseProduct(r.transpose() *
                                                           b.angular_velocity_rad_per_s.col(i));
}

Vector3 body_frame_angular_velocity(const BodyArrays& b, Eigen::Index i) {
  return rotation_of(b, i).transpose() * b.angular_velocity_rad_per_s.col(i);
}

Simulation free_top(const Vector3& body_frame_omega, const Eigen::Quaterniond& orientation) {
  test::SceneBuilder scene;
  scene.time_step(1e-6);
  const int clumps = scene.add_clump_population({asymmetric_shape()});
  scene.clump(clumps, 0, Vector3::Zero(), orientation, Vector3::Zero(),
              orientation.toRotationMatrix() * body_frame_omega);
  return Simulation(scene.build());
}

TEST(FreeRigidBody, TheAsymmetricTopKeepsEnergyAndAngularMomentum) {
  const ClumpShape shape = asymmetric_shape();
  ASSERT_LT(shape.principal_inertia_per_density[0], 0.95 * shape.principal_inertia_per_density[1]);
  ASSERT_LT(shape.principal_inertia_per_density[1], 0.95 * shape.principal_inertia_per_density[2]);
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.4, Vector3(1, -2, 3).normalized()));
  Simulation sim = free_top(Vector3(700.0, 300.0, 500.0), tilt);
  const double energy = sim.diagnostics().kinetic_energy_j;
  const Vector3 momentum = spin_momentum(sim.bodies(), 0);
  double worst_energy = 0.0;
  double worst_momentum = 0.0;
  for (int block = 0; block < 100; ++block) {
    sim.step(1000);
    worst_energy =
        std::max(worst_energy, std::abs(sim.diagnostics().kinetic_energy_j / energy - 1.0));
    worst_momentum = std::max(worst_momentum,
                              (spin_momentum(sim.bodies(), 0) - momentum).norm() / momentum.norm());
  }
  EXPECT_EQ(sim.step_index(), 100'000);
  EXPECT_LT(worst_energy, 1e-4);
  EXPECT_LT(worst_momentum, 1e-4);
  const auto q = sim.bodies().orientation.col(0);
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  EXPECT_LT(sim.bodies().velocity_m_per_s.col(0).norm(), 1e-30);  // no contact, no force
}

// Spun about its middle axis with a small disturbance the top tumbles: the middle component of
// its body-frame angular velocity changes sign. About the axes of largest and smallest moment
// the same disturbance stays small.
TEST(FreeRigidBody, RotationAboutTheMiddleAxisIsUnstable) {
  auto smallest_fraction_kept = [](int axis) {
    Vector3 omega = Vector3::Constant(5.0);
    omega[axis] = 1000.0;
    Simulation sim = free_top(omega, Eigen::Quaterniond::Identity());
    double smallest = 1.0;
    for (int block = 0; block < 200; ++block) {
      sim.step(250);
      smallest = std::min(smallest, body_frame_angular_velocity(sim.bodies(), 0)[axis] / 1000.0);
    }
    return smallest;
  };
  EXPECT_LT(smallest_fraction_kept(1), -0.5);  // flipped
  EXPECT_GT(smallest_fraction_kept(0), 0.9);
  EXPECT_GT(smallest_fraction_kept(2), 0.9);
}

TEST(ClumpCollision, MomentumIsConservedAndABodysOwnSpheresNeverTouch) {
  test::SceneBuilder scene;
  scene.models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .dissipation(0.0)
      .time_step(2e-9);
  const int clumps = scene.add_clump_population({rod_shape(), asymmetric_shape()});
  const Eigen::Quaterniond turn_a(Eigen::AngleAxisd(0.3, Vector3(0, 0, 1)));
  const Eigen::Quaterniond turn_b(Eigen::AngleAxisd(1.1, Vector3(1, 1, 0).normalized()));
  scene.clump(clumps, 0, Vector3(-60e-6, 4e-6, 0), turn_a, Vector3(1.0, 0, 0), Vector3(0, 0, 2e3));
  scene.clump(clumps, 1, Vector3(60e-6, -3e-6, 2e-6), turn_b, Vector3(-1.0, 0.05, 0),
              Vector3(1e3, 0, 0));
  Simulation sim(scene.build());
  ASSERT_EQ(sim.spheres().size(), 7);
  EXPECT_EQ(sim.diagnostics().contact_count, 0);  // the rod's spheres overlap one another

  auto totals = [&sim]() {
    const BodyArrays& b = sim.bodies();
    Vector3 linear = Vector3::Zero();
    Vector3 angular = Vector3::Zero();
    for (Eigen::Index i = 0; i < b.size(); ++i) {
      linear += b.mass_kg[i] * b.velocity_m_per_s.col(i);
      angular +=
          b.position_m.col(i).cross(b.mass_kg[i] * b.velocity_m_per_s.col(i)) + spin_momentum(b, i);
    }
    return std::pair{linear, angular};
  };
  const auto [linear, angular] = totals();
  const double energy = sim.diagnostics().kinetic_energy_j;
  std::int64_t contacts_seen = 0;
  for (int block = 0; block < 150; ++block) {
    sim.step(500);
    contacts_seen = std::max(contacts_seen, sim.diagnostics().contact_count);
  }
  ASSERT_GT(contacts_seen, 0) << "the clumps never met";
  EXPECT_EQ(sim.diagnostics().contact_count, 0) << "still in contact at the end";
  const auto [linear_after, angular_after] = totals();
  const double scale = sim.bodies().mass_kg[0] * 0.5;
  EXPECT_LT((linear_after - linear).norm(), 1e-9 * scale);
  EXPECT_LT((angular_after - angular).norm(), 1e-6 * angular.norm());
  // Undamped Hertz normal with Mindlin friction: no energy is gained.
  EXPECT_LT(sim.diagnostics().kinetic_energy_j, energy * (1.0 + 1e-3));
}

// The reference paper's observation on P(z): clumps rest lower than spheres of equal volume.
TEST(ClumpOnSubstrate, ClumpsComeToRestLowerThanTheEquivalentSphere) {
  test::SceneBuilder scene;
  scene.models(TangentialModel::kMindlin, AdhesionModel::kNone, false)
      .dissipation(1.5e-6)
      .gravity(Vector3(0, 0, -9.81))
      .substrate(393.0, -0.5e-3)
      .time_step(4e-8);
  const int clumps = scene.add_clump_population({rod_shape()});
  const double start_z = -0.5e-3 + 2.5 * kRadius;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Quaterniond orientation(
        Eigen::AngleAxisd(0.7 + 0.9 * k, Vector3(0.3 * k, 1.0, 0.5).normalized()));
    scene.clump(clumps, 0, Vector3(-0.4e-3 + 0.2e-3 * k, 0, start_z), orientation, Vector3::Zero(),
                Vector3::Zero());
  }
  Simulation sim(scene.build());
  sim.step(200'000);  // 8 ms
  const Diagnostics d = sim.diagnostics();
  EXPECT_LT(d.kinetic_energy_j, 1e-16);
  EXPECT_GT(d.contact_count, 3);
  double mean_height = 0.0;
  for (Eigen::Index i = 0; i < sim.bodies().size(); ++i)
    mean_height += sim.bodies().position_m(2, i) + 0.5e-3;
  mean_height /= static_cast<double>(sim.bodies().size());
  EXPECT_LT(mean_height, 0.9 * kRadius);
  // A rod lying flat rests on its spheres, whose radius is 0.34 of the equivalent diameter.
  EXPECT_GT(mean_height, 0.6 * kRadius);
}

// Compact clumps on a jittered lattice, nearly touching and with random velocities, so that they
// collide at once, and spheres inserted at random above them.
SimulationConfig clump_bed() {
  test::SceneBuilder scene;
  const double side = 0.52e-3;
  scene.models(TangentialModel::kMindlin, AdhesionModel::kJkr, true)
      .box(Vector3::Zero(), Vector3(side, side, 0.6e-3), false, true)
      .gravity(Vector3(0, 0, -9.81))
      .substrate(443.0)
      .time_step(2e-8);
  const ClumpShape shape = tetrahedron_shape();
  const int clumps = scene.add_clump_population({shape});
  SimulationConfig& c = scene.config();
  LatticeInsertion lattice;
  lattice.population = clumps;
  lattice.jitter_m = 0.2e-6;
  lattice.spacing_m = 2.0 * shape.bounding_radius * 2.0 * kRadius + 2.0 * lattice.jitter_m + 0.1e-6;
  lattice.region = {Vector3::Zero(), lattice.spacing_m * Vector3(14, 14, 10)};
  lattice.velocity_amplitude_m_per_s = 0.5;
  lattice.seed = 3;
  c.insertions.push_back(lattice);
  RandomBoxInsertion spheres;
  spheres.region = {Vector3(0, 0, 0.42e-3), Vector3(side, side, 0.6e-3)};
  spheres.shares = {{0, 1.0}};
  spheres.target_volume_m3 = 300 * 4.0 / 3.0 * units::pi * std::pow(kRadius, 3);
  spheres.seed = 5;
  c.insertions.push_back(spheres);
  return scene.build();
}

// A clump of one sphere set off its centre of mass (a shape the scene schema allows) is a body
// with as many spheres as bodies but not a sphere: the substrate's push on its sphere turns it,
// with the torque r x F about its centre.
TEST(ClumpOnSubstrate, AOneSphereClumpOffItsCentreIsTurnedByTheSubstrate) {
  ClumpShape offset_sphere;
  offset_sphere.name = "offset sphere";
  offset_sphere.sphere_offset = {Vector3(0.3, 0.0, 0.0)};
  offset_sphere.sphere_radius = {0.5};
  offset_sphere.bounding_radius = 0.8;
  test::SceneBuilder scene;
  scene.substrate(393.0);
  const int clumps = scene.add_clump_population({offset_sphere});
  // The sphere (radius kRadius, 0.6 kRadius to the body's +x) 0.1 um into the substrate.
  scene.clump(clumps, 0, Vector3(-0.6 * kRadius, 0.0, kRadius - 0.1e-6),
              Eigen::Quaterniond::Identity(), Vector3::Zero(), Vector3::Zero());
  const Simulation sim(scene.build());
  const SphereArrays& spheres = sim.spheres();
  const BodyArrays& bodies = sim.bodies();
  ASSERT_EQ(spheres.size(), 1);
  const Vector3 force = spheres.force_n.col(0);
  ASSERT_GT(force.z(), 0.0);
  const Vector3 arm = spheres.position_m.col(0) - bodies.position_m.col(0);
  EXPECT_NEAR(arm.x(), 0.6 * kRadius, 1e-12);
  const Vector3 expected = spheres.torque_n_m.col(0) + arm.cross(force);
  EXPECT_NEAR(bodies.torque_n_m(1, 0), -0.6 * kRadius * force.z(), 1e-9 * kRadius * force.z());
  EXPECT_LT((bodies.torque_n_m.col(0) - expected).norm(), 1e-12 * kRadius * force.norm());
}

TEST(ClumpBed, OneAndTwoThreadsAndARestartGiveTheSameBits) {
  Simulation one(clump_bed());
  one.set_threads(1);
  // Over 2,048 bodies (and so spheres and pairs): every parallel loop splits on two threads.
  ASSERT_GT(one.bodies().size(), 2048);
  one.step(750);
  const StateArchive saved = one.save_state();
  one.step(750);

  Simulation two(clump_bed());
  two.set_threads(2);
  two.step(1500);
  EXPECT_TRUE(test::identical_fields(one.bodies(), two.bodies()));

  Simulation resumed(clump_bed(), saved);
  resumed.set_threads(1);
  resumed.step(750);
  EXPECT_TRUE(test::identical_fields(one.bodies(), resumed.bodies(), true));
  EXPECT_GT(one.diagnostics().contact_count, 100);
}

}  // namespace
}  // namespace powderdem
