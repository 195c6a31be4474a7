#pragma once
#include <cmath>

#include "powderdem/units.hpp"

namespace powderdem::contact {

// k_t = 8 G*_T sqrt(R* xi); with JKR the square root is the contact radius a.   (paper, Eq. Ft)
inline double mindlin_stiffness(double effective_shear_modulus_pa, double contact_radius_m) {
  return 8.0 * effective_shear_modulus_pa * contact_radius_m;
}

// Turns a stored spring (a force or a torque in the old tangent plane) into the plane normal to
// `normal`, keeping its magnitude, so that it turns with the contact instead of shrinking.
[[gnu::always_inline]] inline void rotate_into_tangent_plane(Vector3& spring,
                                                             const Vector3& normal) {
  const double before = spring.norm();
  spring -= spring.dot(normal) * normal;
  const double after = spring.norm();
  if (after > 0.0) spring *= before / after;
}

// F_t = -min[mu |F_n|, |int k_t ds + A_t sqrt(R* xi) v_t|] e_t, A_t = 2 A_n E*_T   (paper, Eq. Ft)
//
// In two parts: the force before the limit (mindlin_trial_force) and, where it slides, the cut
// to the limit (coulomb_slip). The contact law runs them apart, so that the contact pass can take
// a block of contacts to the limit together (contact_pass::PairBlock).

// The tangential force before the Coulomb limit, and the limit mu L.
struct TangentialTrial {
  Vector3 force_n = Vector3::Zero();
  double magnitude_n = 0.0;  // |force_n|
  double limit_n = 0.0;
  bool slides() const { return magnitude_n > limit_n; }
};

// The force on b before the limit, with the minus sign of F_t. `spring_n` is the contact's
// history: the elastic part, integrated incrementally and kept in the current tangent plane. v_t
// is b's velocity relative to a.
[[gnu::always_inline]] inline TangentialTrial mindlin_trial_force(
    Vector3& spring_n, const Vector3& normal, const Vector3& tangential_velocity_m_per_s,
    double stiffness_n_per_m, double damping_n_s_per_m, double coulomb_limit_n, double dt_s) {
  rotate_into_tangent_plane(spring_n, normal);
  spring_n -= stiffness_n_per_m * dt_s * tangential_velocity_m_per_s;
  TangentialTrial trial;
  trial.force_n = spring_n - damping_n_s_per_m * tangential_velocity_m_per_s;
  trial.magnitude_n = trial.force_n.norm();
  trial.limit_n = coulomb_limit_n;
  return trial;
}

// A sliding contact's force cut to mu L, and its spring too where it holds more, so that it
// cannot store more than mu L.
[[gnu::always_inline]] inline void coulomb_slip(Vector3& spring_n, TangentialTrial& trial) {
  trial.force_n *= trial.limit_n / trial.magnitude_n;
  const double spring_magnitude = spring_n.norm();
  if (spring_magnitude > trial.limit_n) spring_n *= trial.limit_n / spring_magnitude;
}

}  // namespace powderdem::contact
