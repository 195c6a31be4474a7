#pragma once
// What a scene will cost, estimated from its configuration without inserting anything.

#include "powderdem/config.hpp"

namespace powderdem {

// Particles the insertions will place: random boxes give their target volume over the mean sphere
// volume of each population's diameter range (d uniform), lattices their sites (up to max_count),
// explicit lists their length.
double estimated_particle_count(const SimulationConfig& config);

// Bytes of engine state for that many particles in a dense bed: body and sphere arrays and about
// eight neighbour pairs per sphere (indices, periodic shift, key, history).
double estimated_memory_bytes(double particle_count);

}  // namespace powderdem
