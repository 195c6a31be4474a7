#include "pipeline/reductions.hpp"

namespace powderdem {

void Incidence::build(std::int64_t sphere_count, const neighbor::SpherePairs& pairs,
                      const std::vector<std::int32_t>& wall_sphere) {
  const auto n = static_cast<std::size_t>(sphere_count);
  pair_first = neighbor::incidence_offsets(sphere_count, pairs);
  slot_of_a.resize(pairs.size());
  slot_of_b.resize(pairs.size());
  std::vector<std::int32_t> next(pair_first.begin(), pair_first.end() - 1);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    slot_of_a[k] = next[pairs.a[k]]++;
    slot_of_b[k] = next[pairs.b[k]]++;
  }
  wall_first.assign(n + 1, 0);
  for (const std::int32_t s : wall_sphere) ++wall_first[s + 1];
  for (std::size_t s = 0; s < n; ++s) wall_first[s + 1] += wall_first[s];
}

void SphereChunks::sort(std::int64_t sphere_count, const neighbor::SpherePairs& pairs,
                        const WallCandidates& walls, std::span<const std::int64_t> first_pairs) {
  const auto n = static_cast<std::size_t>(sphere_count);
  const int pass_chunks = static_cast<int>(first_pairs.size()) - 1;
  pair_first.assign(first_pairs.begin(), first_pairs.end());
  in_one_chunk.assign(n, 1);
  first_pair_chunk.assign(n, -1);
  first_chunk_slots.assign(n, 0);
  std::vector<int> chunk_of(n, -1);
  auto note = [&](std::int32_t s, int chunk) {
    if (chunk_of[s] < 0) chunk_of[s] = chunk;
    if (chunk_of[s] != chunk) in_one_chunk[s] = 0;
  };
  auto note_pair = [&](std::int32_t s, int chunk) {
    if (first_pair_chunk[s] < 0) first_pair_chunk[s] = static_cast<std::int16_t>(chunk);
    if (first_pair_chunk[s] == chunk) ++first_chunk_slots[s];
    note(s, chunk);
  };
  shared_pairs_end.assign(static_cast<std::size_t>(pass_chunks), 0);
  for (int chunk = 0; chunk < pass_chunks; ++chunk) {
    std::int64_t shared_end = pair_first[chunk];
    for (std::int64_t k = pair_first[chunk]; k < pair_first[chunk + 1]; ++k) {
      note_pair(pairs.a[k], chunk);
      note_pair(pairs.b[k], chunk);
      // Noted, each sphere's first chunk is an earlier one or this.
      if (first_pair_chunk[pairs.a[k]] < chunk || first_pair_chunk[pairs.b[k]] < chunk) {
        shared_end = k + 1;
      }
    }
    shared_pairs_end[chunk] = shared_end;
    const IndexRange wall_range = wall_chunk_range(walls, pairs, pair_first, chunk);
    for (std::int64_t k = wall_range.begin; k < wall_range.end; ++k) note(walls.sphere[k], chunk);
  }
  chunks = pass_chunks;
  list_split();
}

void SphereChunks::list_split() {
  split.clear();
  for (std::size_t s = 0; s < in_one_chunk.size(); ++s) {
    if (!in_one_chunk[s]) split.push_back(static_cast<std::int32_t>(s));
  }
}

void summarise_contacts(std::span<const OverlapScan> pair_scans, const WallCandidates& walls,
                        const ContactResults& wall_results, const Eigen::VectorXd& sphere_radius_m,
                        std::size_t wall_count, ContactSummary& summary) {
  OverlapScan all;
  for (const OverlapScan& scan : pair_scans) all.append(scan);
  summary.wall_force_n.assign(wall_count, Vector3::Zero());
  for (std::size_t k = 0; k < walls.size(); ++k) {
    if (!wall_results.touching[k]) continue;
    const int s = walls.sphere[k];
    summary.wall_force_n[walls.wall[k]] -= wall_results.force_n.col(k);
    all.note(wall_results.overlap_m[k], sphere_radius_m[s], s);
  }
  summary.contact_count = all.count;
  summary.max_overlap_ratio = all.max_ratio;
  summary.max_overlap_sphere = all.max_sphere;
}

}  // namespace powderdem
