#pragma once
// Linked-cell pair search: spheres binned into cells at least as wide as the largest reach,
// so every pair within reach sits in the same or an adjacent cell. Binning and search run on
// query.threads threads and list the pairs in the same order for any count: cell by cell in
// traversal order, each thread searching a contiguous run of cells into its own buffer.

#include <algorithm>
#include <array>
#include <vector>

#include "neighbor/sphere_pairs.hpp"

namespace powderdem::neighbor {

class CellList {
 public:
  // The grid's bounds: per axis, and in all a fixed floor or a few cells per sphere, so that a
  // sparse box gets wide cells rather than memory in proportion to its volume. Every scene the
  // regression records were taken with stays below both (its grid is unchanged).
  static constexpr int kMaxCellsPerAxis = 1 << 10;
  static double max_cells(double spheres) { return std::max(double{1 << 20}, 8.0 * spheres); }

  // Positions may lie outside the box along its periodic axes (spheres of clumps whose centres
  // were wrapped): they are binned by their image inside it.
  void find_pairs(const PairQuery& query, SpherePairs& out);

  // The spheres of the last search cell by cell, in the order the search visits the cells.
  const std::vector<std::int32_t>& traversal_order() const { return sorted_; }

 private:
  std::array<int, 3> cell_of(const Vector3& position) const;
  int flat(const std::array<int, 3>& cell) const {
    const auto [fastest, middle, slowest] = stride_order_;
    return (cell[slowest] * dims_[middle] + cell[middle]) * dims_[fastest] + cell[fastest];
  }
  void bin(const PairQuery& query, int threads);
  // The distinct cells around `here` (itself included), ascending.
  int neighbour_cells(const PairQuery& query, int here, std::array<int, 27>& cells) const;
  void search_cells(const PairQuery& query, int first_cell, int end_cell, SpherePairs& out) const;

  std::array<int, 3> dims_{1, 1, 1};
  // The axes from the one whose cells are adjacent in traversal order to the one whose cells are
  // furthest apart: by ascending cell count, so that the cells around one lie within the fewest
  // cells of its run (the search's working set) and a split of the run into chunks cuts the
  // box across its smallest section.
  std::array<int, 3> stride_order_{0, 1, 2};
  std::array<bool, 3> periodic_{false, false, false};
  Vector3 lower_ = Vector3::Zero();
  Vector3 width_ = Vector3::Ones();
  std::vector<std::int32_t> cell_start_;  // CSR offsets into sorted_
  std::vector<std::int32_t> sorted_;      // sphere indices grouped by cell, ascending in each
  std::vector<std::int32_t> sphere_cell_;
  std::vector<std::vector<std::int32_t>> chunk_counts_;  // per binning chunk, per cell
  std::vector<SpherePairs> chunk_pairs_;                 // per search chunk
};

}  // namespace powderdem::neighbor
