#include "neighbor/cell_list.hpp"

#include <algorithm>
#include <cmath>

namespace powderdem::neighbor {

std::array<int, 3> CellList::cell_of(const Vector3& position) const {
  std::array<int, 3> cell{};
  for (int axis = 0; axis < 3; ++axis) {
    const int index = static_cast<int>(std::floor((position[axis] - lower_[axis]) / width_[axis]));
    cell[axis] = std::clamp(index, 0, dims_[axis] - 1);
  }
  return cell;
}

void CellList::find_pairs(const PairQuery& q, SpherePairs& out) {
  out.clear();
  const int n = static_cast<int>(q.radius_m.size());
  if (n == 0) return;
  const double reach = 2.0 * q.radius_m.maxCoeff() + q.margin_m;
  lower_ = q.box.lower();
  for (int axis = 0; axis < 3; ++axis) {
    const double length = q.box.length()[axis];
    dims_[axis] = std::clamp(static_cast<int>(std::floor(length / reach)), 1, 1 << 10);
    width_[axis] = length / dims_[axis];
  }
  const int cells = dims_[0] * dims_[1] * dims_[2];

  // Counting sort of the spheres by cell.
  sphere_cell_.resize(n);
  cell_start_.assign(cells + 1, 0);
  for (int i = 0; i < n; ++i) {
    sphere_cell_[i] = flat(cell_of(q.position_m.col(i)));
    ++cell_start_[sphere_cell_[i] + 1];
  }
  for (int c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(n);
  std::vector<std::int32_t> next(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < n; ++i) sorted_[next[sphere_cell_[i]]++] = i;

  std::array<int, 27> neighbours{};
  for (int cz = 0; cz < dims_[2]; ++cz) {
    for (int cy = 0; cy < dims_[1]; ++cy) {
      for (int cx = 0; cx < dims_[0]; ++cx) {
        const int here = flat({cx, cy, cz});
        if (cell_start_[here] == cell_start_[here + 1]) continue;  // most of a spreading box is air
        // The distinct cells around this one: on a periodic axis of fewer than three cells,
        // several offsets land on the same cell.
        int count = 0;
        for (int dz = -1; dz <= 1; ++dz) {
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              std::array<int, 3> other{cx + dx, cy + dy, cz + dz};
              bool inside = true;
              for (int axis = 0; axis < 3; ++axis) {
                if (other[axis] >= 0 && other[axis] < dims_[axis]) continue;
                if (q.box.periodic(axis)) {
                  other[axis] = (other[axis] + dims_[axis]) % dims_[axis];
                } else {
                  inside = false;
                }
              }
              if (inside) neighbours[count++] = flat(other);
            }
          }
        }
        std::sort(neighbours.begin(), neighbours.begin() + count);
        count = static_cast<int>(std::unique(neighbours.begin(), neighbours.begin() + count) -
                                 neighbours.begin());

        for (int s = cell_start_[here]; s < cell_start_[here + 1]; ++s) {
          const int i = sorted_[s];
          const Vector3 xi = q.position_m.col(i);
          const double ri = q.radius_m[i];
          for (int k = 0; k < count; ++k) {
            for (int t = cell_start_[neighbours[k]]; t < cell_start_[neighbours[k] + 1]; ++t) {
              const int j = sorted_[t];
              if (j <= i || q.owner[j] == q.owner[i]) continue;
              const Vector3 separation = q.position_m.col(j) - xi;
              const Vector3 shift = q.box.image_shift(separation);
              const double limit = ri + q.radius_m[j] + q.margin_m;
              if ((separation + shift).squaredNorm() < limit * limit) out.add(i, j, shift);
            }
          }
        }
      }
    }
  }
}

}  // namespace powderdem::neighbor
