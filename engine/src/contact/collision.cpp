#include "powderdem/collision.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "contact/hertz_normal_kernel.hpp"

namespace powderdem {
namespace {

// Within the bracket a collision lasts at most ~3.3 scaled units (33,000 steps): the cap only
// guards against a change to the integrator that would let one never end.
constexpr long kMaxOdeSteps = 1'000'000;
// Bisection from a bracket of width 100 to a relative width of 1e-10 takes about 40 halvings; the
// cap bounds targets near e = 1, whose beta approaches 0 and never meets a relative tolerance.
constexpr int kMaxBisections = 200;

// x'' = -max(0, x^{3/2} + 3/2 beta sqrt(x) x'), x(0) = 0, x'(0) = 1; returns -x' at separation.
double scaled_restitution(double beta) {
  if (!(beta >= 0.0 && beta <= kMaxScaledDissipation)) {
    throw std::invalid_argument("restitution: scaled dissipation " + std::to_string(beta) +
                                " outside [0, " + std::to_string(kMaxScaledDissipation) +
                                "], where the collision ODE is resolved");
  }
  struct State {
    double x, u;
  };
  auto acceleration = [beta](double x, double u) {
    if (x <= 0.0) return 0.0;
    const double root = std::sqrt(x);
    return -std::max(0.0, root * (x + 1.5 * beta * u));
  };
  auto derivative = [&](const State& s) { return State{s.u, acceleration(s.x, s.u)}; };
  // The elastic collision lasts about 3.2 in these units; with this step e is accurate to ~1e-8
  // (against a step twenty times finer), far below any use, and A_n is found in ~25 ms.
  constexpr double h = 1e-4;
  State s{0.0, 1.0};
  for (long step = 0; step < kMaxOdeSteps; ++step) {
    const State k1 = derivative(s);
    const State k2 = derivative({s.x + 0.5 * h * k1.x, s.u + 0.5 * h * k1.u});
    const State k3 = derivative({s.x + 0.5 * h * k2.x, s.u + 0.5 * h * k2.u});
    const State k4 = derivative({s.x + h * k3.x, s.u + h * k3.u});
    s.x += h / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
    s.u += h / 6.0 * (k1.u + 2.0 * k2.u + 2.0 * k3.u + k4.u);
    // Separated: the overlap is gone, or the clamped force has reached zero while unloading
    // (it then stays zero and the speed no longer changes).
    if (s.u < 0.0 && (s.x <= 0.0 || s.x + 1.5 * beta * s.u <= 0.0)) return -s.u;
  }
  throw std::logic_error("restitution: collision did not end");
}

}  // namespace

double scaled_dissipation(double dissipation_s, const CollisionPartners& p,
                          double impact_speed_m_per_s) {
  const double rho = contact::hertz_elastic_constant(p.effective_modulus_pa, p.effective_radius_m);
  return dissipation_s * std::pow(rho / p.effective_mass_kg, 0.4) *
         std::pow(impact_speed_m_per_s, 0.2);
}

double restitution_coefficient(double dissipation_s, const CollisionPartners& p,
                               double impact_speed_m_per_s) {
  return scaled_restitution(scaled_dissipation(dissipation_s, p, impact_speed_m_per_s));
}

double minimum_restitution() {
  static const double smallest = scaled_restitution(kMaxScaledDissipation);
  return smallest;
}

double dissipation_for_restitution(double restitution, const CollisionPartners& p,
                                   double impact_speed_m_per_s) {
  if (!(restitution >= minimum_restitution() && restitution < 1.0)) {
    throw std::invalid_argument("restitution must lie in [" +
                                std::to_string(minimum_restitution()) +
                                ", 1): smaller targets need a scaled dissipation beyond " +
                                std::to_string(kMaxScaledDissipation));
  }
  // e falls monotonically with beta: the bracket [0, high] doubles from 0.1 until it holds the
  // target, and never passes the largest resolved beta, where e is at most the target (checked
  // above).
  double low = 0.0;
  double high = 0.1;
  while (scaled_restitution(high) > restitution) high = std::min(2.0 * high, kMaxScaledDissipation);
  for (int halving = 0; halving < kMaxBisections && high - low > 1e-10 * high; ++halving) {
    const double mid = 0.5 * (low + high);
    (scaled_restitution(mid) > restitution ? low : high) = mid;
  }
  return 0.5 * (low + high) / scaled_dissipation(1.0, p, impact_speed_m_per_s);
}

double hertz_contact_time_s(const CollisionPartners& p, double impact_speed_m_per_s) {
  const double m = p.effective_mass_kg;
  const double e = p.effective_modulus_pa;
  // In units of (m*/rho)^{2/5} v^{-1/5} the collision lasts 2 x_max int_0^1 (1 - s^{5/2})^{-1/2}
  // ds, x_max = (5/4)^{2/5}; the integral is (2/5) B(2/5, 1/2).
  const double scaled_duration =
      2.0 * std::pow(1.25, 0.4) * 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  const double rho = contact::hertz_elastic_constant(e, p.effective_radius_m);
  return scaled_duration * std::pow(m / rho, 0.4) * std::pow(impact_speed_m_per_s, -0.2);
}

}  // namespace powderdem
