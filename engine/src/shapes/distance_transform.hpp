#pragma once
// The exact Euclidean distance transform of a voxel grid (internal to the shape generator; the
// unit tests check it against brute force).

#include <array>
#include <cstdint>
#include <vector>

namespace powderdem {

// For every voxel (x running fastest), the squared distance in voxel units from its centre to the
// nearest voxel centre where `inside` is 0: 0 there, +infinity everywhere when there is none.
// Felzenszwalb and Huttenlocher (2012): the lower envelope of parabolas, one 1-D pass per axis.
// The squared distances are integers, exact in a float below 2^24 (grids under ~2800 voxels on a
// side).
std::vector<float> squared_distance_to_outside(const std::vector<std::uint8_t>& inside,
                                               const std::array<int, 3>& count);

}  // namespace powderdem
