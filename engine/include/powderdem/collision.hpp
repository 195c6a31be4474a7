#pragma once
// Binary-collision theory of the dissipative Hertz law: the coefficient of restitution from an
// accurate solution of the collision ODE, its inverse (A_n for a target restitution), and the
// analytic Hertz contact time. Used to set up scenes and, independently, to validate the engine.

namespace powderdem {

struct CollisionPartners {
  double effective_mass_kg;     // m_a m_b / (m_a + m_b); the body mass against a wall
  double effective_radius_m;    // R*
  double effective_modulus_pa;  // E* (at the collision temperature)
};

// Restitution of a head-on collision: m xi'' = -max(0, rho (xi^{3/2} + 3/2 A_n sqrt(xi) xi')),
// xi(0) = 0, xi'(0) = impact speed, integrated with fourth-order Runge-Kutta in scaled variables.
// std::invalid_argument when the scaled dissipation exceeds kMaxScaledDissipation.
double restitution_coefficient(double dissipation_s, const CollisionPartners& partners,
                               double impact_speed_m_per_s);

// The largest scaled dissipation beta (below) the collision ODE is solved for. Its step resolves
// e to 3e-6 relative there (against a step ten times finer); beyond it the error grows as beta
// and, past beta ~ 1e6, the explicit step turns unstable and the collision need never end.
constexpr double kMaxScaledDissipation = 100.0;

// The restitution at kMaxScaledDissipation, 3.08e-4: the smallest target that can be solved for
// (any smaller e is a perfectly plastic contact for every purpose).
double minimum_restitution();

// The A_n [s] whose collision at `impact_speed_m_per_s` has restitution `restitution`, in
// [minimum_restitution(), 1); std::invalid_argument outside. Bisection on beta in [0, 100]: at most
// about 50 solutions of the ODE of at most 33,000 steps each (tens of milliseconds).
double dissipation_for_restitution(double restitution, const CollisionPartners& partners,
                                   double impact_speed_m_per_s);

// Duration of an elastic Hertz collision: 2.868 (m*^2 / (R* E*^2 v))^{1/5}  [s]
double hertz_contact_time_s(const CollisionPartners& partners, double impact_speed_m_per_s);

// The restitution-vs-dissipation relation depends on A_n only through this dimensionless group:
// beta = A_n (rho / m*)^{2/5} v^{1/5}, rho = (4/3) E* sqrt(R*).
double scaled_dissipation(double dissipation_s, const CollisionPartners& partners,
                          double impact_speed_m_per_s);

}  // namespace powderdem
