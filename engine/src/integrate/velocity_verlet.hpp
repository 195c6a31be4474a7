#pragma once
// Velocity Verlet for rigid bodies: a half kick, a drift, forces, a half kick. Spheres (shape -1)
// take the isotropic fast path: omega += (dt/2) T / I, no orientation. Clumps keep their
// orientation q and integrate rotation by the symplectic splitting of the free rigid body into
// rotations about the principal axes (Dullweber, Leimkuhler and McLachlan 1997, J. Chem. Phys.
// 107, 5840; the "NO_SQUISH" family of Miller et al. 2002): each sub-rotation is exact, so the
// angular momentum's magnitude is kept to round-off and the energy error stays bounded. The
// kernels update one body; the step runs them inside its fused body loops (step.cpp).

#include <cmath>

#include <Eigen/Geometry>

#include "core/parallel_for.hpp"
#include "powderdem/state.hpp"
#include "powderdem/units.hpp"

namespace powderdem {

inline Eigen::Quaterniond orientation_of(const BodyArrays& bodies, std::int64_t i) {
  const auto q = bodies.orientation.col(i);
  return {q[0], q[1], q[2], q[3]};
}

inline void set_orientation(BodyArrays& bodies, std::int64_t i, const Eigen::Quaterniond& q) {
  bodies.orientation.col(i) << q.w(), q.x(), q.y(), q.z();
}

// L_body = I omega_body, from the world-frame angular velocity.
inline Vector3 body_angular_momentum(const BodyArrays& bodies, const Eigen::Matrix3d& rotation,
                                     std::int64_t i) {
  return bodies.principal_inertia_kg_m2.col(i).cwiseProduct(
      rotation.transpose() * bodies.angular_velocity_rad_per_s.col(i));
}

// v += (dt/2) F/m and omega += (dt/2) T/I of body i, a sphere.
POWDERDEM_LOOP_BODY inline void half_kick_sphere(BodyArrays& bodies, double half_dt_s,
                                                 std::int64_t i) {
  bodies.velocity_m_per_s.col(i) += (half_dt_s / bodies.mass_kg[i]) * bodies.force_n.col(i);
  bodies.angular_velocity_rad_per_s.col(i) +=
      (half_dt_s / bodies.principal_inertia_kg_m2(0, i)) * bodies.torque_n_m.col(i);
}

// v += (dt/2) F/m and L += (dt/2) T (omega += (dt/2) T/I for spheres).
POWDERDEM_LOOP_BODY inline void half_kick_body(BodyArrays& bodies, double half_dt_s,
                                               std::int64_t i) {
  if (bodies.shape[i] < 0) {
    half_kick_sphere(bodies, half_dt_s, i);
    return;
  }
  bodies.velocity_m_per_s.col(i) += (half_dt_s / bodies.mass_kg[i]) * bodies.force_n.col(i);
  const Eigen::Matrix3d rotation = orientation_of(bodies, i).toRotationMatrix();
  const Vector3 momentum = body_angular_momentum(bodies, rotation, i) +
                           half_dt_s * (rotation.transpose() * bodies.torque_n_m.col(i));
  bodies.angular_velocity_rad_per_s.col(i) =
      rotation * momentum.cwiseQuotient(bodies.principal_inertia_kg_m2.col(i));
}

// The free rotation of a clump over dt: about body axes x, y for dt/2, z for dt, y, x for dt/2.
// About axis k the body-frame momentum turns by -theta and the body by +theta, with
// theta = tau L_k / I_k exact because L_k stays fixed in that sub-flow.
inline void rotate_free(BodyArrays& bodies, double dt_s, std::int64_t i) {
  Eigen::Quaterniond q = orientation_of(bodies, i);
  const Vector3 inertia = bodies.principal_inertia_kg_m2.col(i);
  Vector3 momentum = body_angular_momentum(bodies, q.toRotationMatrix(), i);
  // One sine and one cosine per sub-rotation: of the half angle, which the quaternion needs;
  // the momentum's rotation by -theta takes cos theta = c^2 - s^2 and sin theta = 2 s c.
  auto turn = [&](int axis, double tau) {
    const double half = 0.5 * tau * momentum[axis] / inertia[axis];
    const double s = std::sin(half);
    const double c = std::cos(half);
    const int u = (axis + 1) % 3;
    const int v = (axis + 2) % 3;
    const double cos_theta = c * c - s * s;
    const double sin_theta = 2.0 * s * c;
    const double lu = momentum[u];
    const double lv = momentum[v];
    momentum[u] = cos_theta * lu + sin_theta * lv;
    momentum[v] = cos_theta * lv - sin_theta * lu;
    Eigen::Quaterniond step(c, 0.0, 0.0, 0.0);
    step.vec()[axis] = s;
    q = q * step;
  };
  turn(0, 0.5 * dt_s);
  turn(1, 0.5 * dt_s);
  turn(2, dt_s);
  turn(1, 0.5 * dt_s);
  turn(0, 0.5 * dt_s);
  q.normalize();
  set_orientation(bodies, i, q);
  bodies.angular_velocity_rad_per_s.col(i) = q.toRotationMatrix() * momentum.cwiseQuotient(inertia);
}

// x += dt v, and a clump's rotation.
POWDERDEM_LOOP_BODY inline void drift_body(BodyArrays& bodies, double dt_s, std::int64_t i) {
  bodies.position_m.col(i) += dt_s * bodies.velocity_m_per_s.col(i);
  if (bodies.shape[i] >= 0) rotate_free(bodies, dt_s, i);
}

// Translational plus rotational kinetic energy, J.
inline double kinetic_energy_j(const BodyArrays& bodies, std::int64_t i) {
  const double translation = 0.5 * bodies.mass_kg[i] * bodies.velocity_m_per_s.col(i).squaredNorm();
  if (bodies.shape[i] < 0) {
    return translation + 0.5 * bodies.principal_inertia_kg_m2(0, i) *
                             bodies.angular_velocity_rad_per_s.col(i).squaredNorm();
  }
  const Vector3 omega_body = orientation_of(bodies, i).toRotationMatrix().transpose() *
                             bodies.angular_velocity_rad_per_s.col(i);
  return translation +
         0.5 * bodies.principal_inertia_kg_m2.col(i).dot(omega_body.cwiseProduct(omega_body));
}

}  // namespace powderdem
