#pragma once
#include <string>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/insertion_report.hpp"

namespace powderdem {

struct NewParticle {
  int population = 0;
  Vector3 position_m = Vector3::Zero();
  Vector3 velocity_m_per_s = Vector3::Zero();
  Vector3 angular_velocity_rad_per_s = Vector3::Zero();
  double radius_m = 0.0;  // half the equivalent diameter for clumps
  double temperature_k = 0.0;
  int shape = -1;                // a sphere; else the index into the population's shapes
  double bounding_radius_m = 0;  // the clump's farthest surface point from its centre
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

// Runs every insertion of the scene in order. Random-box insertion also avoids the particles
// placed by the insertions before it.
std::vector<NewParticle> insert_particles(const SimulationConfig& config, InsertionReport& report);

}  // namespace powderdem
