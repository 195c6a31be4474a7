#pragma once
// Velocity Verlet for bodies with an isotropic moment of inertia: a half kick, a drift, forces,
// a half kick. Each body is updated by one thread.

#include "core/parallel_for.hpp"
#include "powderdem/state.hpp"

namespace powderdem {

// v += (dt/2) F/m and omega += (dt/2) T/I.
inline void half_kick(BodyArrays& bodies, double dt_s, int threads) {
  const double half = 0.5 * dt_s;
  parallel_for(threads, bodies.size(), [&](std::int64_t i) {
    bodies.velocity_m_per_s.col(i) += (half / bodies.mass_kg[i]) * bodies.force_n.col(i);
    bodies.angular_velocity_rad_per_s.col(i) +=
        (half / bodies.moment_of_inertia_kg_m2[i]) * bodies.torque_n_m.col(i);
  });
}

// x += dt v.
inline void drift(BodyArrays& bodies, double dt_s, int threads) {
  parallel_for(threads, bodies.size(), [&](std::int64_t i) {
    bodies.position_m.col(i) += dt_s * bodies.velocity_m_per_s.col(i);
  });
}

}  // namespace powderdem
