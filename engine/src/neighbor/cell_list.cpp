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
  rank_.resize(n);
  parallel_chunks(threads, n, [&](int chunk, std::int64_t begin, std::int64_t end) {
    std::vector<std::int32_t>& next = chunk_counts_[chunk];
    for (std::int64_t i = begin; i < end; ++i) {
      const std::int32_t rank = next[sphere_cell_[i]]++;
      sorted_[rank] = static_cast<std::int32_t>(i);
      rank_[i] = rank;
    }
  });
}

int CellList::later_neighbour_cells(const PairQuery& q, int here,
                                    std::array<int, 27>& cells) const {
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
  const auto distinct = std::unique(cells.begin(), cells.begin() + count);
  const auto later = std::upper_bound(cells.begin(), distinct, here);
  std::copy(later, distinct, cells.begin());
  return static_cast<int>(distinct - later);
}

void CellList::search_cells(const PairQuery& q, int first_cell, int end_cell, SpherePairs& in_order,
                            SpherePairs& reversed) const {
  in_order.clear();
  reversed.clear();
  std::array<int, 27> later{};
  for (int here = first_cell; here < end_cell; ++here) {
    if (cell_start_[here] == cell_start_[here + 1]) continue;  // most of a spreading box is air
    const int count = later_neighbour_cells(q, here, later);
    for (int s = cell_start_[here]; s < cell_start_[here + 1]; ++s) {
      const int i = sorted_[s];
      // As a full-shell search from the lower index would test it: b's image nearest a.
      auto test = [&](int j) {
        if (q.owner[j] == q.owner[i]) return;
        const int a = std::min(i, j);
        const int b = std::max(i, j);
        const Vector3 separation = q.position_m.col(b) - q.position_m.col(a);
        const Vector3 shift = q.box.image_shift(separation);
        const double limit = q.radius_m[a] + q.radius_m[b] + q.margin_m;
        if ((separation + shift).squaredNorm() < limit * limit)
          (i < j ? in_order : reversed).add(a, b, shift);
      };
      for (int t = s + 1; t < cell_start_[here + 1]; ++t) test(sorted_[t]);
      for (int k = 0; k < count; ++k) {
        for (int t = cell_start_[later[k]]; t < cell_start_[later[k] + 1]; ++t) test(sorted_[t]);
      }
    }
  }
}

// A counting sort by the rank of a. It is stable, and the pairs come in ascending rank of b: each
// was found while its b was searched, and the chunks searched runs of ascending rank.
void CellList::sort_reversed(int chunks) {
  const auto n = rank_.size();
  reversed_first_.assign(n + 1, 0);
  std::size_t total = 0;
  for (int chunk = 0; chunk < chunks; ++chunk) {
    for (const std::int32_t a : chunk_reversed_[chunk].a) ++reversed_first_[rank_[a] + 1];
    total += chunk_reversed_[chunk].size();
  }
  reversed_.resize(total);
  if (total == 0) return;
  for (std::size_t r = 0; r < n; ++r) reversed_first_[r + 1] += reversed_first_[r];
  std::vector<std::int32_t> next(reversed_first_.begin(), reversed_first_.end() - 1);
  for (int chunk = 0; chunk < chunks; ++chunk) {
    const SpherePairs& part = chunk_reversed_[chunk];
    for (std::size_t k = 0; k < part.size(); ++k) {
      const std::int32_t slot = next[rank_[part.a[k]]]++;
      reversed_.a[slot] = part.a[k];
      reversed_.b[slot] = part.b[k];
      reversed_.shift_m[slot] = part.shift_m[k];
    }
  }
}

void CellList::merge_chunk(int chunk, std::int32_t first_rank, std::int32_t end_rank,
                           std::size_t offset, SpherePairs& out) const {
  const SpherePairs& in_order = chunk_pairs_[chunk];
  const std::int32_t reversed_end = reversed_first_[end_rank];
  auto key = [this](const SpherePairs& p, std::size_t k) {
    return (static_cast<std::uint64_t>(rank_[p.a[k]]) << 32) |
           static_cast<std::uint32_t>(rank_[p.b[k]]);
  };
  std::int32_t r = reversed_first_[first_rank];
  if (r == reversed_end) {
    std::copy(in_order.a.begin(), in_order.a.end(), out.a.begin() + offset);
    std::copy(in_order.b.begin(), in_order.b.end(), out.b.begin() + offset);
    std::copy(in_order.shift_m.begin(), in_order.shift_m.end(), out.shift_m.begin() + offset);
    return;
  }
  std::size_t i = 0;
  for (std::size_t o = offset; i < in_order.size() || r < reversed_end; ++o) {
    const bool reversed_next =
        r < reversed_end && (i == in_order.size() || key(reversed_, r) < key(in_order, i));
    const SpherePairs& from = reversed_next ? reversed_ : in_order;
    const std::size_t k = reversed_next ? static_cast<std::size_t>(r++) : i++;
    out.a[o] = from.a[k];
    out.b[o] = from.b[k];
    out.shift_m[o] = from.shift_m[k];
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
  chunk_pairs_.resize(chunks);
  chunk_reversed_.resize(chunks);
  for_each_chunk(chunks, [&](int chunk) {
    chunk_pairs_[chunk].reserve(expected / static_cast<std::size_t>(chunks) * 5 / 4);
    search_cells(q, first_cell[chunk], first_cell[chunk + 1], chunk_pairs_[chunk],
                 chunk_reversed_[chunk]);
  });
  sort_reversed(chunks);
  if (chunks == 1 && reversed_.size() == 0) {  // the list as found; `out`'s storage is reused
    std::swap(out, chunk_pairs_[0]);
    return;
  }
  // Chunk c's part of the list: the pairs whose a lies in its run of cells.
  auto first_rank = [&](int chunk) { return cell_start_[first_cell[chunk]]; };
  std::vector<std::size_t> offset(chunks + 1, 0);
  for (int chunk = 0; chunk < chunks; ++chunk) {
    offset[chunk + 1] = offset[chunk] + chunk_pairs_[chunk].size() +
                        static_cast<std::size_t>(reversed_first_[first_rank(chunk + 1)] -
                                                 reversed_first_[first_rank(chunk)]);
  }
  out.resize(offset[chunks]);
  for_each_chunk(chunks, [&](int chunk) {
    merge_chunk(chunk, first_rank(chunk), first_rank(chunk + 1), offset[chunk], out);
  });
}

}  // namespace powderdem::neighbor
