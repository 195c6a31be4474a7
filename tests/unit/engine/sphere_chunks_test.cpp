// Which spheres a parallel contact pass sums in one chunk: those whose listed pairs and wall
// candidates all fall in the same chunk. Each chunk takes the wall candidates of the spheres its
// pairs start at. A sphere left out of the rule would be written by two chunks.

#include <gtest/gtest.h>

#include <vector>

#include "pipeline/contact_pass.hpp"

namespace powderdem {
namespace {

// Two chunks: pairs 0-1 start at sphere 0, pairs 2-3 at sphere 3.
neighbor::SpherePairs four_pairs() {
  neighbor::SpherePairs pairs;
  for (const auto& [a, b] : {std::pair{0, 1}, {0, 4}, {3, 5}, {3, 6}}) {
    pairs.add(a, b, Vector3::Zero());
  }
  return pairs;
}

TEST(SphereChunks, EachChunkTakesTheWallsOfTheSpheresItsPairsStartAt) {
  const neighbor::SpherePairs pairs = four_pairs();
  WallCandidates walls;
  walls.sphere = {1, 2, 3, 4, 6};
  walls.wall = {0, 0, 0, 0, 0};
  const std::vector<std::int64_t> halves{0, 2, 4};
  const IndexRange first = wall_chunk_range(walls, pairs, halves, 0);
  const IndexRange second = wall_chunk_range(walls, pairs, halves, 1);
  EXPECT_EQ(first.begin, 0);
  EXPECT_EQ(first.end, 2);  // spheres 1 and 2, below sphere 3
  EXPECT_EQ(second.begin, 2);
  EXPECT_EQ(second.end, 5);
  const IndexRange all = wall_chunk_range(walls, pairs, std::vector<std::int64_t>{0, 4}, 0);
  EXPECT_EQ(all.begin, 0);
  EXPECT_EQ(all.end, 5);
}

TEST(SphereChunks, ASphereWhosePairsAndWallsFallInTwoChunksGoesThroughSlots) {
  const neighbor::SpherePairs pairs = four_pairs();
  WallCandidates walls;
  walls.sphere = {1, 3, 4};  // sphere 4's pair is in chunk 0, its wall in chunk 1
  walls.wall = {0, 0, 0};
  SphereChunks chunks;
  chunks.sort(8, pairs, walls, std::vector<std::int64_t>{0, 2, 4});
  EXPECT_EQ(chunks.chunks, 2);
  // Sphere 7 has neither pairs nor walls: nothing to add, so any chunk "has" it.
  EXPECT_EQ(chunks.in_one_chunk, (std::vector<std::uint8_t>{1, 1, 1, 1, 0, 1, 1, 1}));
  EXPECT_EQ(chunks.split, std::vector<std::int32_t>{4});
  chunks.sort(8, pairs, walls, std::vector<std::int64_t>{0, 4});  // one chunk has every sphere
  EXPECT_EQ(chunks.in_one_chunk, std::vector<std::uint8_t>(8, 1));
  EXPECT_TRUE(chunks.split.empty());
}

TEST(SphereChunks, ASphereWithPairsInBothChunksGoesThroughSlots) {
  neighbor::SpherePairs pairs;
  for (const auto& [a, b] : {std::pair{0, 2}, {1, 2}, {2, 3}, {2, 4}})
    pairs.add(a, b, Vector3::Zero());
  SphereChunks chunks;
  chunks.sort(5, pairs, WallCandidates{}, std::vector<std::int64_t>{0, 2, 4});
  EXPECT_EQ(chunks.in_one_chunk, (std::vector<std::uint8_t>{1, 1, 0, 1, 1}));
  EXPECT_EQ(chunks.split, std::vector<std::int32_t>{2});
  // Sphere 2's first chunk, 0, fills its first two slots (pairs 0 and 1) and adds them onto its
  // sums; both of chunk 1's pairs have sphere 2, so chunk 1 tests them all.
  EXPECT_EQ(chunks.first_pair_chunk, (std::vector<std::int16_t>{0, 0, 0, 1, 1}));
  EXPECT_EQ(chunks.first_chunk_slots, (std::vector<std::int32_t>{1, 1, 2, 1, 1}));
  EXPECT_EQ(chunks.shared_pairs_end, (std::vector<std::int64_t>{0, 4}));
}

// Three chunks: the spheres a chunk shares with an earlier one lie at its start, and past the
// last pair with one of them the chunk adds every pair's loads onto sums.
TEST(SphereChunks, EachChunkTestsOnlyThePairsUpToItsLastWithAnEarlierChunksSphere) {
  neighbor::SpherePairs pairs;
  for (const auto& [a, b] : {std::pair{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}, {5, 6}, {6, 7}})
    pairs.add(a, b, Vector3::Zero());
  pairs.add(8, 9, Vector3::Zero());  // no sphere of another chunk
  SphereChunks chunks;
  chunks.sort(10, pairs, WallCandidates{}, std::vector<std::int64_t>{0, 2, 5, 8});
  // Chunk 1 is pairs 2-4, (2,3) (3,4) (4,5): sphere 2 came first in chunk 0. Chunk 2 is pairs
  // 5-7, (5,6) (6,7) (8,9): sphere 5 came first in chunk 1.
  EXPECT_EQ(chunks.shared_pairs_end, (std::vector<std::int64_t>{0, 3, 6}));
  EXPECT_EQ(chunks.first_pair_chunk, (std::vector<std::int16_t>{0, 0, 0, 1, 1, 1, 2, 2, 2, 2}));
  EXPECT_EQ(chunks.first_chunk_slots, (std::vector<std::int32_t>{1, 2, 1, 2, 2, 1, 2, 1, 1, 1}));
  EXPECT_EQ(chunks.split, (std::vector<std::int32_t>{2, 5}));
}

}  // namespace
}  // namespace powderdem
