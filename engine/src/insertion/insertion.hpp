#pragma once
#include <algorithm>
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

// The bodies a random insertion's overlap grid may have to hold: those placed before it and at
// most as many as fit its target volume at the smallest diameter (or its attempts). The grid has
// at most a few cells per body, so its memory follows the particles, not the domain.
double random_box_capacity(const SimulationConfig& config, const RandomBoxInsertion& spec,
                           double placed_before);
constexpr int kMaxInsertionCellsPerAxis = 2048;
inline double max_insertion_grid_cells(double capacity) { return std::max(4096.0, 2.0 * capacity); }

// Runs every insertion of the scene in order. Random-box insertion also avoids the particles
// placed by the insertions before it.
std::vector<NewParticle> insert_particles(const SimulationConfig& config, InsertionReport& report);

}  // namespace powderdem
