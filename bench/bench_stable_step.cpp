// The stable limit of the engine's integrator in time steps per contact: two PA12 spheres
// collide head-on through the engine at dt = t_c / N (t_c the Hertz contact time at the impact
// speed). The outcome at small N depends on where the steps fall in the contact, so each N is run
// at eight phases of the approach and the worst is kept. A scan down from N = 64 (2 % apart)
// finds the largest N at which collisions create energy (restitution above its converged value
// by more than 1e-3, i.e. 0.2 % of the kinetic energy; on average over the phases, and at the
// worst phase) and the largest at which the restitution
// misses its converged value by more than 1 %; a bisection between that N and the next one
// scanned refines each to 0.5 %. With and without dissipation and JKR adhesion.
// docs/physics.md ("Time step") records the figures; the scene layer refuses time steps beyond
// the stable limit.
//
//   bench_stable_step            prints one line per case

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>

#include "powderdem/collision.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem_test/pa12.hpp"
#include "powderdem_test/scene_builder.hpp"

namespace {

using namespace powderdem;

struct Case {
  const char* name;
  double dissipation_s;
  bool adhesion;
  double speed_m_per_s;
};

// Restitution of one head-on collision at `steps_per_contact` steps of the Hertz contact time:
// the closing speed after the contact has ended (with JKR, once the neck has broken) over the
// closing speed before.
double restitution(const Case& c, double steps_per_contact, double phase) {
  const CollisionPartners pair = test::sphere_pair(1.0);
  const double dt = hertz_contact_time_s(pair, c.speed_m_per_s) / steps_per_contact;
  test::SceneBuilder scene;
  scene
      .models(TangentialModel::kNone, c.adhesion ? AdhesionModel::kJkr : AdhesionModel::kNone,
              false)
      .dissipation(c.dissipation_s)
      .time_step(dt);
  scene.config().guards.max_overlap_ratio = 1.0;
  scene.config().guards.max_speed_m_per_s = 1e3;
  const double gap = c.speed_m_per_s * dt * (3.0 + phase);
  const double r = test::kRadius;
  scene.sphere(Vector3(-r - 0.5 * gap, 0, 0), Vector3(0.5 * c.speed_m_per_s, 0, 0));
  scene.sphere(Vector3(r + 0.5 * gap, 0, 0), Vector3(-0.5 * c.speed_m_per_s, 0, 0));
  Simulation sim(scene.build());
  const auto& bodies = sim.bodies();
  auto closing = [&] { return bodies.velocity_m_per_s(0, 0) - bodies.velocity_m_per_s(0, 1); };
  bool touched = false;
  for (int step = 0; step < 10'000'000; ++step) {
    sim.step(1);
    const double gap_now = bodies.position_m(0, 1) - bodies.position_m(0, 0) - 2.0 * r;
    const bool in_contact = sim.diagnostics().contact_count > 0;
    touched = touched || in_contact;
    if (touched && !in_contact && gap_now > 0.0) return -closing() / c.speed_m_per_s;
  }
  throw std::runtime_error("the collision did not end");
}

// The restitutions at eight phases of the approach: the largest, and the one farthest from `to`.
struct Spread {
  double largest;
  double mean;
  double farthest_error;
};
Spread over_phases(const Case& c, double steps_per_contact, double to) {
  constexpr int kPhases = 8;
  Spread spread{0.0, 0.0, 0.0};
  for (int k = 0; k < kPhases; ++k) {
    const double e = restitution(c, steps_per_contact, static_cast<double>(k) / kPhases);
    spread.largest = std::max(spread.largest, e);
    spread.mean += e / kPhases;
    spread.farthest_error = std::max(spread.farthest_error, std::abs(e - to));
  }
  return spread;
}

// The largest N in [1, 64] at which `fails` holds (1 when it never does): scanned down, then
// bisected between the failing N and the passing one above it.
double largest_failing(const std::function<bool(double)>& fails) {
  double passing = 64.0;
  if (fails(passing)) return passing;
  double failing = passing / 1.02;
  while (failing > 1.0 && !fails(failing)) {
    passing = failing;
    failing /= 1.02;
  }
  if (failing <= 1.0) return 1.0;
  while (passing / failing > 1.005) {
    const double mid = std::sqrt(failing * passing);
    (fails(mid) ? failing : passing) = mid;
  }
  return failing;
}

}  // namespace

int main() {
  const double damped = dissipation_for_restitution(0.7, test::sphere_pair(1.0), 0.05);
  const Case cases[] = {
      {"undamped", 0.0, false, 0.05},       {"e = 0.7", damped, false, 0.05},
      {"undamped, JKR", 0.0, true, 0.05},   {"e = 0.7, JKR", damped, true, 0.05},
      {"undamped, 1 m/s", 0.0, false, 1.0}, {"e = 0.7, JKR, 0.2 m/s", damped, true, 0.2},
  };
  std::printf("%-24s %9s %14s %14s %14s   %s\n", "case", "e(2000)", "mean gains <=",
              "worst gains <=", "1 % error <=", "mean / largest e at N = 2, 3, 4, 6, 10");
  for (const Case& c : cases) {
    const double converged = restitution(c, 2000.0, 0.5);
    const double mean_gains = largest_failing(
        [&](double n) { return over_phases(c, n, converged).mean > converged + 1e-3; });
    const double gains = largest_failing(
        [&](double n) { return over_phases(c, n, converged).largest > converged + 1e-3; });
    const double inaccurate = largest_failing(
        [&](double n) { return over_phases(c, n, converged).farthest_error > 0.01 * converged; });
    std::printf("%-24s %9.5f %14.2f %14.2f %14.2f  ", c.name, converged, mean_gains, gains,
                inaccurate);
    for (const double n : {2.0, 3.0, 4.0, 6.0, 10.0}) {
      const Spread spread = over_phases(c, n, converged);
      std::printf(" %.3f/%.3f", spread.mean, spread.largest);
    }
    std::printf("\n");
  }
  return 0;
}
