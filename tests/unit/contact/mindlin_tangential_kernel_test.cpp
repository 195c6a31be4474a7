#include "contact/mindlin_tangential_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "powderdem_test/assertions.hpp"

namespace powderdem::contact {
namespace {

using test::relatively_near;

constexpr double kStiffness = 0.5;  // N/m
constexpr double kDt = 1e-8;        // s
const Vector3 kNormal = Vector3::UnitZ();

// F_t on b as the contact law takes it: the force before the limit, cut to it where it slides.
Vector3 mindlin_tangential_force(Vector3& spring, const Vector3& normal, const Vector3& velocity,
                                 double stiffness, double damping, double limit, double dt) {
  TangentialTrial trial =
      mindlin_trial_force(spring, normal, velocity, stiffness, damping, limit, dt);
  if (trial.slides()) coulomb_slip(spring, trial);
  return trial.force_n;
}

TEST(MindlinStiffness, IsEightShearModulusContactRadius) {
  EXPECT_DOUBLE_EQ(mindlin_stiffness(2.5e5, 1e-7), 8.0 * 2.5e5 * 1e-7);
}

TEST(MindlinTangentialForce, StickingSpringIsStiffnessTimesDisplacement) {
  Vector3 spring = Vector3::Zero();
  const Vector3 velocity(1e-3, 2e-3, 0.0);
  const int steps = 40;
  Vector3 force;
  for (int k = 0; k < steps; ++k)
    force = mindlin_tangential_force(spring, kNormal, velocity, kStiffness, 0.0, 1.0, kDt);
  const Vector3 displacement = steps * kDt * velocity;
  const double expected = kStiffness * displacement.norm();
  EXPECT_LE((spring + kStiffness * displacement).norm(), 1e-13 * expected);
  EXPECT_LE((force + kStiffness * displacement).norm(), 1e-13 * expected);
}

TEST(MindlinTangentialForce, DampingOpposesTheSlidingVelocity) {
  Vector3 spring = Vector3::Zero();
  const Vector3 velocity(1e-3, 0.0, 0.0);
  const double damping = 2e-7;
  const Vector3 force =
      mindlin_tangential_force(spring, kNormal, velocity, kStiffness, damping, 1.0, kDt);
  EXPECT_TRUE(relatively_near(force.x(), -kStiffness * kDt * 1e-3 - damping * 1e-3, 1e-14));
  // The dashpot is not history: the spring holds only the elastic part.
  EXPECT_TRUE(relatively_near(spring.x(), -kStiffness * kDt * 1e-3, 1e-14));
}

TEST(MindlinTangentialForce, CoulombCapsTheForceAndRescalesTheSpring) {
  const double limit = 1e-9;
  Vector3 spring = Vector3::Zero();
  const Vector3 velocity(3e-3, -4e-3, 0.0);
  Vector3 force;
  // 2000 steps move the spring far past the limit: k |v| dt 2000 = 5e-8 N.
  for (int k = 0; k < 2000; ++k) {
    force = mindlin_tangential_force(spring, kNormal, velocity, kStiffness, 1e-7, limit, kDt);
    EXPECT_LE(force.norm(), limit * (1.0 + 1e-15));
    EXPECT_LE(spring.norm(), limit * (1.0 + 1e-15));
  }
  EXPECT_TRUE(relatively_near(force.norm(), limit, 1e-15));
  EXPECT_TRUE(relatively_near(spring.norm(), limit, 1e-15));
  EXPECT_TRUE(
      relatively_near(force.dot(velocity) / velocity.norm(), -limit, 1e-14));  // opposes the slip

  // Reversing unloads the spring from the Coulomb limit, not from the unlimited displacement.
  const Vector3 before = spring;
  mindlin_tangential_force(spring, kNormal, -velocity, kStiffness, 0.0, limit, kDt);
  EXPECT_TRUE(relatively_near((spring - before).norm(), kStiffness * kDt * velocity.norm(), 1e-6));
  EXPECT_LT(spring.norm(), limit);
}

TEST(MindlinTangentialForce, RotatesTheSpringIntoTheNewTangentPlane) {
  const Vector3 stored(2e-10, -1e-10, 0.0);
  for (double angle : {0.01, 0.3, 1.2}) {
    Vector3 spring = stored;
    const Vector3 normal = Eigen::AngleAxisd(angle, Vector3(1.0, 1.0, 0.0).normalized()) * kNormal;
    const Vector3 force =
        mindlin_tangential_force(spring, normal, Vector3::Zero(), kStiffness, 0.0, 1.0, kDt);
    EXPECT_TRUE(relatively_near(spring.norm(), stored.norm(), 1e-14)) << "angle " << angle;
    EXPECT_NEAR(spring.dot(normal), 0.0, 1e-15 * stored.norm());
    EXPECT_EQ(force, spring);  // no motion: no increment and no dashpot
    // The spring turns with the plane, by no more than the plane turned.
    EXPECT_GE(spring.normalized().dot(stored.normalized()), std::cos(angle) - 1e-12);
  }
}

}  // namespace
}  // namespace powderdem::contact
