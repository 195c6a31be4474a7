#pragma once
#include <string>

#include "powderdem/config.hpp"

namespace powderdem {

struct TimeStepEstimate {
  double rayleigh_time_s = 0.0;       // pi R sqrt(rho/G) / (0.1631 nu + 0.8766), smallest sphere
  double hertz_contact_time_s = 0.0;  // stiffest, smallest contact at the largest expected speed
  double dt_s = 0.0;                  // fixed_dt_s, or fraction x min of the two
  std::string limiting_contact;       // which pair set the contact time, for reports
};

TimeStepEstimate estimate_time_step(const SimulationConfig& config);

// The integrator's stable limit: a time step must resolve the Hertz contact time in at least this
// many steps. Below it head-on collisions gain energy (bench/bench_stable_step, docs/physics.md).
constexpr double kMinStepsPerContact = 5.0;

}  // namespace powderdem
