#pragma once
// Velocity Verlet for bodies with an isotropic moment of inertia: a half kick, a drift, forces,
// a half kick. The kernels update one body; the step runs them inside its fused body loops
// (step.cpp), each body updated by one thread.

#include "core/parallel_for.hpp"
#include "powderdem/state.hpp"

namespace powderdem {

// v += (dt/2) F/m and omega += (dt/2) T/I.
POWDERDEM_LOOP_BODY inline void half_kick_body(BodyArrays& bodies, double half_dt_s,
                                               std::int64_t i) {
  bodies.velocity_m_per_s.col(i) += (half_dt_s / bodies.mass_kg[i]) * bodies.force_n.col(i);
  bodies.angular_velocity_rad_per_s.col(i) +=
      (half_dt_s / bodies.moment_of_inertia_kg_m2[i]) * bodies.torque_n_m.col(i);
}

// x += dt v.
POWDERDEM_LOOP_BODY inline void drift_body(BodyArrays& bodies, double dt_s, std::int64_t i) {
  bodies.position_m.col(i) += dt_s * bodies.velocity_m_per_s.col(i);
}

}  // namespace powderdem
