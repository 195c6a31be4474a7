// A frictional collision that happens while the pair crosses the periodic boundary, with several
// neighbour-list rebuilds during the contact, must be the same collision as in the middle of the
// box with no rebuild at all (a skin wider than the box): one unbroken contact, the same
// tangential spring history, and total momentum conserved to round-off.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "powderdem/collision.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/assertions.hpp"
#include "powderdem_test/pa12.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace powderdem {
namespace {

using test::kRadius;

const Vector3 kLower(0.0, 0.0, -60e-6);
const Vector3 kUpper(120e-6, 120e-6, 60e-6);
constexpr double kClosing = 0.05;         // normal approach along x
const Vector3 kSliding(0.0, 0.03, 0.01);  // b relative to a, in the tangent plane
constexpr double kDrift = 2.0;            // m/s: 1.5 um per ~56 steps, a rebuild each time
constexpr int kLeadSteps = 20;
constexpr int kSteps = 700;

struct Case {
  std::string name;
  bool periodic_x;
  Vector3 drift_direction;
  AdhesionModel adhesion;
};

struct Record {
  std::vector<std::int64_t> contacts;
  std::vector<Vector3> separation, relative_velocity, spin_a, spin_b, spring, momentum;
  std::vector<double> a_y;
  std::int64_t rebuilds_in_contact = 0;
};

double dt() { return hertz_contact_time_s(test::sphere_pair(1.0), kClosing) / 500.0; }

// `meet` is where the pair's centre is halfway through the contact.
Record run(const Case& c, const Vector3& meet, double skin_m) {
  test::SceneBuilder scene;
  scene.models(TangentialModel::kMindlin, c.adhesion, false)
      .time_step(dt())
      .box(kLower, kUpper, c.periodic_x, true);
  scene.config().skin_m = skin_m;
  const Vector3 drift = kDrift * c.drift_direction;
  const Vector3 centre_velocity = drift + 0.5 * kSliding;
  const double gap = kClosing * dt() * (kLeadSteps + 0.5);
  const double halfway =
      dt() * (kLeadSteps + 0.5) + 0.5 * hertz_contact_time_s(test::sphere_pair(1.0), kClosing);
  const Vector3 start = meet - halfway * centre_velocity;
  const Vector3 half_apart(kRadius + 0.5 * gap, 0.0, 0.0);
  scene.sphere(start - half_apart, drift + Vector3(0.5 * kClosing, 0.0, 0.0));
  scene.sphere(start + half_apart, drift + kSliding - Vector3(0.5 * kClosing, 0.0, 0.0));
  Simulation simulation(scene.build());

  const Vector3 length = kUpper - kLower;
  const bool periodic[2] = {c.periodic_x, true};
  Record r;
  const BodyArrays& b = simulation.bodies();
  for (int k = 0; k < kSteps; ++k) {
    const std::int64_t rebuilds = simulation.diagnostics().neighbor_rebuilds;
    simulation.step(1);
    const Diagnostics d = simulation.diagnostics();
    r.contacts.push_back(d.contact_count);
    if (d.contact_count > 0) r.rebuilds_in_contact += d.neighbor_rebuilds - rebuilds;
    Vector3 separation = b.position_m.col(1) - b.position_m.col(0);
    for (int axis = 0; axis < 2; ++axis) {
      if (periodic[axis])
        separation[axis] -= length[axis] * std::round(separation[axis] / length[axis]);
    }
    r.separation.push_back(separation);
    r.relative_velocity.push_back(b.velocity_m_per_s.col(1) - b.velocity_m_per_s.col(0));
    r.spin_a.push_back(b.angular_velocity_rad_per_s.col(0));
    r.spin_b.push_back(b.angular_velocity_rad_per_s.col(1));
    r.momentum.push_back(b.mass_kg[0] * b.velocity_m_per_s.col(0) +
                         b.mass_kg[1] * b.velocity_m_per_s.col(1));
    r.a_y.push_back(b.position_m(1, 0));
    const StateArchive state = simulation.save_state();
    // Per pair: spring x, y, z, then the JKR contact radius.
    const std::vector<double>& history = state.reals.at("pair.history");
    r.spring.push_back(history.size() >= 4 ? Vector3(history[0], history[1], history[2])
                                           : Vector3::Zero());
  }
  return r;
}

// The steps [first, last] with a contact, after checking that the contact never broke in between.
std::pair<std::size_t, std::size_t> contact_window(const Record& r) {
  const auto first =
      std::find_if(r.contacts.begin(), r.contacts.end(), [](std::int64_t n) { return n > 0; });
  const auto end = std::find(first, r.contacts.end(), 0);
  EXPECT_NE(first, r.contacts.end());
  EXPECT_TRUE(std::all_of(first, end, [](std::int64_t n) { return n == 1; }));
  EXPECT_TRUE(std::all_of(end, r.contacts.end(), [](std::int64_t n) { return n == 0; }));
  return {static_cast<std::size_t>(first - r.contacts.begin()),
          static_cast<std::size_t>(end - r.contacts.begin()) - 1};
}

double largest_difference(const std::vector<Vector3>& x, const std::vector<Vector3>& y) {
  double worst = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) worst = std::max(worst, (x[k] - y[k]).norm());
  return worst;
}

