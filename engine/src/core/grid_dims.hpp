#pragma once
// The cell counts of a uniform grid over a box: cells at least `cell_m` wide, at most
// `max_per_axis` per axis and `max_cells` in all. A grid sized by the box alone would ask for
// memory in proportion to the box's volume whatever it holds; the total cap, which callers set
// from the number of things the grid holds, widens the cells of a sparse box instead.

#include <algorithm>
#include <array>
#include <cmath>

#include "powderdem/units.hpp"

namespace powderdem {

inline std::array<int, 3> grid_dims(const Vector3& length_m, double cell_m, int max_per_axis,
                                    double max_cells) {
  std::array<int, 3> dims{};
  for (int axis = 0; axis < 3; ++axis) {
    dims[axis] = static_cast<int>(
        std::clamp(std::floor(length_m[axis] / cell_m), 1.0, static_cast<double>(max_per_axis)));
  }
  auto cells = [&dims] { return static_cast<double>(dims[0]) * dims[1] * dims[2]; };
  while (cells() > std::max(1.0, max_cells)) {
    int& widest = *std::max_element(dims.begin(), dims.end());
    widest = std::max(1, widest / 2);
  }
  return dims;
}

}  // namespace powderdem
