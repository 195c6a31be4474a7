#pragma once
// The contact law composed from its slots: normal (dissipative Hertz, always), tangential
// (Mindlin or none), adhesion (JKR or none), the load of the Coulomb limit (net or adhesion-
// corrected) and rolling resistance (EPSD or none), with or without thermal softening of E*.
// Each combination is its own instantiation, so a model a scene switches off costs nothing.
//
// To add a model to a slot: write its stateless kernel in a *_kernel.hpp beside this file, add an
// enumerator to ContactModels in config.hpp, branch on it here, and extend `with_contact_law`.

#include <cmath>
#include <utility>

#include "contact/coulomb_limit_kernel.hpp"
#include "contact/hertz_normal_kernel.hpp"
#include "contact/jkr_adhesion_kernel.hpp"
#include "contact/material_pairs.hpp"
#include "contact/mindlin_tangential_kernel.hpp"
#include "contact/modulus_kernel.hpp"
#include "contact/rolling_resistance_kernel.hpp"
#include "powderdem/config.hpp"

namespace powderdem::contact {

struct ContactGeometry {
  Vector3 normal;                     // unit vector from a to b
  double overlap_m;                   // r_a + r_b - distance; negative while apart
  Vector3 relative_velocity_m_per_s;  // b minus a, at the contact point
  double effective_radius_m;          // R*
  double mean_temperature_k;          // (T_a + T_b)/2
  // Read by rolling resistance only (the pass fills them in for such laws alone).
  Vector3 relative_angular_velocity_rad_per_s = Vector3::Zero();  // omega_b - omega_a
  double rolling_inertia_kg_m2 = 0.0;  // I_r, the reduced moment of inertia about the contact
};

// Per-contact history, kept by the contact lists and re-mapped when they are rebuilt.
struct ContactHistory {
  Vector3 spring_n = Vector3::Zero();
  // Set while touching, under every law: the lists carry only such histories through a rebuild.
  // For JKR it is also the hysteresis: a contact made at touch lives on until -xi_t.
  bool in_contact = false;
  // b's key is the first of the pair's sorted key: the lists turn the rolling spring round when a
  // rebuild lists the pair the other way round. (It shares the padding after in_contact.)
  bool b_first = false;
  double contact_radius_m = 0.0;  // of the last evaluation: the JKR solver's starting guess
};

// The rolling resistance's springs, as torques on b (twisting: about the normal a -> b). Laws
// with rolling resistance keep them in an array beside the histories, which is empty (and so
// costs nothing) without it.
struct RollingHistory {
  Vector3 rolling_spring_n_m = Vector3::Zero();
  double twisting_spring_n_m = 0.0;
};

struct ContactResult {
  Vector3 force_on_b_n;
  double normal_force_n;  // signed: positive pushes the two apart
  double contact_radius_m;
  Vector3 torque_on_b_n_m = Vector3::Zero();  // a pure torque (a takes the opposite); only with
                                              // rolling resistance
};

struct ContactSettings {
  double modulus_floor_fraction = 1e-2;
  RollingResistance rolling;  // read only by laws with rolling resistance
};

template <bool kSoftening, bool kTangential, bool kAdhesion, bool kCorrectedLimit = false,
          bool kRolling = false>
struct ContactLaw {
  static constexpr bool softening = kSoftening;
  static constexpr bool tangential = kTangential;
  static constexpr bool adhesion = kAdhesion;
  static constexpr bool corrected_limit = kCorrectedLimit;  // mu (F_n + 2 F_po) for JKR contacts
  static constexpr bool rolling = kRolling;

  // False when a and b are not in contact; the history is then cleared. `dt_s` advances the
  // springs. `rolling`, the contact's rolling springs, is read only by laws with rolling
  // resistance (and must be given to them).
  [[gnu::always_inline]] static bool evaluate(const ContactGeometry& g, const PairParameters& p,
                                              const ContactSettings& s, double dt_s,
                                              ContactHistory& history, ContactResult& out,
                                              RollingHistory* rolling = nullptr) {
    TangentialTrial tangential;
    if (!evaluate_before_slip(g, p, s, dt_s, history, out, tangential, rolling)) return false;
    if (tangential.slides()) slip(history, tangential);
    finish(out, tangential);
    return true;
  }

  // evaluate() in parts. This one leaves out the tangential force (laws with friction), giving it
  // in `tangential` before the Coulomb limit; slip() (where it slides) and finish() complete
  // `out`. The contact pass runs this part for a block of contacts and then slip() for those it
  // listed as sliding: as a branch per contact the choice cost the settled 20k bed a fifth of its
  // pass (docs/benchmarks.md, "Ninth pass").
  [[gnu::always_inline]] static bool evaluate_before_slip(
      const ContactGeometry& g, const PairParameters& p, const ContactSettings& s, double dt_s,
      ContactHistory& history, ContactResult& out, TangentialTrial& tangential,
      RollingHistory* rolling = nullptr) {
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
        forget(history, rolling);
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
        forget(history, rolling);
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
    double load = net_load(normal_force);
    if constexpr (kCorrectedLimit) {
      if (adhesive) {
        load =
            adhesion_corrected_load(normal_force, jkr_pull_off_force(r, p.surface_energy_j_per_m2));
      }
    }
    if constexpr (kTangential) {
      const Vector3 tangential_velocity =
          g.relative_velocity_m_per_s - (g.relative_velocity_m_per_s.dot(g.normal)) * g.normal;
      const double shear_modulus = p.shear_to_youngs_ratio * modulus;
      tangential = mindlin_trial_force(history.spring_n, g.normal, tangential_velocity,
                                       mindlin_stiffness(shear_modulus, contact_radius),
                                       2.0 * p.dissipation_s * modulus * contact_radius,
                                       p.friction_coefficient * load, dt_s);
    }
    if constexpr (kRolling) {
      out.torque_on_b_n_m =
          rolling_torque(g, s.rolling, 2.0 * modulus * contact_radius, load, dt_s, *rolling);
    }
    return true;
  }

