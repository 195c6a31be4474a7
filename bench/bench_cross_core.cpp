// What it costs this machine to move data between its cores, the probe for the two-thread
// figures of docs/benchmarks.md ("Seventh pass"). Two chunks of the engine's thread team each
// write their half of 5,000 positions, as the kick does, in rounds; in the second measurement each
// also reads the other half afterwards, as the contact pass reads the spheres across the seam
// between its chunks, so that every round moves the lines written by one core to the other.
// The difference between the two is the price of that exchange.
//
//   build/bench/bench_cross_core [rounds]

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <Eigen/Core>

#include "core/parallel_for.hpp"

namespace {

using powderdem::chunk_range;
using powderdem::for_each_chunk;

constexpr int kPositions = 5000;
constexpr int kChunks = 2;

// Microseconds a round, averaged over `rounds`; with `read_other_half`, each chunk then sums the
// other chunk's half.
double round_us(int rounds, bool read_other_half, Eigen::Matrix3Xd& position,
                const Eigen::Matrix3Xd& velocity, double& sink) {
  double sums[kChunks] = {0.0, 0.0};
  const auto start = std::chrono::steady_clock::now();
  for (int round = 0; round < rounds; ++round) {
    for_each_chunk(kChunks, [&](int chunk) {
      const auto own = chunk_range(kPositions, chunk, kChunks);
      const auto count = own.end - own.begin;
      position.middleCols(own.begin, count) += 1e-9 * velocity.middleCols(own.begin, count);
      if (!read_other_half) return;
      const auto other = chunk_range(kPositions, (chunk + 1) % kChunks, kChunks);
      for (auto i = other.begin; i < other.end; ++i) sums[chunk] += position(0, i);
    });
  }
  const std::chrono::duration<double, std::micro> elapsed =
      std::chrono::steady_clock::now() - start;
  sink += sums[0] + sums[1];
  return elapsed.count() / rounds;
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 20000;
  if (rounds < 1 || rounds > 100'000'000) {
    std::fprintf(stderr, "bench_cross_core: rounds must be in [1, 1e8], got %s\n", argv[1]);
    return 2;
  }
  Eigen::Matrix3Xd position = Eigen::Matrix3Xd::Random(3, kPositions);
  const Eigen::Matrix3Xd velocity = Eigen::Matrix3Xd::Random(3, kPositions);
  double sink = 0.0;
  round_us(rounds / 10 + 1, true, position, velocity, sink);  // the team started, caches warm
  const double own_us = round_us(rounds, false, position, velocity, sink);
  const double exchange_us = round_us(rounds, true, position, velocity, sink);
  std::printf(
      "2 chunks, %d positions, %d rounds: own half %.2f us a round, with the other half read "
      "%.2f us (exchange %.2f us; checksum %g)\n",
      kPositions, rounds, own_us, exchange_us, exchange_us - own_us, sink);
  return 0;
}
