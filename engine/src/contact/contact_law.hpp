#pragma once
// The contact law composed from its slots: normal (dissipative Hertz, always), tangential
// (Mindlin or none) and adhesion (JKR or none), with or without thermal softening of E*.
// Each combination is its own instantiation, so a model a scene switches off costs nothing.
//
// To add a model to a slot: write its stateless kernel in a *_kernel.hpp beside this file, add an
// enumerator to ContactModels in config.hpp, branch on it here, and extend `with_contact_law`.

#include <cmath>
#include <utility>

#include "contact/hertz_normal_kernel.hpp"
#include "contact/jkr_adhesion_kernel.hpp"
#include "contact/material_pairs.hpp"
#include "contact/mindlin_tangential_kernel.hpp"
#include "contact/modulus_kernel.hpp"
#include "powderdem/config.hpp"

namespace powderdem::contact {

struct ContactGeometry {
  Vector3 normal;                     // unit vector from a to b
  double overlap_m;                   // r_a + r_b - distance; negative while apart
  Vector3 relative_velocity_m_per_s;  // b minus a, at the contact point
  double effective_radius_m;          // R*
  double mean_temperature_k;          // (T_a + T_b)/2
};

// Per-contact history, kept by the contact lists and re-mapped when they are rebuilt.
struct ContactHistory {
  Vector3 spring_n = Vector3::Zero();
  // Set while touching, under every law: the lists carry only such histories through a rebuild.
  // For JKR it is also the hysteresis: a contact made at touch lives on until -xi_t.
  bool in_contact = false;
  double contact_radius_m = 0.0;  // of the last evaluation: the JKR solver's starting guess
};

struct ContactResult {
  Vector3 force_on_b_n;
  double normal_force_n;  // signed: positive pushes the two apart
  double contact_radius_m;
};

struct ContactSettings {
  double modulus_floor_fraction = 1e-2;
};

template <bool kSoftening, bool kTangential, bool kAdhesion>
struct ContactLaw {
  static constexpr bool softening = kSoftening;
  static constexpr bool tangential = kTangential;
  static constexpr bool adhesion = kAdhesion;

  // False when a and b are not in contact; the history is then cleared. `dt_s` advances the
  // tangential spring.
  [[gnu::always_inline]] static bool evaluate(const ContactGeometry& g, const PairParameters& p,
                                              const ContactSettings& s, double dt_s,
                                              ContactHistory& history, ContactResult& out) {
    double modulus = p.youngs_modulus_pa;
    if constexpr (kSoftening) {
      modulus *= softening_factor(g.mean_temperature_k, p.melting_temperature_k,
                                  p.transition_width_k, s.modulus_floor_fraction);
    }
    const double r = g.effective_radius_m;
    const double overlap_rate = -g.relative_velocity_m_per_s.dot(g.normal);
    double contact_radius = 0.0;
    double normal_force = 0.0;
    bool adhesive = false;
    if constexpr (kAdhesion) adhesive = p.surface_energy_j_per_m2 > 0.0;

    if (adhesive) {
      const double gamma = p.surface_energy_j_per_m2;
      // Under tension only: the break separation costs a cube root.
      if (g.overlap_m < 0.0 &&
          (!history.in_contact || g.overlap_m < -jkr_break_separation(r, gamma, modulus))) {
        history = ContactHistory{};
        return false;
      }
      history.in_contact = true;
      contact_radius = jkr_contact_radius(g.overlap_m, r, jkr_adhesion_scale(gamma, modulus),
                                          history.contact_radius_m);
      history.contact_radius_m = contact_radius;
      // Viscous term A_n dF_el/dxi dxi/dt, with the JKR contact stiffness 2 E* a.
      const double repulsive = jkr_elastic_force(contact_radius, r, modulus) +
                               2.0 * p.dissipation_s * modulus * contact_radius * overlap_rate;
      normal_force = std::max(0.0, repulsive) - jkr_adhesive_force(contact_radius, gamma, modulus);
    } else {
      if (g.overlap_m <= 0.0) {
        history = ContactHistory{};
        return false;
      }
      history.in_contact = true;
      contact_radius = std::sqrt(r * g.overlap_m);
      normal_force = dissipative_hertz_force(hertz_elastic_constant(modulus, r), g.overlap_m,
                                             overlap_rate, p.dissipation_s);
    }

    out.force_on_b_n = normal_force * g.normal;
    out.normal_force_n = normal_force;
    out.contact_radius_m = contact_radius;
    if constexpr (kTangential) {
      const Vector3 tangential_velocity =
          g.relative_velocity_m_per_s - (g.relative_velocity_m_per_s.dot(g.normal)) * g.normal;
      const double shear_modulus = p.shear_to_youngs_ratio * modulus;
      out.force_on_b_n +=
          mindlin_tangential_force(history.spring_n, g.normal, tangential_velocity,
                                   mindlin_stiffness(shear_modulus, contact_radius),
                                   2.0 * p.dissipation_s * modulus * contact_radius,
                                   p.friction_coefficient * std::abs(normal_force), dt_s);
    }
    return true;
  }
};

// Calls `body.template operator()<Law>()` with the law the scene's models select.
template <class Body>
decltype(auto) with_contact_law(const ContactModels& models, Body&& body) {
  const bool softening = models.thermal_softening;
  const bool tangential = models.tangential == TangentialModel::kMindlin;
  const bool adhesion = models.adhesion == AdhesionModel::kJkr;
  auto pick = [&]<bool S>() -> decltype(auto) {
    if (tangential) {
      return adhesion ? body.template operator()<ContactLaw<S, true, true>>()
                      : body.template operator()<ContactLaw<S, true, false>>();
    }
    return adhesion ? body.template operator()<ContactLaw<S, false, true>>()
                    : body.template operator()<ContactLaw<S, false, false>>();
  };
  return softening ? pick.template operator()<true>() : pick.template operator()<false>();
}

}  // namespace powderdem::contact
