#include "neighbor/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/grid_dims.hpp"
#include "core/parallel_for.hpp"

namespace powderdem::neighbor {

std::array<int, 3> CellList::cell_of(const Vector3& position) const {
  std::array<int, 3> cell{};
  for (int axis = 0; axis < 3; ++axis) {
    int index = static_cast<int>(std::floor((position[axis] - lower_[axis]) / width_[axis]));
    // A clump's sphere may stick out of the box although its body's centre was wrapped: along a
    // periodic axis it belongs to the cell of its image.
    if (periodic_[axis]) index = ((index % dims_[axis]) + dims_[axis]) % dims_[axis];
    cell[axis] = std::clamp(index, 0, dims_[axis] - 1);
  }
  return cell;
}

// A counting sort of the spheres by cell, stable (ascending index within a cell): each chunk of
// spheres counts its own, and chunk c's spheres go after those of chunks before it.
void CellList::bin(const PairQuery& q, int threads) {
  const int n = static_cast<int>(q.radius_m.size());
  const int cells = dims_[0] * dims_[1] * dims_[2];
  sphere_cell_.resize(n);
  const int chunks = chunk_count(threads, n);
  chunk_counts_.resize(chunks);
  parallel_chunks(threads, n, [&](int chunk, std::int64_t begin, std::int64_t end) {
    std::vector<std::int32_t>& count = chunk_counts_[chunk];
    count.assign(cells, 0);
    for (std::int64_t i = begin; i < end; ++i) {
      sphere_cell_[i] = flat(cell_of(q.position_m.col(i)));
      ++count[sphere_cell_[i]];
    }
  });
  // Turn the counts into each chunk's first slot per cell.
  cell_start_.resize(cells + 1);
  std::int32_t slot = 0;
  for (int c = 0; c < cells; ++c) {
    cell_start_[c] = slot;
    for (int chunk = 0; chunk < chunks; ++chunk) {
      const std::int32_t count = chunk_counts_[chunk][c];
      chunk_counts_[chunk][c] = slot;
      slot += count;
    }
  }
  cell_start_[cells] = slot;
  sorted_.resize(n);
  parallel_chunks(threads, n, [&](int chunk, std::int64_t begin, std::int64_t end) {
    std::vector<std::int32_t>& next = chunk_counts_[chunk];
    for (std::int64_t i = begin; i < end; ++i)
      sorted_[next[sphere_cell_[i]]++] = static_cast<std::int32_t>(i);
  });
}

int CellList::neighbour_cells(const PairQuery& q, int here, std::array<int, 27>& cells) const {
  const auto [fastest, middle, slowest] = stride_order_;
  std::array<int, 3> cell{};
  cell[fastest] = here % dims_[fastest];
  cell[middle] = (here / dims_[fastest]) % dims_[middle];
  cell[slowest] = here / (dims_[fastest] * dims_[middle]);
  // On a periodic axis of fewer than three cells, several offsets land on the same cell.
  int count = 0;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        std::array<int, 3> other{cell[0] + dx, cell[1] + dy, cell[2] + dz};
        bool inside = true;
        for (int axis = 0; axis < 3; ++axis) {
          if (other[axis] >= 0 && other[axis] < dims_[axis]) continue;
          if (q.box.periodic(axis)) {
            other[axis] = (other[axis] + dims_[axis]) % dims_[axis];
          } else {
            inside = false;
          }
        }
        if (inside) cells[count++] = flat(other);
      }
    }
  }
  std::sort(cells.begin(), cells.begin() + count);
  return static_cast<int>(std::unique(cells.begin(), cells.begin() + count) - cells.begin());
}

void CellList::search_cells(const PairQuery& q, int first_cell, int end_cell,
                            SpherePairs& out) const {
  out.clear();
  std::array<int, 27> neighbours{};
  for (int here = first_cell; here < end_cell; ++here) {
    if (cell_start_[here] == cell_start_[here + 1]) continue;  // most of a spreading box is air
    const int count = neighbour_cells(q, here, neighbours);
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

void CellList::find_pairs(const PairQuery& q, SpherePairs& out) {
  const std::size_t expected = out.size();  // the last search's count: a list changes slowly
  out.clear();
  const int n = static_cast<int>(q.radius_m.size());
  if (n == 0) return;
  const double reach = 2.0 * q.radius_m.maxCoeff() + q.margin_m;
  lower_ = q.box.lower();
  dims_ = grid_dims(q.box.length(), reach, kMaxCellsPerAxis, max_cells(n));
  // On a tie z runs fastest, then y: a spreading box is longest in x, the blade's direction.
  stride_order_ = {2, 1, 0};
  std::stable_sort(stride_order_.begin(), stride_order_.end(),
                   [this](int a, int b) { return dims_[a] < dims_[b]; });
  for (int axis = 0; axis < 3; ++axis) {
    periodic_[axis] = q.box.periodic(axis);
    width_[axis] = q.box.length()[axis] / dims_[axis];
  }
  const int cells = dims_[0] * dims_[1] * dims_[2];
  bin(q, q.threads);

  // Runs of cells with about equal numbers of spheres, one per thread, searched side by side and
  // joined in order.
  const int chunks = chunk_count(q.threads, n);
  std::vector<int> first_cell(chunks + 1, cells);
  first_cell[0] = 0;
  for (int chunk = 1, c = 0; chunk < chunks; ++chunk) {
    const std::int64_t target = static_cast<std::int64_t>(n) * chunk / chunks;
    while (c < cells && cell_start_[c] < target) ++c;
    first_cell[chunk] = c;
  }
  if (chunks == 1) {  // straight into `out`, whose storage is warm from the last search
    search_cells(q, 0, cells, out);
    return;
  }
  chunk_pairs_.resize(chunks);
  for_each_chunk(chunks, [&](int chunk) {
    chunk_pairs_[chunk].reserve(expected / static_cast<std::size_t>(chunks) * 5 / 4);
    search_cells(q, first_cell[chunk], first_cell[chunk + 1], chunk_pairs_[chunk]);
  });
  std::vector<std::size_t> offset(chunks + 1, 0);
  for (int chunk = 0; chunk < chunks; ++chunk)
    offset[chunk + 1] = offset[chunk] + chunk_pairs_[chunk].size();
  out.resize(offset[chunks]);
  for_each_chunk(chunks, [&](int chunk) {
    const SpherePairs& part = chunk_pairs_[chunk];
    std::copy(part.a.begin(), part.a.end(), out.a.begin() + offset[chunk]);
    std::copy(part.b.begin(), part.b.end(), out.b.begin() + offset[chunk]);
    std::copy(part.shift_m.begin(), part.shift_m.end(), out.shift_m.begin() + offset[chunk]);
  });
}

}  // namespace powderdem::neighbor
