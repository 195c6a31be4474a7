#include <gtest/gtest.h>

#include "protocol/status.hpp"
#include "session/particle_selection.hpp"

namespace powderdem::server {
namespace {

// Bodies 10, 11, 12, 13 at x = 0, 1, 2, 3 with (equivalent) radius 0.1 * (index + 1); 10 to 12
// are spheres, 13 a clump of two spheres turned half a turn about z.
struct Fixture {
  BodyArrays bodies;
  SphereArrays spheres;
  Fixture() {
    const int n = 4;
    resize_fields(bodies, n);
    resize_fields(spheres, n + 1);
    bodies.position_m.setZero();
    bodies.velocity_m_per_s.setZero();
    bodies.angular_velocity_rad_per_s.setZero();
    for (int i = 0; i < n; ++i) {
      bodies.id[i] = 10 + i;
      bodies.population[i] = i % 2;
      bodies.first_sphere[i] = i;
      bodies.sphere_count[i] = 1;
      bodies.shape[i] = -1;
      bodies.orientation.col(i) << 1, 0, 0, 0;
      bodies.position_m(0, i) = i;
      bodies.velocity_m_per_s(2, i) = -i;
      bodies.temperature_k[i] = 400.0 + i;
      bodies.equivalent_radius_m[i] = 0.1 * (i + 1);
      spheres.radius_m[i] = 0.1 * (i + 1);
      spheres.position_m.col(i) = bodies.position_m.col(i);
    }
    bodies.shape[3] = 0;
    bodies.sphere_count[3] = 2;
    bodies.orientation.col(3) << 0, 0, 0, 1;
    spheres.radius_m[3] = spheres.radius_m[4] = 0.3;
    spheres.position_m.col(3) = Eigen::Vector3d(2.9, 0, 0);
    spheres.position_m.col(4) = Eigen::Vector3d(3.1, 0, 0);
  }
};

v1::Box box(double x0, double x1) {
  v1::Box b;
  b.mutable_lower_m()->set_x(x0);
  b.mutable_lower_m()->set_y(-1);
  b.mutable_lower_m()->set_z(-1);
  b.mutable_upper_m()->set_x(x1);
  b.mutable_upper_m()->set_y(1);
  b.mutable_upper_m()->set_z(1);
  return b;
}

TEST(ParticleSelection, DefaultsToIdsAndPositionsOfAll) {
  const Fixture f;
  const v1::ParticleData data = select_particles(f.bodies, f.spheres, v1::ParticleSelection(), 100);
  EXPECT_EQ(data.count(), 4);
  EXPECT_EQ(data.matched(), 4);
  EXPECT_EQ(data.id_size(), 4);
  EXPECT_EQ(data.position_m_size(), 12);
  EXPECT_EQ(data.position_m(6), 2.0);
  EXPECT_EQ(data.temperature_k_size(), 0);
}

TEST(ParticleSelection, RegionIdsAndCut) {
  const Fixture f;
  v1::ParticleSelection selection;
  *selection.mutable_region() = box(0.5, 3.0);  // bodies 11, 12, 13; bounds inclusive
  selection.add_ids(13);
  selection.add_ids(10);  // outside the region
  selection.add_ids(99);  // no such body
  selection.add_ids(11);
  selection.add_fields(v1::PARTICLE_FIELD_ID);
  selection.add_fields(v1::PARTICLE_FIELD_RADIUS);
  selection.add_fields(v1::PARTICLE_FIELD_TEMPERATURE);
  selection.add_fields(v1::PARTICLE_FIELD_VELOCITY);
  selection.add_fields(v1::PARTICLE_FIELD_POPULATION);
  v1::ParticleData data = select_particles(f.bodies, f.spheres, selection, 100);
  ASSERT_EQ(data.count(), 2);
  EXPECT_EQ(data.id(0), 13);  // in the order asked for
  EXPECT_EQ(data.id(1), 11);
  EXPECT_DOUBLE_EQ(data.radius_m(0), 0.4);
  EXPECT_DOUBLE_EQ(data.temperature_k(1), 401.0);
  EXPECT_DOUBLE_EQ(data.velocity_m_per_s(2), -3.0);
  EXPECT_EQ(data.population(0), 1);
  EXPECT_EQ(data.position_m_size(), 0);

  selection.set_max_count(1);
  data = select_particles(f.bodies, f.spheres, selection, 100);
  EXPECT_EQ(data.count(), 1);
  EXPECT_EQ(data.matched(), 2);
  EXPECT_EQ(data.id_size(), 1);
}

TEST(ParticleSelection, ClumpsAnswerWithOrientationShapeAndTheirSpheres) {
  const Fixture f;
  v1::ParticleSelection selection;
  *selection.mutable_region() = box(1.5, 3.0);  // bodies 12 and 13
  for (const auto field : {v1::PARTICLE_FIELD_ID, v1::PARTICLE_FIELD_ORIENTATION,
                           v1::PARTICLE_FIELD_SHAPE, v1::PARTICLE_FIELD_SPHERES})
    selection.add_fields(field);
  v1::ParticleData data = select_particles(f.bodies, f.spheres, selection, 100);
  ASSERT_EQ(data.count(), 2);
  EXPECT_EQ(data.shape(0), -1);
  EXPECT_EQ(data.shape(1), 0);
  ASSERT_EQ(data.orientation_size(), 8);
  EXPECT_EQ(data.orientation(4), 0.0);  // body 13: w = 0, z = 1
  EXPECT_EQ(data.orientation(7), 1.0);
  ASSERT_EQ(data.sphere_count_size(), 2);
  EXPECT_EQ(data.sphere_count(1), 2);
  ASSERT_EQ(data.sphere_radius_m_size(), 3);
  EXPECT_EQ(data.sphere_position_m(2 * 3), 3.1);  // the clump's second sphere
  // The spheres count against the limit: the clump's two would pass a limit of 2.
  data = select_particles(f.bodies, f.spheres, selection, 2);
  EXPECT_EQ(data.count(), 1);
  EXPECT_EQ(data.matched(), 2);
  EXPECT_EQ(data.sphere_radius_m_size(), 1);
}

TEST(ParticleSelection, ServerLimitCapsAnUnlimitedQuery) {
  const Fixture f;
  const v1::ParticleData data = select_particles(f.bodies, f.spheres, v1::ParticleSelection(), 3);
  EXPECT_EQ(data.count(), 3);
  EXPECT_EQ(data.matched(), 4);
}

TEST(ParticleSelection, ChecksNameTheField) {
  auto refusal = [](const v1::ParticleSelection& selection) {
    try {
      check_selection(selection, 10);
    } catch (const RequestError& e) {
      return std::string(status_name(e.code())) + " " + e.field_path();
    }
    return std::string("accepted");
  };
  v1::ParticleSelection selection;
  EXPECT_EQ(refusal(selection), "accepted");
  selection.add_fields(static_cast<v1::ParticleField>(42));
  EXPECT_EQ(refusal(selection), "INVALID_ARGUMENT query.particles.fields[0]");
  selection.clear_fields();
  selection.add_fields(v1::PARTICLE_FIELD_UNSPECIFIED);
  EXPECT_EQ(refusal(selection), "INVALID_ARGUMENT query.particles.fields[0]");
  selection.clear_fields();
  *selection.mutable_region() = box(2.0, 1.0);
  EXPECT_EQ(refusal(selection), "INVALID_ARGUMENT query.particles.region");
  selection.mutable_region()->mutable_upper_m()->set_y(NAN);
  EXPECT_EQ(refusal(selection), "INVALID_ARGUMENT query.particles.region.upper_m.y");
  selection.clear_region();
  selection.set_max_count(-1);
  EXPECT_EQ(refusal(selection), "INVALID_ARGUMENT query.particles.max_count");
  selection.set_max_count(11);
  EXPECT_EQ(refusal(selection), "RESOURCE_EXHAUSTED query.particles.max_count");
}

}  // namespace
}  // namespace powderdem::server
