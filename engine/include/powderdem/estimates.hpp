#pragma once
// What a scene will cost, estimated from its configuration without inserting anything.

#include "powderdem/config.hpp"

namespace powderdem {

struct SceneSize {
  double bodies = 0.0;
  double spheres = 0.0;  // a clump counts its spheres
  bool heat = false;     // the scene has heat transfer
  // What does not grow with the bodies alone: the pair tables (materials^2), the largest random
  // insertion's overlap grid, the pair search's cell grid (and, with heat, the radiation list's),
  // and the listed pairs per sphere, which grow with the skin.
  double material_pairs = 0.0;
  double insertion_grid_cells = 0.0;
  double neighbour_grid_cells = 0.0;
  double pairs_per_sphere = 0.0;
};

// Bodies the insertions will place, and their spheres: random boxes give their target volume
// over the mean body volume of each population's diameter range (d uniform), lattices their
// sites (up to max_count), explicit lists their length; clumps the mean sphere count of their
// population's shapes. The grids are sized as the insertion and the pair search size them.
SceneSize estimated_size(const SimulationConfig& config);
double estimated_particle_count(const SimulationConfig& config);  // estimated_size().bodies

// Bytes of engine state for a scene of that size in a dense bed: body and sphere arrays, the
// listed pairs (indices, periodic shift, key, history, contact results), the material pair
// tables, the insertion grid and the cell grids (with per-thread counts for up to 16 threads);
// with heat, the radiation list (about 16 pairs per sphere within 1.625 D50 at a packing of 0.6)
// and the heat flows per contact slot and per body.
double estimated_memory_bytes(const SceneSize& size);

}  // namespace powderdem
