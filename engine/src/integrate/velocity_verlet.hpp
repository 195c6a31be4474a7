#pragma once
// Velocity Verlet for bodies with an isotropic moment of inertia: a half kick, a drift, forces,
// a half kick. Each body is updated by one thread.

#include "core/parallel_for.hpp"
#include "powderdem/state.hpp"

namespace powderdem {

// v += (dt/2) F/m and omega += (dt/2) T/I.
POWDERDEM_LOOP_BODY inline void half_kick_body(BodyArrays& bodies, double half_dt_s, std::int64_t i) {
  bodies.velocity_m_per_s.col(i) += (half_dt_s / bodies.mass_kg[i]) * bodies.force_n.col(i);
  bodies.angular_velocity_rad_per_s.col(i) +=
      (half_dt_s / bodies.moment_of_inertia_kg_m2[i]) * bodies.torque_n_m.col(i);
}

inline void half_kick(BodyArrays& bodies, double dt_s, int threads) {
  parallel_for(threads, bodies.size(),
               [&](std::int64_t i) POWDERDEM_LOOP_BODY { half_kick_body(bodies, 0.5 * dt_s, i); });
}

// The half kick, then x += dt v, body by body.
inline void half_kick_and_drift(BodyArrays& bodies, double dt_s, int threads) {
  parallel_for(threads, bodies.size(), [&](std::int64_t i) POWDERDEM_LOOP_BODY {
    half_kick_body(bodies, 0.5 * dt_s, i);
    bodies.position_m.col(i) += dt_s * bodies.velocity_m_per_s.col(i);
  });
}

}  // namespace powderdem
