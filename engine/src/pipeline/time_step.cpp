#include "powderdem/time_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "contact/modulus_kernel.hpp"
#include "powderdem/collision.hpp"

namespace powderdem {

TimeStepEstimate estimate_time_step(const SimulationConfig& config) {
  TimeStepEstimate estimate;
  estimate.rayleigh_time_s = std::numeric_limits<double>::infinity();
  estimate.hertz_contact_time_s = std::numeric_limits<double>::infinity();
  const double speed = config.time_step.max_expected_speed_m_per_s;
  auto consider_contact = [&](const CollisionPartners& partners, const std::string& label) {
    const double t = hertz_contact_time_s(partners, speed);
    if (t < estimate.hertz_contact_time_s) {
      estimate.hertz_contact_time_s = t;
      estimate.limiting_contact = label;
    }
  };
  // The smallest sphere that can touch, paired with its own mass as a solid sphere. For a clump
  // that is lighter than the clump itself, so the estimate errs short: an off-centre contact on a
  // clump sees an effective mass below the clump's.
  auto contact_radius_of = [](const Population& p) {
    double r = 0.5 * p.diameter_min_m;
    for (const ClumpShape& shape : p.shapes) {
      for (const double u : shape.sphere_radius) r = std::min(r, p.diameter_min_m * u);
    }
    return r;
  };
  auto mass_of = [&](const Population& p) {
    const double r = contact_radius_of(p);
    return config.materials[p.material].density_kg_per_m3 * 4.0 / 3.0 * units::pi * r * r * r;
  };

  for (const Population& p : config.populations) {
    const Material& m = config.materials[p.material];
    const double r = contact_radius_of(p);
    const double shear = m.youngs_modulus_pa / (2.0 * (1.0 + m.poisson_ratio));
    estimate.rayleigh_time_s =
        std::min(estimate.rayleigh_time_s, units::pi * r * std::sqrt(m.density_kg_per_m3 / shear) /
                                               (0.1631 * m.poisson_ratio + 0.8766));
    for (const Population& q : config.populations) {
      const Material& n = config.materials[q.material];
      const double mp = mass_of(p);
      const double mq = mass_of(q);
      consider_contact({mp * mq / (mp + mq), contact::effective_radius(r, contact_radius_of(q)),
                        contact::effective_youngs_modulus(m.youngs_modulus_pa, m.poisson_ratio,
                                                          n.youngs_modulus_pa, n.poisson_ratio)},
                       p.name + " - " + q.name);
    }
    auto consider_wall = [&](int material, const std::string& wall) {
      const Material& w = config.materials[material];
      consider_contact({mass_of(p), r,
                        contact::effective_youngs_modulus(m.youngs_modulus_pa, m.poisson_ratio,
                                                          w.youngs_modulus_pa, w.poisson_ratio)},
                       p.name + " - " + wall);
    };
    for (const PlaneWall& wall : config.planes) consider_wall(wall.material, wall.name);
    if (config.blade) consider_wall(config.blade->material, "blade");
  }
  estimate.dt_s = config.time_step.fixed_dt_s > 0.0
                      ? config.time_step.fixed_dt_s
                      : config.time_step.fraction *
                            std::min(estimate.rayleigh_time_s, estimate.hertz_contact_time_s);
  return estimate;
}

}  // namespace powderdem