  [[gnu::always_inline]] static void slip(ContactHistory& history, TangentialTrial& tangential) {
    if constexpr (kTangential) coulomb_slip(history.spring_n, tangential);
  }
  [[gnu::always_inline]] static void finish(ContactResult& out, const TangentialTrial& tangential) {
    if constexpr (kTangential) out.force_on_b_n += tangential.force_n;
  }

  // A contact that ended starts afresh.
  [[gnu::always_inline]] static void forget(ContactHistory& history, RollingHistory* rolling) {
    const bool b_first = history.b_first;  // the pair's listing, not the contact's
    history = ContactHistory{};
    history.b_first = b_first;
    if constexpr (kRolling) *rolling = RollingHistory{};
  }

  // The EPSD rolling torque on b, plus the twisting one when its coefficient is positive. The
  // normal stiffness is the contact's 2 E*_T a (Hertz and JKR alike).
  [[gnu::always_inline]] static Vector3 rolling_torque(const ContactGeometry& g,
                                                       const RollingResistance& rolling,
                                                       double normal_stiffness, double load,
                                                       double dt_s, RollingHistory& history) {
    const double r = g.effective_radius_m;
    const Vector3& spin = g.relative_angular_velocity_rad_per_s;
    const double twist_rate = spin.dot(g.normal);
    rotate_into_tangent_plane(history.rolling_spring_n_m, g.normal);
    const double mu_r = rolling.friction_coefficient;
    const double k_r = epsd_stiffness(normal_stiffness, mu_r, r);
    Vector3 torque = epsd_torque(
        history.rolling_spring_n_m, Vector3(spin - twist_rate * g.normal), k_r,
        epsd_damping(rolling.damping_ratio, g.rolling_inertia_kg_m2, k_r), mu_r * r * load, dt_s);
    const double mu_tw = rolling.twisting_friction_coefficient;
    if (mu_tw > 0.0) {
      // About the normal a sphere's inertia is (2/5) m r^2, 2/7 of that about its contact point.
      const double k_tw = epsd_stiffness(normal_stiffness, mu_tw, r);
      torque += epsd_torque(history.twisting_spring_n_m, twist_rate, k_tw,
                            epsd_damping(rolling.damping_ratio,
                                         (2.0 / 7.0) * g.rolling_inertia_kg_m2, k_tw),
                            mu_tw * r * load, dt_s) *
                g.normal;
    }
    return torque;
  }
};

// Rolling resistance is on when the scene names it with a positive coefficient: with both
// coefficients 0 it would apply no torque, and the law without it is the same, for free.
inline bool rolling_resistance_on(const ContactModels& models) {
  const auto& rolling = models.rolling_resistance;
  return rolling &&
         (rolling->friction_coefficient > 0.0 || rolling->twisting_friction_coefficient > 0.0);
}

// Calls `body.template operator()<Law>()` with the law the scene's models select. The corrected
// limit differs from the net load only for JKR contacts with a limit to apply (friction or
// rolling), so elsewhere it folds into the net-load instantiation.
template <class Body>
decltype(auto) with_contact_law(const ContactModels& models, Body&& body) {
  const bool softening = models.thermal_softening;
  const bool tangential = models.tangential == TangentialModel::kMindlin;
  const bool adhesion = models.adhesion == AdhesionModel::kJkr;
  const bool corrected = adhesion && models.friction_limit == FrictionLimit::kAdhesionCorrected;
  const bool rolling = rolling_resistance_on(models);
  auto law = [&]<bool S, bool T, bool A, bool C>() -> decltype(auto) {
    return rolling ? body.template operator()<ContactLaw<S, T, A, C, true>>()
                   : body.template operator()<ContactLaw<S, T, A, C && T, false>>();
  };
  auto pick = [&]<bool S>() -> decltype(auto) {
    if (tangential) {
      if (!adhesion) return law.template operator()<S, true, false, false>();
      return corrected ? law.template operator()<S, true, true, true>()
                       : law.template operator()<S, true, true, false>();
    }
    if (!adhesion) return law.template operator()<S, false, false, false>();
    return corrected ? law.template operator()<S, false, true, true>()
                     : law.template operator()<S, false, true, false>();
  };
  return softening ? pick.template operator()<true>() : pick.template operator()<false>();
}

}  // namespace powderdem::contact
