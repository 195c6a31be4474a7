#pragma once
// Linked-cell pair search: spheres binned into cells at least as wide as the largest reach,
// so every pair within reach sits in the same or an adjacent cell. Each sphere is tested against
// the spheres after it in its own cell and those of the adjacent cells after its own in
// traversal order (a half shell: 13 of the 26 in the interior of the grid), so every pair is
// tested once. Binning and search run on query.threads threads and list the pairs in the same
// order for any count: a < b, by the traversal rank of a, then of b (the order of a full-shell
// search keeping b > a, which the contact pass sums loads in). Each thread searches a contiguous
// run of cells into its own buffers.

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
  // The distinct cells around `here` that come after it in traversal order, ascending.
  int later_neighbour_cells(const PairQuery& query, int here, std::array<int, 27>& cells) const;
  // The pairs of the spheres in cells [first_cell, end_cell) with the spheres after them: into
  // `in_order` where the sphere searched has the lower index (the list's order already), else
  // into `reversed` (a pair to be put in its place under its a, which comes later).
  void search_cells(const PairQuery& query, int first_cell, int end_cell, SpherePairs& in_order,
                    SpherePairs& reversed) const;
  // The reversed pairs of every chunk, in order of the rank of a, then of b, into reversed_.
  void sort_reversed(int chunks);
  // Chunk `chunk`'s in-order pairs and the reversed pairs whose a it searched, merged into
  // `out` from `offset`.
  void merge_chunk(int chunk, std::int32_t first_rank, std::int32_t end_rank, std::size_t offset,
                   SpherePairs& out) const;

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
  std::vector<std::int32_t> rank_;        // each sphere's place in sorted_
  std::vector<std::int32_t> sphere_cell_;
  std::vector<std::vector<std::int32_t>> chunk_counts_;  // per binning chunk, per cell
  std::vector<SpherePairs> chunk_pairs_;                 // per search chunk, in order
  std::vector<SpherePairs> chunk_reversed_;              // per search chunk
  SpherePairs reversed_;                                 // of all chunks, by rank of a, then of b
  std::vector<std::int32_t> reversed_first_;  // per rank of a: its first entry in reversed_
};

}  // namespace powderdem::neighbor
