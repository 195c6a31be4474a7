#pragma once
// What a scene will cost, estimated from its configuration without inserting anything.

#include "powderdem/config.hpp"

namespace powderdem {

struct SceneSize {
  double bodies = 0.0;
  double spheres = 0.0;  // a clump counts its spheres
  bool heat = false;     // the scene has heat transfer
};

// Bodies the insertions will place, and their spheres: random boxes give their target volume
// over the mean body volume of each population's diameter range (d uniform), lattices their
// sites (up to max_count), explicit lists their length; clumps the mean sphere count of their
// population's shapes.
SceneSize estimated_size(const SimulationConfig& config);
double estimated_particle_count(const SimulationConfig& config);  // estimated_size().bodies

// Bytes of engine state for a scene of that size in a dense bed: body and sphere arrays and about
// eight neighbour pairs per sphere (indices, periodic shift, key, history, contact results); with
// heat, the radiation list (about 16 pairs per sphere within 1.625 D50 at a packing of 0.6) and
// the heat flows per contact slot and per body.
double estimated_memory_bytes(const SceneSize& size);

}  // namespace powderdem