double largest(const std::vector<Vector3>& x) {
  double worst = 0.0;
  for (const Vector3& v : x) worst = std::max(worst, v.norm());
  return worst;
}

TEST(PeriodicBoundary, ContactCrossingTheBoundaryThroughRebuildsIsTheUndisturbedContact) {
  const Case cases[] = {
      {"periodic_y", false, Vector3::UnitY(), AdhesionModel::kNone},
      {"periodic_y_jkr", false, Vector3::UnitY(), AdhesionModel::kJkr},
      {"periodic_xy_corner", true, Vector3(1.0, 1.0, 0.0).normalized(), AdhesionModel::kNone},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    // Halfway through the contact the pair's centre is on the y boundary (and, periodic in x too,
    // on the corner); the control meets in the middle of the box and never rebuilds its lists.
    const Vector3 boundary(c.periodic_x ? kUpper.x() : 0.5 * (kLower.x() + kUpper.x()), kUpper.y(),
                           0.0);
    const Record crossing = run(c, boundary, 0.0);
    const Record control = run(c, 0.5 * (kLower + kUpper), 1e-3);

    const auto window = contact_window(crossing);
    EXPECT_EQ(window, contact_window(control));
    EXPECT_GE(crossing.rebuilds_in_contact, 5);
    EXPECT_EQ(control.rebuilds_in_contact, 0);
    bool wrapped_in_contact = false;
    for (std::size_t k = window.first + 1; k <= window.second; ++k) {
      wrapped_in_contact |= crossing.a_y[k] < crossing.a_y[k - 1] - 0.5 * (kUpper.y() - kLower.y());
    }
    EXPECT_TRUE(wrapped_in_contact);

    const double separation_error = largest_difference(crossing.separation, control.separation);
    const double velocity_error =
        largest_difference(crossing.relative_velocity, control.relative_velocity);
    const double spin_error = std::max(largest_difference(crossing.spin_a, control.spin_a),
                                       largest_difference(crossing.spin_b, control.spin_b));
    const double spring_error = largest_difference(crossing.spring, control.spring);
    test::record(c.name + "_separation_error_m", separation_error);
    test::record(c.name + "_relative_velocity_error_m_per_s", velocity_error);
    test::record(c.name + "_spring_error_over_max", spring_error / largest(control.spring));
    EXPECT_LT(separation_error, 1e-12 * kRadius);
    EXPECT_LT(velocity_error, 1e-9 * kClosing);
    EXPECT_LT(spin_error, 1e-9 * largest(control.spin_a));
    EXPECT_GT(largest(control.spring), 0.0);
    EXPECT_LT(spring_error, 1e-6 * largest(control.spring));

    for (const Record* r : {&crossing, &control}) {
      double drift = 0.0;
      for (const Vector3& p : r->momentum)
        drift = std::max(drift, (p - r->momentum.front()).norm());
      test::record(c.name + (r == &crossing ? "_crossing" : "_control") + "_momentum_drift_rel",
                   drift / r->momentum.front().norm());
      EXPECT_LT(drift, 1e-13 * r->momentum.front().norm());
    }
  }
}

}  // namespace
}  // namespace powderdem
